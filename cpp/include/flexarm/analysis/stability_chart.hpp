#pragma once
/// @file
/// Stability charts over a grid of gains and delays (docs/delay-stability.md, Sec. 6).

#include <Eigen/Core>
#include <vector>

#include "flexarm/analysis/quasi_polynomial.hpp"
#include "flexarm/analysis/sampled_boundary.hpp"

namespace flexarm {

struct ChartOptions {
  double rate_hz = 1000.0;  ///< fs of the sampled loop, Hz
  bool sampled = true;      ///< also compute the sampled loop
  int nodes = 0;            ///< Chebyshev nodes (0: automatic, as in RootOptions)
  /// Compute the continuous loop (and, with sampled, the sampled spectral radius at every
  /// point). false with sampled true: the sampled-only chart, from the exact gain boundary
  /// at each delay (sampled_boundary.hpp) without an eigenvalue problem per point.
  bool continuous = true;
};

/// A point of a critical-delay curve.
struct CriticalPoint {
  double gain = 0.0;
  double tau = 0.0;    ///< s
  double omega = 0.0;  ///< rad/s
  int direction = 0;
};

struct StabilityChart {
  Eigen::VectorXd gains;   ///< k, as given
  Eigen::VectorXd delays;  ///< tau, s, as given
  /// Spectral abscissa of the continuous loop without the persistent s = 0 root,
  /// gains x delays, 1/s (< 0: stable).
  Eigen::MatrixXd spectral_abscissa;
  /// Spectral radius of the sampled loop without the persistent z = 1, gains x delays
  /// (< 1: stable); empty if not requested.
  Eigen::MatrixXd spectral_radius;
  /// d = max(1, round(tau fs)) used for each delay column of the sampled loop.
  Eigen::VectorXi delay_samples;
  /// 1 where the sampled loop is stable by its exact gain boundary, else 0, gains x delays;
  /// empty if not requested.
  Eigen::MatrixXi sampled_stable;
  /// The exact gain boundary of the sampled loop for each delay column, over the chart's
  /// gains (equal d share one).
  std::vector<SampledGainBoundary> sampled_boundaries;
  /// Critical delays tau_k(gain) in [0, max delay] for every gain (paper Eq. (15)).
  std::vector<CriticalPoint> critical;
};

/// The chart of the family loop(k) = {A, b, k f1, k h1}: for DFS on the model,
/// f1 = e_theta, h1 = -e_theta. The continuous loop at each point by rightmost_roots
/// (collocation + Newton on the rightmost roots), the sampled one by sampled_spectral_radius
/// and, always when sampled, by its exact gain boundary per delay.
/// @throws InvalidArgument for an empty or non-finite grid, a delay < 0, a gain k with
/// k h1 = 0, an invalid family, or a bad option (neither continuous nor sampled).
StabilityChart stability_chart(const Eigen::Ref<const Eigen::MatrixXd>& A,
                               const Eigen::Ref<const Eigen::VectorXd>& b,
                               const Eigen::Ref<const Eigen::VectorXd>& f1,
                               const Eigen::Ref<const Eigen::VectorXd>& h1,
                               const Eigen::Ref<const Eigen::VectorXd>& gains,
                               const Eigen::Ref<const Eigen::VectorXd>& delays,
                               const ChartOptions& options = {});

}  // namespace flexarm
