#pragma once
/// @file
/// Many closed-loop runs reduced to a few numbers each, inside the batch: robustness studies
/// (docs/studies.md) need metrics of millions of runs, not their trajectories.

#include <Eigen/Core>
#include <limits>
#include <vector>

#include "flexarm/sim/batch.hpp"

namespace flexarm {

/// How the metrics read a run; the definitions follow python/flexarm/analysis/metrics.py.
struct MetricOptions {
  double settling_band = 0.02;  ///< settled within this fraction of the peak deviation, (0, 1)
  double steady_window = 0.05;  ///< final fraction of the run that gives the steady state, (0, 0.5]
  /// Also the hub angle's settling time and steady state (RunMetrics::hub_*), as a sweep
  /// reports them: one more pass over each run.
  bool hub_angle = false;
};

/// Welch's PSD of each run's tip deflection in a few bins, as python/flexarm/analysis/psd.py
/// (psd_at) takes it: Hann segments (periodic window) of `segment` samples overlapping by
/// `overlap`, each segment's mean removed, the one-sided density averaged over the segments,
/// m^2/Hz. A sweep's reductions read it at the open-loop modal peaks.
struct SpectralBins {
  Eigen::Index segment = 0;  ///< samples a segment (nperseg), 8 <= segment <= the run's samples
  Eigen::Index overlap = 0;  ///< samples two segments share (noverlap), 0 <= overlap < segment
  /// items x B: the bins k (frequency k rate / segment, 0 <= k <= segment / 2) of each item;
  /// -1 for none (its density is NaN).
  Eigen::MatrixXi bins;
};

/// One run's metrics from its tip deflection w(L, t_k) (m) and applied torque u_k (N m),
/// k = 0..N. The steady state w_inf is the mean of w over the final window (steady_window of
/// the samples, at least one); the deviation is |w - w_inf|. NaN where a metric does not
/// exist: every metric of a run that did not complete (status not Ok).
struct RunMetrics {
  /// Completed and not growing: the largest deviation in the second half of the run (samples
  /// k >= samples / 2) is below the largest in the first half, or the deviation is zero
  /// throughout. A run that diverged or failed is not stable.
  bool stable = false;
  /// The last instant t_k = k / rate at which the deviation exceeds settling_band times its
  /// peak, s; 0 if it never does; NaN if it does inside the final window (not settled).
  double settling_time_s = 0.0;
  double tip_peak = 0.0;     ///< max |w|, m
  double tip_rms = 0.0;      ///< sqrt(mean w^2), m
  double torque_peak = 0.0;  ///< max |u|, N m
  double control_rms = 0.0;  ///< sqrt(mean u^2), N m
  /// Residual vibration: max |w| over t_k >= residual_from_s of the item (the end of the
  /// maneuver; as residual_peak_m of python/flexarm/analysis/maneuver.py), m; NaN if the run
  /// ends before then.
  double residual = 0.0;
  /// The hub angle's settling time (s) and steady state (rad), by the tip's definitions,
  /// with MetricOptions::hub_angle; NaN without.
  double hub_settling_time_s = std::numeric_limits<double>::quiet_NaN();
  double hub_steady_state = std::numeric_limits<double>::quiet_NaN();
};

/// simulate_batch() on `threads` threads (0: all cores) that keeps only each run's metrics:
/// memory is a few trajectories per thread, whatever the number of items. residual_from_s
/// has one entry per item (s, finite, >= 0). Each item's metrics depend on it alone, not on
/// the thread count. `statuses` receives how each run ended (as simulate_batch() reports).
/// With `spectral` (and `density`, items x B) it also writes each completed run's PSD in
/// its bins (NaN elsewhere).
/// @throws InvalidArgument for bad options (those of simulate_batch(), a settling_band not
/// in (0, 1), a steady_window not in (0, 0.5]), a residual_from_s of the wrong size or
/// with an entry not finite and >= 0, or spectral bins that do not fit (rows, segment,
/// overlap, a bin past segment / 2); nothing is run then.
std::vector<RunMetrics> simulate_batch_metrics(
    const std::vector<BatchItem>& items, const Eigen::Ref<const Eigen::VectorXd>& residual_from_s,
    const SimulationOptions& options, const MetricOptions& metric_options,
    std::vector<BatchStatus>& statuses, int threads = 0, const SpectralBins* spectral = nullptr,
    Eigen::MatrixXd* density = nullptr);

/// The metrics of one completed run sampled at rate_hz: tip deflection w and torque u, each
/// of `samples` (>= 2) entries; with options.hub_angle also the hub angle `theta` (stride
/// w_stride; may be null otherwise). The function simulate_batch_metrics() applies; noexcept.
RunMetrics run_metrics(const double* w, std::ptrdiff_t w_stride, const double* u,
                       Eigen::Index samples, double rate_hz, double residual_from_s,
                       const MetricOptions& options, const double* theta = nullptr) noexcept;

}  // namespace flexarm
