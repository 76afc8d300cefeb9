#include "flexarm/sim/rk4_stability.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <string>

#include "flexarm/core/error.hpp"

namespace flexarm {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxSubsteps = 10000000;

// max over lambda of |R(lambda h)| and whether some mode is amplified beyond its exact flow.
bool stable_at(const Eigen::VectorXcd& lambda, double h, double* amplification) {
  bool stable = true;
  double worst = 0.0;
  for (Eigen::Index i = 0; i < lambda.size(); ++i) {
    const std::complex<double> z = lambda(i) * h;
    const double r = std::abs(rk4_amplification(z));
    worst = std::max(worst, r);
    // The rigid-body mode is a defective double eigenvalue 0, computed as +-delta with delta
    // up to ~1e-8 |A|; comparing with the exact flow e^z (not with 1) keeps it from counting.
    if (r > std::max(1.0, std::exp(z.real())) * (1.0 + 1e-9)) stable = false;
  }
  if (amplification) *amplification = worst;
  return stable;
}

}  // namespace

std::complex<double> rk4_amplification(std::complex<double> z) noexcept {
  return 1.0 + z * (1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)));
}

Rk4Stability rk4_stability(const Eigen::Ref<const Eigen::MatrixXd>& A, double period,
                           int substeps) {
  if (A.rows() != A.cols() || A.rows() == 0 || !A.allFinite()) {
    throw InvalidArgument("the RK4 stability check needs a finite square A, got " +
                          std::to_string(A.rows()) + "x" + std::to_string(A.cols()));
  }
  detail::require_positive("control period", period);
  detail::require(substeps >= 1, "substeps", "an integer >= 1", substeps);
  Eigen::VectorXcd lambda;
  const Eigen::EigenSolver<Eigen::MatrixXd> eig(A, false);
  if (eig.info() == Eigen::Success) {
    lambda = eig.eigenvalues();
  } else {
    // Conservative fallback: every eigenvalue lies in the disc of radius |A|_inf; test the
    // point of that circle on the imaginary axis.
    lambda = Eigen::VectorXcd::Constant(1, std::complex<double>(0.0, A.lpNorm<Eigen::Infinity>()));
  }
  Rk4Stability out;
  out.fastest_eigenvalue = lambda.cwiseAbs().maxCoeff();
  out.step = period / substeps;
  out.stable = stable_at(lambda, out.step, &out.amplification);
  out.min_substeps = substeps;
  if (!out.stable) {
    // Start where |lambda| h drops below 3 (no stable point of RK4's region is farther out
    // than 2.96) and walk up.
    int s = std::max(substeps + 1,
                     static_cast<int>(std::min<double>(kMaxSubsteps,
                                                       out.fastest_eigenvalue * period / 3.0)));
    while (s < kMaxSubsteps && !stable_at(lambda, period / s, nullptr)) ++s;
    out.min_substeps = s;
  } else {
    // the smallest stable count may be below the one asked for
    int s = 1;
    while (s < substeps && !stable_at(lambda, period / s, nullptr)) ++s;
    out.min_substeps = s;
  }
  return out;
}

void require_rk4_stable(const Eigen::Ref<const Eigen::MatrixXd>& A, double rate_hz,
                        int substeps) {
  detail::require_positive("rate_hz", rate_hz);
  const double period = 1.0 / rate_hz;
  const Rk4Stability s = rk4_stability(A, period, substeps);
  if (s.stable) return;
  const double stable_rate = std::ceil(rate_hz * s.min_substeps / substeps);
  const double lh = s.fastest_eigenvalue * s.step;
  throw InvalidArgument(
      "RK4 step h = 1 / (rate_hz * substeps) = " + detail::format_number(s.step) +
      " s is beyond RK4's stability limit for the fastest mode of the plant: |lambda| = " +
      detail::format_number(s.fastest_eigenvalue) + " rad/s (" +
      detail::format_number(s.fastest_eigenvalue / (2.0 * kPi)) + " Hz), |lambda| h = " +
      detail::format_number(lh) + (lh > kRk4ImaginaryAxisLimit ? " > " : " <= ") +
      "2 sqrt(2) = 2.83, the limit on the imaginary axis; |R(lambda h)| = " +
      detail::format_number(s.amplification) +
      " > 1, so the run would diverge. Use substeps >= " + std::to_string(s.min_substeps) +
      " at rate_hz = " + detail::format_number(rate_hz) + ", or rate_hz >= " +
      detail::format_number(stable_rate) + " with substeps = " + std::to_string(substeps) +
      " (this also changes the controller's sampling), or integrator 'cvode', or fewer modes");
}

}  // namespace flexarm
