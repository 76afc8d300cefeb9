#pragma once
// Private to the fast path (cpp/src/sim): the loop on a step kernel for N states, one
// instantiation per state count of 1..10 modes. Defined in fast_path_kernels_impl.hpp and
// instantiated in fast_path_kernels_*.cpp by ranges of N, so that the sizes compile in
// parallel. Not installed.

#include <Eigen/Core>

#include "run_loop.hpp"

namespace flexarm::detail {

/// The fast path for N states on a step kernel (step_kernel.hpp), the AVX2 one where the CPU
/// has it and allow_avx2_kernel() allows it.
template <int N>
Bad run_kernel(const Loop& loop, const StepMap& map, Controller& active,
               const Eigen::Ref<const Eigen::VectorXd>& x0, const TrajectoryView& out);

/// Whether the fast path may run on the AVX2 kernel (allow_avx2_kernel, fast_path.cpp).
bool avx2_kernel_allowed() noexcept;

}  // namespace flexarm::detail
