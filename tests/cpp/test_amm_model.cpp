#include "flexarm/model/amm_model.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <string>

#include "flexarm/core/error.hpp"

namespace {

using flexarm::AmmModel;
using flexarm::AmmOptions;
using flexarm::BeamParameters;
using flexarm::Damping;
using flexarm::ModeNormalization;

AmmModel paper_model(int n = 2, Damping damping = Damping{}) {
  return AmmModel(BeamParameters{}, AmmOptions{n, ModeNormalization::UnitTip, damping});
}

TEST(BeamParameters, DerivedQuantitiesOfThePaperBeam) {
  const BeamParameters beam;
  EXPECT_NEAR(beam.second_moment(), 5.1924e-11, 1e-15);  // the paper prints 10^11
  EXPECT_NEAR(beam.area(), 19.008e-3 * 3.2004e-3, 1e-18);
  EXPECT_NEAR(beam.beam_inertia(), 2710 * 19.008e-3 * 3.2004e-3 * std::pow(0.9, 3) / 3, 1e-15);
}

TEST(BeamParameters, EveryBadParameterIsNamed) {
  const char* names[] = {"beam.length", "beam.width", "beam.thickness", "beam.youngs_modulus",
                         "beam.density", "beam.hub_inertia", "beam.payload_mass",
                         "beam.payload_inertia"};
  for (int which = 0; which < 8; ++which) {
    BeamParameters beam;
    double* fields[] = {&beam.length, &beam.width, &beam.thickness, &beam.youngs_modulus,
                        &beam.density, &beam.hub_inertia, &beam.payload_mass,
                        &beam.payload_inertia};
    for (double bad : {-1.0, double(NAN), double(INFINITY)}) {
      *fields[which] = bad;
      try {
        flexarm::validate(beam);
        FAIL() << names[which] << " = " << bad << " was accepted";
      } catch (const flexarm::InvalidArgument& e) {
        EXPECT_NE(std::string(e.what()).find(names[which]), std::string::npos) << e.what();
      }
    }
  }
  BeamParameters zero_length;
  zero_length.length = 0.0;
  EXPECT_THROW(flexarm::validate(zero_length), flexarm::InvalidArgument);
}

TEST(AmmModel, MassMatrixIsSymmetricPositiveDefinite) {
  for (int n : {1, 2, 5, 10}) {
    const AmmModel model = paper_model(n);
    const Eigen::MatrixXd& M = model.mass();
    EXPECT_LT((M - M.transpose()).norm(), 1e-15);
    EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(M).info(), Eigen::Success);
    EXPECT_GT(model.stiffness().diagonal().tail(n).minCoeff(), 0.0);
    EXPECT_EQ(model.stiffness().row(0).norm(), 0.0);  // the hub angle is a rigid-body motion
  }
}

TEST(AmmModel, OneModeClassicalMatricesByHand) {
  BeamParameters beam;
  const AmmModel model(beam, AmmOptions{1, ModeNormalization::Classical, Damping::rayleigh(0, 0)});
  const double b = 1.87510407 / beam.length;
  const double rho_a = beam.mass_per_length();
  EXPECT_NEAR(model.mass()(0, 0), beam.hub_inertia + rho_a * std::pow(beam.length, 3) / 3, 1e-12);
  EXPECT_NEAR(model.mass()(0, 1), rho_a * 2.0 / (b * b), 1e-9);  // integral x phi = 2 / beta^2
  EXPECT_NEAR(model.mass()(1, 1), rho_a * beam.length, 1e-12);
  EXPECT_NEAR(model.stiffness()(1, 1), beam.flexural_rigidity() * std::pow(b, 4) * beam.length,
              1e-6);
}

TEST(AmmModel, PayloadEntersAsPointMassAndRotaryInertia) {
  BeamParameters bare;
  BeamParameters loaded;
  loaded.payload_mass = 0.05;
  loaded.payload_inertia = 1e-4;
  const AmmOptions options{3, ModeNormalization::UnitTip, Damping::rayleigh(0, 0)};
  const AmmModel a(bare, options), b(loaded, options);
  const Eigen::VectorXd slope = a.modes().tip_slopes();
  EXPECT_NEAR(b.mass()(0, 0) - a.mass()(0, 0), 0.05 * 0.81 + 1e-4, 1e-14);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(b.mass()(0, i + 1) - a.mass()(0, i + 1), 0.05 * 0.9 * 1.0 + 1e-4 * slope(i), 1e-13);
    EXPECT_NEAR(b.mass()(i + 1, i + 1) - a.mass()(i + 1, i + 1), 0.05 + 1e-4 * slope(i) * slope(i),
                1e-13);
  }
  for (int i = 0; i < 3; ++i) EXPECT_LT(b.natural_frequencies()(i), a.natural_frequencies()(i));
}

TEST(AmmModel, DampingRatiosAreRecoveredFromTheEigenvaluesOfA) {
  for (const Damping& damping :
       {Damping::stiffness_ratio(0.02), Damping::modal_ratios(0.01, 0.02),
        Damping::rayleigh(0.5, 1e-4), Damping::modal(Eigen::Vector3d(0.01, 0.03, 0.005))}) {
    const AmmModel model = paper_model(3, damping);
    const Eigen::VectorXcd lambda = model.state_space().A.eigenvalues();
    const Eigen::VectorXd expected = model.damping_ratios();
    const Eigen::VectorXd omega = model.natural_frequencies();
    for (int i = 0; i < 3; ++i) {
      // the eigenvalue of A with |lambda| = omega_i has -Re(lambda) / |lambda| = zeta_i
      int best = 0;
      for (int k = 1; k < lambda.size(); ++k) {
        if (std::abs(std::abs(lambda(k)) - omega(i)) < std::abs(std::abs(lambda(best)) - omega(i)))
          best = k;
      }
      EXPECT_NEAR(std::abs(lambda(best)), omega(i), 1e-8 * omega(i));
      EXPECT_NEAR(-lambda(best).real() / std::abs(lambda(best)), expected(i), 1e-9);
    }
  }
  const AmmModel ratios = paper_model(2, Damping::modal_ratios(0.01, 0.02));
  EXPECT_NEAR(ratios.damping_ratios()(0), 0.01, 1e-14);
  EXPECT_NEAR(ratios.damping_ratios()(1), 0.02, 1e-14);
  const AmmModel stiff = paper_model(2, Damping::stiffness_ratio(0.01));
  EXPECT_EQ(stiff.rayleigh_alpha(), 0.0);
  EXPECT_NEAR(stiff.damping_ratios()(0), 0.01, 1e-14);
}

TEST(AmmModel, ModalDampingGivesEachModeItsRatioAndLeavesTheRigidModeFree) {
  const Eigen::VectorXd given = (Eigen::VectorXd(5) << 0.01, 0.02, 0.005, 0.01, 0.04).finished();
  const AmmModel model = paper_model(5, Damping::modal(given));
  EXPECT_EQ(model.damping_ratios(), given);
  EXPECT_EQ(model.rayleigh_alpha(), 0.0);
  // no damping force on a rigid rotation (D e_1 = 0) and D symmetric positive semi-definite
  EXPECT_LT(model.damping().col(0).cwiseAbs().maxCoeff(), 1e-12 * model.damping().norm());
  EXPECT_TRUE(model.damping().isApprox(model.damping().transpose(), 1e-15));
  // the eigenvalues of A: a double zero and -zeta w +- j w sqrt(1 - zeta^2) per mode
  const Eigen::VectorXcd lambda = model.state_space().A.eigenvalues();
  int near_zero = 0;
  for (Eigen::Index k = 0; k < lambda.size(); ++k) near_zero += std::abs(lambda(k)) < 1e-6 ? 1 : 0;
  EXPECT_EQ(near_zero, 2);
  for (int i = 0; i < 5; ++i) {
    const double w = model.natural_frequencies()(i), z = given(i);
    const std::complex<double> expected(-z * w, w * std::sqrt(1 - z * z));
    double best = 1e300;
    for (Eigen::Index k = 0; k < lambda.size(); ++k)
      best = std::min(best, std::abs(lambda(k) - expected));
    EXPECT_LT(best, 1e-8 * w) << "mode " << i + 1;
  }
  // one ratio for every mode
  const AmmModel one = paper_model(3, Damping::modal(Eigen::VectorXd::Constant(1, 0.02)));
  EXPECT_EQ(one.damping_ratios(), Eigen::VectorXd::Constant(3, 0.02));
}

TEST(AmmModel, RejectsBadDamping) {
  EXPECT_THROW(paper_model(3, Damping::modal(Eigen::Vector2d(0.01, 0.01))),
               flexarm::InvalidArgument);
  EXPECT_THROW(paper_model(2, Damping::modal(Eigen::VectorXd())), flexarm::InvalidArgument);
  EXPECT_THROW(paper_model(2, Damping::modal(Eigen::Vector2d(0.01, 1.0))),
               flexarm::InvalidArgument);
  EXPECT_THROW(paper_model(2, Damping::modal(Eigen::Vector2d(0.01, NAN))),
               flexarm::InvalidArgument);
  EXPECT_THROW(paper_model(2, Damping::stiffness_ratio(-0.1)), flexarm::InvalidArgument);
  EXPECT_THROW(paper_model(2, Damping::stiffness_ratio(NAN)), flexarm::InvalidArgument);
  EXPECT_THROW(paper_model(2, Damping::rayleigh(-1, 0)), flexarm::InvalidArgument);
  EXPECT_THROW(paper_model(1, Damping::modal_ratios(0.01, 0.01)), flexarm::InvalidArgument);
  // zeta2 far above zeta1 * w2 / w1 needs alpha < 0
  EXPECT_THROW(paper_model(2, Damping::modal_ratios(0.001, 0.5)), flexarm::InvalidArgument);
  EXPECT_THROW(paper_model(0), flexarm::InvalidArgument);
}

TEST(AmmModel, StateSpaceHasThePaperBlockStructure) {
  const AmmModel model = paper_model(2);
  const auto& ss = model.state_space();
  ASSERT_EQ(ss.A.rows(), 6);
  EXPECT_TRUE(ss.A.topLeftCorner(3, 3).isZero());
  EXPECT_TRUE(ss.A.topRightCorner(3, 3).isIdentity());
  const Eigen::MatrixXd Minv = model.mass().inverse();
  EXPECT_TRUE(ss.A.bottomLeftCorner(3, 3).isApprox(-Minv * model.stiffness(), 1e-12));
  EXPECT_TRUE(ss.A.bottomRightCorner(3, 3).isApprox(-Minv * model.damping(), 1e-12));
  EXPECT_TRUE(ss.B.bottomRows(3).isApprox(Minv.col(0), 1e-12));
  EXPECT_TRUE(ss.B.topRows(3).isZero());
  // outputs: theta, theta', w(L) = sum q_i (unit-tip modes), L theta + w(L)
  Eigen::VectorXd x(6);
  x << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6;
  const Eigen::VectorXd y = ss.C * x;
  EXPECT_DOUBLE_EQ(y(0), 0.1);
  EXPECT_DOUBLE_EQ(y(1), 0.4);
  EXPECT_NEAR(y(2), 0.5, 1e-12);
  EXPECT_NEAR(y(3), 0.9 * 0.1 + 0.5, 1e-12);
}

TEST(AmmModel, FrequenciesAgreeWithTheEigenvaluesOfTheUndampedStateMatrix) {
  const AmmModel model = paper_model(4, Damping::rayleigh(0, 0));
  Eigen::VectorXcd lambda = model.state_space().A.eigenvalues();
  int matched = 0;
  for (int i = 0; i < 4; ++i) {
    for (int k = 0; k < lambda.size(); ++k) {
      if (std::abs(lambda(k).imag() - model.natural_frequencies()(i)) <
          1e-8 * model.natural_frequencies()(i)) {
        ++matched;
        EXPECT_NEAR(lambda(k).real(), 0.0, 1e-6);
      }
    }
  }
  EXPECT_EQ(matched, 4);
}

}  // namespace
