#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <complex>
#include <vector>

#include "flexarm/analysis/quasi_polynomial.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/model/amm_model.hpp"

namespace {

using cd = std::complex<double>;
using Poly = std::vector<double>;  // highest power first

cd horner(const Eigen::VectorXd& c, cd s) {
  cd v = 0.0;
  for (Eigen::Index i = 0; i < c.size(); ++i) v = v * s + c(i);
  return v;
}

Poly multiply(const Poly& a, const Poly& b) {
  Poly out(a.size() + b.size() - 1, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j) out[i + j] += a[i] * b[j];
  return out;
}

Poly add(const Poly& a, const Poly& b, double sign = 1.0) {
  Poly out(std::max(a.size(), b.size()), 0.0);
  for (std::size_t i = 0; i < a.size(); ++i) out[out.size() - a.size() + i] += a[i];
  for (std::size_t i = 0; i < b.size(); ++i) out[out.size() - b.size() + i] += sign * b[i];
  return out;
}

// det of a matrix of polynomials by Laplace expansion along the first row (small sizes only).
Poly poly_det(const std::vector<std::vector<Poly>>& m) {
  const std::size_t n = m.size();
  if (n == 1) return m[0][0];
  Poly total{0.0};
  for (std::size_t j = 0; j < n; ++j) {
    std::vector<std::vector<Poly>> minor;
    for (std::size_t r = 1; r < n; ++r) {
      std::vector<Poly> row;
      for (std::size_t c = 0; c < n; ++c)
        if (c != j) row.push_back(m[r][c]);
      minor.push_back(row);
    }
    total = add(total, multiply(m[0][j], poly_det(minor)), j % 2 == 0 ? 1.0 : -1.0);
  }
  return total;
}

// det(s^2 M + s D + K) and its (0, 0) cofactor, the closed form of the model's
// D(s) det(M) and N(s) det(M) for the hub-angle output (theta / u = cof_00 / det).
void model_polynomials(const flexarm::AmmModel& model, Poly* det, Poly* cof00) {
  const Eigen::MatrixXd& M = model.mass();
  const Eigen::MatrixXd& D = model.damping();
  const Eigen::MatrixXd& K = model.stiffness();
  const auto n = static_cast<std::size_t>(M.rows());
  std::vector<std::vector<Poly>> m(n, std::vector<Poly>(n));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) {
      const auto a = static_cast<Eigen::Index>(i), b = static_cast<Eigen::Index>(j);
      m[i][j] = {M(a, b), D(a, b), K(a, b)};
    }
  *det = poly_det(m);
  std::vector<std::vector<Poly>> minor;
  for (std::size_t r = 1; r < n; ++r) minor.emplace_back(m[r].begin() + 1, m[r].end());
  *cof00 = poly_det(minor);
}

TEST(QuasiPolynomial, CoefficientsOfTheModelDfsLoopMatchTheClosedFormDeterminant) {
  // P = D + k N, Q = -k N with D = det(s^2 M + s D + K) / det M, N = cof_00 / det M.
  const double k = 55.0;
  for (int modes = 1; modes <= 3; ++modes) {
    flexarm::AmmOptions opt;
    opt.n_modes = modes;
    const flexarm::AmmModel model(flexarm::BeamParameters{}, opt);
    Poly det, cof;
    model_polynomials(model, &det, &cof);
    const double detM = model.mass().determinant();
    const int n = model.n_states();
    ASSERT_EQ(det.size(), static_cast<std::size_t>(n + 1));
    const auto qp = flexarm::characteristic_coefficients(flexarm::dfs_delay_loop(model, k));
    ASSERT_EQ(qp.P.size(), n + 1);
    ASSERT_EQ(qp.Q.size(), n);
    Eigen::VectorXd Pref(n + 1), Qref = Eigen::VectorXd::Zero(n);
    for (int i = 0; i <= n; ++i) Pref(i) = det[static_cast<std::size_t>(i)] / detM;
    for (std::size_t i = 0; i < cof.size(); ++i) {
      const auto row = static_cast<Eigen::Index>(n - cof.size() + i);
      Pref(row + 1) += k * cof[i] / detM;
      Qref(row) = -k * cof[i] / detM;
    }
    // compare scaled coefficients c_j rho^j (s = rho sigma), normwise
    const double rho = qp.radius;
    double scale = 0.0, err = 0.0;
    for (int i = 0; i <= n; ++i) {
      const double w = std::pow(rho, -i);
      scale = std::max(scale, std::abs(Pref(i)) * w);
      err = std::max(err, std::abs(qp.P(i) - Pref(i)) * w);
      if (i < n) {
        err = std::max(err, std::abs(qp.Q(i) - Qref(i)) * w / rho);
      }
    }
    EXPECT_LT(err, 1e-12 * scale) << modes << " modes";
    EXPECT_EQ(qp.P(0), 1.0);
  }
}

TEST(QuasiPolynomial, RealisationOfGivenCoefficientsReproducesThem) {
  Eigen::VectorXd P(6), Q(4);
  P << 2.0, 3.0, -1.0, 4.0, 0.5, 7.0;
  Q << 0.0, 1.5, -2.0, 3.0;  // a leading zero is dropped: deg Q = 2
  const flexarm::DelayLoop loop = flexarm::delay_loop_from_coefficients(P, Q);
  EXPECT_EQ(loop.size(), 5);
  const auto qp = flexarm::characteristic_coefficients(loop);
  for (int i = 0; i <= 5; ++i) EXPECT_NEAR(qp.P(i), P(i) / 2.0, 1e-12 * 4.0) << i;
  EXPECT_NEAR(qp.Q(0), 0.0, 1e-13);
  EXPECT_NEAR(qp.Q(1), 0.0, 1e-12);
  EXPECT_NEAR(qp.Q(2), 1.5 / 2.0, 1e-12);
  EXPECT_NEAR(qp.Q(3), -2.0 / 2.0, 1e-12);
  EXPECT_NEAR(qp.Q(4), 3.0 / 2.0, 1e-12);
}

TEST(QuasiPolynomial, CharacteristicValueAgreesWithHornerOnTheCoefficients) {
  Eigen::VectorXd P(4), Q(2);
  P << 1.0, 0.4, 3.0, 0.2;
  Q << 0.7, -1.1;
  const flexarm::DelayLoop loop = flexarm::delay_loop_from_coefficients(P, Q);
  for (const cd s : {cd(0.3, 1.7), cd(-2.0, 0.5), cd(0.0, 5.0), cd(1.0, 0.0)}) {
    const double tau = 0.8;
    const cd p = horner(P, s), q = horner(Q, s) * std::exp(-s * tau);
    const auto v = flexarm::characteristic_value(loop, s, tau);
    EXPECT_LT(std::abs(v.delta_over_p - (p + q) / p), 1e-13 * (1.0 + std::abs(q / p)));
    EXPECT_NEAR(v.relative_residual, std::abs(p + q) / (std::abs(p) + std::abs(q)), 1e-13);
  }
}

TEST(QuasiPolynomial, GeneralLawBuildsTheExpectedRows) {
  Eigen::MatrixXd A(2, 2);
  A << 0, 1, -4, -0.2;
  const Eigen::Vector2d b(0, 1), c(1, 0);
  const auto loop = flexarm::delay_loop(A, b, c, {2.0, 0.5, -3.0});
  EXPECT_TRUE(loop.f.isApprox(Eigen::Vector2d(2.0, 0.5)));  // kp c + kd A^T c
  EXPECT_TRUE(loop.h.isApprox(Eigen::Vector2d(-3.0, 0.0)));
  // P = s^2 + (0.2 + 0.5) s + 4 + 2, Q = -3
  const auto qp = flexarm::characteristic_coefficients(loop);
  EXPECT_NEAR(qp.P(1), 0.7, 1e-13);
  EXPECT_NEAR(qp.P(2), 6.0, 1e-13);
  EXPECT_NEAR(qp.Q(0), 0.0, 1e-14);
  EXPECT_NEAR(qp.Q(1), -3.0, 1e-13);
}

TEST(QuasiPolynomial, BadInputIsRefused) {
  using flexarm::InvalidArgument;
  const flexarm::AmmModel model(flexarm::BeamParameters{}, flexarm::AmmOptions{});
  EXPECT_THROW(flexarm::dfs_delay_loop(model, 0.0), InvalidArgument);
  EXPECT_THROW(flexarm::dfs_delay_loop(model, NAN), InvalidArgument);
  Eigen::MatrixXd A(2, 2);
  A << 0, 1, -4, -0.2;
  const Eigen::Vector2d b(0, 1), c(1, 0);
  EXPECT_THROW(flexarm::delay_loop(A, b, c, {1.0, 0.0, 0.0}), InvalidArgument);  // no delay
  EXPECT_THROW(flexarm::delay_loop(A, b, Eigen::Vector2d(0, 1), {1.0, 1.0, 1.0}),
               InvalidArgument);  // kd with c^T b != 0
  EXPECT_THROW(flexarm::delay_loop(A, Eigen::Vector3d(0, 1, 0), c, {1.0, 0.0, 1.0}),
               InvalidArgument);
  Eigen::VectorXd P(3), Q(3), Z = Eigen::VectorXd::Zero(2);
  P << 1, 2, 3;
  Q << 1, 0, 0;
  EXPECT_THROW(flexarm::delay_loop_from_coefficients(P, Q), InvalidArgument);  // neutral
  EXPECT_THROW(flexarm::delay_loop_from_coefficients(P, Z), InvalidArgument);  // no delay
  Eigen::VectorXd P0(3);
  P0 << 0, 1, 2;
  EXPECT_THROW(flexarm::delay_loop_from_coefficients(P0, Eigen::VectorXd::Ones(1)),
               InvalidArgument);
  EXPECT_THROW(
      flexarm::delay_loop_from_coefficients(Eigen::VectorXd::Ones(1), Eigen::VectorXd::Ones(1)),
      InvalidArgument);
  flexarm::DelayLoop loop = flexarm::dfs_delay_loop(model, 55.0);
  EXPECT_THROW(flexarm::characteristic_value(loop, {0.0, 1.0}, -1e-3), InvalidArgument);
  loop.h.setZero();
  EXPECT_THROW(flexarm::characteristic_coefficients(loop), InvalidArgument);
}

}  // namespace
