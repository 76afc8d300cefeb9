#include "flexarm/sim/batch_metrics.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>

#include "flexarm/core/error.hpp"

namespace flexarm {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Runs per simulate_batch() call of a worker: enough to amortise the call, few enough that
/// a worker's trajectories stay small and the cores share the work evenly.
constexpr std::size_t kRunsPerCall = 8;

RunMetrics not_run() {
  RunMetrics m;
  m.stable = false;
  m.settling_time_s = m.tip_peak = m.tip_rms = m.torque_peak = m.residual = kNaN;
  return m;
}

}  // namespace

RunMetrics run_metrics(const double* w, std::ptrdiff_t w_stride, const double* u,
                       Eigen::Index samples, double rate_hz, double residual_from_s,
                       const MetricOptions& options) noexcept {
  const Eigen::Index n = samples;
  auto at = [&](Eigen::Index k) { return w[k * w_stride]; };
  // the final window, rounded as Python's round() (half to even) rounds in metrics.py
  const auto tail = std::max<Eigen::Index>(
      1, static_cast<Eigen::Index>(std::nearbyint(options.steady_window * static_cast<double>(n))));
  double sum = 0.0;
  for (Eigen::Index k = n - tail; k < n; ++k) sum += at(k);
  const double w_inf = sum / static_cast<double>(tail);

  // One pass over each half, four samples at a time into four accumulators per reduction:
  // one accumulator would make each pass wait on the latency of its additions and
  // comparisons. The lanes and their order are fixed, so the result is too.
  constexpr int kLanes = 4;
  double tip[kLanes] = {}, sum_sq[kLanes] = {}, torque[kLanes] = {};
  auto pass = [&](Eigen::Index lo, Eigen::Index hi) {
    double peak[kLanes] = {};  // of the deviation from w_inf
    auto take = [&](int l, Eigen::Index k) {
      const double v = at(k);
      peak[l] = std::max(peak[l], std::abs(v - w_inf));
      tip[l] = std::max(tip[l], std::abs(v));
      sum_sq[l] += v * v;
      torque[l] = std::max(torque[l], std::abs(u[k]));
    };
    Eigen::Index k = lo;
    for (; k + kLanes <= hi; k += kLanes) {
      for (int l = 0; l < kLanes; ++l) take(l, k + l);
    }
    for (int l = 0; k < hi; ++k, ++l) take(l, k);
    return std::max(std::max(peak[0], peak[1]), std::max(peak[2], peak[3]));
  };
  const double peak_first = pass(0, n / 2), peak_second = pass(n / 2, n);
  RunMetrics m;
  m.tip_peak = std::max(std::max(tip[0], tip[1]), std::max(tip[2], tip[3]));
  m.torque_peak = std::max(std::max(torque[0], torque[1]), std::max(torque[2], torque[3]));
  m.tip_rms =
      std::sqrt(((sum_sq[0] + sum_sq[1]) + (sum_sq[2] + sum_sq[3])) / static_cast<double>(n));
  const double peak_dev = std::max(peak_first, peak_second);
  // a growing run deviates most in its second half (halves, not the final window: a slow
  // oscillation can have a quiet final window however fast it grows)
  m.stable = peak_dev == 0.0 || peak_second < peak_first;

  Eigen::Index last = -1;
  for (Eigen::Index k = n - 1; k >= 0; --k) {
    if (std::abs(at(k) - w_inf) > options.settling_band * peak_dev) {
      last = k;
      break;
    }
  }
  m.settling_time_s = last < 0 ? 0.0 : last < n - tail ? static_cast<double>(last) / rate_hz : kNaN;

  // the first sample at or after residual_from_s, with the tolerance of signals.py's steps
  const double from = residual_from_s - 1e-12 * std::max(1.0, residual_from_s);
  auto first = std::max<Eigen::Index>(0, static_cast<Eigen::Index>(std::ceil(from * rate_hz)) - 1);
  while (first < n && static_cast<double>(first) / rate_hz < from) ++first;
  if (first >= n) {
    m.residual = kNaN;
  } else {
    double residual[kLanes] = {};
    Eigen::Index k = first;
    for (; k + kLanes <= n; k += kLanes) {
      for (int l = 0; l < kLanes; ++l) residual[l] = std::max(residual[l], std::abs(at(k + l)));
    }
    for (; k < n; ++k) residual[0] = std::max(residual[0], std::abs(at(k)));
    m.residual = std::max(std::max(residual[0], residual[1]), std::max(residual[2], residual[3]));
  }
  return m;
}

std::vector<RunMetrics> simulate_batch_metrics(
    const std::vector<BatchItem>& items, const Eigen::Ref<const Eigen::VectorXd>& residual_from_s,
    const SimulationOptions& options, const MetricOptions& metric_options,
    std::vector<BatchStatus>& statuses, int threads) {
  const Eigen::Index samples = sample_count(options);
  detail::require(metric_options.settling_band > 0.0 && metric_options.settling_band < 1.0,
                  "settling_band", "in (0, 1)", metric_options.settling_band);
  detail::require(metric_options.steady_window > 0.0 && metric_options.steady_window <= 0.5,
                  "steady_window", "in (0, 0.5]", metric_options.steady_window);
  detail::require(residual_from_s.size() == static_cast<Eigen::Index>(items.size()),
                  "residual_from_s size", "one entry per batch item",
                  static_cast<double>(residual_from_s.size()));
  for (Eigen::Index i = 0; i < residual_from_s.size(); ++i) {
    detail::require_non_negative("residual_from_s", residual_from_s(i));
  }
  detail::require(threads >= 0, "threads", "an integer >= 0 (0: all cores)", threads);
  for (std::size_t i = 0; i < items.size(); ++i) {
    if ((items[i].model == nullptr) == (items[i].plant == nullptr)) {
      throw InvalidArgument(
          "batch item " + std::to_string(i) +
          (items[i].model == nullptr ? " has no model or plant" : " has both a model and a plant"));
    }
  }
  std::vector<RunMetrics> metrics(items.size());
  statuses.assign(items.size(), BatchStatus{});

  std::atomic<std::size_t> next{0};
  std::exception_ptr failure;  // the first error a worker met (none expected after the checks)
  std::mutex failure_mutex;
  auto work = [&]() {
    std::vector<double> outputs(kRunsPerCall * static_cast<std::size_t>(samples * kNumOutputs));
    std::vector<double> control(kRunsPerCall * static_cast<std::size_t>(samples));
    std::vector<BatchItem> group;
    for (std::size_t begin = next.fetch_add(kRunsPerCall); begin < items.size();
         begin = next.fetch_add(kRunsPerCall)) {
      const std::size_t end = std::min(items.size(), begin + kRunsPerCall);
      group.assign(items.begin() + static_cast<std::ptrdiff_t>(begin),
                   items.begin() + static_cast<std::ptrdiff_t>(end));
      const BatchOutputs out{outputs.data(), control.data(), nullptr, nullptr};
      const std::vector<BatchStatus> ended = simulate_batch(group, options, out, 1);
      for (std::size_t j = 0; j < group.size(); ++j) {
        const std::size_t i = begin + j;
        statuses[i] = ended[j];
        const auto offset = static_cast<Eigen::Index>(j) * samples;
        metrics[i] =
            ended[j].ok()
                ? run_metrics(outputs.data() + offset * kNumOutputs +
                                  static_cast<int>(Output::TipDeflection),
                              kNumOutputs, control.data() + offset, samples, options.rate_hz,
                              residual_from_s(static_cast<Eigen::Index>(i)), metric_options)
                : not_run();
      }
    }
  };
  auto worker = [&]() noexcept {
    try {
      work();
    } catch (...) {
      const std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      next = items.size();
    }
  };
  const unsigned hardware = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t groups = (items.size() + kRunsPerCall - 1) / kRunsPerCall;
  const std::size_t count =
      std::min<std::size_t>(groups, threads > 0 ? static_cast<std::size_t>(threads) : hardware);
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < count; ++t) pool.emplace_back(worker);
  worker();
  for (auto& thread : pool) thread.join();
  if (failure) std::rethrow_exception(failure);
  return metrics;
}

}  // namespace flexarm
