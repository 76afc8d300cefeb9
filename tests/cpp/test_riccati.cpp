#include "flexarm/control/riccati.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <cmath>
#include <optional>
#include <random>
#include <utility>
#include <string>

#include "flexarm/core/error.hpp"
#include "flexarm/model/amm_model.hpp"
#include "linalg/linalg.hpp"  // the private linear algebra (cpp/src), built into this test
#include "portable_random.hpp"

namespace {

using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using flexarm::CareOptions;
using flexarm::solve_care;

// The CARE residual, written out again here so that the test does not trust the solver's own.
double residual_norm(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
                     const MatrixXd& N, const MatrixXd& X) {
  const MatrixXd F = X * B + N;
  const MatrixXd res = A.transpose() * X + X * A - F * R.inverse() * F.transpose() + Q;
  return res.norm() / (2 * (A.transpose() * X).norm() + Q.norm() +
                       (F * R.inverse() * F.transpose()).norm());
}

MatrixXd random_matrix(std::mt19937& gen, int rows, int cols) {
  const flexarm::test::PortableNormal dist;
  MatrixXd M(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) M(i, j) = dist(gen);
  return M;
}

template <class F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(SolveCare, DoubleIntegratorHasTheKnownGain) {
  // x'' = u, Q = I, R = 1: K = [1, sqrt(3)], X = [[sqrt3, 1], [1, sqrt3]] (Drake's test).
  MatrixXd A(2, 2), B(2, 1);
  A << 0, 1, 0, 0;
  B << 0, 1;
  const auto r = solve_care(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  EXPECT_NEAR(r.K(0, 0), 1.0, 1e-14);
  EXPECT_NEAR(r.K(0, 1), std::sqrt(3.0), 1e-14);
  EXPECT_NEAR(r.X(0, 0), std::sqrt(3.0), 1e-14);
  EXPECT_NEAR(r.X(0, 1), 1.0, 1e-14);
  EXPECT_NEAR(r.X(1, 0), 1.0, 1e-14);
  EXPECT_NEAR(r.X(1, 1), std::sqrt(3.0), 1e-14);
  // eig(A - B K) = roots of s^2 + sqrt(3) s + 1 = -sqrt(3)/2 +- j/2.
  ASSERT_EQ(r.closed_loop_eigenvalues.size(), 2);
  for (const auto& e : r.closed_loop_eigenvalues) {
    EXPECT_NEAR(e.real(), -std::sqrt(3.0) / 2, 1e-14);
    EXPECT_NEAR(std::abs(e.imag()), 0.5, 1e-14);
  }
  EXPECT_LT(r.residual, 1e-15);
  EXPECT_GE(r.u11_condition, 1.0);
}

TEST(SolveCare, ScalarCasesByHand) {
  // 2 a X - b^2 X^2 / r + q = 0: X = (a r + sqrt(a^2 r^2 + b^2 q r)) / b^2, pole -sqrt(a^2 + b^2 q / r).
  for (double a : {-3.0, -0.5, 0.0, 0.5, 2.0, 1e3}) {
    for (double b : {0.01, 1.0, 7.0}) {
      for (double q : {0.0, 1e-4, 1.0, 1e6}) {
        for (double rr : {1e-3, 1.0, 50.0}) {
          if (a >= 0.0 && q == 0.0 && a == 0.0) continue;  // undetectable at 0: tested below
          const double x = (a * rr + std::sqrt(a * a * rr * rr + b * b * q * rr)) / (b * b);
          const auto r = solve_care(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b),
                                    MatrixXd::Constant(1, 1, q), MatrixXd::Constant(1, 1, rr));
          // X = 0 exactly for a stable a with q = 0: measure the error against |a| r / b^2.
          const double scale = std::max(std::abs(x), std::abs(a) * rr / (b * b));
          EXPECT_NEAR(r.X(0, 0), x, 1e-13 * scale) << a << " " << b << " " << q << " " << rr;
          EXPECT_NEAR(r.K(0, 0), b * x / rr, 1e-13 * b * scale / rr);
          EXPECT_NEAR(r.closed_loop_eigenvalues(0).real(), -std::sqrt(a * a + b * b * q / rr),
                      1e-12 * std::sqrt(a * a + b * b * q / rr));
        }
      }
    }
  }
}

TEST(SolveCare, ScalarWithCrossTermByHand) {
  // With N: a~ = a - b n / r, q~ = q - n^2 / r; X = (a~ r + sqrt(a~^2 r^2 + b^2 q~ r)) / b^2,
  // K = (b X + n) / r.
  const double a = 1.5, b = 2.0, q = 3.0, rr = 0.5, nn = 0.8;
  const double at = a - b * nn / rr, qt = q - nn * nn / rr;
  const double x = (at * rr + std::sqrt(at * at * rr * rr + b * b * qt * rr)) / (b * b);
  const auto r = solve_care(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b),
                            MatrixXd::Constant(1, 1, q), MatrixXd::Constant(1, 1, rr),
                            MatrixXd::Constant(1, 1, nn));
  EXPECT_NEAR(r.X(0, 0), x, 1e-14 * x);
  EXPECT_NEAR(r.K(0, 0), (b * x + nn) / rr, 1e-14 * x);
}

TEST(SolveCare, RandomSystemsSatisfyTheEquation) {
  std::mt19937 gen(42);
  // Single-input random systems of order 25 and more are numerically uncontrollable (||X|| ~
  // 1e12 and beyond); they get more inputs here.
  for (int n : {1, 2, 3, 6, 10, 25}) {
    for (int m : {n < 20 ? 1 : 4, n < 20 ? 3 : 7}) {
      const MatrixXd A = random_matrix(gen, n, n);
      const MatrixXd B = random_matrix(gen, n, m);
      const MatrixXd C = random_matrix(gen, n, n);
      const MatrixXd Q = C.transpose() * C;
      const MatrixXd Rf = random_matrix(gen, m, m);
      const MatrixXd R = Rf.transpose() * Rf + MatrixXd::Identity(m, m);
      const auto r = solve_care(A, B, Q, R);
      // The attainable residual grows with the conditioning (||X|| ~ 1e7 for 6 states, 1 input).
      const double bound = r.u11_condition < 1e6 ? 1e-13 : 1e-11;
      EXPECT_LT(residual_norm(A, B, Q, R, MatrixXd::Zero(n, m), r.X), bound) << n << " " << m;
      EXPECT_LT(r.residual, bound);
      EXPECT_LE(r.residual, r.schur_residual);
      EXPECT_LT((r.X - r.X.transpose()).norm(), 1e-15 * r.X.norm());
      // K = R^-1 B^T X, A - B K stable and the eigenvalues reported are its eigenvalues.
      EXPECT_LT((r.K - R.ldlt().solve(B.transpose() * r.X)).norm(), 1e-12 * r.K.norm());
      const Eigen::VectorXcd e = (A - B * r.K).eigenvalues();
      EXPECT_LT(e.real().maxCoeff(), 0.0);
      EXPECT_NEAR(e.real().sum(), r.closed_loop_eigenvalues.real().sum(),
                  1e-10 * e.cwiseAbs().sum());
      // With Q > 0 the stabilising X is positive definite.
      EXPECT_GT(Eigen::SelfAdjointEigenSolver<MatrixXd>(r.X).eigenvalues()(0), 0.0);
    }
  }
}

TEST(SolveCare, CrossTermMatchesTheEquivalentProblemWithoutIt) {
  // u = v - R^-1 N^T x turns the cost with N into one without: X is the same, K shifts.
  std::mt19937 gen(7);
  const int n = 5, m = 2;
  const MatrixXd A = random_matrix(gen, n, n);
  const MatrixXd B = random_matrix(gen, n, m);
  const MatrixXd N = 0.3 * random_matrix(gen, n, m);
  const MatrixXd R = MatrixXd::Identity(m, m) * 2.0;
  const MatrixXd C = random_matrix(gen, n, n);
  const MatrixXd Q = C.transpose() * C + N * R.inverse() * N.transpose();
  const auto with_n = solve_care(A, B, Q, R, N);
  const MatrixXd Ft = R.inverse() * N.transpose();
  const auto without = solve_care(A - B * Ft, B, Q - N * R.inverse() * N.transpose(), R);
  EXPECT_LT((with_n.X - without.X).norm(), 1e-12 * without.X.norm());
  EXPECT_LT((with_n.K - (without.K + Ft)).norm(), 1e-12 * with_n.K.norm());
  EXPECT_LT(residual_norm(A, B, Q, R, N, with_n.X), 1e-13);
}

TEST(SolveCare, StateScalingGivesTheTransformedSolution) {
  // x = T z with T = diag(10^k): the solution transforms as X_z = T^T X T. Balancing and
  // scaling must keep it accurate though the entries span 16 decades.
  std::mt19937 gen(3);
  const int n = 6;
  const MatrixXd A = random_matrix(gen, n, n);
  const MatrixXd B = random_matrix(gen, n, 1);
  const MatrixXd Q = MatrixXd::Identity(n, n);
  const MatrixXd R = MatrixXd::Identity(1, 1);
  VectorXd t(n);
  t << 1e-4, 1e-2, 1.0, 1e2, 1e3, 1e4;
  const MatrixXd Az = t.cwiseInverse().asDiagonal() * A * t.asDiagonal();
  const MatrixXd Bz = t.cwiseInverse().asDiagonal() * B;
  const MatrixXd Qz = t.asDiagonal() * Q * t.asDiagonal();
  const auto x = solve_care(A, B, Q, R);
  const auto z = solve_care(Az, Bz, Qz, R);
  const MatrixXd expected = t.asDiagonal() * x.X * t.asDiagonal();
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      EXPECT_NEAR(z.X(i, j), expected(i, j), 1e-10 * std::sqrt(expected(i, i) * expected(j, j)));
  EXPECT_LT(z.residual, 1e-13);
}

TEST(SolveCare, WidelyDifferentNormsOfQAndGAreScaled) {
  MatrixXd A(2, 2), B(2, 1);
  A << 0, 1, 0, 0;
  B << 0, 1e-4;
  const auto r = solve_care(A, B, 1e8 * MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  EXPECT_NE(r.scaling, 1.0);
  EXPECT_EQ(std::exp2(std::round(std::log2(r.scaling))), r.scaling);  // a power of 2
  EXPECT_LT(r.residual, 1e-14);
}

TEST(SolveCare, HubAngleGainIsSqrtOfItsWeightOnThePaperModel) {
  // docs/lqr.md, Sec. 6: A e_theta = 0 makes e_theta^T (ARE) e_theta read (B^T X e_theta)^2 = R
  // Q_theta,theta, so K_theta = sqrt(Q_00 / R) whatever the other weights are.
  std::mt19937 gen(11);
  for (int modes : {1, 2, 4}) {
    const flexarm::AmmModel model(flexarm::BeamParameters{},
                                  flexarm::AmmOptions{modes, flexarm::ModeNormalization::UnitTip,
                                                      flexarm::Damping{}});
    const auto& ss = model.state_space();
    const int n = model.n_states();
    MatrixXd Q = MatrixXd::Zero(n, n);
    Q.topLeftCorner(modes + 1, modes + 1).setIdentity();
    Q *= 10.0;
    const auto paper = solve_care(ss.A, ss.B, Q, MatrixXd::Identity(1, 1));
    EXPECT_NEAR(paper.K(0, 0), std::sqrt(10.0), 1e-10) << modes;
    const MatrixXd C = random_matrix(gen, n, n);
    const MatrixXd Qr = C.transpose() * C;
    const double rr = 0.37;
    const auto random = solve_care(ss.A, ss.B, Qr, MatrixXd::Constant(1, 1, rr));
    EXPECT_NEAR(random.K(0, 0), std::sqrt(Qr(0, 0) / rr), 1e-8 * std::sqrt(Qr(0, 0) / rr));
  }
}

TEST(SolveCare, BadSizesAreNamed) {
  const MatrixXd I2 = MatrixXd::Identity(2, 2), I1 = MatrixXd::Identity(1, 1);
  const MatrixXd B = MatrixXd::Ones(2, 1);
  EXPECT_THROW(solve_care(MatrixXd::Ones(2, 3), B, I2, I1), flexarm::InvalidArgument);
  EXPECT_THROW(solve_care(MatrixXd(0, 0), MatrixXd(0, 1), MatrixXd(0, 0), I1),
               flexarm::InvalidArgument);
  EXPECT_THROW(solve_care(I2, MatrixXd::Ones(3, 1), I2, I1), flexarm::InvalidArgument);
  EXPECT_THROW(solve_care(I2, MatrixXd::Ones(2, 0), I2, MatrixXd(0, 0)), flexarm::InvalidArgument);
  EXPECT_NE(message_of([&] { solve_care(I2, B, MatrixXd::Identity(3, 3), I1); }).find("Q must be 2 x 2"),
            std::string::npos);
  EXPECT_NE(message_of([&] { solve_care(I2, B, I2, I2); }).find("R must be 1 x 1"),
            std::string::npos);
  EXPECT_NE(message_of([&] { solve_care(I2, B, I2, I1, MatrixXd::Ones(1, 2)); })
                .find("N must be 2 x 1"),
            std::string::npos);
}

TEST(SolveCare, NonFiniteEntriesAreNamed) {
  const MatrixXd I2 = MatrixXd::Identity(2, 2), I1 = MatrixXd::Identity(1, 1);
  const MatrixXd B = MatrixXd::Ones(2, 1);
  MatrixXd bad = I2;
  bad(1, 0) = NAN;
  EXPECT_NE(message_of([&] { solve_care(bad, B, I2, I1); }).find("A[1, 0] must be finite"),
            std::string::npos);
  MatrixXd bad_b = B;
  bad_b(0, 0) = INFINITY;
  EXPECT_THROW(solve_care(I2, bad_b, I2, I1), flexarm::InvalidArgument);
  EXPECT_THROW(solve_care(I2, B, bad, I1), flexarm::InvalidArgument);
  EXPECT_THROW(solve_care(I2, B, I2, MatrixXd::Constant(1, 1, NAN)), flexarm::InvalidArgument);
  EXPECT_THROW(solve_care(I2, B, I2, I1, MatrixXd::Constant(2, 1, NAN)), flexarm::InvalidArgument);
}

TEST(SolveCare, WeightsMustBeSymmetricAndDefinite) {
  const MatrixXd I2 = MatrixXd::Identity(2, 2), I1 = MatrixXd::Identity(1, 1);
  const MatrixXd B = MatrixXd::Ones(2, 1);
  MatrixXd asym = I2;
  asym(0, 1) = 0.5;
  EXPECT_NE(message_of([&] { solve_care(I2, B, asym, I1); }).find("Q must be symmetric"),
            std::string::npos);
  EXPECT_NE(message_of([&] { solve_care(-I2, B, I2, MatrixXd::Zero(1, 1)); })
                .find("R must be symmetric positive definite"),
            std::string::npos);
  EXPECT_THROW(solve_care(-I2, B, I2, -I1), flexarm::InvalidArgument);
  MatrixXd R2(2, 2);
  R2 << 1, 2, 0, 1;
  EXPECT_NE(message_of([&] { solve_care(-I2, MatrixXd::Ones(2, 2), I2, R2); })
                .find("R must be symmetric"),
            std::string::npos);
}

TEST(SolveCare, IndefiniteWeightsAreSolvedWhereAStabilisingSolutionExists) {
  // Scalar, by hand: 2 a x - b^2 x^2 / r + q = 0 has the stabilising root
  // x = r (a + sqrt(a^2 + b^2 q / r)) / b^2 when a^2 + b^2 q / r > 0: a = 2, b = r = 1, q = -3
  // gives x = 3 and a - b^2 x / r = -1.
  const MatrixXd one = MatrixXd::Identity(1, 1);
  const auto scalar = solve_care(2.0 * one, one, -3.0 * one, one);
  EXPECT_NEAR(scalar.X(0, 0), 3.0, 1e-13);
  EXPECT_NEAR(scalar.closed_loop_eigenvalues(0).real(), -1.0, 1e-13);
  // With a^2 + b^2 q / r < 0 the Hamiltonian eigenvalues are on the imaginary axis.
  EXPECT_THROW(solve_care(one, one, -2.0 * one, one), flexarm::NoStabilizingSolution);
  // Indefinite Q, and [Q N; N^T R] indefinite although Q and R are fine: the equation holds and
  // the gain stabilises.
  const MatrixXd I2 = MatrixXd::Identity(2, 2), I1 = MatrixXd::Identity(1, 1);
  const MatrixXd B = MatrixXd::Ones(2, 1);
  MatrixXd indefinite(2, 2);
  indefinite << 1, 0, 0, -1e-3;
  for (const auto& [Q, N] : {std::pair<MatrixXd, MatrixXd>{indefinite, MatrixXd::Zero(2, 1)},
                             std::pair<MatrixXd, MatrixXd>{I2, MatrixXd::Constant(2, 1, 2.0)}}) {
    const auto r = solve_care(-I2, B, Q, I1, N);
    EXPECT_LT(residual_norm(-I2, B, Q, I1, N, r.X), 1e-14);
    EXPECT_LT((-I2 - B * r.K).eigenvalues().real().maxCoeff(), 0.0);
  }
}

TEST(SolveCare, UnstabilizableModeIsNamed) {
  MatrixXd A(2, 2), B(2, 1);
  A << 0.3, 0, 0, -1;
  B << 0, 1;
  const std::string message = message_of([&] {
    solve_care(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  });
  EXPECT_NE(message.find("not stabilizable"), std::string::npos) << message;
  EXPECT_NE(message.find("eigenvalue 0.3"), std::string::npos) << message;
  EXPECT_THROW(solve_care(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1)),
               flexarm::NotStabilizable);
  // Two identical modes and one input that drives both alike: the PBH rank test (not an
  // eigenvector test) sees that a combination of them is uncontrollable.
  EXPECT_THROW(solve_care(MatrixXd::Identity(2, 2), MatrixXd::Ones(2, 1),
                          MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1)),
               flexarm::NotStabilizable);
  // A stable uncontrollable mode is fine (stabilizable, not controllable).
  A(0, 0) = -0.3;
  const auto r = solve_care(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  EXPECT_LT(r.residual, 1e-14);
  EXPECT_NEAR(r.X(0, 0), 1.0 / 0.6, 1e-14);  // the Lyapunov equation of the free mode
}

TEST(SolveCare, UndetectableModeOnTheImaginaryAxisIsNamed) {
  MatrixXd A(2, 2), B(2, 1);
  A << 0, 2, -2, 0;  // undamped oscillator at 2 rad/s, not weighted
  B << 0, 1;
  const std::string message = message_of([&] {
    solve_care(A, B, MatrixXd::Zero(2, 2), MatrixXd::Identity(1, 1));
  });
  EXPECT_NE(message.find("undetectable mode on the imaginary axis"), std::string::npos);
  EXPECT_NE(message.find("2j"), std::string::npos) << message;
  EXPECT_THROW(solve_care(A, B, MatrixXd::Zero(2, 2), MatrixXd::Identity(1, 1)),
               flexarm::NotDetectable);
  // An unobservable but stable mode off the axis is fine.
  EXPECT_NO_THROW(solve_care(-MatrixXd::Identity(2, 2), B, MatrixXd::Zero(2, 2),
                             MatrixXd::Identity(1, 1)));
  // Weight on position only still sees the oscillator.
  MatrixXd Q = MatrixXd::Zero(2, 2);
  Q(0, 0) = 1;
  EXPECT_NO_THROW(solve_care(A, B, Q, MatrixXd::Identity(1, 1)));
}

TEST(SolveCare, HamiltonianEigenvaluesOnTheAxisAreRefused) {
  // Weights 30 decades apart: scaling (or balancing) makes the problem well posed (X = sqrt(q) = 1e-15) ...
  const MatrixXd zero = MatrixXd::Zero(1, 1), one = MatrixXd::Identity(1, 1);
  const auto r = solve_care(zero, one, MatrixXd::Constant(1, 1, 1e-30), one);
  EXPECT_NEAR(r.X(0, 0), 1e-15, 1e-28);
  // ... without it the Hamiltonian's eigenvalues +-1e-15 are on the axis to the tolerance.
  CareOptions no_scaling;  // balancing alone would scale this problem just as well
  no_scaling.scale = false;
  no_scaling.balance = false;
  const std::string message = message_of([&] {
    solve_care(zero, one, MatrixXd::Constant(1, 1, 1e-30), one, std::nullopt, no_scaling);
  });
  EXPECT_NE(message.find("imaginary axis"), std::string::npos) << message;
  EXPECT_THROW(solve_care(zero, one, MatrixXd::Constant(1, 1, 1e-30), one, std::nullopt,
                          no_scaling),
               flexarm::NoStabilizingSolution);
  // An undamped oscillator that B barely reaches passes the PBH test but not this one.
  MatrixXd A(2, 2), B(2, 1);
  A << 0, 1, -1, 0;
  B << 0, 1e-12;
  EXPECT_THROW(solve_care(A, B, MatrixXd::Identity(2, 2), one), flexarm::NoStabilizingSolution);
  CareOptions bad;
  bad.max_refinement_steps = -1;
  EXPECT_THROW(solve_care(A, B, MatrixXd::Identity(2, 2), one, std::nullopt, bad),
               flexarm::InvalidArgument);
}

TEST(CareResidual, MatchesTheDefinition) {
  std::mt19937 gen(5);
  const MatrixXd A = random_matrix(gen, 4, 4), B = random_matrix(gen, 4, 2);
  const MatrixXd C = random_matrix(gen, 4, 4), Xr = random_matrix(gen, 4, 4);
  const MatrixXd Q = C.transpose() * C, X = Xr + Xr.transpose();
  const MatrixXd R = 3.0 * MatrixXd::Identity(2, 2), N = random_matrix(gen, 4, 2);
  EXPECT_NEAR(flexarm::care_residual(A, B, Q, R, N, X), residual_norm(A, B, Q, R, N, X), 1e-14);
  EXPECT_THROW(flexarm::care_residual(A, B, Q, R, N, MatrixXd::Ones(3, 3)),
               flexarm::InvalidArgument);
}

TEST(ReorderSchur, StableEigenvaluesComeFirstAndTheFactorisationHolds) {
  std::mt19937 gen(1);
  for (int n : {1, 2, 5, 12, 30}) {
    const MatrixXd M = random_matrix(gen, n, n);
    Eigen::ComplexSchur<MatrixXd> schur(M);
    MatrixXcd T = schur.matrixT(), U = schur.matrixU();
    int swaps = 0;
    const int stable = flexarm::linalg::reorder_schur(
        T, U, flexarm::linalg::Region::kOpenLeftHalfPlane, swaps);
    int expected = 0;
    for (int k = 0; k < n; ++k) expected += schur.matrixT()(k, k).real() < 0.0;
    EXPECT_EQ(stable, expected);
    for (int k = 0; k < n; ++k) EXPECT_EQ(T(k, k).real() < 0.0, k < stable) << n << " " << k;
    EXPECT_LT((U * T * U.adjoint() - M.cast<std::complex<double>>()).norm(), 1e-13 * M.norm());
    EXPECT_LT((U.adjoint() * U - MatrixXcd::Identity(n, n)).norm(), 1e-13);
    EXPECT_EQ(T.triangularView<Eigen::StrictlyLower>().toDenseMatrix().norm(), 0.0);
    EXPECT_LE(swaps, n * n / 4);
  }
}

TEST(HessenbergQr, RealSchurFormMatchesEigensEigenvalues) {
  std::mt19937 gen(4);
  for (int n : {1, 2, 3, 7, 12, 30}) {
    const MatrixXd M = random_matrix(gen, n, n);
    MatrixXd H = M, Z;
    flexarm::linalg::hessenberg_reduce(H, &Z);
    for (int j = 0; j < n; ++j)
      for (int i = j + 2; i < n; ++i) EXPECT_EQ(H(i, j), 0.0);
    EXPECT_LT((Z * H * Z.transpose() - M).norm(), 1e-13 * M.norm());
    ASSERT_TRUE(flexarm::linalg::hessenberg_qr(H, &Z));
    EXPECT_LT((Z * H * Z.transpose() - M).norm(), 1e-13 * M.norm());
    EXPECT_LT((Z.transpose() * Z - MatrixXd::Identity(n, n)).norm(), 1e-13);
    for (int j = 0; j < n; ++j)  // quasi-triangular: no two consecutive subdiagonals
      for (int i = j + 1; i < n; ++i)
        if (i > j + 1 || (j > 0 && H(j, j - 1) != 0.0)) {
          EXPECT_EQ(H(i, j), 0.0) << n;
        }
    const Eigen::VectorXcd expected = M.eigenvalues();
    const Eigen::VectorXcd got = flexarm::linalg::eigenvalues(M, "M");
    for (int i = 0; i < n; ++i) {
      EXPECT_LT((got.array() - expected(i)).abs().minCoeff(), 1e-12 * M.norm()) << n;
    }
  }
}

TEST(RealToComplexSchur, TriangularisesTheTwoByTwoBlocks) {
  std::mt19937 gen(2);
  for (int n : {1, 2, 3, 8, 21}) {
    const MatrixXd M = random_matrix(gen, n, n);
    const Eigen::RealSchur<MatrixXd> schur(M);
    MatrixXcd T = schur.matrixT().cast<std::complex<double>>();
    MatrixXcd U = schur.matrixU().cast<std::complex<double>>();
    flexarm::linalg::real_to_complex_schur(T, U);
    EXPECT_EQ(T.triangularView<Eigen::StrictlyLower>().toDenseMatrix().norm(), 0.0);
    EXPECT_LT((U * T * U.adjoint() - M.cast<std::complex<double>>()).norm(), 1e-13 * M.norm());
    EXPECT_LT((U.adjoint() * U - MatrixXcd::Identity(n, n)).norm(), 1e-13);
    // The diagonal holds the eigenvalues: each of EigenSolver's is on it.
    const Eigen::VectorXcd expected = M.eigenvalues();
    for (int i = 0; i < n; ++i) {
      EXPECT_LT((T.diagonal().array() - expected(i)).abs().minCoeff(), 1e-12 * M.norm()) << n;
    }
  }
}

TEST(SolveLyapunov, SatisfiesTheEquation) {
  std::mt19937 gen(9);
  const int n = 8;
  const MatrixXd A = random_matrix(gen, n, n) - 4.0 * MatrixXd::Identity(n, n);
  const MatrixXd Cr = random_matrix(gen, n, n);
  const MatrixXd C = Cr + Cr.transpose();
  const MatrixXd X = flexarm::linalg::solve_lyapunov(A, C);
  EXPECT_LT((A.transpose() * X + X * A + C).norm(), 1e-13 * C.norm() * 10);
  EXPECT_THROW(flexarm::linalg::solve_lyapunov(MatrixXd::Zero(2, 2), MatrixXd::Identity(2, 2)),
               flexarm::NumericalError);
}

TEST(BalancingScaling, EqualisesRowAndColumnNormsWithPowersOfTwo) {
  MatrixXd M(3, 3);
  M << 1, 1e6, 1e12, 1e-6, 1, 1e6, 1e-12, 1e-6, 1;
  const VectorXd d = flexarm::linalg::balancing_scaling(M);
  const MatrixXd Mb = d.cwiseInverse().asDiagonal() * M * d.asDiagonal();
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(std::exp2(std::round(std::log2(d(i)))), d(i));
    const double c = Mb.col(i).cwiseAbs().sum() - std::abs(Mb(i, i));
    const double r = Mb.row(i).cwiseAbs().sum() - std::abs(Mb(i, i));
    EXPECT_LT(std::max(c, r) / std::min(c, r), 10.0);
  }
}

}  // namespace

namespace {

using flexarm::solve_dare;

// The DARE residual, written out again here.
double dare_residual_norm(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q,
                          const MatrixXd& R, const MatrixXd& X) {
  const MatrixXd F = A.transpose() * X * B;
  const MatrixXd res = A.transpose() * X * A - X -
                       F * (R + B.transpose() * X * B).inverse() * F.transpose() + Q;
  return res.norm() / ((A.transpose() * X * A).norm() + X.norm() + Q.norm());
}

// An independent reference: the Riccati difference equation (value iteration), which converges
// to the stabilising solution for Q >= 0, R > 0, (A, B) stabilisable and (Q, A) detectable.
MatrixXd riccati_recursion(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q,
                           const MatrixXd& R) {
  MatrixXd X = Q;
  for (int k = 0; k < 20000; ++k) {
    const MatrixXd F = A.transpose() * X * B;
    MatrixXd next = Q + A.transpose() * X * A -
                    F * (R + B.transpose() * X * B).ldlt().solve(F.transpose());
    next = 0.5 * (next + next.transpose()).eval();
    if ((next - X).norm() <= 1e-15 * next.norm()) return next;
    X = next;
  }
  return X;
}

TEST(SolveStein, SatisfiesTheEquation) {
  std::mt19937 gen(19);
  const int n = 7;
  const MatrixXd A = 0.3 * random_matrix(gen, n, n);
  const MatrixXd Cr = random_matrix(gen, n, n);
  const MatrixXd C = Cr + Cr.transpose();
  const MatrixXd X = flexarm::linalg::solve_stein(A, C);
  EXPECT_LT((A.transpose() * X * A - X + C).norm(), 1e-13 * C.norm());
  // conj(1) * 1 = 1: singular.
  EXPECT_THROW(flexarm::linalg::solve_stein(MatrixXd::Identity(2, 2), MatrixXd::Identity(2, 2)),
               flexarm::NumericalError);
}

TEST(SolveDare, ScalarIsTheGoldenRatio) {
  // a = b = q = r = 1: x^2 - x - 1 = 0, x = (1 + sqrt 5) / 2, K = x / (1 + x) = 1 / x,
  // a - b K = 1 / x^2.
  const MatrixXd one = MatrixXd::Identity(1, 1);
  const double phi = 0.5 * (1.0 + std::sqrt(5.0));
  const auto r = solve_dare(one, one, one, one);
  EXPECT_NEAR(r.X(0, 0), phi, 1e-14);
  EXPECT_NEAR(r.K(0, 0), 1.0 / phi, 1e-14);
  EXPECT_NEAR(r.closed_loop_eigenvalues(0).real(), 1.0 / (phi * phi), 1e-14);
  // Indefinite q: x = a^2 x r / (r + x) + q with a = 2, r = 1, q = -1/2 is
  // x^2 - 2.5 x + 0.5 = 0, whose stabilising root x = 1.25 + sqrt(4.25) / 2 has the closed loop
  // a r / (r + x) = 0.61.
  const auto indefinite = solve_dare(2.0 * one, one, -0.5 * one, one);
  EXPECT_NEAR(indefinite.X(0, 0), 1.25 + 0.5 * std::sqrt(4.25), 1e-13);
  EXPECT_NEAR(indefinite.closed_loop_eigenvalues(0).real(),
              2.0 / (2.25 + 0.5 * std::sqrt(4.25)), 1e-13);
}

TEST(SolveDare, MatchesTheRiccatiRecursionOnRandomAndSingularSystems) {
  std::mt19937 gen(23);
  for (int n : {1, 2, 4, 7, 12}) {
    const int m = 1 + n / 3;
    const MatrixXd A = 0.6 * random_matrix(gen, n, n), B = random_matrix(gen, n, m);
    const MatrixXd C = random_matrix(gen, n, n);
    const MatrixXd Q = C.transpose() * C, R = MatrixXd::Identity(m, m);
    const auto r = solve_dare(A, B, Q, R);
    const MatrixXd reference = riccati_recursion(A, B, Q, R);
    EXPECT_LT((r.X - reference).norm(), 1e-10 * reference.norm()) << n;
    EXPECT_LT(dare_residual_norm(A, B, Q, R, r.X), 1e-13) << n;
    EXPECT_LT((A - B * r.K).eigenvalues().cwiseAbs().maxCoeff(), 1.0) << n;
  }
  // A singular (a nilpotent chain): the Cayley transform needs no inverse of A.
  MatrixXd A = MatrixXd::Zero(3, 3);
  A(0, 1) = A(1, 2) = 1.0;
  const MatrixXd B = MatrixXd::Identity(3, 1), Q = MatrixXd::Identity(3, 3);
  const MatrixXd R = MatrixXd::Identity(1, 1);
  const auto r = solve_dare(A, B, Q, R);
  EXPECT_LT((r.X - riccati_recursion(A, B, Q, R)).norm(), 1e-12 * r.X.norm());
}

TEST(SolveDare, DescriptorAndCrossTermAreTheTransformedProblems) {
  std::mt19937 gen(29);
  const int n = 5, m = 2;
  const MatrixXd A = random_matrix(gen, n, n), B = random_matrix(gen, n, m);
  const MatrixXd C = random_matrix(gen, n, n);
  const MatrixXd Q = C.transpose() * C + MatrixXd::Identity(n, n), R = MatrixXd::Identity(m, m);
  const MatrixXd E = MatrixXd::Identity(n, n) + 0.3 * random_matrix(gen, n, n);
  const MatrixXd Ei = E.inverse();
  // E^T X E = Y of the standard problem with (E^-1 A, E^-1 B).
  const auto descriptor = solve_dare(A, B, Q, R, std::nullopt, E);
  const auto standard = solve_dare(Ei * A, Ei * B, Q, R);
  EXPECT_LT((E.transpose() * descriptor.X * E - standard.X).norm(), 1e-10 * standard.X.norm());
  EXPECT_LT((descriptor.K - standard.K).norm(), 1e-10 * standard.K.norm());
  // The cross term: u = v - R^-1 S^T x gives the problem (A - B R^-1 S^T, Q - S R^-1 S^T).
  const MatrixXd S = 0.2 * random_matrix(gen, n, m);
  const auto cross = solve_dare(A, B, Q, R, S);
  const auto shifted = solve_dare(A - B * R.inverse() * S.transpose(), B,
                                  Q - S * R.inverse() * S.transpose(), R);
  EXPECT_LT((cross.X - shifted.X).norm(), 1e-10 * shifted.X.norm());
  EXPECT_LT((cross.K - shifted.K - R.inverse() * S.transpose()).norm(), 1e-10 * cross.K.norm());
}

TEST(SolveDare, BadInputAndMissingSolutionsAreNamed) {
  const MatrixXd I2 = MatrixXd::Identity(2, 2), I1 = MatrixXd::Identity(1, 1);
  MatrixXd B(2, 1);
  B << 0, 1;
  // The eigenvalue 2 of A is not reached by B.
  MatrixXd A(2, 2);
  A << 2, 0, 0, 0.5;
  const std::string unstabilizable = message_of([&] { solve_dare(A, B, I2, I1); });
  EXPECT_NE(unstabilizable.find("not stabilizable: the eigenvalue 2 "), std::string::npos)
      << unstabilizable;
  EXPECT_THROW(solve_dare(A, B, I2, I1), flexarm::NotStabilizable);
  // A rotation (|lambda| = 1) that Q does not see.
  MatrixXd rotation(2, 2);
  rotation << std::cos(0.3), -std::sin(0.3), std::sin(0.3), std::cos(0.3);
  EXPECT_THROW(solve_dare(rotation, B, MatrixXd::Zero(2, 2), I1), flexarm::NotDetectable);
  EXPECT_NE(message_of([&] { solve_dare(rotation, B, MatrixXd::Zero(2, 2), I1); })
                .find("unit circle"),
            std::string::npos);
  EXPECT_THROW(solve_dare(I2, B, I2, I1, std::nullopt, MatrixXd::Zero(2, 2)),
               flexarm::InvalidArgument);
  EXPECT_NE(message_of([&] { solve_dare(I2, B, I2, I1, std::nullopt, MatrixXd::Zero(2, 2)); })
                .find("E must be nonsingular"),
            std::string::npos);
  EXPECT_NE(message_of([&] { solve_dare(I2, B, I2, -I1); })
                .find("R must be symmetric positive semidefinite, got smallest eigenvalue -1"),
            std::string::npos);
  EXPECT_NE(message_of([&] { solve_dare(I2, B, MatrixXd::Ones(3, 3), I1); }).find("Q must be"),
            std::string::npos);
  EXPECT_NE(message_of([&] { solve_dare(MatrixXd::Ones(2, 3), B, I2, I1); }).find("A must be"),
            std::string::npos);
  // Scalar with no stabilising solution: x = a^2 x r / (r + x) + q, a = 1, q = -1, r = 1 gives
  // x^2 + x + 1 = 0 with roots on the unit circle's image.
  EXPECT_THROW(solve_dare(I1, I1, -I1, I1), flexarm::NoStabilizingSolution);
}

// --- the extended-pencil (QZ) path: singular and badly conditioned R ---

TEST(ReorderQz, InsideTheUnitCircleFirstAndTheDeflatingSubspacesHold) {
  std::mt19937 gen(31);
  for (int n : {1, 2, 5, 12, 30}) {
    const MatrixXd A = random_matrix(gen, n, n);
    MatrixXd B = random_matrix(gen, n, n);
    if (n > 2) B.row(1).setZero();  // a singular B: an infinite eigenvalue
    MatrixXcd S, T, V;
    flexarm::linalg::complex_qz(A, B, S, T, V, "a random pencil");
    int expected = 0;
    for (int k = 0; k < n; ++k) expected += std::abs(S(k, k)) < std::abs(T(k, k));
    int swaps = 0;
    const int inside = flexarm::linalg::reorder_qz(S, T, V, swaps);
    EXPECT_EQ(inside, expected) << n;
    for (int k = 0; k < n; ++k) {
      EXPECT_EQ(std::abs(S(k, k)) < std::abs(T(k, k)), k < inside) << n << " " << k;
    }
    EXPECT_EQ(S.triangularView<Eigen::StrictlyLower>().toDenseMatrix().norm(), 0.0);
    EXPECT_EQ(T.triangularView<Eigen::StrictlyLower>().toDenseMatrix().norm(), 0.0);
    EXPECT_LT((V.adjoint() * V - MatrixXcd::Identity(n, n)).norm(), 1e-13);
    // A V = W S and B V = W T with W unitary: W = A V S^-1 where S is well conditioned; here
    // checked as: each leading k columns V_k span a deflating subspace, A V_k and B V_k lie in
    // the span of the same k orthonormal columns (those of [A V_k, B V_k] from a QR).
    const MatrixXcd Ac = A.cast<std::complex<double>>(), Bc = B.cast<std::complex<double>>();
    for (int k = 1; k <= n; ++k) {
      MatrixXcd both(n, 2 * k);
      both << Ac * V.leftCols(k), Bc * V.leftCols(k);
      const Eigen::JacobiSVD<MatrixXcd> svd(both);
      const double sigma = k < n ? svd.singularValues()(k) : 0.0;  // rank k
      EXPECT_LT(sigma, 1e-12 * (A.norm() + B.norm())) << n << " " << k;
    }
    // The eigenvalues are those of the pencil: det(A - lambda B) = 0 at each finite one.
    for (int k = 0; k < n; ++k) {
      if (std::abs(T(k, k)) < 1e-8 * B.norm()) continue;
      const std::complex<double> lambda = S(k, k) / T(k, k);
      const Eigen::JacobiSVD<MatrixXcd> svd(Ac - lambda * Bc);
      EXPECT_LT(svd.singularValues()(n - 1), 1e-10 * (A.norm() + std::abs(lambda) * B.norm()))
          << n << " " << k;
    }
  }
}

TEST(SolveDare, VanDoorensSingularRExampleHasTheIdentityAsSolution) {
  // DAREX Example 1.1 (Van Dooren 1981, Ex. II; Abels and Benner 1999): R = 0, X = I, K = [2 -1],
  // A - B K = [0 0; 1 0] (nilpotent).
  MatrixXd A(2, 2), B(2, 1), Q = MatrixXd::Zero(2, 2);
  A << 2, -1, 1, 0;
  B << 1, 0;
  Q(1, 1) = 1.0;
  const auto r = solve_dare(A, B, Q, MatrixXd::Zero(1, 1));
  EXPECT_EQ(r.method, "pencil");
  EXPECT_LT((r.X - MatrixXd::Identity(2, 2)).norm(), 1e-14);
  EXPECT_NEAR(r.K(0, 0), 2.0, 1e-14);
  EXPECT_NEAR(r.K(0, 1), -1.0, 1e-14);
  EXPECT_LT(r.closed_loop_eigenvalues.cwiseAbs().maxCoeff(), 1e-7);  // a double zero
}

TEST(SolveDare, SingularAndIllConditionedRMatchTheRiccatiRecursion) {
  // The recursion needs only R + B^T X B > 0, which Q > 0 and B of full column rank give.
  std::mt19937 gen(37);
  for (int n : {2, 4, 7, 12}) {
    const int m = 1 + n / 3;
    const MatrixXd A = 0.6 * random_matrix(gen, n, n), B = random_matrix(gen, n, m);
    const MatrixXd C = random_matrix(gen, n, n);
    const MatrixXd Q = C.transpose() * C + MatrixXd::Identity(n, n);
    MatrixXd singular = MatrixXd::Identity(m, m);
    singular(0, 0) = 0.0;
    MatrixXd ill = MatrixXd::Identity(m, m);
    ill(0, 0) = 1e-12;  // m >= 2: cond(R) = 1e12 > 1e8, not the fast path
    for (const MatrixXd& R : {MatrixXd(MatrixXd::Zero(m, m)), singular, ill}) {
      if (m == 1 && R(0, 0) > 0.0) continue;  // a positive scalar is perfectly conditioned
      const auto r = solve_dare(A, B, Q, R);
      EXPECT_EQ(r.method, "pencil") << n;
      const MatrixXd reference = riccati_recursion(A, B, Q, R);
      EXPECT_LT((r.X - reference).norm(), 1e-10 * reference.norm()) << n;
      EXPECT_LT(dare_residual_norm(A, B, Q, R, r.X), 1e-13) << n;
      EXPECT_LT((A - B * r.K).eigenvalues().cwiseAbs().maxCoeff(), 1.0) << n;
    }
    // The well-conditioned R keeps the fast path.
    EXPECT_EQ(solve_dare(A, B, Q, MatrixXd::Identity(m, m)).method, "cayley");
  }
}

TEST(SolveDare, SingularRWithCrossTermAndDescriptorAreTheTransformedProblems) {
  std::mt19937 gen(41);
  const int n = 5, m = 2;
  const MatrixXd A = random_matrix(gen, n, n), B = random_matrix(gen, n, m);
  const MatrixXd C = random_matrix(gen, n, n);
  const MatrixXd Q = C.transpose() * C + MatrixXd::Identity(n, n);
  MatrixXd R = MatrixXd::Zero(m, m);
  R(1, 1) = 2.0;
  const MatrixXd E = MatrixXd::Identity(n, n) + 0.3 * random_matrix(gen, n, n);
  const MatrixXd Ei = E.inverse();
  const auto descriptor = solve_dare(A, B, Q, R, std::nullopt, E);
  const auto standard = solve_dare(Ei * A, Ei * B, Q, R);
  EXPECT_EQ(descriptor.method, "pencil");
  EXPECT_LT((E.transpose() * descriptor.X * E - standard.X).norm(), 1e-10 * standard.X.norm());
  // A cross term cannot be removed by R^-1 here; the reference is the Riccati recursion with
  // S in it ([Q S; S^T R] need not be >= 0 for this X: the recursion still converges here).
  const MatrixXd S = 0.2 * random_matrix(gen, n, m);
  const auto cross = solve_dare(A, B, Q, R, S);
  MatrixXd X = Q;
  for (int k = 0; k < 20000; ++k) {
    const MatrixXd F = A.transpose() * X * B + S;
    MatrixXd next = Q + A.transpose() * X * A -
                    F * (R + B.transpose() * X * B).ldlt().solve(F.transpose());
    next = 0.5 * (next + next.transpose()).eval();
    const bool done = (next - X).norm() <= 1e-15 * next.norm();
    X = next;
    if (done) break;
  }
  EXPECT_LT((cross.X - X).norm(), 1e-10 * X.norm());
}

TEST(SolveDare, IllPosedSingularRIsRefusedWithTheReason) {
  MatrixXd A(2, 2), B(2, 2);
  A << 0.5, 0, 0, 2;
  B << 1, 0, 1, 0;  // the second input does nothing, and R does not weight it
  MatrixXd R = MatrixXd::Zero(2, 2);
  R(0, 0) = 1.0;
  const MatrixXd I2 = MatrixXd::Identity(2, 2);
  EXPECT_THROW(solve_dare(A, B, I2, R), flexarm::NoStabilizingSolution);
  EXPECT_NE(message_of([&] { solve_dare(A, B, I2, R); }).find("R + B^T X B is singular"),
            std::string::npos);
  // A rotation that the cost does not see, with R = 0 and a (zero) cross term so that only the
  // pencil's unit-circle test can see it: A = blkdiag(rotation, 0.5), Q = diag(0, 0, 1).
  MatrixXd A3 = MatrixXd::Zero(3, 3), b(3, 1), Q3 = MatrixXd::Zero(3, 3);
  A3.topLeftCorner(2, 2) << std::cos(0.3), -std::sin(0.3), std::sin(0.3), std::cos(0.3);
  A3(2, 2) = 0.5;
  b << 0, 1, 1;
  Q3(2, 2) = 1.0;
  const MatrixXd Z1 = MatrixXd::Zero(1, 1), S = MatrixXd::Zero(3, 1);
  EXPECT_THROW(solve_dare(A3, b, Q3, Z1, S), flexarm::NoStabilizingSolution);
  const std::string circle = message_of([&] { solve_dare(A3, b, Q3, Z1, S); });
  EXPECT_NE(circle.find("unit circle"), std::string::npos) << circle;
  // Without S the PBH test names the mode first.
  EXPECT_THROW(solve_dare(A3, b, Q3, Z1), flexarm::NotDetectable);
  // No cost at all (Q, S, R = 0): the pencil is singular, every gain is as good as any other.
  EXPECT_NE(message_of([&] { solve_dare(A3, b, MatrixXd::Zero(3, 3), Z1, S); })
                .find("pencil is singular"),
            std::string::npos);
}

}  // namespace
