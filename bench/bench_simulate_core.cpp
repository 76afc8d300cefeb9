// The simulation core near its arithmetic limit: the paper's 2 s DFS scenario at 1 kHz, timed
// in C++ (no Python), and the cost per step against the multiply-adds the step must do at the
// machine's measured multiply-add rate. Printed as ratios; run by `make bench`.
//
// The baseline: a plain loop written here on the same fixed-size RK4 step map, doing what the
// paper's loop must (DFS law, store x, u and C x), with none of flexarm's generality (plants,
// signals, the controller list). flexarm / baseline, measured in the same run, is what the
// open loop of issue 12 may cost on the fast path (docs/performance.md).

#include <Eigen/Core>
#if defined(__x86_64__)
#include <immintrin.h>
#endif
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

#include "flexarm/flexarm.hpp"
#include "flexarm/sim/batch.hpp"
#include "flexarm/sim/batch_metrics.hpp"

namespace {

using Clock = std::chrono::steady_clock;

template <class F>
double median_seconds(F&& f, int repeats) {
  std::vector<double> t(static_cast<std::size_t>(repeats));
  for (auto& s : t) {
    const auto start = Clock::now();
    f();
    s = std::chrono::duration<double>(Clock::now() - start).count();
  }
  std::nth_element(t.begin(), t.begin() + repeats / 2, t.end());
  return t[static_cast<std::size_t>(repeats / 2)];
}

// Medians of f and g timed alternately, so that a change in the machine's load (other
// processes) affects both alike and their ratio stays meaningful.
template <class F, class G>
std::pair<double, double> paired_median_seconds(F&& f, G&& g, int repeats) {
  std::vector<double> a(static_cast<std::size_t>(repeats)), b(a.size());
  for (int i = 0; i < repeats; ++i) {
    auto start = Clock::now();
    f();
    a[static_cast<std::size_t>(i)] = std::chrono::duration<double>(Clock::now() - start).count();
    start = Clock::now();
    g();
    b[static_cast<std::size_t>(i)] = std::chrono::duration<double>(Clock::now() - start).count();
  }
  std::nth_element(a.begin(), a.begin() + repeats / 2, a.end());
  std::nth_element(b.begin(), b.begin() + repeats / 2, b.end());
  return {a[static_cast<std::size_t>(repeats / 2)], b[static_cast<std::size_t>(repeats / 2)]};
}

// Multiply-adds per second at the machine's full throughput for the step's kind of work: a
// multiply and a separate add (the build has no FMA), on eight independent chains so that no
// latency is waited on, four doubles wide where the CPU has AVX2 (as the step kernel), two
// otherwise.
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
__attribute__((target("avx2"))) double avx2_peak_rate() {
  __m256d acc[8];
  for (int i = 0; i < 8; ++i) acc[i] = _mm256_set1_pd(1.0 + i * 1e-3);
  const __m256d a = _mm256_set1_pd(0.999999), b = _mm256_set1_pd(1e-7);
  const long iterations = 20000000;
  const auto start = Clock::now();
  for (long n = 0; n < iterations; ++n) {
    for (auto& x : acc) x = _mm256_add_pd(_mm256_mul_pd(x, a), b);
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  double sink = 0.0, lanes[4];
  for (const auto& x : acc) _mm256_storeu_pd(lanes, x), sink += lanes[0];
  if (!std::isfinite(sink)) std::printf("(overflow in the rate loop)\n");
  return 8.0 * 4.0 * iterations / seconds;
}
#endif

double peak_rate() {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  if (__builtin_cpu_supports("avx2")) return avx2_peak_rate();
#endif
  double acc[8] = {1, 1, 1, 1, 1, 1, 1, 1};
  const long iterations = 20000000;
  const auto start = Clock::now();
  for (long n = 0; n < iterations; ++n) {
    for (double& x : acc) x = x * 0.999999 + 1e-7;
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  if (!std::isfinite(acc[0] + acc[7])) std::printf("(overflow in the rate loop)\n");
  return 8.0 * iterations / seconds;
}

// The plain loop: set-up (the step map) included, as in simulate().
template <int N>
double baseline_run(const flexarm::AmmModel& model, const Eigen::VectorXd& x0, int substeps,
                    Eigen::MatrixXd& states, Eigen::VectorXd& control, Eigen::MatrixXd& outputs) {
  using Vector = Eigen::Matrix<double, N, 1>;
  const flexarm::StateSpace& ss = model.state_space();
  const flexarm::StepMap map = flexarm::rk4_step_map(ss.A, ss.B.col(0), 1e-3 / substeps, substeps);
  const Eigen::Matrix<double, N, N> P = map.P;
  const Vector G = map.G;
  const Eigen::Matrix<double, 4, N> C = ss.C;
  Vector x = x0, next;
  double past[5];
  for (double& p : past) p = x(0);
  for (int k = 0; k <= 2000; ++k) {
    const double delayed = past[k % 5];
    past[k % 5] = x(0);
    const double u = -55.0 * (x(0) - delayed);
    states.col(k) = x;
    outputs.col(k) = C * x;
    control(k) = u;
    next.noalias() = P * x;
    x = next + G * u;
  }
  return x(0);
}

// The loop alone, ns a step: batches of 8 runs of 4 s and of 1 ms into buffers that stay in
// cache, one thread; the difference per step removes the set-up (docs/performance.md).
double loop_ns_per_step(const flexarm::AmmModel& model, const Eigen::VectorXd& x0, int substeps) {
  auto per_run = [&](double duration) {
    const flexarm::SimulationOptions options{1000.0, duration, substeps};
    std::vector<flexarm::BatchItem> items(8);
    for (auto& item : items) {
      item.model = &model;
      item.controller = flexarm::DelayedFeedbackController(55.0, 5);
      item.x0 = x0;
    }
    const auto samples = static_cast<std::size_t>(flexarm::sample_count(options));
    std::vector<double> outputs(items.size() * samples * 4), control(items.size() * samples);
    const flexarm::BatchOutputs out{outputs.data(), control.data()};
    return median_seconds([&] { flexarm::simulate_batch(items, options, out, 1); }, 101) / 8.0;
  };
  return (per_run(4.0) - per_run(0.001)) / 3999.0 * 1e9;
}

// The paper's DFS scenario for `count` gains from 1 to 100 N m/rad.
std::vector<flexarm::BatchItem> dfs_items(const flexarm::AmmModel& model, int count) {
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(model.n_states());
  x0(2) = 1e-3;
  x0(4) = 1e-5;
  std::vector<flexarm::BatchItem> items(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    items[static_cast<std::size_t>(i)].model = &model;
    items[static_cast<std::size_t>(i)].controller =
        flexarm::DelayedFeedbackController(1.0 + 99.0 * i / std::max(1, count - 1), 5);
    items[static_cast<std::size_t>(i)].x0 = x0;
  }
  return items;
}

// Batches of the paper's scenario: 10,000 runs into one set of buffers (the trajectories, 80
// kB a run, go to main memory: written once here beforehand, as numpy's allocation is not
// counted), the same 10,000 as 100 calls of 100 runs into buffers that stay in cache (the
// simulation alone), the same 10,000 with their metrics computed in the batch (each worker's
// trajectories in an 8-run scratch; what a study runs), and a million runs as 100 calls of
// 10,000 into reused buffers.
void batches() {
  const flexarm::AmmModel model(flexarm::BeamParameters{}, flexarm::AmmOptions{2});
  const flexarm::SimulationOptions options{1000.0, 2.0, 1};
  const auto big = dfs_items(model, 10000);
  const auto small = dfs_items(model, 100);
  std::vector<double> outputs(big.size() * 2001 * 4, 0.0), control(big.size() * 2001, 0.0);
  const flexarm::BatchOutputs out{outputs.data(), control.data()};
  const Eigen::VectorXd from = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(big.size()));
  std::vector<flexarm::BatchStatus> statuses;
  std::printf("\nbatches of the paper's DFS scenario (2 s at 1 kHz, k from 1 to 100 N m/rad):\n");
  std::printf("%-58s %8s %12s %12s\n", "what", "threads", "time (ms)", "us per run");
  for (int threads : {1, 2}) {
    const double t =
        median_seconds([&] { flexarm::simulate_batch(big, options, out, threads); }, 5);
    std::printf("%-58s %8d %12.1f %12.2f\n", "10,000 runs, one call (trajectories to memory)",
                threads, t * 1e3, t / 1e4 * 1e6);
    const double c = median_seconds(
        [&] {
          for (int r = 0; r < 100; ++r) flexarm::simulate_batch(small, options, out, threads);
        },
        5);
    std::printf("%-58s %8d %12.1f %12.2f\n",
                "10,000 runs, 100 calls of 100 (trajectories in cache)", threads, c * 1e3,
                c / 1e4 * 1e6);
    const double mt = median_seconds(
        [&] { flexarm::simulate_batch_metrics(big, from, options, {}, statuses, threads); }, 5);
    std::printf("%-58s %8d %12.1f %12.2f\n",
                "10,000 runs, metrics in the batch (simulate_batch_metrics)", threads, mt * 1e3,
                mt / 1e4 * 1e6);
  }
  const auto start = Clock::now();
  for (int r = 0; r < 100; ++r) flexarm::simulate_batch(big, options, out, 2);
  const double m = std::chrono::duration<double>(Clock::now() - start).count();
  std::printf("%-58s %8d %12.1f %12.2f\n", "1,000,000 runs, 100 calls of 10,000 (no metrics)", 2,
              m * 1e3, m / 1e6 * 1e6);
}

}  // namespace

int main() {
  const double rate = peak_rate();
  std::printf("measured multiply-add rate (independent multiplies and adds, no FMA): %.2f G/s\n",
              rate / 1e9);
  std::printf("%-8s %-9s %12s %12s %14s %10s %14s %16s\n", "modes", "substeps", "run (us)",
              "ns/step", "limit ns/step", "ratio", "baseline (us)", "flexarm/baseline");
  double loop_ns[2] = {};
  for (int n_modes : {2, 10}) {
    const flexarm::AmmModel model(flexarm::BeamParameters{}, flexarm::AmmOptions{n_modes});
    const int nx = model.n_states();
    Eigen::VectorXd x0 = Eigen::VectorXd::Zero(nx);
    x0(2) = 1e-3;
    x0(n_modes + 2) = 1e-5;
    const int substeps = n_modes > 2 ? 2 : 1;  // 10 modes reach 828 Hz: RK4 needs 2 per ms
    const flexarm::SimulationOptions options{1000.0, 2.0, substeps};
    const flexarm::DelayedFeedbackController dfs(55.0, 5);
    Eigen::MatrixXd states(nx, 2001), outputs(4, 2001);
    Eigen::VectorXd control(2001);
    double sink = 0.0;
    const auto [seconds, base] = paired_median_seconds(
        [&] {
          const auto r = flexarm::simulate(model, dfs, x0, options);
          if (!r.states.allFinite()) std::printf("diverged\n");
        },
        [&] {
          sink += n_modes == 2 ? baseline_run<6>(model, x0, substeps, states, control, outputs)
                               : baseline_run<22>(model, x0, substeps, states, control, outputs);
        },
        1000);
    if (!std::isfinite(sink)) std::printf("baseline diverged\n");
    const double steps = 2000.0;
    // per step: the step with its two carried outputs, [P; C_w P] x ((nx + 2) nx) and
    // [G; C_w G] u (nx + 2), and the DFS law (2); step_kernel.hpp
    const double fmas = (nx + 2.0) * nx + (nx + 2.0) + 2.0;
    const double limit_ns = fmas / rate * 1e9;
    const double ns = seconds / steps * 1e9;
    std::printf("%-8d %-9d %12.1f %12.1f %14.2f %10.1f %14.1f %16.2f\n", n_modes, substeps,
                seconds * 1e6, ns, limit_ns, ns / limit_ns, base * 1e6, seconds / base);
    loop_ns[n_modes == 2 ? 0 : 1] = loop_ns_per_step(model, x0, substeps);
  }
  std::printf(
      "the loop alone (runs of 4 s less runs of 1 ms, batches of 8 in cache): %.2f ns a "
      "step at 2 modes, %.2f at 10\n",
      loop_ns[0], loop_ns[1]);
  std::printf(
      "(run: one simulate() call of the paper's 2 s DFS scenario, 2001 samples, set-up "
      "included; ratio: cost per step over its multiply-adds at the measured rate; "
      "baseline: a plain fixed-size step-map loop written in this bench, same run)\n");
  batches();
  return 0;
}
