// The fast path of a linear plant: the loop on the RK4 step map, on a step kernel
// (step_kernel.hpp; the loop on it in fast_path_kernels.hpp) for 1 to 10 modes, in run_loop
// beyond.
#include <atomic>

#include "fast_path_kernels.hpp"
#include "run_loop.hpp"
#include "step_kernel.hpp"

namespace flexarm::detail {

namespace {

/// Whether the fast path may run on the AVX2 kernel (a test switch: both give the same bits).
std::atomic<bool> avx2_kernel_allowed_flag{true};

/// The fast path at sizes without a kernel (more than 10 modes) or for a read-out whose hub
/// rows are not states: run_loop with the kernels' step arithmetic (step_any_size).
Bad run_any_size(const Loop& loop, const StepMap& map, Controller& active,
                 const Eigen::Ref<const Eigen::VectorXd>& x0, const TrajectoryView& out) {
  Eigen::VectorXd scratch(step_any_size_scratch(x0.size()));
  auto advance = [&](Eigen::VectorXd& x, double u, double, double) {
    step_any_size(map.P, map.G, x, u, scratch);
  };
  auto no_derivative = [](Eigen::VectorXd&, const Eigen::VectorXd&, double, double, double) {};
  return dispatch<Eigen::Dynamic, false>(loop, active, x0, advance, no_derivative, out);
}

}  // namespace

/// x+ = P x + G u on the RK4 step map (docs/theory.md, Eq. (5.1)): 1 to 10 modes on a step
/// kernel, the rest in run_loop, with the same arithmetic on every CPU.
Bad run_fast(const Loop& loop, const StepMap& map, Controller& active,
             const Eigen::Ref<const Eigen::VectorXd>& x0, const TrajectoryView& out) {
  const ReadOut& ro = *loop.read_out;
  if (!hub_outputs_are_states(ro.outputs, ro.hub_angle, ro.hub_rate)) {
    return run_any_size(loop, map, active, x0, out);
  }
  return with_fixed_size(x0.size(), [&](auto size) {
    constexpr int kN = decltype(size)::value;
    if constexpr (kN == Eigen::Dynamic) {
      return run_any_size(loop, map, active, x0, out);
    } else {
      return run_kernel<kN>(loop, map, active, x0, out);
    }
  });
}

bool avx2_kernel_allowed() noexcept {
  return avx2_kernel_allowed_flag.load(std::memory_order_relaxed);
}

void allow_avx2_kernel(bool allowed) noexcept {
  avx2_kernel_allowed_flag.store(allowed, std::memory_order_relaxed);
}

}  // namespace flexarm::detail
