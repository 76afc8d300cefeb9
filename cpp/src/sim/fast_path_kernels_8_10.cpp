// The fast path's loop on a step kernel for 8 to 10 modes (fast_path_kernels.hpp).
#include "fast_path_kernels_impl.hpp"

namespace flexarm::detail {

template Bad run_kernel<18>(const Loop&, const StepMap&, Controller&,
                            const Eigen::Ref<const Eigen::VectorXd>&, const TrajectoryView&);
template Bad run_kernel<20>(const Loop&, const StepMap&, Controller&,
                            const Eigen::Ref<const Eigen::VectorXd>&, const TrajectoryView&);
template Bad run_kernel<22>(const Loop&, const StepMap&, Controller&,
                            const Eigen::Ref<const Eigen::VectorXd>&, const TrajectoryView&);

}  // namespace flexarm::detail
