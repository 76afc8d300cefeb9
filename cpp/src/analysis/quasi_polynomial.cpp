#include "flexarm/analysis/quasi_polynomial.hpp"

#include <Eigen/LU>
#include <cmath>
#include <string>

#include "flexarm/core/constants.hpp"
#include "detail/linalg.hpp"
#include "detail/prepared_loop.hpp"
#include "flexarm/analysis/delay_stability.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/model/amm_model.hpp"

namespace flexarm {

namespace {


void require_finite(const char* name, const Eigen::Ref<const Eigen::MatrixXd>& m) {
  for (Eigen::Index j = 0; j < m.cols(); ++j) {
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      if (!std::isfinite(m(i, j))) {
        throw InvalidArgument(std::string(name) + " must be finite, got " +
                              detail::format_number(m(i, j)) + " at (" + std::to_string(i) + ", " +
                              std::to_string(j) + ")");
      }
    }
  }
}

void require_size(const char* name, Eigen::Index size, Eigen::Index n) {
  if (size != n) {
    throw InvalidArgument(std::string(name) + " must have n = " + std::to_string(n) +
                          " entries (the size of A), got " + std::to_string(size));
  }
}

}  // namespace

void validate(const DelayLoop& loop) {
  const Eigen::Index n = loop.A.rows();
  if (n < 1 || loop.A.cols() != n) {
    throw InvalidArgument("the loop's A must be square and non-empty, got " +
                          std::to_string(loop.A.rows()) + " x " + std::to_string(loop.A.cols()));
  }
  require_size("the loop's b", loop.b.size(), n);
  require_size("the loop's f", loop.f.size(), n);
  require_size("the loop's h", loop.h.size(), n);
  require_finite("the loop's A", loop.A);
  require_finite("the loop's b", loop.b);
  require_finite("the loop's f", loop.f);
  require_finite("the loop's h", loop.h);
  if (loop.h.isZero(0.0) || loop.b.isZero(0.0)) {
    throw InvalidArgument(
        "the loop has no delayed feedback (h = 0 or b = 0): there is no delay to analyse; "
        "give a non-zero delayed gain");
  }
}

DelayLoop delay_loop(const Eigen::Ref<const Eigen::MatrixXd>& A,
                     const Eigen::Ref<const Eigen::VectorXd>& b,
                     const Eigen::Ref<const Eigen::VectorXd>& c, const DelayedOutputFeedback& law) {
  const Eigen::Index n = A.rows();
  if (n < 1 || A.cols() != n) {
    throw InvalidArgument("A must be square and non-empty, got " + std::to_string(A.rows()) +
                          " x " + std::to_string(A.cols()));
  }
  require_size("b", b.size(), n);
  require_size("c", c.size(), n);
  require_finite("A", A);
  require_finite("b", b);
  require_finite("c", c);
  detail::require(std::isfinite(law.kp), "kp", "finite", law.kp);
  detail::require(std::isfinite(law.kd), "kd", "finite", law.kd);
  detail::require(std::isfinite(law.g) && law.g != 0.0, "the delayed gain g",
                  "finite and non-zero (g = 0 leaves no delayed loop)", law.g);
  if (c.isZero(0.0)) throw InvalidArgument("the output row c must not be zero");
  if (law.kd != 0.0 && c.dot(b) != 0.0) {
    throw InvalidArgument(
        "kd != 0 needs an output with c^T b = 0 (y' must not depend on u), "
        "got c^T b = " +
        detail::format_number(c.dot(b)));
  }
  DelayLoop loop;
  loop.A = A;
  loop.b = b;
  loop.f = law.kp * c + law.kd * (A.transpose() * c);
  loop.h = law.g * c;
  return loop;
}

DelayLoop dfs_delay_loop(const AmmModel& model, double k) {
  detail::require(std::isfinite(k) && k != 0.0, "the DFS gain k",
                  "finite and non-zero (k = 0 leaves no delayed loop)", k);
  const StateSpace& ss = model.state_space();
  const Eigen::VectorXd c = ss.C.row(static_cast<int>(Output::HubAngle)).transpose();
  return delay_loop(ss.A, ss.B.col(0), c, DelayedOutputFeedback{k, 0.0, -k});
}

DelayLoop delay_loop_from_coefficients(const Eigen::Ref<const Eigen::VectorXd>& P,
                                       const Eigen::Ref<const Eigen::VectorXd>& Q) {
  require_finite("P", P);
  require_finite("Q", Q);
  if (P.size() < 2) {
    throw InvalidArgument(
        "P must have degree >= 1 (at least 2 coefficients, highest power "
        "first), got " +
        std::to_string(P.size()) + " coefficient(s)");
  }
  if (P(0) == 0.0) {
    throw InvalidArgument(
        "the leading coefficient of P (highest power first) must be non-zero; "
        "drop the leading zeros");
  }
  Eigen::Index q0 = 0;
  while (q0 < Q.size() && Q(q0) == 0.0) ++q0;
  if (q0 == Q.size()) {
    throw InvalidArgument("Q is zero: the quasi-polynomial has no delayed term to analyse");
  }
  const Eigen::VectorXd q = Q.tail(Q.size() - q0);
  const int n = static_cast<int>(P.size() - 1);
  const int m = static_cast<int>(q.size() - 1);
  if (m >= n) {
    throw InvalidArgument("deg Q = " + std::to_string(m) +
                          " must be < deg P = " + std::to_string(n) +
                          " (a retarded equation; deg Q = deg P is of neutral type)");
  }
  // rho from the lowest non-zero coefficient: |p_{n'} / p_0|^(1/n') (the geometric mean of the
  // non-zero roots' moduli), so the scaled coefficients are balanced.
  int last = n;
  while (last > 0 && P(last) == 0.0) --last;
  double rho = last > 0 ? std::pow(std::abs(P(last) / P(0)), 1.0 / last) : 1.0;
  if (!std::isfinite(rho) || rho <= 0.0) rho = 1.0;

  // docs, Eq. (D5): sigma = s / rho, monic p^(sigma) = P(rho sigma) / (p_0 rho^n), companion C;
  // A = rho C, b = e_n, h_i = q_{m-i} rho^(i+1-n) / p_0.
  DelayLoop loop;
  loop.A = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i + 1 < n; ++i) loop.A(i, i + 1) = rho;
  for (int j = 0; j < n; ++j) {
    // last row: -a_n, ..., -a_1 with a_j = p_j / (p_0 rho^j)
    const int power = n - j;
    loop.A(n - 1, j) = -P(power) / (P(0) * std::pow(rho, power)) * rho;
  }
  loop.b = Eigen::VectorXd::Unit(n, n - 1);
  loop.f = Eigen::VectorXd::Zero(n);
  loop.h = Eigen::VectorXd::Zero(n);
  for (int i = 0; i <= m; ++i) loop.h(i) = q(m - i) * std::pow(rho, i + 1 - n) / P(0);
  return loop;
}

QuasiPolynomial characteristic_coefficients(const DelayLoop& loop) {
  return detail::coefficients(detail::prepare(loop));
}

namespace detail {

QuasiPolynomial coefficients(const PreparedLoop& p) {
  const int n = p.n;
  const int N = n + 1;
  const double rho = p.scale;
  Eigen::VectorXcd pv(N), qv(N);
  for (int m = 0; m < N; ++m) {
    const std::complex<double> s = std::polar(rho, 2.0 * kPi * m / N);
    const Eigen::PartialPivLU<Eigen::MatrixXcd> lu(s * Eigen::MatrixXcd::Identity(n, n) -
                                                   p.Ap.cast<std::complex<double>>());
    const std::complex<double> det = lu.determinant();
    const std::complex<double> g =
        p.h.cast<std::complex<double>>().dot(lu.solve(p.b.cast<std::complex<double>>()));
    pv(m) = det;
    qv(m) = det * g;
  }
  // Eq. (D4): c_j rho^j = (1/N) sum_m F(s_m) e^{-2 pi i j m / N}, ascending powers j.
  QuasiPolynomial out;
  out.radius = rho;
  out.P.resize(n + 1);
  out.Q.resize(n);
  for (int j = 0; j <= n; ++j) {
    std::complex<double> cp = 0.0, cq = 0.0;
    for (int m = 0; m < N; ++m) {
      const std::complex<double> w = std::polar(1.0, -2.0 * kPi * static_cast<double>(j) * m / N);
      cp += pv(m) * w;
      cq += qv(m) * w;
    }
    const double unscale = std::pow(rho, -j) / N;
    out.P(n - j) = cp.real() * unscale;
    if (j < n) out.Q(n - 1 - j) = cq.real() * unscale;
  }
  // Structural coefficients, exact: P is monic and the s^(n-1) coefficient of
  // h^T adj(sI - A_P) b is h^T b.
  out.P(0) = 1.0;
  out.Q(0) = p.h.dot(p.b);
  if (!out.P.allFinite() || !out.Q.allFinite()) {
    // e.g. 50 modes: the coefficients span more than the doubles' range (rho^j for j up to
    // n = 102); every result built on them (crossings, root speeds) would be NaN
    throw NumericalError(
        "the characteristic quasi-polynomial of this " + std::to_string(n) +
        "-state loop has coefficients beyond the range of doubles (scale " +
        format_number(rho) + " to the power " + std::to_string(n) +
        "): its crossing analysis cannot be computed; analyse fewer modes");
  }
  return out;
}

}  // namespace detail

CharacteristicValue characteristic_value(const DelayLoop& loop, std::complex<double> s,
                                         double tau) {
  detail::require_non_negative("tau", tau);
  if (!std::isfinite(s.real()) || !std::isfinite(s.imag())) {
    throw InvalidArgument("s must be finite, got " + detail::format_number(s.real()) + " + " +
                          detail::format_number(s.imag()) + "j");
  }
  return detail::evaluate(detail::prepare(loop), s, tau);
}

namespace detail {

PreparedLoop prepare(const DelayLoop& loop) {
  validate(loop);
  PreparedLoop p;
  p.n = loop.size();
  p.Ap = loop.undelayed_matrix();
  p.scaling = linalg::balance(p.Ap);
  p.b = loop.b.cwiseQuotient(p.scaling);
  p.h = loop.h.cwiseProduct(p.scaling);
  const Eigen::VectorXcd eig = linalg::balanced_eigenvalues(p.Ap, "A_P");
  const double top = eig.cwiseAbs().maxCoeff();
  double sum = 0.0;
  int count = 0;
  for (Eigen::Index i = 0; i < eig.size(); ++i) {
    const double a = std::abs(eig(i));
    if (a > 1e-12 * top && a > 0.0) {
      sum += std::log(a);
      ++count;
    }
  }
  p.scale = count > 0 ? std::exp(sum / count) : 1.0;
  const Eigen::MatrixXd sum_matrix = p.Ap - p.b * p.h.transpose();
  p.zero_delay_eigenvalues = linalg::balanced_eigenvalues(sum_matrix, "A_P - b h^T");
  p.persistent = null_space(sum_matrix, 1e-11);
  p.persistent_original = p.scaling.asDiagonal() * p.persistent;
  return p;
}

TransferValue transfer(const PreparedLoop& p, std::complex<double> s) {
  using C = std::complex<double>;
  const Eigen::PartialPivLU<Eigen::MatrixXcd> lu(s * Eigen::MatrixXcd::Identity(p.n, p.n) -
                                                 p.Ap.cast<C>());
  const Eigen::VectorXcd x = lu.solve(p.b.cast<C>());
  const Eigen::VectorXcd y = lu.solve(x);
  TransferValue t;
  t.g = p.h.cast<C>().dot(x);  // dot conjugates its left argument; h is real
  t.dg = -p.h.cast<C>().dot(y);
  t.finite = std::isfinite(t.g.real()) && std::isfinite(t.g.imag()) && std::isfinite(t.dg.real()) &&
             std::isfinite(t.dg.imag());
  return t;
}

CharacteristicValue evaluate(const PreparedLoop& p, std::complex<double> s, double tau) {
  const TransferValue t = transfer(p, s);
  CharacteristicValue v;
  if (!t.finite) {
    v.delta_over_p = std::complex<double>(INFINITY, 0.0);
    v.g = v.delta_over_p;
    v.relative_residual = 1.0;
    return v;
  }
  const std::complex<double> ge = t.g * std::exp(-s * tau);
  v.g = t.g;
  v.delta_over_p = 1.0 + ge;
  v.relative_residual = std::abs(v.delta_over_p) / (1.0 + std::abs(ge));
  return v;
}

CharacteristicRoot newton(const PreparedLoop& p, std::complex<double> s0, double tau,
                          double residual_tolerance, int max_iterations) {
  using C = std::complex<double>;
  const int n = p.n;
  const Eigen::MatrixXcd Ap = p.Ap.cast<C>();
  const Eigen::VectorXcd b = p.b.cast<C>();
  const Eigen::VectorXcd h = p.h.cast<C>();
  const Eigen::MatrixXcd bh = b * h.transpose();
  CharacteristicRoot root;
  root.spectral = s0;
  C s = s0;
  Eigen::MatrixXcd M(n, n);
  double previous = INFINITY;
  for (int it = 1; it <= max_iterations; ++it) {
    const C e = std::exp(-s * tau);
    M = -Ap + e * bh;
    M.diagonal().array() += s;
    const Eigen::PartialPivLU<Eigen::MatrixXcd> lu(M);
    const Eigen::MatrixXcd inv = lu.inverse();
    // Eq. (D12): Delta'/Delta = tr(M^-1 M') with M' = I - tau e b h^T
    const C trace = inv.trace() - tau * e * (h.transpose() * (inv * b)).value();
    if (!std::isfinite(trace.real()) || !std::isfinite(trace.imag()) || trace == C(0.0)) break;
    const C step = 1.0 / trace;
    s -= step;
    root.iterations = it;
    const double size = std::abs(step);
    if (!std::isfinite(s.real()) || !std::isfinite(s.imag()) ||
        std::abs(s - s0) > 1e3 * (std::abs(s0) + p.scale)) {
      break;
    }
    // converged to rounding: a step below 1e-13 |s| (quadratic convergence makes the next one
    // negligible), or steps that stopped shrinking at the 1e-9 level
    const double ref = std::abs(s) + 1e-6 * p.scale;
    if (size <= 1e-13 * ref || (size <= 1e-9 * ref && size >= 0.5 * previous)) break;
    previous = size;
  }
  const CharacteristicValue v = evaluate(p, s, tau);
  root.residual = v.relative_residual;
  root.converged =
      std::isfinite(s.real()) && std::isfinite(s.imag()) && root.residual <= residual_tolerance;
  // a failed refinement keeps the collocation estimate
  root.s = root.converged ? s : s0;
  return root;
}

}  // namespace detail
}  // namespace flexarm
