#include "flexarm/sim/simulate.hpp"

#include <gtest/gtest.h>

#include <string>
#include <unsupported/Eigen/MatrixFunctions>

#include "flexarm/core/error.hpp"
#include "flexarm/sim/rk4.hpp"

namespace {

using flexarm::AmmModel;

AmmModel model() { return AmmModel(flexarm::BeamParameters{}, flexarm::AmmOptions{}); }

Eigen::VectorXd paper_x0() {
  Eigen::VectorXd x0(6);
  x0 << 0, 0, 1e-3, 0, 1e-5, 0;
  return x0;
}

TEST(Simulate, OpenLoopIsTheRk4PolynomialMapAtEverySample) {
  // One RK4 step of x' = A x is x+ = (I + Z + Z^2/2 + Z^3/6 + Z^4/24) x with Z = A h.
  const AmmModel m = model();
  const auto r = flexarm::simulate(m, flexarm::OpenLoop{}, paper_x0(), {1000.0, 0.5, 1});
  ASSERT_EQ(r.time.size(), 501);
  const Eigen::MatrixXd Z = m.state_space().A * 1e-3;
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(6, 6);
  const Eigen::MatrixXd step = I + Z * (I + Z * (I / 2 + Z * (I / 6 + Z / 24)));
  Eigen::VectorXd x = paper_x0();
  double worst = 0.0, scale = 0.0;
  for (int k = 0; k <= 500; ++k) {
    worst = std::max(worst, (r.states.row(k).transpose() - x).cwiseAbs().maxCoeff());
    scale = std::max(scale, x.cwiseAbs().maxCoeff());
    x = step * x;
  }
  EXPECT_LT(worst, 1e-12 * scale);
}

TEST(Simulate, StepMapLoopEqualsStageByStageRk4ToRounding) {
  // The loop runs on the precomputed map x+ = P x + G u; a loop of Rk4Stepper::step() calls
  // with the same controller must give the same trajectory up to rounding.
  for (int n_modes : {2, 5, 12}) {  // fixed-size (6, 12 states) and dynamic (26 states) paths
    const AmmModel m(flexarm::BeamParameters{}, flexarm::AmmOptions{n_modes});
    const int nx = m.n_states();
    Eigen::VectorXd x0 = Eigen::VectorXd::Zero(nx);
    x0(1) = 1e-3;
    x0(2) = 2e-4;
    const int substeps = n_modes > 2 ? 8 : 1;
    const auto r = flexarm::simulate(m, flexarm::PdController(1.2, 0.8), x0,
                                     {1000.0, 0.3, substeps});
    flexarm::Rk4Stepper rk4(m.state_space().A, m.state_space().B.col(0));
    Eigen::VectorXd x = x0;
    double worst = 0.0, worst_u = 0.0;
    for (Eigen::Index k = 0; k < r.time.size(); ++k) {
      const double u = -(1.2 * x(0) + 0.8 * x(m.hub_velocity_index()));
      worst = std::max(worst, (r.states.row(k).transpose() - x).cwiseAbs().maxCoeff());
      worst_u = std::max(worst_u, std::abs(r.control(k) - u));
      for (int s = 0; s < substeps; ++s) rk4.step(x, u, 1e-3 / substeps);
    }
    EXPECT_LT(worst, 1e-12 * r.states.cwiseAbs().maxCoeff()) << "n_modes = " << n_modes;
    EXPECT_LT(worst_u, 1e-12 * r.control.cwiseAbs().maxCoeff()) << "n_modes = " << n_modes;
  }
}

TEST(Simulate, OpenLoopIsCloseToTheExactSolutionAsRk4Predicts) {
  // Against the matrix exponential, RK4's error is O((w h)^4): 16 times smaller with 2 substeps.
  const AmmModel m = model();
  const Eigen::MatrixXd exact_step = (m.state_space().A * 1e-3).exp();
  double err[2] = {0.0, 0.0};
  for (int s = 0; s < 2; ++s) {
    const auto r = flexarm::simulate(m, flexarm::OpenLoop{}, paper_x0(), {1000.0, 0.5, 1 << s});
    Eigen::VectorXd x = paper_x0();
    for (int k = 0; k <= 500; ++k) {
      err[s] = std::max(err[s], (r.states.row(k).transpose() - x).cwiseAbs().maxCoeff());
      x = exact_step * x;
    }
  }
  EXPECT_NEAR(err[0] / err[1], 16.0, 2.0);
}

TEST(Simulate, OpenLoopConservesAngularMomentumWithoutMassDamping) {
  // With alpha = 0 the first rows of K and D vanish, so (M Q')_0 is conserved (no torque).
  const AmmModel m = model();
  ASSERT_EQ(m.rayleigh_alpha(), 0.0);
  const auto r = flexarm::simulate(m, flexarm::OpenLoop{}, paper_x0(), {1000.0, 2.0, 1});
  const Eigen::RowVectorXd row = m.mass().row(0);
  const double h0 = row.dot(paper_x0().tail(3));
  for (Eigen::Index k = 0; k < r.time.size(); k += 100) {
    // RK4 keeps linear invariants exactly; what is left is rounding in a sum of terms ~1e-2
    EXPECT_NEAR(row.dot(r.states.row(k).tail(3)), h0, 1e-15);
  }
}

TEST(Simulate, ControlIsComputedFromTheSampledStateAndHeld) {
  const AmmModel m = model();
  const auto r = flexarm::simulate(m, flexarm::PdController(1.2, 0.8), paper_x0(), {1000.0, 0.1, 1});
  for (Eigen::Index k = 0; k < r.time.size(); ++k) {
    EXPECT_DOUBLE_EQ(r.control(k), -(1.2 * r.states(k, 0) + 0.8 * r.states(k, 3)));
  }
  const auto d = flexarm::simulate(m, flexarm::DelayedFeedbackController(55.0, 5), paper_x0(),
                                   {1000.0, 0.1, 1});
  for (Eigen::Index k = 0; k < d.time.size(); ++k) {
    const double past = k >= 5 ? d.states(k - 5, 0) : paper_x0()(0);
    EXPECT_DOUBLE_EQ(d.control(k), -55.0 * (d.states(k, 0) - past));
  }
}

TEST(Simulate, SubstepsConvergeAtFourthOrderToTheSampledDataSolution) {
  const AmmModel m = model();
  const flexarm::PdController pd(1.2, 0.8);
  const auto reference = flexarm::simulate(m, pd, paper_x0(), {1000.0, 0.2, 64});
  double err[2];
  for (int s = 0; s < 2; ++s) {
    const auto r = flexarm::simulate(m, pd, paper_x0(), {1000.0, 0.2, 1 << s});
    err[s] = (r.states - reference.states).cwiseAbs().maxCoeff();
  }
  EXPECT_NEAR(err[0] / err[1], 16.0, 2.0);
}

TEST(Simulate, OutputsAreTheOutputMatrixTimesTheStates) {
  const AmmModel m = model();
  const auto r = flexarm::simulate(m, flexarm::OpenLoop{}, paper_x0(), {1000.0, 0.05, 1});
  const Eigen::MatrixXd expected = r.states * m.state_space().C.transpose();
  EXPECT_TRUE(r.outputs.isApprox(expected, 1e-14));
}

TEST(Simulate, DivergenceStopsWithTheTimeAndTheController) {
  const AmmModel m = model();
  try {
    // negative stiffness: exponential growth at ~500 1/s, well inside RK4's stable step
    flexarm::simulate(m, flexarm::PdController(-1e4, 0.0), paper_x0(), {1000.0, 5.0, 1});
    FAIL() << "a diverging run returned";
  } catch (const flexarm::NumericalError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("t = "), std::string::npos) << msg;
    EXPECT_NE(msg.find("'pd'"), std::string::npos) << msg;
  }
}

TEST(Simulate, DivergenceNamesTheFirstNonFiniteSample) {
  // A loop written here on the RK4 polynomial map (the same arithmetic as the library's, not
  // its code) finds the first sample whose state is not finite; the error must name that time,
  // whether it falls between the library loop's periodic checks or not. (A stage-by-stage loop
  // overflows a few samples earlier: its stages A x grow past the largest double first.)
  const AmmModel m = model();
  const Eigen::MatrixXd Z = m.state_space().A * 1e-3;
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(6, 6);
  const Eigen::MatrixXd R = I + Z * (I / 2 + Z * (I / 6 + Z / 24));
  const Eigen::MatrixXd P = I + Z * R;
  const Eigen::VectorXd G = 1e-3 * R * m.state_space().B.col(0);
  for (double kp : {-1e4, -2.2e4, -5e4}) {
    const flexarm::PdController pd(kp, 0.0);
    Eigen::VectorXd x = paper_x0();
    int first = -1;
    for (int k = 0; k <= 5000 && first < 0; ++k) {
      const double u = pd.step(x(0), x(3));
      if (!x.allFinite() || !std::isfinite(u)) first = k;  // the state, or the torque from it
      x = P * x + G * u;
    }
    ASSERT_GT(first, 0);
    try {
      flexarm::simulate(m, pd, paper_x0(), {1000.0, 5.0, 1});
      FAIL() << "a diverging run returned";
    } catch (const flexarm::NumericalError& e) {
      const std::string msg = e.what();
      const double t = std::stod(msg.substr(msg.find("t = ") + 4));
      EXPECT_NEAR(t, first * 1e-3, 1e-9) << msg << " (kp = " << kp << ", first = " << first << ")";
    }
  }
}

TEST(Simulate, RejectsBadInput) {
  const AmmModel m = model();
  EXPECT_THROW(flexarm::simulate(m, flexarm::OpenLoop{}, Eigen::VectorXd::Zero(4), {}),
               flexarm::InvalidArgument);
  Eigen::VectorXd nan_x0 = paper_x0();
  nan_x0(2) = NAN;
  EXPECT_THROW(flexarm::simulate(m, flexarm::OpenLoop{}, nan_x0, {}), flexarm::InvalidArgument);
  EXPECT_THROW(flexarm::simulate(m, flexarm::OpenLoop{}, paper_x0(), {-1.0, 2.0, 1}),
               flexarm::InvalidArgument);
  EXPECT_THROW(flexarm::simulate(m, flexarm::OpenLoop{}, paper_x0(), {1000.0, 0.0, 1}),
               flexarm::InvalidArgument);
  EXPECT_THROW(flexarm::simulate(m, flexarm::OpenLoop{}, paper_x0(), {1000.0, 1.0, 0}),
               flexarm::InvalidArgument);
  EXPECT_THROW(flexarm::simulate(m, flexarm::StateFeedbackController(Eigen::VectorXd::Ones(4)),
                                 paper_x0(), {}),
               flexarm::InvalidArgument);
}

}  // namespace
