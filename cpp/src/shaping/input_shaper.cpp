// Input shaper design (docs/shaping.md). Every shaper is designed for a mode of unit natural
// frequency (omega = 1 rad/s), where V depends on omega t and zeta only, and its times are then
// divided by the design omega. The ZV family has the Singer-Seering closed forms; EI, two-hump
// EI and UM-ZV solve their defining equations by Newton (Levenberg-Marquardt steps), continued
// in the damping ratio from the undamped closed form.

#include "flexarm/shaping/input_shaper.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "flexarm/core/constants.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/core/limits.hpp"

namespace flexarm {
namespace {

using Complex = std::complex<double>;
using detail::format_number;

void check_mode(double frequency_hz, double damping_ratio, const std::string& where) {
  if (!(std::isfinite(frequency_hz) && frequency_hz > 0.0)) {
    throw InvalidArgument(where + "frequency (Hz) must be finite and > 0, got " +
                          format_number(frequency_hz));
  }
  if (!(std::isfinite(damping_ratio) && damping_ratio >= 0.0 && damping_ratio < 1.0)) {
    throw InvalidArgument(where + "damping ratio must be in [0, 1), got " +
                          format_number(damping_ratio));
  }
}

void check_vtol(double vtol) {
  if (!(std::isfinite(vtol) && vtol > 0.0 && vtol < 1.0)) {
    throw InvalidArgument("vtol (tolerable residual vibration) must be in (0, 1), got " +
                          format_number(vtol));
  }
}

// P = sum A_i exp(-zeta w (t_n - t_i)) exp(i w_d t_i), |P| = V of (S4), and dP/dw.
struct Phasor {
  Complex value;
  Complex derivative;
};

Phasor phasor(const Eigen::Ref<const Eigen::VectorXd>& A,
              const Eigen::Ref<const Eigen::VectorXd>& t, double w, double zeta) {
  const double root = std::sqrt(1.0 - zeta * zeta);
  const double tn = t(t.size() - 1);
  Phasor p{};
  for (Eigen::Index i = 0; i < A.size(); ++i) {
    if (A(i) == 0.0) continue;  // a digital shaper is mostly zero weights
    const Complex term = A(i) * std::exp(Complex(-zeta * w * (tn - t(i)), w * root * t(i)));
    p.value += term;
    p.derivative += term * Complex(-zeta * (tn - t(i)), root * t(i));
  }
  return p;
}

double magnitude(const Phasor& p) { return std::abs(p.value); }
// dV/dw = Re(conj(P) P') / |P|, for P != 0 (used at the humps, where V = Vtol > 0).
double magnitude_derivative(const Phasor& p) {
  return std::real(std::conj(p.value) * p.derivative) / std::abs(p.value);
}

// Solves residual(x) = 0 (square or over-determined) by Levenberg-Marquardt with a central-
// difference Jacobian. Returns x with max |residual| <= 1e-12, or throws NumericalError.
Eigen::VectorXd solve(const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& residual,
                      Eigen::VectorXd x, const std::string& what) {
  Eigen::VectorXd r = residual(x);
  double cost = r.squaredNorm();
  double lambda = 1e-6;
  for (int iteration = 0; iteration < 200 && r.cwiseAbs().maxCoeff() > 1e-14; ++iteration) {
    Eigen::MatrixXd J(r.size(), x.size());
    for (Eigen::Index j = 0; j < x.size(); ++j) {
      const double h = 1e-7 * std::max(1.0, std::abs(x(j)));
      Eigen::VectorXd up = x, down = x;
      up(j) += h;
      down(j) -= h;
      J.col(j) = (residual(up) - residual(down)) / (2.0 * h);
    }
    const Eigen::MatrixXd normal = J.transpose() * J;
    const Eigen::VectorXd gradient = J.transpose() * r;
    bool improved = false;
    for (int attempt = 0; attempt < 30 && !improved; ++attempt) {
      Eigen::MatrixXd damped = normal;
      damped.diagonal() += lambda * (normal.diagonal().array() + 1e-12).matrix();
      const Eigen::VectorXd trial = x - damped.ldlt().solve(gradient);
      const Eigen::VectorXd r_trial = residual(trial);
      if (r_trial.allFinite() && r_trial.squaredNorm() < cost) {
        x = trial;
        r = r_trial;
        cost = r.squaredNorm();
        lambda = std::max(lambda / 10.0, 1e-12);
        improved = true;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;
  }
  if (!(r.allFinite() && r.cwiseAbs().maxCoeff() <= 1e-12)) {
    throw NumericalError(what + ": the design equations did not converge (largest residual " +
                         format_number(r.cwiseAbs().maxCoeff()) +
                         "); this happens at high damping ratios (or vtol near 1): use a "
                         "ZV-family shaper");
  }
  return x;
}

using DampedResidual = std::function<Eigen::VectorXd(const Eigen::VectorXd&, double zeta)>;

// Solves residual(x, zeta) = 0 by continuation in the damping ratio, in steps of at most 0.05
// from the undamped solution x, so that the solution is the branch through the undamped closed
// form (a solve from far away can land on another one, e.g. with coincident impulses).
Eigen::VectorXd continue_in_damping(const DampedResidual& residual, Eigen::VectorXd x, double zeta,
                                    const std::string& what) {
  const int steps = std::max(1, static_cast<int>(std::ceil(zeta / 0.05)));
  for (int k = 1; k <= steps; ++k) {
    const double z = zeta * k / steps;
    x = solve([&](const Eigen::VectorXd& v) { return residual(v, z); }, x,
              what + " (damping ratio " + format_number(z) + ")");
  }
  return x;
}

struct Unit {  // a shaper for omega = 1 rad/s
  Eigen::VectorXd A, t;
};

// (S1)-(S3): binomial amplitudes in K, times at multiples of half the damped period.
Unit zv_family(int order, double zeta) {
  const double root = std::sqrt(1.0 - zeta * zeta);
  const double K = std::exp(-zeta * kPi / root);
  const int n = order + 1;
  Unit u{Eigen::VectorXd(n), Eigen::VectorXd(n)};
  double binomial = 1.0;
  for (int i = 0; i < n; ++i) {
    u.A(i) = binomial * std::pow(K, i);
    u.t(i) = i * kPi / root;
    binomial = binomial * (order - i) / (i + 1);
  }
  u.A /= u.A.sum();
  return u;
}

// (S5) EI: sum A = 1, V(1) = Vtol, dV/dw(1) = 0, and V = 0 at w_1 < 1 < w_2 (unknown).
// Undamped closed form: A = [(1+V)/4, (1-V)/2, (1+V)/4], t = [0, T/2, T].
Unit extra_insensitive(double damping, double vtol) {
  const double spread = std::acos((1 - vtol) / (1 + vtol)) / kPi;
  Eigen::VectorXd x(7);
  x << (1 + vtol) / 4, (1 - vtol) / 2, (1 + vtol) / 4, kPi, 2 * kPi, 1.0 - spread, 1.0 + spread;
  auto unpack = [](const Eigen::VectorXd& v) {
    Unit u{v.head(3), Eigen::VectorXd(3)};
    u.t << 0.0, v(3), v(4);
    return u;
  };
  const auto residual = [&](const Eigen::VectorXd& v, double zeta) {
    const Unit u = unpack(v);
    const Phasor design = phasor(u.A, u.t, 1.0, zeta);
    const Complex z1 = phasor(u.A, u.t, v(5), zeta).value;
    const Complex z2 = phasor(u.A, u.t, v(6), zeta).value;
    Eigen::VectorXd r(7);
    r << u.A.sum() - 1.0, magnitude(design) - vtol, magnitude_derivative(design), z1.real(),
        z1.imag(), z2.real(), z2.imag();
    return r;
  };
  return unpack(
      continue_in_damping(residual, x, damping, "EI shaper for vtol " + format_number(vtol)));
}

// (S6) two-hump EI: sum A = 1, V(1) = 0, V = Vtol with dV/dw = 0 at humps w_a < 1 < w_b, and
// V = 0 at w_l < w_a and w_h > w_b. Undamped closed form (Singhose): X = (V^2 (sqrt(1-V^2)
// + 1))^(1/3), A_1 = A_4 = (3 X^2 + 2 X + 3 V^2) / (16 X), A_2 = A_3 = 1/2 - A_1, t = i T/2.
Unit two_hump_extra_insensitive(double damping, double vtol) {
  const double X = std::cbrt(vtol * vtol * (std::sqrt(1 - vtol * vtol) + 1));
  const double a1 = (3 * X * X + 2 * X + 3 * vtol * vtol) / (16 * X);
  const double a2 = 0.5 - a1;
  // undamped: V = |2 c (4 a1 c^2 - 3 a1 + a2)|, c = cos(pi w / 2): humps and outer zeros at
  // c^2 = (3 a1 - a2) / (12 a1) and (3 a1 - a2) / (4 a1).
  const auto below = [](double c2) { return 2.0 * std::acos(std::sqrt(c2)) / kPi; };
  const double hump = below((3 * a1 - a2) / (12 * a1));
  const double zero = below((3 * a1 - a2) / (4 * a1));
  Eigen::VectorXd x(11);
  x << a1, a2, a2, a1, kPi, 2 * kPi, 3 * kPi, hump, 2.0 - hump, zero, 2.0 - zero;
  auto unpack = [](const Eigen::VectorXd& v) {
    Unit u{v.head(4), Eigen::VectorXd(4)};
    u.t << 0.0, v(4), v(5), v(6);
    return u;
  };
  const auto residual = [&](const Eigen::VectorXd& v, double zeta) {
    const Unit u = unpack(v);
    const Complex design = phasor(u.A, u.t, 1.0, zeta).value;
    const Phasor ha = phasor(u.A, u.t, v(7), zeta);
    const Phasor hb = phasor(u.A, u.t, v(8), zeta);
    const Complex zl = phasor(u.A, u.t, v(9), zeta).value;
    const Complex zh = phasor(u.A, u.t, v(10), zeta).value;
    Eigen::VectorXd r(11);
    r << u.A.sum() - 1.0, design.real(), design.imag(), magnitude(ha) - vtol,
        magnitude_derivative(ha), magnitude(hb) - vtol, magnitude_derivative(hb), zl.real(),
        zl.imag(), zh.real(), zh.imag();
    return r;
  };
  return unpack(continue_in_damping(residual, x, damping,
                                    "two-hump EI shaper for vtol " + format_number(vtol)));
}

// (S7) UM-ZV: A = [1, -1, 1], V(1) = 0; undamped t = [0, T/6, T/3] (Singhose et al. 1997).
Unit unity_magnitude_zv(double damping) {
  Eigen::VectorXd A(3);
  A << 1.0, -1.0, 1.0;
  Eigen::VectorXd x(2);
  x << kPi / 3, 2 * kPi / 3;
  const auto times = [](const Eigen::VectorXd& v) {
    Eigen::VectorXd t(3);
    t << 0.0, v(0), v(1);
    return t;
  };
  const auto residual = [&](const Eigen::VectorXd& v, double zeta) {
    const Complex p = phasor(A, times(v), 1.0, zeta).value;
    return Eigen::Vector2d(p.real(), p.imag()).eval();
  };
  const Eigen::VectorXd t = times(continue_in_damping(residual, x, damping, "UM-ZV shaper"));
  return Unit{A, t};
}

Unit design_unit(ShaperKind kind, double zeta, double vtol) {
  switch (kind) {
    case ShaperKind::Zv:
      return zv_family(1, zeta);
    case ShaperKind::Zvd:
      return zv_family(2, zeta);
    case ShaperKind::Zvdd:
      return zv_family(3, zeta);
    case ShaperKind::Ei:
      return extra_insensitive(zeta, vtol);
    case ShaperKind::TwoHumpEi:
      return two_hump_extra_insensitive(zeta, vtol);
    case ShaperKind::UmZv:
      return unity_magnitude_zv(zeta);
  }
  throw InvalidArgument("unknown shaper kind " + std::to_string(static_cast<int>(kind)));
}

// Impulses of design_unit(kind, ...).
int design_unit_size(ShaperKind kind) {
  switch (kind) {
    case ShaperKind::Zv:
      return 2;
    case ShaperKind::Zvd:
    case ShaperKind::Ei:
    case ShaperKind::UmZv:
      return 3;
    case ShaperKind::Zvdd:
    case ShaperKind::TwoHumpEi:
      return 4;
  }
  return 4;
}

void check_unit(const Unit& u, ShaperKind kind, double zeta) {
  bool ok = u.A.allFinite() && u.t.allFinite();
  for (Eigen::Index i = 1; i < u.t.size(); ++i) ok = ok && u.t(i) > u.t(i - 1);
  if (kind != ShaperKind::UmZv) ok = ok && (u.A.array() > 0.0).all();
  if (!ok) {
    throw NumericalError(std::string(shaper_kind_name(kind)) + " shaper at damping ratio " +
                         format_number(zeta) +
                         ": the design equations converged to a shaper with negative amplitudes "
                         "or unordered times; use a ZV-family shaper");
  }
}

// Impulse sequence convolution: all sums of times, products of amplitudes, sorted, merged.
std::pair<Eigen::VectorXd, Eigen::VectorXd> convolve(const Eigen::VectorXd& A1,
                                                     const Eigen::VectorXd& t1,
                                                     const Eigen::VectorXd& A2,
                                                     const Eigen::VectorXd& t2) {
  std::vector<std::pair<double, double>> impulses;  // (time, amplitude)
  for (Eigen::Index i = 0; i < A1.size(); ++i)
    for (Eigen::Index j = 0; j < A2.size(); ++j)
      impulses.emplace_back(t1(i) + t2(j), A1(i) * A2(j));
  std::sort(impulses.begin(), impulses.end());
  const double merge = 1e-12 * std::max(1.0, impulses.back().first);
  std::vector<std::pair<double, double>> merged;
  for (const auto& impulse : impulses) {
    if (!merged.empty() && impulse.first - merged.back().first <= merge) {
      merged.back().second += impulse.second;
    } else {
      merged.push_back(impulse);
    }
  }
  const auto n = static_cast<Eigen::Index>(merged.size());
  Eigen::VectorXd A(n), t(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    t(i) = merged[static_cast<std::size_t>(i)].first;
    A(i) = merged[static_cast<std::size_t>(i)].second;
  }
  return {A, t};
}

// (S9): the weights (a, b) at samples k, k+1 of an impulse A at (k + alpha) T that keep its
// damped phasor exp((sigma + i omega_d) t) at the design mode.
DigitalShaper digitize_single(const Eigen::VectorXd& A, const Eigen::VectorXd& t,
                              double frequency_hz, double zeta, double T) {
  const double w = 2 * kPi * frequency_hz;
  const double theta = w * std::sqrt(1 - zeta * zeta) * T;
  const double sigma = zeta * w;
  if (!(theta < kPi)) {
    throw InvalidArgument("digital shaper: the design frequency " + format_number(frequency_hz) +
                          " Hz (damped) must be below the Nyquist frequency 1 / (2 T) = " +
                          format_number(0.5 / T) + " Hz; raise the control rate");
  }
  const double last = t(t.size() - 1) / T;
  Eigen::VectorXd weights = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(std::ceil(last)) + 2);
  for (Eigen::Index i = 0; i < A.size(); ++i) {
    const double u = t(i) / T;
    auto k = static_cast<Eigen::Index>(std::floor(u));
    double alpha = u - static_cast<double>(k);
    if (alpha > 1.0 - 1e-12) {  // on a sample, to rounding
      ++k;
      alpha = 0.0;
    } else if (alpha < 1e-12) {
      alpha = 0.0;
    }
    weights(k) +=
        A(i) * std::exp(sigma * alpha * T) * std::sin((1 - alpha) * theta) / std::sin(theta);
    if (alpha > 0.0) {
      weights(k + 1) +=
          A(i) * std::exp(-sigma * (1 - alpha) * T) * std::sin(alpha * theta) / std::sin(theta);
    }
  }
  Eigen::Index length = weights.size();
  while (length > 1 && weights(length - 1) == 0.0) --length;
  DigitalShaper d;
  d.weights = weights.head(length) / weights.head(length).sum();
  d.sample_period = T;
  return d;
}

}  // namespace

const char* shaper_kind_name(ShaperKind kind) noexcept {
  switch (kind) {
    case ShaperKind::Zv:
      return "zv";
    case ShaperKind::Zvd:
      return "zvd";
    case ShaperKind::Zvdd:
      return "zvdd";
    case ShaperKind::Ei:
      return "ei";
    case ShaperKind::TwoHumpEi:
      return "two_hump_ei";
    case ShaperKind::UmZv:
      return "um_zv";
  }
  return "unknown";
}

ShaperKind shaper_kind_from_name(const std::string& name) {
  std::string allowed;
  for (const ShaperKind kind : {ShaperKind::Zv, ShaperKind::Zvd, ShaperKind::Zvdd, ShaperKind::Ei,
                                ShaperKind::TwoHumpEi, ShaperKind::UmZv}) {
    if (name == shaper_kind_name(kind)) return kind;
    allowed += std::string(allowed.empty() ? "" : ", ") + shaper_kind_name(kind);
  }
  throw InvalidArgument("shaper kind must be one of " + allowed + ", got '" + name + "'");
}

Shaper design_shaper(ShaperKind kind, double frequency_hz, double damping_ratio, double vtol) {
  return design_shaper(kind, Eigen::VectorXd::Constant(1, frequency_hz),
                       Eigen::VectorXd::Constant(1, damping_ratio), vtol);
}

Shaper design_shaper(ShaperKind kind, const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz,
                     const Eigen::Ref<const Eigen::VectorXd>& damping_ratios, double vtol) {
  if (frequencies_hz.size() < 1 || damping_ratios.size() != frequencies_hz.size()) {
    throw InvalidArgument(
        "shaper: frequencies and damping ratios must have the same size >= 1, "
        "got " +
        std::to_string(frequencies_hz.size()) + " and " + std::to_string(damping_ratios.size()));
  }
  check_vtol(vtol);
  const bool several = frequencies_hz.size() > 1;
  for (Eigen::Index j = 0; j < frequencies_hz.size(); ++j) {
    check_mode(frequencies_hz(j), damping_ratios(j),
               several ? "mode " + std::to_string(j + 1) + ": " : std::string());
  }
  // the convolution of the modes' shapers has up to k^n impulses: refused before it is made
  const double impulses = std::pow(static_cast<double>(design_unit_size(kind)),
                                   static_cast<double>(frequencies_hz.size()));
  limits::check_shaper_impulses(impulses, static_cast<int>(frequencies_hz.size()),
                                shaper_kind_name(kind));
  Shaper s;
  s.kind = kind;
  s.frequencies_hz = frequencies_hz;
  s.damping_ratios = damping_ratios;
  s.vtol = vtol;
  s.amplitudes = Eigen::VectorXd::Ones(1);
  s.times = Eigen::VectorXd::Zero(1);
  for (Eigen::Index j = 0; j < frequencies_hz.size(); ++j) {
    const Unit u = design_unit(kind, damping_ratios(j), vtol);
    check_unit(u, kind, damping_ratios(j));
    auto [A, t] = convolve(s.amplitudes, s.times, u.A, u.t / (2 * kPi * frequencies_hz(j)));
    s.amplitudes = std::move(A);
    s.times = std::move(t);
  }
  return s;
}

double residual_vibration(const Eigen::Ref<const Eigen::VectorXd>& amplitudes,
                          const Eigen::Ref<const Eigen::VectorXd>& times, double frequency_hz,
                          double damping_ratio) {
  if (amplitudes.size() < 1 || times.size() != amplitudes.size()) {
    throw InvalidArgument(
        "residual vibration: amplitudes and times must have the same size >= "
        "1, got " +
        std::to_string(amplitudes.size()) + " and " + std::to_string(times.size()));
  }
  if (!(std::isfinite(frequency_hz) && frequency_hz >= 0.0)) {
    throw InvalidArgument("residual vibration: frequency (Hz) must be finite and >= 0, got " +
                          format_number(frequency_hz));
  }
  check_mode(1.0, damping_ratio, "residual vibration: ");
  return magnitude(phasor(amplitudes, times, 2 * kPi * frequency_hz, damping_ratio));
}

double residual_vibration(const Shaper& shaper, double frequency_hz, double damping_ratio) {
  return residual_vibration(shaper.amplitudes, shaper.times, frequency_hz, damping_ratio);
}

InsensitivityBand insensitivity_band(const Shaper& shaper, double design_hz, double damping_ratio,
                                     double vtol) {
  check_vtol(vtol);
  check_mode(design_hz, damping_ratio, "insensitivity band: design ");
  const double level = vtol * (1.0 + 1e-9);
  const auto V = [&](double f) { return residual_vibration(shaper, f, damping_ratio); };
  const double at_design = V(design_hz);
  if (at_design > level) {
    throw InvalidArgument("insensitivity band: the residual vibration at the design frequency " +
                          format_number(design_hz) + " Hz is " + format_number(at_design) +
                          ", above vtol = " + format_number(vtol) +
                          ": the band is empty; raise vtol");
  }
  // Walk out from the design frequency in steps of 0.001 f0 to the first f with V > level, then
  // bisect between the last point inside and that one.
  const auto edge = [&](double direction) {
    const double step = 1e-3 * design_hz;
    double inside = design_hz;
    for (int k = 1; k <= 9000; ++k) {
      const double f = std::max(design_hz + direction * step * k, 0.0);
      if (V(f) > level) {
        double outside = f;
        while (std::abs(outside - inside) > 1e-10 * design_hz) {
          const double mid = 0.5 * (inside + outside);
          (V(mid) > level ? outside : inside) = mid;
        }
        return 0.5 * (inside + outside);
      }
      inside = f;
    }
    throw NumericalError("insensitivity band: V stays <= vtol up to " +
                         format_number(design_hz * (1 + 9.0 * direction)) + " Hz");
  };
  return InsensitivityBand{edge(-1.0), edge(+1.0)};
}

Eigen::VectorXd DigitalShaper::times() const {
  return Eigen::VectorXd::LinSpaced(weights.size(), 0.0, duration());
}

DigitalShaper digitize(const Shaper& shaper, double sample_period) {
  detail::require_positive("digital shaper: sample period (s)", sample_period);
  // The length, the sum of the factors' spans (each ceil(t_n / T) + 2 samples at most), is
  // checked before anything is allocated: a design frequency of 1e-300 Hz spans 1e299 s.
  std::vector<Unit> units;
  double span_s = 0.0, samples = 1.0;
  for (Eigen::Index j = 0; j < shaper.frequencies_hz.size(); ++j) {
    const double f = shaper.frequencies_hz(j), zeta = shaper.damping_ratios(j);
    units.push_back(design_unit(shaper.kind, zeta, shaper.vtol));
    units.back().t /= 2 * kPi * f;
    const double t_n = units.back().t(units.back().t.size() - 1);
    span_s += t_n;
    samples += std::ceil(t_n / sample_period) + 1.0;
  }
  limits::check_shaper_samples(samples, span_s, sample_period);
  DigitalShaper total;
  total.weights = Eigen::VectorXd::Ones(1);
  total.sample_period = sample_period;
  for (std::size_t j = 0; j < units.size(); ++j) {
    const auto m = static_cast<Eigen::Index>(j);
    const double f = shaper.frequencies_hz(m), zeta = shaper.damping_ratios(m);
    const DigitalShaper factor = digitize_single(units[j].A, units[j].t, f, zeta, sample_period);
    Eigen::VectorXd product =
        Eigen::VectorXd::Zero(total.weights.size() + factor.weights.size() - 1);
    // a factor has at most two non-zero weights per impulse: visit only those
    for (Eigen::Index b = 0; b < factor.weights.size(); ++b) {
      if (factor.weights(b) == 0.0) continue;
      product.segment(b, total.weights.size()) += factor.weights(b) * total.weights;
    }
    total.weights = std::move(product);
  }
  return total;
}

double residual_vibration(const DigitalShaper& shaper, double frequency_hz, double damping_ratio) {
  return residual_vibration(shaper.weights, shaper.times(), frequency_hz, damping_ratio);
}

}  // namespace flexarm
