#include "flexarm/analysis/sampled_delay_loop.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

#include "detail/delay_internal.hpp"
#include "detail/linalg.hpp"
#include "detail/prepared_loop.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/core/limits.hpp"

namespace flexarm {

namespace {

// Eigenvector of L for the persistent z = 1: [v; (h^T v) 1_d; -((f + h)^T v) 1_c] for v in
// null(A_P - b h^T) (the continuous equilibrium x = v, held by the constant command
// -(f + h)^T v, is kept exactly by the exact discretisation).
Eigen::MatrixXd persistent_vectors(const DelayLoop& loop, const Eigen::MatrixXd& null, int d,
                                   int c) {
  const int n = loop.size();
  Eigen::MatrixXd V(n + d + c, null.cols());
  for (Eigen::Index j = 0; j < null.cols(); ++j) {
    V.block(0, j, n, 1) = null.col(j);
    V.block(n, j, d, 1).setConstant(loop.h.dot(null.col(j)));
    V.block(n + d, j, c, 1).setConstant(-(loop.f + loop.h).dot(null.col(j)));
  }
  return V;
}

}  // namespace

namespace detail {

double sampled_radius(const DelayLoop& loop, const ZohDiscretization& zoh,
                      const Eigen::MatrixXd& null, int d, Eigen::VectorXcd* eigenvalues, int c) {
  const Eigen::MatrixXd L = lifted_loop_matrix(loop, zoh, d, c);
  const Eigen::MatrixXd Ld = detail::deflate(L, persistent_vectors(loop, null, d, c), nullptr);
  const Eigen::VectorXcd ev = linalg::balanced_eigenvalues(Ld, "the lifted sampled loop");
  if (eigenvalues) {
    std::vector<std::complex<double>> v(ev.data(), ev.data() + ev.size());
    std::sort(v.begin(), v.end(), [](auto a, auto b) {
      return std::abs(a) != std::abs(b) ? std::abs(a) > std::abs(b) : a.imag() > b.imag();
    });
    *eigenvalues = Eigen::Map<Eigen::VectorXcd>(v.data(), static_cast<Eigen::Index>(v.size()));
  }
  return ev.size() > 0 ? ev.cwiseAbs().maxCoeff() : 0.0;
}

}  // namespace detail

ZohDiscretization zoh_discretize(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                 const Eigen::Ref<const Eigen::VectorXd>& b, double period) {
  detail::require_positive("period T (s)", period);
  const Eigen::Index n = A.rows();
  if (n < 1 || A.cols() != n || b.size() != n) {
    throw InvalidArgument("zoh_discretize needs a square A and b of the same size, got A " +
                          std::to_string(A.rows()) + " x " + std::to_string(A.cols()) + ", b " +
                          std::to_string(b.size()));
  }
  if (!A.allFinite() || !b.allFinite()) throw InvalidArgument("A and b must be finite");
  // Eq. (D13): exp([A b; 0 0] T) = [Phi Gamma; 0 1].
  Eigen::MatrixXd aug = Eigen::MatrixXd::Zero(n + 1, n + 1);
  aug.topLeftCorner(n, n) = A * period;
  aug.topRightCorner(n, 1) = b * period;
  const Eigen::MatrixXd E = aug.exp();
  if (!E.allFinite()) {
    throw NumericalError("the matrix exponential of the plant over T = " +
                         detail::format_number(period) + " s is not finite");
  }
  ZohDiscretization z;
  z.Phi = E.topLeftCorner(n, n);
  z.Gamma = E.topRightCorner(n, 1);
  z.period = period;
  return z;
}

Eigen::MatrixXd lifted_loop_matrix(const DelayLoop& loop, const ZohDiscretization& zoh, int d,
                                   int c) {
  validate(loop);
  detail::require(d >= 1, "delay (samples) d", "an integer >= 1", d);
  detail::require(c >= 0, "computation delay (samples) c", "an integer >= 0", c);
  limits::check_delay_samples("delay (samples) d + computation delay c", static_cast<double>(d) + c,
                              loop.size());
  const int n = loop.size();
  if (zoh.Phi.rows() != n || zoh.Gamma.size() != n) {
    throw InvalidArgument("the discretisation has size " + std::to_string(zoh.Phi.rows()) +
                          ", the loop " + std::to_string(n));
  }
  // Eq. (D14): z = [x_k; w_{k-1}..w_{k-d}], u_k = -f^T x_k - w_{k-d}, w_k = h^T x_k.
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(n + d + c, n + d + c);
  if (c == 0) {
    L.topLeftCorner(n, n) = zoh.Phi - zoh.Gamma * loop.f.transpose();
    L.block(0, n + d - 1, n, 1) = -zoh.Gamma;
  } else {
    // Eq. (D15): z = [..; v_{k-1}..v_{k-c}], x_{k+1} = Phi x_k + Gamma v_{k-c}, the command
    // v_k = -f^T x_k - w_{k-d} entering the command buffer.
    L.topLeftCorner(n, n) = zoh.Phi;
    L.block(0, n + d + c - 1, n, 1) = zoh.Gamma;
    L.block(n + d, 0, 1, n) = -loop.f.transpose();
    L(n + d, n + d - 1) = -1.0;
    for (int i = 1; i < c; ++i) L(n + d + i, n + d + i - 1) = 1.0;
  }
  L.block(n, 0, 1, n) = loop.h.transpose();
  for (int i = 1; i < d; ++i) L(n + i, n + i - 1) = 1.0;
  return L;
}

double sampled_spectral_radius(const DelayLoop& loop, const ZohDiscretization& zoh, int d, int c) {
  const detail::PreparedLoop p = detail::prepare(loop);
  return detail::sampled_radius(loop, zoh, p.persistent_original, d, nullptr, c);
}

double sampled_spectral_radius(const DelayLoop& loop, int delay_samples, double rate_hz,
                               int computation_delay_samples) {
  // the checks and the arithmetic of analyze_sampled_loop up to its spectral_radius
  detail::require_positive("rate_hz", rate_hz);
  detail::require(delay_samples >= 1, "delay (samples) d", "an integer >= 1", delay_samples);
  const int c = computation_delay_samples;
  detail::require(c >= 0, "computation_delay_samples", "an integer >= 0", c);
  const detail::PreparedLoop p = detail::prepare(loop);
  const ZohDiscretization zoh = zoh_discretize(loop.A, loop.b, 1.0 / rate_hz);
  return detail::sampled_radius(loop, zoh, p.persistent_original, delay_samples, nullptr, c);
}

SampledLoopResult analyze_sampled_loop(const DelayLoop& loop, int delay_samples,
                                       const SampledOptions& options) {
  detail::require_positive("rate_hz", options.rate_hz);
  detail::require(delay_samples >= 1, "delay (samples) d", "an integer >= 1", delay_samples);
  limits::check_delay_samples("delay (samples) d", delay_samples, loop.size());
  const int c = options.computation_delay_samples;
  detail::require(c >= 0, "computation_delay_samples", "an integer >= 0", c);
  limits::check_delay_samples("delay (samples) d + computation delay c",
                              static_cast<double>(delay_samples) + c, loop.size());
  detail::require(options.max_delay_samples >= 0, "max_delay_samples",
                  "an integer >= 0 (0: automatic)", options.max_delay_samples);
  limits::check_delay_scan(options.max_delay_samples, loop.size());
  const detail::PreparedLoop p = detail::prepare(loop);
  const ZohDiscretization zoh = zoh_discretize(loop.A, loop.b, 1.0 / options.rate_hz);
  SampledLoopResult r;
  r.rate_hz = options.rate_hz;
  r.delay_samples = delay_samples;
  r.computation_delay_samples = c;
  r.persistent_unit_roots = static_cast<int>(p.persistent_original.cols());
  r.spectral_radius =
      detail::sampled_radius(loop, zoh, p.persistent_original, delay_samples, &r.eigenvalues, c);
  r.stable = r.spectral_radius < 1.0;

  int limit = options.max_delay_samples;
  if (limit == 0) {
    double tau1 = 0.0;
    const CrossingAnalysis ca = detail::crossings(p, detail::coefficients(p), {});
    for (const auto& e : ca.events) {
      if (e.direction > 0) {
        tau1 = e.tau;
        break;
      }
    }
    const double guess = tau1 > 0.0 ? 4.0 * options.rate_hz * tau1 + 10.0 : 0.1 * options.rate_hz;
    // bounded by the scan limit: past it the result is flagged as a lower bound
    limit = static_cast<int>(std::min<double>(
        limits::kMaxDelayScan, std::max<double>(delay_samples + 1, std::ceil(guess))));
  }
  for (int d = 1; d <= limit; ++d) {
    const double rho = d == delay_samples ? r.spectral_radius
                                          : detail::sampled_radius(loop, zoh, p.persistent_original,
                                                                   d, nullptr, c);
    r.radius_by_delay.push_back(rho);
    if (rho >= 1.0) break;
    r.max_stable_delay_samples = d;
  }
  r.max_stable_is_lower_bound = r.max_stable_delay_samples == limit;
  return r;
}

}  // namespace flexarm
