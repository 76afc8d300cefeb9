#include "flexarm/analysis/sampled_boundary.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <string>

#include "detail/sampled_response.hpp"
#include "flexarm/core/constants.hpp"
#include "flexarm/core/error.hpp"

namespace flexarm {

bool SampledGainBoundary::stable_at(double k) const {
  if (stable.empty()) return false;
  const auto above = std::upper_bound(edges.begin(), edges.end(), k) - edges.begin();
  const auto i =
      std::clamp<std::ptrdiff_t>(above - 1, 0, static_cast<std::ptrdiff_t>(stable.size()) - 1);
  return stable[static_cast<std::size_t>(i)];
}

namespace detail {

namespace {

void check_family(const Eigen::Ref<const Eigen::MatrixXd>& A,
                  const Eigen::Ref<const Eigen::VectorXd>& b,
                  const Eigen::Ref<const Eigen::VectorXd>& f1,
                  const Eigen::Ref<const Eigen::VectorXd>& h1, const ZohDiscretization& zoh) {
  const Eigen::Index n = A.rows();
  if (n < 1 || A.cols() != n || b.size() != n || f1.size() != n || h1.size() != n ||
      zoh.Phi.rows() != n || zoh.Phi.cols() != n || zoh.Gamma.size() != n) {
    throw InvalidArgument(
        "the sampled gain boundary needs A (n x n), b, f1, h1 (n) and a "
        "discretisation of the same n; got A " +
        std::to_string(A.rows()) + " x " + std::to_string(A.cols()) + ", Phi " +
        std::to_string(zoh.Phi.rows()) + " x " + std::to_string(zoh.Phi.cols()));
  }
  if (!A.allFinite() || !b.allFinite() || !f1.allFinite() || !h1.allFinite() ||
      !zoh.Phi.allFinite() || !zoh.Gamma.allFinite()) {
    throw InvalidArgument("the sampled gain boundary needs finite A, b, f1, h1, Phi and Gamma");
  }
  if (h1.isZero(0.0)) throw InvalidArgument("h1 must be non-zero (no delayed feedback)");
}

}  // namespace

SampledResponse::SampledResponse(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                 const Eigen::Ref<const Eigen::VectorXd>& b,
                                 const Eigen::Ref<const Eigen::VectorXd>& f1,
                                 const Eigen::Ref<const Eigen::VectorXd>& h1,
                                 const ZohDiscretization& zoh, int d_max)
    : A_(A),
      Phi_(zoh.Phi.cast<std::complex<double>>()),
      b_(b),
      f1_(f1),
      h1_(h1),
      Gamma_(zoh.Gamma.cast<std::complex<double>>()),
      zoh_(&zoh) {
  check_family(A, b, f1, h1, zoh);
  detail::require(d_max >= 1, "the largest delay (samples)", "an integer >= 1", d_max);
  const auto n = static_cast<int>(A.rows());
  // A uniform grid with ~16 points between consecutive zeros of Im G_d (at most n + d of
  // them on [0, pi]), and points packed around every lightly damped pole of Phi, where
  // G_d turns by pi over a width of about 1 - |mu|: theta + sigma tan(phi), phi uniform.
  const int uniform = 16 * (n + d_max) + 64;
  for (int i = 1; i < uniform; ++i) w_.push_back(kPi * i / uniform);
  const Eigen::VectorXcd mu = Eigen::EigenSolver<Eigen::MatrixXd>(zoh.Phi, false).eigenvalues();
  for (Eigen::Index i = 0; i < mu.size(); ++i) {
    const double theta = std::arg(mu(i));
    if (theta <= 0.0) continue;
    const double sigma = std::max(1.0 - std::abs(mu(i)), 1e-9);
    for (int j = -24; j <= 24; ++j) {
      const double w = theta + sigma * std::tan(1.5 * j / 24.0);
      if (w > 0.0 && w < kPi) w_.push_back(w);
    }
  }
  std::sort(w_.begin(), w_.end());
  w_.erase(std::unique(w_.begin(), w_.end()), w_.end());
  r_.reserve(w_.size());
  for (double w : w_) r_.push_back(response(w));
}

std::pair<std::complex<double>, std::complex<double>> SampledResponse::response(double w) const {
  Eigen::MatrixXcd M = -Phi_;
  M.diagonal().array() += std::polar(1.0, w);
  const Eigen::VectorXcd x = M.partialPivLu().solve(Gamma_);
  // f^T x (dot() would conjugate its first argument)
  return {(f1_.cast<std::complex<double>>().transpose() * x).value(),
          (h1_.cast<std::complex<double>>().transpose() * x).value()};
}

std::complex<double> SampledResponse::loop_gain(
    std::pair<std::complex<double>, std::complex<double>> r, double w, int d) {
  return r.first + std::polar(1.0, -w * d) * r.second;
}

SampledGainBoundary SampledResponse::boundary(int d, double k_lo, double k_hi) const {
  detail::require(d >= 1, "delay (samples) d", "an integer >= 1", d);
  if (!(std::isfinite(k_lo) && std::isfinite(k_hi) && k_lo < k_hi)) {
    throw InvalidArgument("the gain range must be finite with k_lo < k_hi, got [" +
                          format_number(k_lo) + ", " + format_number(k_hi) + "]");
  }
  SampledGainBoundary out;
  out.delay_samples = d;
  auto add = [&](std::complex<double> g, double w) {
    const double k = -g.real() / std::norm(g);  // -1/G for a real G
    if (std::isfinite(k) && k != 0.0) {
      out.crossing_gains.push_back(k);
      out.crossing_omegas.push_back(w);
    }
  };
  add(loop_gain(response(kPi), kPi, d), kPi);  // z = -1 (z = 1 is the open loop, k = 0)
  auto phase = [&](double w) { return loop_gain(response(w), w, d).imag(); };
  double prev = loop_gain(r_[0], w_[0], d).imag();
  for (std::size_t i = 1; i < w_.size(); ++i) {
    const double cur = loop_gain(r_[i], w_[i], d).imag();
    if (cur == 0.0) {
      add(loop_gain(r_[i], w_[i], d), w_[i]);
    } else if (prev != 0.0 && (prev < 0.0) != (cur < 0.0)) {
      // Illinois regula falsi on the bracket: a few solves to full precision
      double a = w_[i - 1], b = w_[i], fa = prev, fb = cur;
      int side = 0;
      for (int it = 0; it < 60 && b - a > 1e-15 * b; ++it) {
        const double c = (a * fb - b * fa) / (fb - fa);
        const double fc = phase(c);
        if (fc == 0.0) {
          a = b = c;
          break;
        }
        if ((fc < 0.0) == (fb < 0.0)) {
          b = c, fb = fc;
          if (side == -1) fa *= 0.5;
          side = -1;
        } else {
          a = c, fa = fc;
          if (side == 1) fb *= 0.5;
          side = 1;
        }
      }
      const double w = 0.5 * (a + b);
      add(loop_gain(response(w), w, d), w);
    }
    prev = cur;
  }
  out.crossing_gains.push_back(0.0);
  out.crossing_omegas.push_back(0.0);
  std::vector<std::size_t> order(out.crossing_gains.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) {
    return out.crossing_gains[i] < out.crossing_gains[j];
  });
  std::vector<double> gains, omegas;
  for (std::size_t i : order) {
    gains.push_back(out.crossing_gains[i]);
    omegas.push_back(out.crossing_omegas[i]);
  }
  out.crossing_gains = gains;
  out.crossing_omegas = omegas;

  out.edges.push_back(k_lo);
  for (double k : gains) {
    if (k > k_lo && k < k_hi) out.edges.push_back(k);
  }
  out.edges.push_back(k_hi);
  DelayLoop loop;
  loop.A = A_;
  loop.b = b_;
  for (std::size_t i = 0; i + 1 < out.edges.size(); ++i) {
    const double mid = 0.5 * (out.edges[i] + out.edges[i + 1]);
    loop.f = mid * f1_;
    loop.h = mid * h1_;
    const double rho = sampled_spectral_radius(loop, *zoh_, d);
    out.radius.push_back(rho);
    out.stable.push_back(rho < 1.0);
  }
  return out;
}

}  // namespace detail

SampledGainBoundary sampled_gain_boundary(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                          const Eigen::Ref<const Eigen::VectorXd>& b,
                                          const Eigen::Ref<const Eigen::VectorXd>& f1,
                                          const Eigen::Ref<const Eigen::VectorXd>& h1,
                                          const ZohDiscretization& zoh, int d, double k_lo,
                                          double k_hi) {
  detail::require(d >= 1, "delay (samples) d", "an integer >= 1", d);
  return detail::SampledResponse(A, b, f1, h1, zoh, d).boundary(d, k_lo, k_hi);
}

}  // namespace flexarm
