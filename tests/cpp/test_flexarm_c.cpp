// The C interface (flexarm/flexarm_c.h), called from C++: each object's life cycle, the error
// codes and messages for bad input, and the design helpers against the C++ functions they wrap.
// (The header is compiled as C99 by examples/c_controller, run by ctest.)

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <string>

#include "flexarm/config.hpp"
#include "flexarm/flexarm_c.h"
#include "flexarm/sim/rk4.hpp"
#include "flexarm/sim/step_map.hpp"
#include "paper_scenario.hpp"

namespace {

std::string last_message() { return flexarm_last_error_message(); }

TEST(CInterface, PdLifeCycle) {
  flexarm_pd* pd = nullptr;
  ASSERT_EQ(flexarm_pd_create(1.2, 0.8, &pd), FLEXARM_OK);
  ASSERT_NE(pd, nullptr);
  EXPECT_DOUBLE_EQ(flexarm_pd_step(pd, 0.01, -0.5), -(1.2 * 0.01 + 0.8 * -0.5));
  flexarm_pd_reset(pd);
  flexarm_pd_destroy(pd);
  flexarm_pd_destroy(nullptr);
  EXPECT_EQ(flexarm_pd_step(nullptr, 1.0, 1.0), 0.0);
}

TEST(CInterface, DfsLifeCycle) {
  flexarm_dfs* dfs = nullptr;
  ASSERT_EQ(flexarm_dfs_create(55.0, 2, &dfs), FLEXARM_OK);
  flexarm_dfs_reset(dfs, 0.1);
  EXPECT_DOUBLE_EQ(flexarm_dfs_step(dfs, 0.1), 0.0);
  EXPECT_DOUBLE_EQ(flexarm_dfs_step(dfs, 0.3), -55.0 * (0.3 - 0.1));
  EXPECT_DOUBLE_EQ(flexarm_dfs_step(dfs, 0.2), -55.0 * (0.2 - 0.1));
  EXPECT_DOUBLE_EQ(flexarm_dfs_step(dfs, 0.0), -55.0 * (0.0 - 0.3));
  flexarm_dfs_reset(dfs, 0.0);
  EXPECT_DOUBLE_EQ(flexarm_dfs_step(dfs, 1.0), -55.0);
  flexarm_dfs_destroy(dfs);
}

TEST(CInterface, StateFeedbackLifeCycle) {
  const std::array<double, 3> k{1.0, -2.0, 0.5};
  const std::array<double, 3> x{0.2, 0.1, -1.0};
  flexarm_state_feedback* sf = nullptr;
  ASSERT_EQ(flexarm_state_feedback_create(k.data(), k.size(), &sf), FLEXARM_OK);
  EXPECT_DOUBLE_EQ(flexarm_state_feedback_step(sf, x.data()), -(0.2 - 0.2 - 0.5));
  flexarm_state_feedback_reset(sf);
  EXPECT_EQ(flexarm_state_feedback_step(sf, nullptr), 0.0);
  flexarm_state_feedback_destroy(sf);
}

TEST(CInterface, BadInputGivesACodeAndAMessageAndNoHandle) {
  flexarm_dfs* dfs = nullptr;
  EXPECT_EQ(flexarm_dfs_create(55.0, 0, &dfs), FLEXARM_ERROR_OUT_OF_RANGE);
  EXPECT_EQ(dfs, nullptr);
  EXPECT_EQ(last_message(),
            "delay (samples) must be an integer in [1, 1000000] (the limit of a delay line of "
            "dynamic capacity: 8 MB; docs/limits.md), got 0");
  // the limits of docs/limits.md, before anything is allocated (INT_MAX: a 16 GiB line)
  EXPECT_EQ(flexarm_dfs_create(55.0, 2147483647, &dfs), FLEXARM_ERROR_OUT_OF_RANGE);
  EXPECT_EQ(dfs, nullptr);
  EXPECT_EQ(flexarm_dfs_create(0.0, 5, &dfs), FLEXARM_ERROR_OUT_OF_RANGE);
  EXPECT_EQ(flexarm_dfs_create(NAN, 5, &dfs), FLEXARM_ERROR_NOT_FINITE);
  EXPECT_EQ(last_message(), "dfs.k must be finite and non-zero, got nan");
  EXPECT_EQ(flexarm_dfs_create(55.0, 5, nullptr), FLEXARM_ERROR_NULL_POINTER);
  EXPECT_EQ(last_message(), "out must not be null");
  EXPECT_EQ(dfs, nullptr);

  flexarm_pd* pd = nullptr;
  EXPECT_EQ(flexarm_pd_create(INFINITY, 0.8, &pd), FLEXARM_ERROR_NOT_FINITE);
  EXPECT_EQ(pd, nullptr);

  const std::array<double, 3> k{1.0, NAN, 0.5};
  flexarm_state_feedback* sf = nullptr;
  EXPECT_EQ(flexarm_state_feedback_create(k.data(), 3, &sf), FLEXARM_ERROR_NOT_FINITE);
  EXPECT_EQ(last_message(), "state feedback gain K[1] must be finite, got nan");
  EXPECT_EQ(flexarm_state_feedback_create(k.data(), 0, &sf), FLEXARM_ERROR_SIZE_MISMATCH);
  EXPECT_EQ(flexarm_state_feedback_create(nullptr, 3, &sf), FLEXARM_ERROR_NULL_POINTER);
  EXPECT_EQ(sf, nullptr);

  // A successful call leaves the last message alone.
  ASSERT_EQ(flexarm_pd_create(1.0, 1.0, &pd), FLEXARM_OK);
  EXPECT_EQ(last_message(), "state feedback gain K must not be null");
  flexarm_pd_destroy(pd);
}

TEST(CInterface, StatusNamesAndVersion) {
  EXPECT_STREQ(flexarm_status_name(FLEXARM_OK), "ok");
  EXPECT_STREQ(flexarm_status_name(FLEXARM_ERROR_SIZE_MISMATCH), "size mismatch");
  EXPECT_STREQ(flexarm_version(), FLEXARM_VERSION_STRING);
}

TEST(CInterface, DesignHelpersMatchTheCppFunctions) {
  const flexarm::AmmModel model = flexarm::test::paper_model();
  const flexarm::StateSpace& ss = model.state_space();
  const flexarm_beam beam = flexarm_beam_paper();
  EXPECT_EQ(beam.length, 0.9);
  EXPECT_EQ(beam.hub_inertia, 5.8598e-4);
  Eigen::Matrix<double, 6, 6> A;
  Eigen::Matrix<double, 6, 1> b;
  ASSERT_EQ(flexarm_amm_state_space(&beam, 2, 0.01, A.data(), b.data(), 6), FLEXARM_OK);
  EXPECT_EQ(Eigen::MatrixXd(A), ss.A);
  EXPECT_EQ(Eigen::VectorXd(b), ss.B.col(0));
  EXPECT_EQ(flexarm_amm_state_space(&beam, 2, 0.01, A.data(), b.data(), 8),
            FLEXARM_ERROR_SIZE_MISMATCH);
  EXPECT_EQ(last_message(), "n_states must be 2 (n_modes + 1) = 6 for n_modes = 2, got 8");
  flexarm_beam bad = beam;
  bad.youngs_modulus = -1.0;
  EXPECT_EQ(flexarm_amm_state_space(&bad, 2, 0.01, A.data(), b.data(), 6),
            FLEXARM_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(last_message().find("youngs_modulus"), std::string::npos) << last_message();

  Eigen::Matrix<double, 6, 6> Q = Eigen::Matrix<double, 6, 6>::Zero();
  Q.topLeftCorner<3, 3>().diagonal().setConstant(10.0);
  Eigen::Matrix<double, 6, 1> K;
  ASSERT_EQ(flexarm_lqr_gain(A.data(), b.data(), Q.data(), 1.0, 6, K.data()), FLEXARM_OK);
  EXPECT_EQ(Eigen::VectorXd(K), flexarm::test::paper_lqr_gain(model));
  EXPECT_EQ(flexarm_lqr_gain(A.data(), b.data(), Q.data(), -1.0, 6, K.data()),
            FLEXARM_ERROR_INVALID_ARGUMENT);
  EXPECT_FALSE(last_message().empty());
}

TEST(CInterface, PlantStepMatchesRk4) {
  const flexarm::AmmModel model = flexarm::test::paper_model();
  const flexarm::StateSpace& ss = model.state_space();
  const Eigen::MatrixXd A = ss.A;
  const Eigen::VectorXd b = ss.B.col(0);
  flexarm_plant* plant = nullptr;
  ASSERT_EQ(flexarm_plant_create_rk4(A.data(), b.data(), 6, 5e-4, 2, &plant), FLEXARM_OK);
  EXPECT_EQ(flexarm_plant_size(plant), 6u);
  flexarm::Rk4Stepper rk4(A, b);
  Eigen::VectorXd x = flexarm::test::paper_x0(), xr = x;
  for (int k = 0; k < 200; ++k) {
    flexarm_plant_step(plant, x.data(), 0.01);
    rk4.step(xr, 0.01, 5e-4);
    rk4.step(xr, 0.01, 5e-4);
  }
  EXPECT_LT((x - xr).cwiseAbs().maxCoeff(), 1e-14);
  flexarm_plant_destroy(plant);

  const flexarm::StepMap map = flexarm::rk4_step_map(A, b, 1e-3);
  ASSERT_EQ(flexarm_plant_create(map.P.data(), map.G.data(), 6, &plant), FLEXARM_OK);
  Eigen::VectorXd y = flexarm::test::paper_x0();
  flexarm_plant_step(plant, y.data(), 0.5);
  EXPECT_EQ(y, Eigen::VectorXd(map.P * flexarm::test::paper_x0() + map.G * 0.5));
  flexarm_plant_step(nullptr, y.data(), 0.5);  // a no-op
  flexarm_plant_destroy(plant);

  plant = nullptr;
  EXPECT_EQ(flexarm_plant_create_rk4(A.data(), b.data(), 6, -1e-3, 1, &plant),
            FLEXARM_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(flexarm_plant_create_rk4(A.data(), b.data(), 6, 1e-3, 0, &plant),
            FLEXARM_ERROR_INVALID_ARGUMENT);
  // the Python limit of 1e5 substeps, before the substeps matrix products
  EXPECT_EQ(flexarm_plant_create_rk4(A.data(), b.data(), 6, 1e-3, 2147483647, &plant),
            FLEXARM_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(flexarm_last_error_message()).find("the limit is 100000"),
            std::string::npos);
  EXPECT_EQ(flexarm_plant_create(map.P.data(), nullptr, 6, &plant), FLEXARM_ERROR_NULL_POINTER);
  EXPECT_EQ(flexarm_plant_create(map.P.data(), map.G.data(), 0, &plant),
            FLEXARM_ERROR_SIZE_MISMATCH);
  Eigen::MatrixXd P = map.P;
  P(2, 3) = NAN;
  EXPECT_EQ(flexarm_plant_create(P.data(), map.G.data(), 6, &plant), FLEXARM_ERROR_NOT_FINITE);
  EXPECT_EQ(plant, nullptr);
  EXPECT_EQ(flexarm_plant_size(nullptr), 0u);
}

}  // namespace
