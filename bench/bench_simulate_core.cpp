// The simulation core near its arithmetic limit: the paper's 2 s DFS scenario at 1 kHz, timed
// in C++ (no Python), and the cost per step against the multiply-adds the step must do at the
// machine's measured multiply-add rate. Printed as ratios; run by `make bench`.

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include "flexarm/flexarm.hpp"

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

// Multiply-adds per second of a cache-resident fixed-size 16x16 matrix-vector product, the
// same kind of work as the step, repeated: the machine's practical rate for it.
double measured_fma_rate() {
  Eigen::Matrix<double, 16, 16> P = Eigen::Matrix<double, 16, 16>::Random() * 0.06;
  Eigen::Matrix<double, 16, 1> x = Eigen::Matrix<double, 16, 1>::Random(), y;
  const int iterations = 2000000;
  const double seconds = median_seconds([&] {
    for (int i = 0; i < iterations; ++i) {
      y.noalias() = P * x;
      x = y;  // a dependency chain, as in the simulation
    }
  }, 5);
  if (!x.allFinite()) std::printf("(overflow in the rate loop)\n");
  return 256.0 * iterations / seconds;
}

}  // namespace

int main() {
  const double rate = measured_fma_rate();
  std::printf("measured multiply-add rate (16x16 matrix-vector chain): %.2f G/s\n", rate / 1e9);
  std::printf("%-8s %-9s %12s %12s %14s %10s\n", "modes", "substeps", "run (us)", "ns/step",
              "limit ns/step", "ratio");
  for (int n_modes : {2, 10}) {
    const flexarm::AmmModel model(flexarm::BeamParameters{}, flexarm::AmmOptions{n_modes});
    const int nx = model.n_states();
    Eigen::VectorXd x0 = Eigen::VectorXd::Zero(nx);
    x0(2) = 1e-3;
    x0(n_modes + 2) = 1e-5;
    const int substeps = n_modes > 2 ? 2 : 1;  // 10 modes reach 828 Hz: RK4 needs 2 per ms
    const flexarm::SimulationOptions options{1000.0, 2.0, substeps};
    const flexarm::DelayedFeedbackController dfs(55.0, 5);
    const double seconds = median_seconds([&] {
      const auto r = flexarm::simulate(model, dfs, x0, options);
      if (!r.states.allFinite()) std::printf("diverged\n");
    }, 200);
    const double steps = 2000.0;
    // per step: P x (nx^2), G u (nx), outputs C x (4 nx), the DFS law (2)
    const double fmas = nx * nx + nx + 4.0 * nx + 2.0;
    const double limit_ns = fmas / rate * 1e9;
    const double ns = seconds / steps * 1e9;
    std::printf("%-8d %-9d %12.1f %12.1f %14.2f %10.1f\n", n_modes, substeps, seconds * 1e6, ns,
                limit_ns, ns / limit_ns);
  }
  std::printf("(run: one simulate() call of the paper's 2 s DFS scenario, 2001 samples, set-up "
              "included; ratio: cost per step over its multiply-adds at the measured rate)\n");
  return 0;
}
