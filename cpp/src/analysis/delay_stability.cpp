#include "flexarm/analysis/delay_stability.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "flexarm/core/constants.hpp"
#include "detail/delay_internal.hpp"
#include "detail/linalg.hpp"
#include "detail/prepared_loop.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/core/limits.hpp"

namespace flexarm {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void validate(const RootOptions& o) {
  limits::check_count("count", o.count, 1, limits::kMaxRoots, "roots returned");
  limits::check_nodes(o.nodes);
  detail::require(std::isfinite(o.residual_tolerance) && o.residual_tolerance > 0.0 &&
                      o.residual_tolerance < 1.0,
                  "residual_tolerance", "in (0, 1)", o.residual_tolerance);
  detail::require(o.max_iterations >= 1, "max_iterations", "an integer >= 1", o.max_iterations);
}

void validate(const CrossingOptions& o) {
  detail::require_non_negative("tau_max", o.tau_max);
  detail::require(
      std::isfinite(o.axis_tolerance) && o.axis_tolerance > 0.0 && o.axis_tolerance < 1.0,
      "axis_tolerance", "in (0, 1)", o.axis_tolerance);
}

// Newton on phi(w) = log|G(j w)| (Eq. (D7)); phi'(w) = -Im(G'/G).
bool polish_crossing(const detail::PreparedLoop& p, double& w) {
  for (int it = 0; it < 60; ++it) {
    const detail::TransferValue t = detail::transfer(p, {0.0, w});
    if (!t.finite || t.g == 0.0) return false;
    const double phi = std::log(std::abs(t.g));
    const double dphi = -(t.dg / t.g).imag();
    if (dphi == 0.0 || !std::isfinite(dphi)) return std::abs(phi) < 1e-12;
    double step = phi / dphi;
    // keep w positive and the step modest
    if (std::abs(step) > 0.5 * w) step = std::copysign(0.5 * w, step);
    w -= step;
    if (std::abs(step) <= 1e-15 * w) break;
  }
  const detail::TransferValue t = detail::transfer(p, {0.0, w});
  return t.finite && std::abs(std::log(std::abs(t.g))) <= 1e-9;
}

}  // namespace

namespace detail {

std::vector<RawCrossing> crossing_frequencies(const PreparedLoop& p, double axis_tolerance) {
  const int n = p.n;
  Eigen::MatrixXd H(2 * n, 2 * n);
  H.topLeftCorner(n, n) = p.Ap;
  H.topRightCorner(n, n) = p.b * p.b.transpose();
  H.bottomLeftCorner(n, n) = -p.h * p.h.transpose();
  H.bottomRightCorner(n, n) = -p.Ap.transpose();
  Eigen::VectorXcd ev = linalg::balanced_eigenvalues(H, "the Hamiltonian of |G(jw)| = 1");
  std::vector<std::complex<double>> list(ev.data(), ev.data() + ev.size());
  if (p.persistent.cols() > 0) {
    // P(0) + Q(0) = 0 makes s = 0 a double root of P(s)P(-s) - Q(s)Q(-s): it is the
    // persistent root, not a crossing; drop the two eigenvalues nearest 0.
    std::sort(list.begin(), list.end(), [](auto a, auto c) { return std::abs(a) < std::abs(c); });
    list.erase(list.begin(), list.begin() + std::min<std::size_t>(2, list.size()));
  }
  std::vector<double> found;
  for (const auto& l : list) {
    if (l.imag() <= 1e-9 * p.scale) continue;
    if (std::abs(l.real()) > axis_tolerance * std::abs(l)) continue;
    double w = l.imag();
    if (!polish_crossing(p, w) || !(w > 1e-9 * p.scale)) continue;
    found.push_back(w);
  }
  std::sort(found.begin(), found.end(), std::greater<double>());
  // Points within kCluster of each other are one root of |P|^2 - |Q|^2 (a double root gives
  // two Hamiltonian eigenvalues, polished to nearly the same w). Whether |G| crosses 1 there
  // is read from the sign of log|G| on either side (Sec. 2.2): a double root touches.
  constexpr double kCluster = 1e-5;
  std::vector<RawCrossing> out;
  for (std::size_t i = 0; i < found.size();) {
    std::size_t j = i;
    double sum = 0.0;
    while (j < found.size() && found[i] - found[j] <= kCluster * found[i]) sum += found[j++];
    const double w = sum / static_cast<double>(j - i);
    i = j;
    RawCrossing c;
    c.omega = w;
    const TransferValue below = transfer(p, {0.0, w * (1.0 - kCluster)});
    const TransferValue above = transfer(p, {0.0, w * (1.0 + kCluster)});
    const double phi_below = std::log(std::abs(below.g)), phi_above = std::log(std::abs(above.g));
    const bool touches = (phi_below > 0.0) == (phi_above > 0.0);
    const TransferValue t = transfer(p, {0.0, w});
    // Eq. (14): e^{-j beta} = -1 / G(jw) with |G| = 1, so beta = arg(-G(jw)).
    double beta = std::arg(-t.g);
    if (beta < 0.0) beta += 2.0 * kPi;
    if (beta >= 2.0 * kPi - 1e-9 || beta < 1e-9) beta = 0.0;  // on the axis at tau = 0
    c.beta = beta;
    c.z = t.dg / t.g;
    // |G| falling through 1 as w grows is destabilising (Eq. (D8): sign Im(G'/G))
    c.direction = touches ? 0 : (phi_above < phi_below ? 1 : -1);
    out.push_back(c);
  }
  return out;
}

double root_speed(const RawCrossing& c, double tau) {
  // Eq. (D8): ds/dtau = s / (G'/G - tau) at s = j w.
  const std::complex<double> s(0.0, c.omega);
  return (s / (c.z - tau)).real();
}

int auto_nodes(double omega_max, double tau) {
  const double m = std::ceil(1.5 * omega_max * tau) + 20.0;
  return static_cast<int>(std::min(400.0, std::max(20.0, m)));
}

RootsResult rightmost(const PreparedLoop& p, double tau, int nodes, const RootOptions& o) {
  const int n = p.n;
  RootsResult r;
  r.tau = tau;
  r.persistent_zero_roots = static_cast<int>(p.persistent.cols());
  Eigen::MatrixXd L;
  Eigen::MatrixXd V;
  if (tau == 0.0) {
    r.nodes = 0;
    L = p.Ap - p.b * p.h.transpose();
    V = p.persistent;
  } else {
    const int M = nodes;
    r.nodes = M;
    const Eigen::MatrixXd D = chebyshev_differentiation(M, nullptr) * (2.0 / tau);
    // Eq. (D10): unknowns [phi(0) (n); psi_1..psi_M], psi_i = h^T phi(theta_i),
    // theta_i = tau/2 (x_i - 1): phi'(0) = A_P phi(0) - b psi_M, psi' = D psi.
    L = Eigen::MatrixXd::Zero(n + M, n + M);
    L.topLeftCorner(n, n) = p.Ap;
    L.block(0, n + M - 1, n, 1) = -p.b;
    L.block(n, 0, M, n) = D.block(1, 0, M, 1) * p.h.transpose();
    L.bottomRightCorner(M, M) = D.bottomRightCorner(M, M);
    V.resize(n + M, p.persistent.cols());
    for (Eigen::Index j = 0; j < p.persistent.cols(); ++j) {
      V.block(0, j, n, 1) = p.persistent.col(j);
      V.block(n, j, M, 1).setConstant(p.h.dot(p.persistent.col(j)));
    }
  }
  double deflation_residual = 0.0;
  const Eigen::MatrixXd Ld = deflate(L, V, &deflation_residual);
  const Eigen::VectorXcd ev = linalg::balanced_eigenvalues(
      Ld, "the collocated infinitesimal generator (try fewer collocation nodes or a smaller delay)");
  std::vector<std::complex<double>> cand;
  for (Eigen::Index i = 0; i < ev.size(); ++i) {
    if (ev(i).imag() >= -1e-8 * std::abs(ev(i))) cand.push_back(ev(i));
  }
  std::sort(cand.begin(), cand.end(), [](auto a, auto c) {
    return a.real() != c.real() ? a.real() > c.real() : a.imag() > c.imag();
  });
  const std::size_t take = std::min<std::size_t>(cand.size(), o.count + 2);
  std::vector<CharacteristicRoot> roots, failed;
  for (std::size_t i = 0; i < take; ++i) {
    CharacteristicRoot root = newton(p, cand[i], tau, o.residual_tolerance, o.max_iterations);
    if (std::abs(root.s.imag()) <= 1e-12 * std::abs(root.s)) root.s.imag(0.0);
    if (root.s.imag() < 0.0) root.s = std::conj(root.s);
    if (!root.converged) {
      failed.push_back(root);
      continue;
    }
    // Newton pulled to the (deflated) persistent root from elsewhere: not a root of its own.
    // A collocation eigenvalue at 0 itself is kept: s = 0 is then a multiple root (tau = 0).
    if (r.persistent_zero_roots > 0 && std::abs(root.s) <= 1e-9 * p.scale &&
        std::abs(cand[i]) > 1e-6 * p.scale) {
      continue;
    }
    bool duplicate = false;
    for (const auto& other : roots) {
      if (std::abs(other.s - root.s) <= 1e-8 * (std::abs(root.s) + 1e-6 * p.scale)) {
        duplicate = true;
        break;
      }
    }
    if (!duplicate) roots.push_back(root);
  }
  // A collocation eigenvalue whose refinement failed counts only if it lies right of every
  // refined root (then it may decide stability and is reported, flagged); further left it is
  // an unresolved eigenvalue of the discretisation and is dropped.
  const double right =
      roots.empty()
          ? -kInf
          : std::max_element(roots.begin(), roots.end(), [](const auto& a, const auto& c) {
              return a.s.real() < c.s.real();
            })->s.real();
  for (const auto& f : failed) {
    if (f.s.real() > right) roots.push_back(f);
  }
  std::sort(roots.begin(), roots.end(), [](const auto& a, const auto& c) {
    return a.s.real() != c.s.real() ? a.s.real() > c.s.real() : a.s.imag() > c.s.imag();
  });
  r.spectral_abscissa = roots.empty() ? -kInf : roots.front().s.real();
  if (roots.size() > static_cast<std::size_t>(o.count)) roots.resize(o.count);
  r.roots = std::move(roots);
  return r;
}

RootsResult rightmost_adaptive(const PreparedLoop& p, double tau, int nodes, const RootOptions& o) {
  // Eq. (D11) with w_max raised to the largest |s| returned, until the nodes suffice for it.
  RootsResult r = rightmost(p, tau, nodes, o);
  for (int pass = 0; pass < 3 && tau > 0.0; ++pass) {
    double w = 0.0;
    for (const auto& root : r.roots) w = std::max(w, std::abs(root.s));
    const int needed = auto_nodes(w, tau);
    if (needed <= r.nodes) break;
    r = rightmost(p, tau, needed, o);
  }
  return r;
}

CrossingAnalysis crossings(const PreparedLoop& p, const QuasiPolynomial& coeffs,
                           const CrossingOptions& options) {
  const int n = p.n;
  CrossingAnalysis out;
  const std::vector<RawCrossing> raw = crossing_frequencies(p, options.axis_tolerance);

  // Sec. 2.3: the root at s = 0.
  ZeroRoot& z = out.zero_root;
  const Eigen::VectorXcd& e0 = p.zero_delay_eigenvalues;
  const double zero_tol = 1e-6 * p.scale;
  int near_zero = 0;
  for (Eigen::Index i = 0; i < e0.size(); ++i) near_zero += std::abs(e0(i)) <= zero_tol ? 1 : 0;
  if (p.persistent.cols() > 1) {
    throw NumericalError("s = 0 is a root of geometric multiplicity " +
                         std::to_string(p.persistent.cols()) +
                         " of P + Q: a degenerate loop this analysis does not cover (remove the "
                         "uncontrollable or unobservable integrators first)");
  }
  // S = P + Q, highest power first (n + 1 entries)
  Eigen::VectorXd S = coeffs.P;
  S.tail(n) += coeffs.Q;
  const auto coef = [](const Eigen::VectorXd& c, int power) {
    const Eigen::Index i = c.size() - 1 - power;
    return i >= 0 ? c(i) : 0.0;
  };
  if (p.persistent.cols() == 1) {
    z.persistent = 1;
    z.multiplicity_at_zero_delay = std::max(1, near_zero);
    const double q0 = coef(coeffs.Q, 0);
    const double p0 = coef(coeffs.P, 0);
    // scaled magnitude of P(0): relative to the largest scaled coefficient
    double pscale = 0.0;
    for (int k = 0; k <= n; ++k)
      pscale = std::max(pscale, std::abs(coef(coeffs.P, k)) * std::pow(p.scale, k));
    if (std::abs(p0) <= 1e-12 * pscale) {
      throw NumericalError(
          "P(0) = Q(0) = 0: P and Q share the factor s (an integrator the "
          "delayed loop does not see); cancel it before the analysis");
    }
    if (z.multiplicity_at_zero_delay == 1) {
      // Delta'(0, tau) = S'(0) - tau Q(0) vanishes at tau* (Eq. (D9)).
      const double tau_star = coef(S, 1) / q0;
      if (tau_star > 0.0 && std::isfinite(tau_star)) {
        const double denom =
            coef(S, 2) - tau_star * coef(coeffs.Q, 1) + 0.5 * tau_star * tau_star * q0;
        const double speed = q0 / denom;
        z.crossing_delay = tau_star;
        z.crossing_direction = std::isfinite(speed) && speed != 0.0 ? (speed > 0 ? 1 : -1) : 0;
      }
    } else if (z.multiplicity_at_zero_delay == 2) {
      z.departure_speed = q0 / coef(S, 2);
    } else {
      throw NumericalError("s = 0 is a root of multiplicity " +
                           std::to_string(z.multiplicity_at_zero_delay) +
                           " of P + Q at tau = 0; this analysis covers multiplicity 1 and 2 only");
    }
  }

  // Sec. 2.4: the count at tau = 0 and tau = 0+.
  int on_axis_pairs = 0;
  for (Eigen::Index i = 0; i < e0.size(); ++i) {
    const std::complex<double> l = e0(i);
    if (z.persistent > 0 && std::abs(l) <= zero_tol) continue;
    if (std::abs(l.real()) <= 1e-8 * std::abs(l)) {
      if (l.imag() > 0.0) ++on_axis_pairs;
      continue;
    }
    if (l.real() > 0.0) ++out.unstable_at_zero_delay;
  }
  int start = out.unstable_at_zero_delay + (z.departure_speed > 0.0 ? 1 : 0);
  int at_zero = 0;
  for (const auto& c : raw) {
    if (c.beta == 0.0) {
      ++at_zero;
      if (c.direction > 0) start += 2;
    }
  }
  if (at_zero != on_axis_pairs) {
    throw NumericalError("P + Q has " + std::to_string(on_axis_pairs) +
                         " root pair(s) on the imaginary axis at tau = 0 but " +
                         std::to_string(at_zero) +
                         " crossing(s) with beta = 0 were found: the loop is too close to a "
                         "degenerate case for the crossing analysis");
  }
  out.unstable_just_after_zero = start;

  // Walk the critical delays in increasing order (Sec. 2.4).
  int destabilising = 0, stabilising = 0;
  double sum_plus = 0.0, sum_minus = 0.0;
  for (const auto& c : raw) {
    if (c.direction > 0) {
      ++destabilising;
      sum_plus += c.omega;
    } else if (c.direction < 0) {
      ++stabilising;
      sum_minus += c.omega;
    }
  }
  std::vector<int> next(raw.size());
  for (std::size_t j = 0; j < raw.size(); ++j) next[j] = raw[j].beta == 0.0 ? 1 : 0;
  const auto delay_of = [&](std::size_t j, int k) {
    return (raw[j].beta + 2.0 * kPi * k) / raw[j].omega;
  };
  bool zero_pending = std::isfinite(z.crossing_delay);
  int count = start;
  double lower = 0.0;
  bool in_stable = count == 0;
  double tau = 0.0;
  const int bound = 2 * (destabilising + stabilising) + 1;
  const bool grows = sum_plus >= sum_minus;
  for (int guard = 0;; ++guard) {
    // the next event
    double t_next = kInf;
    for (std::size_t j = 0; j < raw.size(); ++j) {
      if (raw[j].direction != 0) t_next = std::min(t_next, delay_of(j, next[j]));
    }
    if (zero_pending) t_next = std::min(t_next, z.crossing_delay);
    const bool decided = (count > bound && grows) || !std::isfinite(t_next);
    if (decided && t_next > options.tau_max) break;
    if (guard > 200000) {
      throw NumericalError(
          "the critical delays did not settle the stability question after "
          "200000 events; give a smaller tau_max");
    }
    tau = t_next;
    const std::size_t first_new = out.events.size();
    for (std::size_t j = 0; j < raw.size(); ++j) {
      if (raw[j].direction == 0) continue;
      const double t = delay_of(j, next[j]);
      if (t <= tau * (1.0 + 1e-14)) {
        count += 2 * raw[j].direction;
        ++next[j];
        out.events.push_back({t, raw[j].omega, raw[j].direction, 0});
      }
    }
    if (zero_pending && z.crossing_delay <= tau * (1.0 + 1e-14)) {
      count += z.crossing_direction;
      zero_pending = false;
      out.events.push_back({z.crossing_delay, 0.0, z.crossing_direction, 0});
    }
    if (count < 0) {
      throw NumericalError(
          "the count of unstable roots became negative at tau = " + detail::format_number(tau) +
          " s: a crossing was missed (try a larger axis_tolerance)");
    }
    for (std::size_t e = first_new; e < out.events.size(); ++e)
      out.events[e].unstable_after = count;
    if (in_stable && count > 0) {
      out.stable_intervals.push_back({lower, tau});
      in_stable = false;
    } else if (!in_stable && count == 0) {
      lower = tau;
      in_stable = true;
    }
  }
  if (in_stable) out.stable_intervals.push_back({lower, kInf});
  out.horizon = std::max(tau, options.tau_max);
  std::sort(out.events.begin(), out.events.end(),
            [](const DelayEvent& a, const DelayEvent& c) { return a.tau < c.tau; });

  for (std::size_t j = 0; j < raw.size(); ++j) {
    Crossing c;
    c.omega = raw[j].omega;
    c.beta = raw[j].beta;
    c.direction = raw[j].direction;
    for (int k = 0;; ++k) {
      const double t = delay_of(j, k);
      if (k > 0 && t > out.horizon) break;
      c.delays.push_back(t);
      c.root_speeds.push_back(root_speed(raw[j], t));
    }
    out.crossings.push_back(std::move(c));
  }
  return out;
}

}  // namespace detail

CrossingAnalysis analyze_crossings(const DelayLoop& loop, const CrossingOptions& options) {
  validate(options);
  const detail::PreparedLoop p = detail::prepare(loop);
  return detail::crossings(p, detail::coefficients(p), options);
}

RootsResult rightmost_roots(const DelayLoop& loop, double tau, const RootOptions& options) {
  detail::require_non_negative("tau", tau);
  validate(options);
  const detail::PreparedLoop p = detail::prepare(loop);
  int nodes = options.nodes;
  if (nodes == 0 && tau > 0.0) {
    double w = 0.0;
    for (const auto& c : detail::crossing_frequencies(p, 1e-6)) w = std::max(w, c.omega);
    nodes = detail::auto_nodes(w, tau);
  }
  if (tau > 0.0 && nodes < 2) {
    throw InvalidArgument("nodes must be >= 2 for tau > 0, got " + std::to_string(nodes));
  }
  return options.nodes == 0 ? detail::rightmost_adaptive(p, tau, nodes, options)
                            : detail::rightmost(p, tau, nodes, options);
}

CharacteristicRoot newton_root(const DelayLoop& loop, std::complex<double> s0, double tau,
                               const RootOptions& options) {
  detail::require_non_negative("tau", tau);
  validate(options);
  if (!std::isfinite(s0.real()) || !std::isfinite(s0.imag())) {
    throw InvalidArgument("the starting point s0 must be finite");
  }
  return detail::newton(detail::prepare(loop), s0, tau, options.residual_tolerance,
                        options.max_iterations);
}

DelayStabilityResult analyze_delay_stability(const DelayLoop& loop, double tau,
                                             const CrossingOptions& crossing_options,
                                             const RootOptions& root_options) {
  detail::require_non_negative("tau", tau);
  validate(crossing_options);
  validate(root_options);
  const detail::PreparedLoop p = detail::prepare(loop);
  DelayStabilityResult r;
  r.coefficients = detail::coefficients(p);
  CrossingOptions co = crossing_options;
  co.tau_max = std::max(co.tau_max, tau);
  r.crossings = detail::crossings(p, r.coefficients, co);
  int nodes = root_options.nodes;
  if (nodes == 0 && tau > 0.0) {
    double w = 0.0;
    for (const auto& c : r.crossings.crossings) w = std::max(w, c.omega);
    nodes = detail::auto_nodes(w, tau);
  }
  r.roots = root_options.nodes == 0 ? detail::rightmost_adaptive(p, tau, nodes, root_options)
                                    : detail::rightmost(p, tau, nodes, root_options);
  for (const auto& iv : r.crossings.stable_intervals) {
    if (tau > iv.lower && tau < iv.upper) r.stable = true;
  }
  // a root within rounding of the axis (1e-9 rho) is marginal, not stable
  r.stable_by_roots = r.roots.spectral_abscissa < -1e-9 * p.scale;
  return r;
}

}  // namespace flexarm
