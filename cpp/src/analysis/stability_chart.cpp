#include "flexarm/analysis/stability_chart.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "detail/delay_internal.hpp"
#include "detail/prepared_loop.hpp"
#include "detail/sampled_response.hpp"
#include "flexarm/analysis/delay_stability.hpp"
#include "flexarm/analysis/sampled_delay_loop.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/core/limits.hpp"

namespace flexarm {

namespace {

/// f(0), ..., f(count - 1) on all cores; the first exception is rethrown.
template <class F>
void parallel_for(Eigen::Index count, F&& f) {
  std::atomic<Eigen::Index> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto worker = [&]() {
    for (Eigen::Index i = next++; i < count; i = next++) {
      try {
        f(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
      }
    }
  };
  const auto threads =
      std::min<Eigen::Index>(count, std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::thread> pool;
  for (Eigen::Index t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& thread : pool) thread.join();
  if (failure) std::rethrow_exception(failure);
}

/// sampled_stable and sampled_boundaries from the exact gain boundary of each distinct d.
void sampled_chart(const Eigen::Ref<const Eigen::MatrixXd>& A,
                   const Eigen::Ref<const Eigen::VectorXd>& b,
                   const Eigen::Ref<const Eigen::VectorXd>& f1,
                   const Eigen::Ref<const Eigen::VectorXd>& h1, const ZohDiscretization& zoh,
                   StabilityChart& chart) {
  std::vector<int> ds(chart.delay_samples.data(),
                      chart.delay_samples.data() + chart.delay_samples.size());
  std::sort(ds.begin(), ds.end());
  ds.erase(std::unique(ds.begin(), ds.end()), ds.end());
  double k_lo = chart.gains.minCoeff(), k_hi = chart.gains.maxCoeff();
  if (k_lo == k_hi) {  // one gain: an interval around it
    k_lo -= 0.25 * std::abs(k_lo);
    k_hi += 0.25 * std::abs(k_hi);
  }
  const detail::SampledResponse response(A, b, f1, h1, zoh, ds.back());
  std::vector<SampledGainBoundary> by_d(ds.size());
  parallel_for(static_cast<Eigen::Index>(ds.size()), [&](Eigen::Index i) {
    by_d[static_cast<std::size_t>(i)] =
        response.boundary(ds[static_cast<std::size_t>(i)], k_lo, k_hi);
  });
  chart.sampled_stable.resize(chart.gains.size(), chart.delays.size());
  for (Eigen::Index j = 0; j < chart.delays.size(); ++j) {
    const auto at = std::lower_bound(ds.begin(), ds.end(), chart.delay_samples(j)) - ds.begin();
    const SampledGainBoundary& boundary = by_d[static_cast<std::size_t>(at)];
    chart.sampled_boundaries.push_back(boundary);
    for (Eigen::Index i = 0; i < chart.gains.size(); ++i) {
      chart.sampled_stable(i, j) = boundary.stable_at(chart.gains(i)) ? 1 : 0;
    }
  }
}

}  // namespace

StabilityChart stability_chart(const Eigen::Ref<const Eigen::MatrixXd>& A,
                               const Eigen::Ref<const Eigen::VectorXd>& b,
                               const Eigen::Ref<const Eigen::VectorXd>& f1,
                               const Eigen::Ref<const Eigen::VectorXd>& h1,
                               const Eigen::Ref<const Eigen::VectorXd>& gains,
                               const Eigen::Ref<const Eigen::VectorXd>& delays,
                               const ChartOptions& options) {
  if (gains.size() == 0 || delays.size() == 0) {
    throw InvalidArgument("the chart grid has no points: got " + std::to_string(gains.size()) +
                          " gain(s) and " + std::to_string(delays.size()) +
                          " delay(s); give at least one of each");
  }
  for (Eigen::Index i = 0; i < gains.size(); ++i) {
    detail::require(std::isfinite(gains(i)) && gains(i) != 0.0, "every chart gain",
                    "finite and non-zero (k = 0 leaves no delayed loop)", gains(i));
  }
  for (Eigen::Index j = 0; j < delays.size(); ++j) {
    detail::require_non_negative("every chart delay tau (s)", delays(j));
  }
  detail::require_positive("rate_hz", options.rate_hz);
  limits::check_nodes(options.nodes);
  if (!options.continuous && !options.sampled) {
    throw InvalidArgument(
        "the chart needs the continuous loop, the sampled loop or both; "
        "got neither (continuous = false, sampled = false)");
  }
  const double points = static_cast<double>(gains.size()) * static_cast<double>(delays.size());
  if (options.continuous && points > limits::kMaxChartPoints) {
    throw InvalidArgument("the chart grid of " + std::to_string(gains.size()) + " gains x " +
                          std::to_string(delays.size()) + " delays = " +
                          std::to_string(static_cast<long long>(points)) +
                          " points would need as many collocation eigenproblems; the limit is " +
                          detail::format_number(limits::kMaxChartPoints) +
                          " points (docs/limits.md)");
  }
  if (options.sampled) {
    const double longest = delays.maxCoeff() * options.rate_hz;
    limits::check_delay_samples("the chart's longest delay tau * rate_hz", std::round(longest),
                                static_cast<int>(A.rows()));
  }

  StabilityChart chart;
  chart.gains = gains;
  chart.delays = delays;
  const double tau_max = delays.maxCoeff();
  ZohDiscretization zoh;
  if (options.sampled) {
    zoh = zoh_discretize(A, b, 1.0 / options.rate_hz);
    chart.delay_samples.resize(delays.size());
    for (Eigen::Index j = 0; j < delays.size(); ++j) {
      chart.delay_samples(j) =
          std::max(1, static_cast<int>(std::lround(delays(j) * options.rate_hz)));
    }
  }
  if (options.sampled) sampled_chart(A, b, f1, h1, zoh, chart);
  if (!options.continuous) return chart;

  chart.spectral_abscissa.resize(gains.size(), delays.size());
  if (options.sampled) chart.spectral_radius.resize(gains.size(), delays.size());
  RootOptions ro;
  ro.count = 3;
  // Each gain is one row, independent of the others: rows run on all cores (docs/performance.md).
  std::vector<std::vector<CriticalPoint>> critical(static_cast<std::size_t>(gains.size()));
  auto row = [&](Eigen::Index i) {
    DelayLoop loop;
    loop.A = A;
    loop.b = b;
    loop.f = gains(i) * f1;
    loop.h = gains(i) * h1;
    const detail::PreparedLoop p = detail::prepare(loop);
    CrossingOptions co;
    co.tau_max = tau_max;
    const CrossingAnalysis ca = detail::crossings(p, detail::coefficients(p), co);
    double w = 0.0;
    for (const auto& c : ca.crossings) {
      w = std::max(w, c.omega);
      for (double t : c.delays) {
        if (t <= tau_max) critical[static_cast<std::size_t>(i)].push_back({gains(i), t, c.omega, c.direction});
      }
    }
    for (Eigen::Index j = 0; j < delays.size(); ++j) {
      const double tau = delays(j);
      const int nodes = options.nodes > 0 ? options.nodes : detail::auto_nodes(w, tau);
      chart.spectral_abscissa(i, j) = detail::rightmost(p, tau, nodes, ro).spectral_abscissa;
    }
    if (options.sampled) {
      std::map<int, double> cache;
      for (Eigen::Index j = 0; j < delays.size(); ++j) {
        const int d = chart.delay_samples(j);
        auto it = cache.find(d);
        if (it == cache.end()) {
          it =
              cache.emplace(d, detail::sampled_radius(loop, zoh, p.persistent_original, d, nullptr))
                  .first;
        }
        chart.spectral_radius(i, j) = it->second;
      }
    }
  };
  parallel_for(gains.size(), row);
  for (const auto& row_points : critical) {
    chart.critical.insert(chart.critical.end(), row_points.begin(), row_points.end());
  }
  return chart;
}

}  // namespace flexarm
