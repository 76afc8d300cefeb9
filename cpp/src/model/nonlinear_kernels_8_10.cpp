// The nonlinear model's kernels for 8 to 10 modes (nonlinear_kernels.hpp).
#include "nonlinear_kernels_impl.hpp"

namespace flexarm::detail {

template struct NonlinearKernels<8>;
template struct NonlinearKernels<9>;
template struct NonlinearKernels<10>;

}  // namespace flexarm::detail
