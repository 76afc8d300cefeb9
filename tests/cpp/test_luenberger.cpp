// The runtime Luenberger observer (runtime/luenberger.hpp): its estimation error decays as
// (A - L C)^k e_0, against a closed form (a double integrator with poles placed by hand) and
// against the eigen decomposition of A - L C (a second algorithm, Eigen's EigenSolver) on a
// random model; the observer interface (runtime/observer.hpp); bad input.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <complex>
#include <random>

#include "flexarm/core/error.hpp"
#include "flexarm/runtime/kalman.hpp"
#include "flexarm/runtime/luenberger.hpp"
#include "flexarm/runtime/observer.hpp"
#include "flexarm/runtime/state_feedback.hpp"
#include "portable_random.hpp"

namespace {

namespace rt = flexarm::runtime;
using Eigen::MatrixXd;
using Eigen::VectorXd;

static_assert(rt::is_observer_v<rt::LuenbergerObserver<4, 2>>);
static_assert(rt::is_observer_v<rt::LuenbergerObserver<rt::Dynamic, rt::Dynamic, rt::Dynamic>>);
static_assert(rt::is_observer_v<rt::KalmanFilter<6, 2>>);
static_assert(rt::is_observer_v<rt::KalmanFilter<rt::Dynamic, rt::Dynamic>>);
static_assert(!rt::is_observer_v<rt::StateFeedback<6>>);
static_assert(!rt::is_observer_v<double>);

MatrixXd random_matrix(std::mt19937& gen, int rows, int cols) {
  const flexarm::test::PortableUniform u(-1.0, 1.0);
  MatrixXd m(rows, cols);
  for (int j = 0; j < cols; ++j) {
    for (int i = 0; i < rows; ++i) m(i, j) = u(gen);
  }
  return m;
}

// Double integrator per sample T, position read: A - L C has the characteristic polynomial
// z^2 - (2 - l1) z + (1 - l1 + l2 T), so poles p1, p2 need l1 = 2 - p1 - p2 and
// l2 = (p1 p2 - 1 + l1) / T; the eigenvector of p is (T, p + l1 - 1). Then
// e_k = c1 p1^k v1 + c2 p2^k v2 with (c1, c2) = [v1 v2]^-1 e_0, whatever the input.
TEST(LuenbergerObserver, ErrorDecaysWithThePlacedPolesClosedForm) {
  const double T = 0.01, p1 = 0.9, p2 = 0.6;
  Eigen::Matrix2d A;
  A << 1.0, T, 0.0, 1.0;
  const Eigen::Vector2d B(0.5 * T * T, T);
  Eigen::RowVector2d C(1.0, 0.0);
  const double l1 = 2.0 - p1 - p2, l2 = (p1 * p2 - 1.0 + l1) / T;
  const Eigen::Vector2d L(l1, l2);
  rt::LuenbergerObserver<2, 1> observer(A, B, C, L);
  ASSERT_TRUE(observer.valid());
  const Eigen::Vector2d v1(T, p1 + l1 - 1.0), v2(T, p2 + l1 - 1.0);
  Eigen::Matrix2d V;
  V << v1, v2;
  Eigen::Vector2d x(0.3, -1.2);  // the truth; the observer starts at 0
  const Eigen::Vector2d e0 = x;
  const Eigen::Vector2d c = V.inverse() * e0;
  observer.reset();
  for (int k = 0; k < 60; ++k) {
    const Eigen::Vector2d expected = c(0) * std::pow(p1, k) * v1 + c(1) * std::pow(p2, k) * v2;
    const Eigen::Vector2d& x_hat = observer.step(Eigen::Matrix<double, 1, 1>(C * x));
    EXPECT_NEAR((x - x_hat - expected).norm(), 0.0, 1e-12 * e0.norm()) << "k = " << k;
    const double u = std::sin(0.3 * k);  // any input: it cancels in the error
    observer.advance(u);
    x = A * x + B * u;
  }
  // and the poles themselves, by a second algorithm
  const Eigen::Matrix2d closed = A - L * C;
  Eigen::EigenSolver<MatrixXd> eig(closed);  // dynamic: the fixed 2 x 2 one compiles for 20 s
  const double a = eig.eigenvalues()(0).real(), b = eig.eigenvalues()(1).real();
  EXPECT_NEAR(std::max(a, b), p1, 1e-12);
  EXPECT_NEAR(std::min(a, b), p2, 1e-12);
}

// A random 6-state, 2-output, 2-input model with a gain L that makes A - L C stable (a
// scaled least-squares gain): the observer's error against V diag(lambda)^k V^-1 e_0 from
// the eigen decomposition, for fixed and Dynamic sizes.
TEST(LuenbergerObserver, ErrorFollowsTheEigenDecompositionOfAMinusLC) {
  std::mt19937 gen(7);
  const int n = 6, p = 2, m = 2;
  const MatrixXd A = 0.5 * random_matrix(gen, n, n), B = random_matrix(gen, n, m);
  const MatrixXd C = random_matrix(gen, p, n), L = 0.3 * random_matrix(gen, n, p);
  const MatrixXd closed = A - L * C;
  Eigen::EigenSolver<MatrixXd> eig(closed);
  ASSERT_EQ(eig.info(), Eigen::Success);
  const Eigen::VectorXcd lambda = eig.eigenvalues();
  ASSERT_LT(lambda.cwiseAbs().maxCoeff(), 1.0);
  const Eigen::MatrixXcd V = eig.eigenvectors(), Vinv = V.inverse();

  rt::LuenbergerObserver<6, 2, 2> fixed(A, B, C, L);
  rt::LuenbergerObserver<rt::Dynamic, rt::Dynamic, rt::Dynamic> dynamic(A, B, C, L);
  EXPECT_EQ(dynamic.states(), n);
  EXPECT_EQ(dynamic.outputs(), p);
  EXPECT_EQ(dynamic.inputs(), m);
  const flexarm::test::PortableUniform u(-1.0, 1.0);
  VectorXd x(n);
  for (int i = 0; i < n; ++i) x(i) = u(gen);
  const Eigen::VectorXcd e0 = x.cast<std::complex<double>>();
  for (int k = 0; k < 40; ++k) {
    const Eigen::VectorXcd power = lambda.array().pow(static_cast<double>(k)).matrix();
    const VectorXd expected = (V * power.asDiagonal() * Vinv * e0).real();
    const VectorXd y = C * x;
    const VectorXd e_fixed = x - fixed.step(y), e_dynamic = x - dynamic.step(y);
    EXPECT_NEAR((e_fixed - expected).norm(), 0.0, 1e-12) << "k = " << k;
    EXPECT_NEAR((e_dynamic - e_fixed).norm(), 0.0, 1e-14) << "k = " << k;
    Eigen::Vector2d input(u(gen), u(gen));
    fixed.advance(input);
    dynamic.advance(input);
    x = A * x + B * input;
  }
}

// The same step as the Kalman filter's predictor form with the same gain: the two observers
// share the update x^+ = A x^ + B u + L (y - C x^) (their designs differ, not their step).
TEST(LuenbergerObserver, MatchesTheKalmanPredictorStep) {
  std::mt19937 gen(11);
  const MatrixXd A = 0.5 * random_matrix(gen, 4, 4), B = random_matrix(gen, 4, 1);
  const MatrixXd C = random_matrix(gen, 2, 4), L = 0.3 * random_matrix(gen, 4, 2);
  rt::LuenbergerObserver<4, 2> observer(A, B, C, L);
  rt::KalmanFilter<4, 2> kalman(A, B, C, L, rt::KalmanForm::Predictor);
  const flexarm::test::PortableUniform u(-1.0, 1.0);
  for (int k = 0; k < 100; ++k) {
    const Eigen::Vector2d y(u(gen), u(gen));
    EXPECT_EQ(observer.step(y), kalman.step(y));
    const double input = u(gen);
    observer.advance(input);
    kalman.advance(input);
    EXPECT_EQ(observer.estimate(), kalman.estimate());
  }
  observer.reset(Eigen::Vector4d(1.0, 2.0, 3.0, 4.0));
  EXPECT_EQ(observer.estimate(), Eigen::Vector4d(1.0, 2.0, 3.0, 4.0));
  observer.reset();
  EXPECT_EQ(observer.estimate(), Eigen::Vector4d::Zero());
}

TEST(LuenbergerObserver, BadInputIsRefused) {
  using Observer = rt::LuenbergerObserver<2, 1>;
  const Eigen::Matrix2d A = Eigen::Matrix2d::Identity();
  const Eigen::Vector2d B(0.0, 1.0), L(0.5, 0.1);
  const Eigen::RowVector2d C(1.0, 0.0);
  EXPECT_TRUE(Observer::check(A, B, C, L).ok());
  EXPECT_EQ(Observer::check(A, B, C, Eigen::MatrixXd::Ones(2, 2)).code, rt::Error::SizeMismatch);
  EXPECT_EQ(Observer::check(Eigen::MatrixXd::Identity(3, 3), B, C, L).code,
            rt::Error::SizeMismatch);
  EXPECT_EQ(Observer::check(A, Eigen::MatrixXd::Ones(3, 1), C, L).code, rt::Error::SizeMismatch);
  EXPECT_EQ((rt::LuenbergerObserver<3, 1>::check(A, B, C, L).code), rt::Error::SizeMismatch);
  Eigen::Matrix2d nan = A;
  nan(1, 0) = NAN;
  const auto status = Observer::check(nan, B, C, L);
  EXPECT_EQ(status.code, rt::Error::NotFinite);
  EXPECT_NE(std::string(status.message).find("finite"), std::string::npos);
  EXPECT_EQ(Observer::check(A, B, C, Eigen::Vector2d(INFINITY, 0.0)).code, rt::Error::NotFinite);
  EXPECT_THROW(Observer(nan, B, C, L), flexarm::InvalidArgument);
  EXPECT_THROW((rt::LuenbergerObserver<rt::Dynamic, rt::Dynamic>(
                   MatrixXd(0, 0), MatrixXd(0, 1), MatrixXd(1, 0), MatrixXd(0, 1))),
               flexarm::InvalidArgument);
}

}  // namespace
