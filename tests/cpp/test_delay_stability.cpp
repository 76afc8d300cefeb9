#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "flexarm/analysis/delay_stability.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/model/amm_model.hpp"

namespace {

using cd = std::complex<double>;
constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();

flexarm::DelayLoop from(std::initializer_list<double> p, std::initializer_list<double> q) {
  Eigen::VectorXd P(static_cast<Eigen::Index>(p.size())), Q(static_cast<Eigen::Index>(q.size()));
  Eigen::Index i = 0;
  for (double v : p) P(i++) = v;
  i = 0;
  for (double v : q) Q(i++) = v;
  return flexarm::delay_loop_from_coefficients(P, Q);
}

cd horner(const Eigen::VectorXd& c, cd s) {
  cd v = 0.0;
  for (Eigen::Index i = 0; i < c.size(); ++i) v = v * s + c(i);
  return v;
}
double horner_abs(const Eigen::VectorXd& c, double r) {
  double v = 0.0;
  for (Eigen::Index i = 0; i < c.size(); ++i) v = v * r + std::abs(c(i));
  return v;
}

flexarm::AmmModel paper_model(int modes = 2) {
  flexarm::AmmOptions opt;
  opt.n_modes = modes;
  return flexarm::AmmModel(flexarm::BeamParameters{}, opt);
}

TEST(DelayStability, FirstOrderEquationHasTheClosedFormCriticalDelay) {
  // x' = -a x - b x(t - tau): w = sqrt(b^2 - a^2), tau* = arccos(-a / b) / w.
  for (const double a : {1.0, -0.5, 0.0}) {
    const double b = 2.0;
    const auto r = flexarm::analyze_crossings(from({1.0, a}, {b}));
    ASSERT_EQ(r.crossings.size(), 1u) << a;
    const double w = std::sqrt(b * b - a * a);
    const double tau = std::acos(-a / b) / w;
    EXPECT_NEAR(r.crossings[0].omega, w, 1e-13 * w);
    EXPECT_NEAR(r.crossings[0].delays[0], tau, 1e-13 * tau);
    EXPECT_NEAR(r.crossings[0].delays[1], tau + 2 * kPi / w, 1e-12 * tau);
    EXPECT_EQ(r.crossings[0].direction, 1);
    EXPECT_EQ(r.zero_root.persistent, 0);
    EXPECT_EQ(r.unstable_at_zero_delay, 0);
    ASSERT_EQ(r.stable_intervals.size(), 1u);
    EXPECT_EQ(r.stable_intervals[0].lower, 0.0);
    EXPECT_NEAR(r.stable_intervals[0].upper, tau, 1e-13 * tau);
    // ds/dtau = s b e / (1 - tau b e) with b e = b e^{-s tau} = -(s + a) at the crossing.
    const cd s(0.0, w), be = -(s + a);
    const cd speed = s * be / (1.0 - tau * be);
    EXPECT_NEAR(r.crossings[0].root_speeds[0], speed.real(), 1e-12 * std::abs(speed));
  }
}

TEST(DelayStability, FirstOrderWithoutCrossingIsStableForEveryDelay) {
  // a > |b|: |P(jw)| > |Q| for all w, stable independently of the delay.
  const auto r = flexarm::analyze_crossings(from({1.0, 3.0}, {2.0}));
  EXPECT_TRUE(r.crossings.empty());
  ASSERT_EQ(r.stable_intervals.size(), 1u);
  EXPECT_EQ(r.stable_intervals[0].upper, kInf);
}

TEST(DelayStability, DampedOscillatorMatchesTheQuadraticInOmegaSquared) {
  // x'' + 2 z w0 x' + w0^2 x + g x(t - tau) = 0: |P(jw)|^2 = g^2 is
  // v^2 + (4 z^2 - 2) w0^2 v + w0^4 - g^2 = 0 with v = w^2; e^{-j beta} = -P(jw) / g.
  const double z = 0.05, w0 = 1.0, g = 0.5;
  const auto r = flexarm::analyze_crossings(from({1.0, 2 * z * w0, w0 * w0}, {g}), {60.0});
  const double bq = (4 * z * z - 2) * w0 * w0, cq = std::pow(w0, 4) - g * g;
  const double disc = std::sqrt(bq * bq - 4 * cq);
  const double w_hi = std::sqrt((-bq + disc) / 2), w_lo = std::sqrt((-bq - disc) / 2);
  ASSERT_EQ(r.crossings.size(), 2u);
  EXPECT_NEAR(r.crossings[0].omega, w_hi, 1e-13);
  EXPECT_NEAR(r.crossings[1].omega, w_lo, 1e-13);
  EXPECT_EQ(r.crossings[0].direction, 1);   // |G| = g / |P| falls through 1 above w0
  EXPECT_EQ(r.crossings[1].direction, -1);  // and rises through 1 below w0
  for (int i = 0; i < 2; ++i) {
    const double w = r.crossings[static_cast<std::size_t>(i)].omega;
    const cd P(w0 * w0 - w * w, 2 * z * w0 * w);
    double beta = std::arg(-P / g) * -1.0;  // e^{-j beta} = -P / g
    if (beta < 0) beta += 2 * kPi;
    const auto& delays = r.crossings[static_cast<std::size_t>(i)].delays;
    for (std::size_t k = 0; k < delays.size(); ++k) {
      EXPECT_NEAR(delays[k], (beta + 2 * kPi * static_cast<double>(k)) / w,
                  1e-12 * static_cast<double>(k + 1));
    }
  }
  // Walk the closed-form events by hand: the first two switches are at the destabilising
  // tau_0(w_hi) and ...; check the intervals against a root count at their midpoints.
  ASSERT_FALSE(r.stable_intervals.empty());
  EXPECT_EQ(r.stable_intervals[0].lower, 0.0);
  EXPECT_NEAR(r.stable_intervals[0].upper, r.crossings[0].delays[0], 1e-14);
  for (const auto& iv : r.stable_intervals) {
    const double mid = std::isfinite(iv.upper) ? 0.5 * (iv.lower + iv.upper) : iv.lower + 1.0;
    EXPECT_LT(
        flexarm::rightmost_roots(from({1.0, 2 * z * w0, w0 * w0}, {g}), mid).spectral_abscissa, 0.0)
        << mid;
  }
}

TEST(DelayStability, TangentialContactFromBelowChangesNoCount) {
  // x'' + x' + x + c x(t - tau) = 0 with c = sqrt(3)/2: |P(jw)|^2 - c^2 = (w^2 - 1/2)^2, a
  // double root at w0 = 1/sqrt(2). |G| = c/|P| <= 1 touches 1 there: at tau_k = (beta + 2 pi
  // k) / w0 a root pair touches the axis at j w0 and goes back; stable for every other delay.
  const double c = std::sqrt(3.0) / 2, w0 = 1.0 / std::sqrt(2.0);
  const auto loop = from({1.0, 1.0, 1.0}, {c});
  const auto r = flexarm::analyze_crossings(loop, {30.0});
  ASSERT_EQ(r.crossings.size(), 1u);
  EXPECT_NEAR(r.crossings[0].omega, w0, 1e-6 * w0);
  EXPECT_EQ(r.crossings[0].direction, 0);
  ASSERT_EQ(r.stable_intervals.size(), 1u);
  EXPECT_EQ(r.stable_intervals[0].lower, 0.0);
  EXPECT_EQ(r.stable_intervals[0].upper, kInf);
  // e^{-j beta} = -P(j w0) / c
  const cd P(1.0 - w0 * w0, w0);
  double beta = -std::arg(-P / c);
  if (beta < 0) beta += 2 * kPi;
  const double tau0 = beta / w0;
  EXPECT_NEAR(r.crossings[0].delays[0], tau0, 1e-5 * tau0);
  // the roots: on the axis at j w0 at tau0 (to the accuracy of the touching frequency), left
  // of it on either side
  const double at = flexarm::rightmost_roots(loop, tau0).spectral_abscissa;
  EXPECT_NEAR(at, 0.0, 1e-5);
  EXPECT_LT(flexarm::rightmost_roots(loop, 0.8 * tau0).spectral_abscissa, -1e-3);
  EXPECT_LT(flexarm::rightmost_roots(loop, 1.2 * tau0).spectral_abscissa, -1e-3);
}

TEST(DelayStability, TangentialContactBesideACrossingKeepsTheCrossingResult) {
  // P = s^3 + 1.5 s^2 + 2.25 s + 1.1875, Q = q0 with q0^2 = 1.1875^2 + 1/4:
  // |P(jw)|^2 - q0^2 = (u - 1)^2 (u - 1/4), u = w^2: a crossing at w = 1/2 (|G| falls through
  // 1: destabilising) and a touch at w = 1. Stable up to the first critical delay of w = 1/2.
  const double q0 = std::sqrt(1.1875 * 1.1875 + 0.25);
  const auto loop = from({1.0, 1.5, 2.25, 1.1875}, {q0});
  const auto r = flexarm::analyze_crossings(loop, {40.0});
  ASSERT_EQ(r.crossings.size(), 2u);
  EXPECT_NEAR(r.crossings[0].omega, 1.0, 1e-6);
  EXPECT_EQ(r.crossings[0].direction, 0);
  EXPECT_NEAR(r.crossings[1].omega, 0.5, 1e-13);
  EXPECT_EQ(r.crossings[1].direction, 1);
  const double w = 0.5;
  const cd P(1.1875 - 1.5 * w * w, 2.25 * w - w * w * w);
  double beta = -std::arg(-P / q0);
  if (beta < 0) beta += 2 * kPi;
  ASSERT_EQ(r.stable_intervals.size(), 1u);
  EXPECT_EQ(r.stable_intervals[0].lower, 0.0);
  EXPECT_NEAR(r.stable_intervals[0].upper, beta / w, 1e-12 * beta / w);
  EXPECT_LT(flexarm::rightmost_roots(loop, 0.9 * beta / w).spectral_abscissa, 0.0);
  EXPECT_GT(flexarm::rightmost_roots(loop, 1.1 * beta / w).spectral_abscissa, 0.0);
}

TEST(DelayStability, UndampedOscillatorStartsUnstableAndHasAStabilityWindow) {
  // x'' + w0^2 x + g x(t - tau) = 0, 0 < g < w0^2: at tau = 0 the roots are on the axis at
  // w+ = sqrt(w0^2 + g) and move right for tau > 0; the pair at w- = sqrt(w0^2 - g) returns at
  // pi / w-, and the next destabilising crossing is at 2 pi / w+ (Cooke & Grossman 1982).
  const double w0 = 1.0, g = 0.5;
  const auto loop = from({1.0, 0.0, w0 * w0}, {g});
  const auto r = flexarm::analyze_crossings(loop);
  const double wp = std::sqrt(w0 * w0 + g), wm = std::sqrt(w0 * w0 - g);
  ASSERT_EQ(r.crossings.size(), 2u);
  EXPECT_NEAR(r.crossings[0].omega, wp, 1e-13);
  EXPECT_EQ(r.crossings[0].beta, 0.0);
  EXPECT_NEAR(r.crossings[1].delays[0], kPi / wm, 1e-12);
  EXPECT_EQ(r.unstable_at_zero_delay, 0);
  EXPECT_EQ(r.unstable_just_after_zero, 2);
  ASSERT_EQ(r.stable_intervals.size(), 1u);
  EXPECT_NEAR(r.stable_intervals[0].lower, kPi / wm, 1e-12);
  EXPECT_NEAR(r.stable_intervals[0].upper, 2 * kPi / wp, 1e-12);
  EXPECT_GT(flexarm::rightmost_roots(loop, 0.5 * kPi / wm).spectral_abscissa, 0.0);
  EXPECT_LT(flexarm::rightmost_roots(loop, 0.5 * (kPi / wm + 2 * kPi / wp)).spectral_abscissa, 0.0);
}

TEST(DelayStability, DelayedDifferenceOnAnIntegratorKeepsARootAtZero) {
  // x' = a (x(t) - x(t - tau)): s = 0 for every tau; Delta'(0) = 1 - a tau, so a real root
  // passes through 0 into the right half-plane at tau* = 1 / a; no crossing at w > 0
  // (|jw - a|^2 - a^2 = w^2 > 0).
  const double a = 2.0;
  const auto loop = from({1.0, -a}, {a});
  const auto r = flexarm::analyze_crossings(loop);
  EXPECT_TRUE(r.crossings.empty());
  EXPECT_EQ(r.zero_root.persistent, 1);
  EXPECT_EQ(r.zero_root.multiplicity_at_zero_delay, 1);
  EXPECT_NEAR(r.zero_root.crossing_delay, 1.0 / a, 1e-12);
  EXPECT_EQ(r.zero_root.crossing_direction, 1);
  ASSERT_EQ(r.stable_intervals.size(), 1u);
  EXPECT_NEAR(r.stable_intervals[0].upper, 1.0 / a, 1e-12);
  const auto before = flexarm::rightmost_roots(loop, 0.5 / a);
  const auto after = flexarm::rightmost_roots(loop, 1.5 / a);
  EXPECT_EQ(before.persistent_zero_roots, 1);
  EXPECT_LT(before.spectral_abscissa, 0.0);
  EXPECT_GT(after.spectral_abscissa, 0.0);
  // the positive real root at tau = 1.5 / a solves s = a (1 - e^{-s tau})
  const cd s = after.roots[0].s;
  EXPECT_NEAR(s.imag(), 0.0, 1e-12);
  EXPECT_NEAR(s.real(), a * (1.0 - std::exp(-s.real() * 1.5 / a)), 1e-10);
}

TEST(DelayStability, DfsOnARigidInertiaHasTheClosedFormWindow) {
  // theta'' = u, u = -k (theta - theta(t - tau)): P = s^2 + k, Q = -k. s = 0 stays; the second
  // root leaves 0 with ds/dtau = Q(0) / R'(0) = -k; |P(jw)| = k at w = sqrt(2 k) with
  // e^{-j beta} = -P / Q = -1, beta = pi: tau_0 = pi / sqrt(2 k), destabilising.
  const double k = 3.0;
  Eigen::MatrixXd A(2, 2);
  A << 0, 1, 0, 0;
  const auto loop =
      flexarm::delay_loop(A, Eigen::Vector2d(0, 1), Eigen::Vector2d(1, 0), {k, 0.0, -k});
  const auto r = flexarm::analyze_crossings(loop);
  EXPECT_EQ(r.zero_root.persistent, 1);
  EXPECT_EQ(r.zero_root.multiplicity_at_zero_delay, 2);
  EXPECT_NEAR(r.zero_root.departure_speed, -k, 1e-12);
  ASSERT_EQ(r.crossings.size(), 1u);
  EXPECT_NEAR(r.crossings[0].omega, std::sqrt(2 * k), 1e-13);
  EXPECT_NEAR(r.crossings[0].beta, kPi, 1e-13);
  EXPECT_EQ(r.crossings[0].direction, 1);
  EXPECT_EQ(r.unstable_just_after_zero, 0);
  ASSERT_EQ(r.stable_intervals.size(), 1u);
  EXPECT_NEAR(r.stable_intervals[0].upper, kPi / std::sqrt(2 * k), 1e-13);
}

TEST(DelayStability, ModelCriticalDelaysMakeTheQuasiPolynomialVanish) {
  // |Delta(j w, tau_k)| by Horner on the coefficients (not the state-space path the crossings
  // came from), relative to the sum of the moduli of its terms.
  for (const int modes : {2, 5}) {
    const auto model = paper_model(modes);
    const auto loop = flexarm::dfs_delay_loop(model, 55.0);
    const auto r = flexarm::analyze_crossings(loop, {0.1});
    const auto qp = flexarm::characteristic_coefficients(loop);
    ASSERT_FALSE(r.crossings.empty());
    EXPECT_EQ(r.zero_root.persistent, 1);
    EXPECT_EQ(r.zero_root.multiplicity_at_zero_delay, 2);
    EXPECT_LT(r.zero_root.departure_speed, 0.0);
    int checked = 0;
    for (const auto& c : r.crossings) {
      for (double tau : c.delays) {
        const cd s(0.0, c.omega);
        const cd delta = horner(qp.P, s) + horner(qp.Q, s) * std::exp(-s * tau);
        const double terms = horner_abs(qp.P, c.omega) + horner_abs(qp.Q, c.omega);
        EXPECT_LT(std::abs(delta), 1e-10 * terms) << modes << " modes, w = " << c.omega;
        EXPECT_LT(flexarm::characteristic_value(loop, s, tau).relative_residual, 1e-12);
        ++checked;
      }
    }
    EXPECT_GT(checked, 10);
  }
}

TEST(DelayStability, SpectralRootsAgreeWithNewtonOnTheModel) {
  const auto loop = flexarm::dfs_delay_loop(paper_model(2), 55.0);
  for (const double tau : {0.001, 0.005, 0.0074, 0.02}) {
    const auto r = flexarm::rightmost_roots(loop, tau);
    EXPECT_EQ(r.persistent_zero_roots, 1);
    ASSERT_EQ(r.roots.size(), 6u);
    for (const auto& root : r.roots) {
      EXPECT_TRUE(root.converged) << tau << " " << root.s;
      EXPECT_LT(root.residual, 1e-10);
      EXPECT_LT(std::abs(root.s - root.spectral), 1e-8 * std::max(1.0, std::abs(root.s)))
          << "tau " << tau << " root " << root.s;
    }
    for (std::size_t i = 1; i < r.roots.size(); ++i) {
      EXPECT_GE(r.roots[i - 1].s.real(), r.roots[i].s.real());
    }
  }
}

TEST(DelayStability, SpectralAbscissaChangesSignAtTheFirstCriticalDelay) {
  const auto loop = flexarm::dfs_delay_loop(paper_model(2), 55.0);
  const auto r = flexarm::analyze_crossings(loop);
  ASSERT_FALSE(r.stable_intervals.empty());
  const double tau1 = r.stable_intervals[0].upper;
  ASSERT_TRUE(std::isfinite(tau1));
  // dense scan over (0.2 tau1, 2 tau1): negative before tau1, positive after
  const int N = 60;
  double first_positive = kInf;
  for (int i = 0; i <= N; ++i) {
    const double tau = tau1 * (0.2 + 1.8 * i / N);
    const double a = flexarm::rightmost_roots(loop, tau, {3}).spectral_abscissa;
    if (a >= 0.0 && !std::isfinite(first_positive)) first_positive = tau;
    if (tau < tau1) {
      EXPECT_LT(a, 0.0) << tau;
    }
  }
  EXPECT_GT(first_positive, tau1);
  EXPECT_LT(first_positive, tau1 * (1.0 + 1.8 / N) + 1e-15);
  // and right at tau1 the rightmost root is on the axis at the crossing frequency
  const auto at = flexarm::rightmost_roots(loop, tau1, {1});
  EXPECT_NEAR(at.roots[0].s.real(), 0.0, 1e-9 * r.crossings[0].omega);
}

TEST(DelayStability, PaperPointIsInsideTheFirstStableInterval) {
  const auto loop = flexarm::dfs_delay_loop(paper_model(2), 55.0);
  const auto r = flexarm::analyze_delay_stability(loop, 0.005);
  EXPECT_TRUE(r.stable);
  EXPECT_TRUE(r.stable_by_roots);
  EXPECT_EQ(r.crossings.unstable_just_after_zero, 0);
  // the slowest root is the real one that left s = 0: s = -k tau / J for small tau
  EXPECT_LT(r.roots.spectral_abscissa, 0.0);
}

TEST(DelayStability, BadInputIsRefused) {
  using flexarm::InvalidArgument;
  const auto loop = flexarm::dfs_delay_loop(paper_model(2), 55.0);
  EXPECT_THROW(flexarm::rightmost_roots(loop, -1e-3), InvalidArgument);
  EXPECT_THROW(flexarm::rightmost_roots(loop, NAN), InvalidArgument);
  EXPECT_THROW(flexarm::analyze_delay_stability(loop, -0.005), InvalidArgument);
  EXPECT_THROW(flexarm::rightmost_roots(loop, 0.005, {0}), InvalidArgument);
  EXPECT_THROW(flexarm::analyze_crossings(loop, {-1.0}), InvalidArgument);
  EXPECT_THROW(flexarm::newton_root(loop, {NAN, 0.0}, 0.005), InvalidArgument);
}

}  // namespace
