// Input shaper design (flexarm/shaping/input_shaper.hpp) against closed forms written out here:
// the Singer-Seering ZV/ZVD/ZVDD amplitudes and times, the undamped sensitivity curves, the
// undamped EI, two-hump EI and UM-ZV closed forms, the defining properties of the damped EI
// kinds, convolution, the digital split and every bad input.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <complex>
#include <string>

#include "flexarm/core/error.hpp"
#include "flexarm/shaping/input_shaper.hpp"

namespace {

using flexarm::ShaperKind;
constexpr double kPi = 3.14159265358979323846;

// Singer-Seering: K = exp(-zeta pi / sqrt(1 - zeta^2)), impulses at multiples of T_d / 2.
void expect_singer_seering(ShaperKind kind, const std::vector<double>& binomial, double f,
                           double zeta) {
  const flexarm::Shaper s = flexarm::design_shaper(kind, f, zeta);
  const double K = std::exp(-zeta * kPi / std::sqrt(1 - zeta * zeta));
  const double half_period = 0.5 / (f * std::sqrt(1 - zeta * zeta));
  const auto n = static_cast<Eigen::Index>(binomial.size());
  ASSERT_EQ(s.amplitudes.size(), n);
  double norm = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) norm += binomial[std::size_t(i)] * std::pow(K, double(i));
  for (Eigen::Index i = 0; i < n; ++i) {
    EXPECT_NEAR(s.amplitudes(i), binomial[std::size_t(i)] * std::pow(K, double(i)) / norm, 1e-14);
    EXPECT_NEAR(s.times(i), double(i) * half_period, 1e-14);
  }
  EXPECT_NEAR(s.duration(), double(n - 1) * half_period, 1e-14);
  EXPECT_LT(flexarm::residual_vibration(s, f, zeta), 1e-13);
}

TEST(InputShaper, ZvFamilyIsSingerSeering) {
  for (const double zeta : {0.0, 0.01, 0.1, 0.5}) {
    expect_singer_seering(ShaperKind::Zv, {1, 1}, 13.3, zeta);
    expect_singer_seering(ShaperKind::Zvd, {1, 2, 1}, 13.3, zeta);
    expect_singer_seering(ShaperKind::Zvdd, {1, 3, 3, 1}, 2.0, zeta);
  }
}

TEST(InputShaper, UndampedSensitivityCurvesAreCosinePowers) {
  // ZV: V = |cos(pi w / (2 w_0))|; ZVD = ZV * ZV: cos^2; ZVDD: |cos|^3.
  const double f0 = 13.3;
  const flexarm::Shaper zv = flexarm::design_shaper(ShaperKind::Zv, f0, 0.0);
  const flexarm::Shaper zvd = flexarm::design_shaper(ShaperKind::Zvd, f0, 0.0);
  const flexarm::Shaper zvdd = flexarm::design_shaper(ShaperKind::Zvdd, f0, 0.0);
  for (double ratio = 0.0; ratio <= 3.0; ratio += 0.0137) {
    const double c = std::abs(std::cos(kPi * ratio / 2));
    EXPECT_NEAR(flexarm::residual_vibration(zv, ratio * f0, 0.0), c, 1e-13);
    EXPECT_NEAR(flexarm::residual_vibration(zvd, ratio * f0, 0.0), c * c, 1e-13);
    EXPECT_NEAR(flexarm::residual_vibration(zvdd, ratio * f0, 0.0), c * c * c, 1e-13);
  }
}

TEST(InputShaper, ResidualVibrationOfADampedImpulsePairIsTheFormula) {
  // (S4) by hand for A = [0.3, 0.7], t = [0, 0.04] s at f = 10 Hz, zeta = 0.2.
  Eigen::Vector2d A(0.3, 0.7), t(0.0, 0.04);
  const double w = 2 * kPi * 10, zeta = 0.2, wd = w * std::sqrt(1 - zeta * zeta);
  const double C = 0.3 + 0.7 * std::exp(zeta * w * 0.04) * std::cos(wd * 0.04);
  const double S = 0.7 * std::exp(zeta * w * 0.04) * std::sin(wd * 0.04);
  EXPECT_NEAR(flexarm::residual_vibration(A, t, 10.0, zeta),
              std::exp(-zeta * w * 0.04) * std::hypot(C, S), 1e-15);
}

TEST(InputShaper, UndampedEiTwoHumpAndUmZvAreTheClosedForms) {
  const double f = 5.0, T = 1 / f, V = 0.05;
  const flexarm::Shaper ei = flexarm::design_shaper(ShaperKind::Ei, f, 0.0, V);
  const Eigen::Vector3d ei_A((1 + V) / 4, (1 - V) / 2, (1 + V) / 4), ei_t(0, T / 2, T);
  EXPECT_LT((ei.amplitudes - ei_A).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((ei.times - ei_t).cwiseAbs().maxCoeff(), 1e-12);

  // Singhose, Seering, Singer (1997): X = (V^2 (sqrt(1 - V^2) + 1))^(1/3).
  const double X = std::cbrt(V * V * (std::sqrt(1 - V * V) + 1));
  const double a1 = (3 * X * X + 2 * X + 3 * V * V) / (16 * X);
  const flexarm::Shaper two = flexarm::design_shaper(ShaperKind::TwoHumpEi, f, 0.0, V);
  const Eigen::Vector4d two_A(a1, 0.5 - a1, 0.5 - a1, a1), two_t(0, T / 2, T, 1.5 * T);
  EXPECT_LT((two.amplitudes - two_A).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LT((two.times - two_t).cwiseAbs().maxCoeff(), 1e-10);

  const flexarm::Shaper um = flexarm::design_shaper(ShaperKind::UmZv, f, 0.0);
  const Eigen::Vector3d um_A(1, -1, 1), um_t(0, T / 6, T / 3);
  EXPECT_EQ(um.amplitudes, um_A);
  EXPECT_LT((um.times - um_t).cwiseAbs().maxCoeff(), 1e-12);
}

// Numerical dV/df by central differences.
double slope(const flexarm::Shaper& s, double f, double zeta) {
  const double h = 1e-5 * f;
  return (flexarm::residual_vibration(s, f + h, zeta) -
          flexarm::residual_vibration(s, f - h, zeta)) /
         (2 * h);
}

TEST(InputShaper, DampedEiHasVtolAtTheDesignFrequencyAndAFlatTop) {
  const double f = 13.3;
  for (const double zeta : {0.01, 0.05, 0.15}) {
    for (const double V : {0.02, 0.05, 0.1}) {
      const flexarm::Shaper s = flexarm::design_shaper(ShaperKind::Ei, f, zeta, V);
      EXPECT_NEAR(s.amplitudes.sum(), 1.0, 1e-13);
      EXPECT_NEAR(flexarm::residual_vibration(s, f, zeta), V, 1e-12);
      EXPECT_NEAR(slope(s, f, zeta) * f, 0.0, 1e-7);
      // V = 0 somewhere below and above: its minimum on a fine grid either side is ~0.
      double low = 1.0, high = 1.0;
      for (double r = 0.7; r < 1.0; r += 1e-5)
        low = std::min(low, flexarm::residual_vibration(s, r * f, zeta));
      for (double r = 1.0; r < 1.4; r += 1e-5)
        high = std::min(high, flexarm::residual_vibration(s, r * f, zeta));
      EXPECT_LT(low, 2e-4);
      EXPECT_LT(high, 2e-4);
    }
  }
}

TEST(InputShaper, DampedTwoHumpEiIsZeroAtTheDesignAndPeaksAtVtol) {
  const double f = 2.0, V = 0.05;
  for (const double zeta : {0.01, 0.05, 0.1}) {
    const flexarm::Shaper s = flexarm::design_shaper(ShaperKind::TwoHumpEi, f, zeta, V);
    EXPECT_NEAR(s.amplitudes.sum(), 1.0, 1e-13);
    EXPECT_LT(flexarm::residual_vibration(s, f, zeta), 1e-12);
    // the hump maxima either side of the design frequency, inside the outer zeros (near 0.66
    // and 1.35 f; beyond them V rises towards 1)
    double below = 0.0, above = 0.0;
    for (double r = 0.7; r < 1.0; r += 1e-5)
      below = std::max(below, flexarm::residual_vibration(s, r * f, zeta));
    for (double r = 1.0; r < 1.3; r += 1e-5)
      above = std::max(above, flexarm::residual_vibration(s, r * f, zeta));
    EXPECT_NEAR(below, V, 1e-8);
    EXPECT_NEAR(above, V, 1e-8);
  }
}

TEST(InputShaper, DampedUmZvHasUnitAmplitudesAndNoVibration) {
  for (const double zeta : {0.02, 0.1, 0.2}) {
    const flexarm::Shaper s = flexarm::design_shaper(ShaperKind::UmZv, 13.3, zeta);
    EXPECT_EQ(s.amplitudes, Eigen::Vector3d(1, -1, 1));
    EXPECT_LT(flexarm::residual_vibration(s, 13.3, zeta), 1e-12);
    // shorter than the ZV shaper (half the damped period)
    EXPECT_LT(s.duration(), flexarm::design_shaper(ShaperKind::Zv, 13.3, zeta).duration());
  }
}

TEST(InputShaper, MultiModeShaperIsTheConvolution) {
  // The phasor of a convolution is the product of the phasors, so V multiplies.
  const Eigen::Vector2d f(13.3, 41.0), zeta(0.01, 0.03);
  const flexarm::Shaper both = flexarm::design_shaper(ShaperKind::Zvd, f, zeta);
  const flexarm::Shaper one = flexarm::design_shaper(ShaperKind::Zvd, f(0), zeta(0));
  const flexarm::Shaper two = flexarm::design_shaper(ShaperKind::Zvd, f(1), zeta(1));
  EXPECT_EQ(both.amplitudes.size(), 9);
  EXPECT_NEAR(both.duration(), one.duration() + two.duration(), 1e-15);
  for (double g = 1.0; g < 60.0; g += 0.7) {
    for (const double z : {0.0, 0.02}) {
      EXPECT_NEAR(flexarm::residual_vibration(both, g, z),
                  flexarm::residual_vibration(one, g, z) * flexarm::residual_vibration(two, g, z),
                  1e-13);
    }
  }
  // The same frequency twice merges coincident impulses: ZV * ZV = ZVD (undamped).
  const flexarm::Shaper zv2 =
      flexarm::design_shaper(ShaperKind::Zv, Eigen::Vector2d(5, 5), Eigen::Vector2d(0, 0));
  EXPECT_EQ(zv2.amplitudes.size(), 3);
  EXPECT_LT((zv2.amplitudes - Eigen::Vector3d(0.25, 0.5, 0.25)).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(InputShaper, InsensitivityBandOfTheUndampedZvIsTheArccos) {
  // cos(pi r / 2) <= V  <=>  r in [2 acos(V) / pi, 2 - 2 acos(V) / pi]
  const double f = 13.3, V = 0.05;
  const flexarm::Shaper zv = flexarm::design_shaper(ShaperKind::Zv, f, 0.0);
  const flexarm::InsensitivityBand band = flexarm::insensitivity_band(zv, f, 0.0, V);
  EXPECT_NEAR(band.low_hz, f * 2 * std::acos(V) / kPi, 1e-8 * f);
  EXPECT_NEAR(band.high_hz, f * (2 - 2 * std::acos(V) / kPi), 1e-8 * f);
  // ZVD: cos^2 <= V
  const flexarm::Shaper zvd = flexarm::design_shaper(ShaperKind::Zvd, f, 0.0);
  EXPECT_NEAR(flexarm::insensitivity_band(zvd, f, 0.0, V).low_hz,
              f * 2 * std::acos(std::sqrt(V)) / kPi, 1e-8 * f);
  // The EI band (its hump touches Vtol at the design frequency) is wider than the ZVD band.
  const flexarm::Shaper ei = flexarm::design_shaper(ShaperKind::Ei, f, 0.02, V);
  EXPECT_GT(flexarm::insensitivity_band(ei, f, 0.02, V).width_hz(),
            flexarm::insensitivity_band(zvd, f, 0.02, V).width_hz() * 1.3);
}

TEST(InputShaper, DigitalSplitKeepsZeroVibrationAtTheDesignFrequency) {
  const double f = 13.3, zeta = 0.02, T = 1e-3;
  for (const ShaperKind kind : {ShaperKind::Zv, ShaperKind::Zvd, ShaperKind::Zvdd, ShaperKind::UmZv,
                                ShaperKind::TwoHumpEi}) {
    const flexarm::Shaper s = flexarm::design_shaper(kind, f, zeta);
    const flexarm::DigitalShaper d = flexarm::digitize(s, T);
    EXPECT_NEAR(d.weights.sum(), 1.0, 1e-14);
    EXPECT_LT(flexarm::residual_vibration(d, f, zeta), 1e-13) << flexarm::shaper_kind_name(kind);
    EXPECT_EQ(d.weights.size(), static_cast<Eigen::Index>(std::ceil(s.duration() / T)) + 1);
    // Near the continuous curve: the split interpolates exp(i omega t) between samples, exactly
    // at the design frequency and to second order in omega T elsewhere (like linear
    // interpolation, whose error is (omega T)^2 / 8); allow sum |A_i| (omega T)^2 / 4 at 3 f.
    const double bound = s.amplitudes.cwiseAbs().sum() * std::pow(2 * kPi * 3 * f * T, 2) / 4;
    for (double r = 0.0; r < 3.0; r += 0.01) {
      EXPECT_NEAR(flexarm::residual_vibration(d, r * f, zeta),
                  flexarm::residual_vibration(s, r * f, zeta), bound);
    }
  }
  // Negative control: rounding each impulse to the nearest sample leaves vibration.
  const flexarm::Shaper zv = flexarm::design_shaper(ShaperKind::Zv, f, zeta);
  Eigen::VectorXd rounded = zv.times;
  for (Eigen::Index i = 0; i < rounded.size(); ++i) rounded(i) = std::round(zv.times(i) / T) * T;
  EXPECT_GT(flexarm::residual_vibration(zv.amplitudes, rounded, f, zeta), 1e-3);
}

TEST(InputShaper, DigitalMultiModeShaperKeepsBothZeros) {
  const Eigen::Vector2d f(13.3, 41.7), zeta(0.01, 0.02);
  const flexarm::DigitalShaper d =
      flexarm::digitize(flexarm::design_shaper(ShaperKind::Zvd, f, zeta), 1e-3);
  EXPECT_LT(flexarm::residual_vibration(d, f(0), zeta(0)), 1e-13);
  EXPECT_LT(flexarm::residual_vibration(d, f(1), zeta(1)), 1e-13);
}

TEST(InputShaper, BadInputIsRefused) {
  using flexarm::InvalidArgument;
  const double nan = std::nan("");
  EXPECT_THROW(flexarm::design_shaper(ShaperKind::Zv, 0.0, 0.01), InvalidArgument);
  EXPECT_THROW(flexarm::design_shaper(ShaperKind::Zv, -3.0, 0.01), InvalidArgument);
  EXPECT_THROW(flexarm::design_shaper(ShaperKind::Zv, nan, 0.01), InvalidArgument);
  EXPECT_THROW(flexarm::design_shaper(ShaperKind::Zv, 13.3, 1.0), InvalidArgument);
  EXPECT_THROW(flexarm::design_shaper(ShaperKind::Zv, 13.3, -0.01), InvalidArgument);
  EXPECT_THROW(flexarm::design_shaper(ShaperKind::Ei, 13.3, 0.01, 0.0), InvalidArgument);
  EXPECT_THROW(flexarm::design_shaper(ShaperKind::Ei, 13.3, 0.01, 1.0), InvalidArgument);
  EXPECT_THROW(
      flexarm::design_shaper(ShaperKind::Zv, Eigen::Vector2d(1, 2), Eigen::Vector3d(0, 0, 0)),
      InvalidArgument);
  EXPECT_THROW(flexarm::shaper_kind_from_name("zvdx"), InvalidArgument);
  EXPECT_EQ(flexarm::shaper_kind_from_name("two_hump_ei"), ShaperKind::TwoHumpEi);
  const flexarm::Shaper zv = flexarm::design_shaper(ShaperKind::Zv, 13.3, 0.01);
  EXPECT_THROW(flexarm::digitize(zv, 0.0), InvalidArgument);
  EXPECT_THROW(flexarm::digitize(zv, 1.0 / 20.0), InvalidArgument);  // 13.3 Hz above Nyquist
  EXPECT_THROW(flexarm::residual_vibration(zv, -1.0, 0.0), InvalidArgument);
  EXPECT_THROW(flexarm::insensitivity_band(zv, 13.3, 0.01, 1.5), InvalidArgument);
  // the EI equations have no solution branch from the undamped one at high damping
  EXPECT_THROW(flexarm::design_shaper(ShaperKind::Ei, 13.3, 0.9), flexarm::NumericalError);
  EXPECT_THROW(flexarm::design_shaper(ShaperKind::TwoHumpEi, 13.3, 0.6), flexarm::NumericalError);
  // sizes (docs/limits.md), refused before anything is allocated: a digital shaper of a mode
  // at 1e-300 Hz (or at 1e300 Hz sampling) would span 1e299 samples, one at 1e-4 Hz 5e6
  const flexarm::Shaper slow = flexarm::design_shaper(ShaperKind::Zv, 1e-300, 0.0);
  EXPECT_THROW(flexarm::digitize(slow, 1e-3), InvalidArgument);
  EXPECT_THROW(flexarm::digitize(zv, 1e-300), InvalidArgument);
  EXPECT_THROW(flexarm::digitize(flexarm::design_shaper(ShaperKind::Zv, 1e-4, 0.0), 1e-3),
               InvalidArgument);
  const flexarm::DigitalShaper long_zv =
      flexarm::digitize(flexarm::design_shaper(ShaperKind::Zv, 1e-3, 0.0), 1e-3);
  EXPECT_NEAR(static_cast<double>(long_zv.weights.size()), 500001.0, 1.0);  // 500 s: allowed
  // a ZVDD shaper of 7 modes would convolve to 4^7 impulses; 6 modes are allowed
  const Eigen::VectorXd seven = Eigen::VectorXd::LinSpaced(7, 10.0, 70.0);
  try {
    flexarm::design_shaper(ShaperKind::Zvdd, seven, Eigen::VectorXd::Zero(7));
    ADD_FAILURE() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("7 modes convolves to 16384 impulses"),
              std::string::npos)
        << e.what();
  }
  EXPECT_NO_THROW(
      flexarm::design_shaper(ShaperKind::Zvdd, seven.head(6), Eigen::VectorXd::Zero(6)));
  // an EI shaper for Vtol = 0.1 has V = 0.1 at its design: no band at 0.05
  const flexarm::Shaper ei = flexarm::design_shaper(ShaperKind::Ei, 13.3, 0.01, 0.1);
  try {
    flexarm::insensitivity_band(ei, 13.3, 0.01, 0.05);
    ADD_FAILURE() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("band is empty"), std::string::npos) << e.what();
  }
}

}  // namespace
