#include "flexarm/sim/rk4.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

#include "flexarm/core/error.hpp"
#include "flexarm/model/amm_model.hpp"

namespace {

// Exact solution with u held: the exponential of the augmented matrix [[A, b], [0, 0]].
Eigen::VectorXd exact(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                      const Eigen::VectorXd& x0, double u, double t) {
  const auto n = A.rows();
  Eigen::MatrixXd aug = Eigen::MatrixXd::Zero(n + 1, n + 1);
  aug.topLeftCorner(n, n) = A * t;
  aug.topRightCorner(n, 1) = b * t;
  Eigen::VectorXd z(n + 1);
  z << x0, u;
  return (aug.exp() * z).head(n);
}

double error_at(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const Eigen::VectorXd& x0,
                double u, double t_end, int steps) {
  flexarm::Rk4Stepper rk4(A, b);
  Eigen::VectorXd x = x0;
  for (int k = 0; k < steps; ++k) rk4.step(x, u, t_end / steps);
  return (x - exact(A, b, x0, u, t_end)).norm();
}

TEST(Rk4Stepper, IsFourthOrderOnTheArmModel) {
  const flexarm::AmmModel model(flexarm::BeamParameters{}, flexarm::AmmOptions{});
  const auto& ss = model.state_space();
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(6);
  x0(1) = 1.0;
  x0(2) = 0.1;
  // steps of 1 ms down to 0.125 ms: the fastest mode (229 rad/s) has w h from 0.23 to 0.03
  double previous = error_at(ss.A, ss.B.col(0), x0, 1.0, 0.1, 100);
  for (int steps : {200, 400, 800}) {
    const double err = error_at(ss.A, ss.B.col(0), x0, 1.0, 0.1, steps);
    const double order = std::log2(previous / err);
    EXPECT_NEAR(order, 4.0, 0.2) << "steps = " << steps;
    previous = err;
  }
}

TEST(Rk4Stepper, OneStepOnAScalarEquationIsTheTaylorPolynomial) {
  // x' = a x + u: one RK4 step is exact to degree 4 of the Taylor expansion of e^(a h).
  Eigen::MatrixXd A(1, 1);
  A << -2.0;
  Eigen::VectorXd b(1);
  b << 1.0;
  flexarm::Rk4Stepper rk4(A, b);
  Eigen::VectorXd x(1);
  x << 1.0;
  const double h = 0.1, z = -0.2, u = 0.5;
  rk4.step(x, u, h);
  const double growth = 1 + z + z * z / 2 + z * z * z / 6 + z * z * z * z / 24;
  // forced part: u * h * (1 + z/2 + z^2/6 + z^3/24)
  const double forced = u * h * (1 + z / 2 + z * z / 6 + z * z * z / 24);
  EXPECT_NEAR(x(0), growth + forced, 1e-15);
}

TEST(Rk4Stepper, RejectsMismatchedSizes) {
  EXPECT_THROW(flexarm::Rk4Stepper(Eigen::MatrixXd::Zero(2, 3), Eigen::VectorXd::Zero(2)),
               flexarm::InvalidArgument);
  EXPECT_THROW(flexarm::Rk4Stepper(Eigen::MatrixXd::Zero(2, 2), Eigen::VectorXd::Zero(3)),
               flexarm::InvalidArgument);
}

}  // namespace
