// The fast path's loop on a step kernel for 1 to 7 modes (fast_path_kernels.hpp).
#include "fast_path_kernels_impl.hpp"

namespace flexarm::detail {

template Bad run_kernel<4>(const Loop&, const StepMap&, Controller&,
                           const Eigen::Ref<const Eigen::VectorXd>&, const TrajectoryView&);
template Bad run_kernel<6>(const Loop&, const StepMap&, Controller&,
                           const Eigen::Ref<const Eigen::VectorXd>&, const TrajectoryView&);
template Bad run_kernel<8>(const Loop&, const StepMap&, Controller&,
                           const Eigen::Ref<const Eigen::VectorXd>&, const TrajectoryView&);
template Bad run_kernel<10>(const Loop&, const StepMap&, Controller&,
                            const Eigen::Ref<const Eigen::VectorXd>&, const TrajectoryView&);
template Bad run_kernel<12>(const Loop&, const StepMap&, Controller&,
                            const Eigen::Ref<const Eigen::VectorXd>&, const TrajectoryView&);
template Bad run_kernel<14>(const Loop&, const StepMap&, Controller&,
                            const Eigen::Ref<const Eigen::VectorXd>&, const TrajectoryView&);
template Bad run_kernel<16>(const Loop&, const StepMap&, Controller&,
                            const Eigen::Ref<const Eigen::VectorXd>&, const TrajectoryView&);

}  // namespace flexarm::detail
