// The nonlinear model's kernels for 1 to 7 modes (nonlinear_kernels.hpp).
#include "nonlinear_kernels_impl.hpp"

namespace flexarm::detail {

template struct NonlinearKernels<1>;
template struct NonlinearKernels<2>;
template struct NonlinearKernels<3>;
template struct NonlinearKernels<4>;
template struct NonlinearKernels<5>;
template struct NonlinearKernels<6>;
template struct NonlinearKernels<7>;

}  // namespace flexarm::detail
