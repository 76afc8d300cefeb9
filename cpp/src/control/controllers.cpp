#include "flexarm/control/delayed_feedback.hpp"
#include "flexarm/control/pd_controller.hpp"
#include "flexarm/control/state_feedback.hpp"
#include "flexarm/core/error.hpp"

namespace flexarm {

namespace {

// The runtime laws check their input without side effects (runtime/error.hpp); the design-side
// classes turn a failed check into InvalidArgument whatever the runtime's exception mode.
void throw_if_error(const runtime::Status& status) {
  if (!status.ok()) throw InvalidArgument(status.message);
}

runtime::Pd checked_pd(double kp, double kd) {
  throw_if_error(runtime::Pd::check(kp, kd));
  return runtime::Pd(kp, kd);
}

using DynamicDfs = runtime::DelayedFeedback<runtime::Dynamic>;
DynamicDfs checked_dfs(double k, int delay_samples) {
  throw_if_error(DynamicDfs::check(k, delay_samples));
  return DynamicDfs(k, delay_samples);
}

using DynamicStateFeedback = runtime::StateFeedback<runtime::Dynamic>;
DynamicStateFeedback checked_state_feedback(const Eigen::Ref<const Eigen::VectorXd>& gain) {
  throw_if_error(DynamicStateFeedback::check(gain.data(), gain.size()));
  return DynamicStateFeedback(gain);
}

}  // namespace

PdController::PdController(double kp, double kd) : law_(checked_pd(kp, kd)) {}

DelayedFeedbackController::DelayedFeedbackController(double k, int delay_samples)
    : law_(checked_dfs(k, delay_samples)) {}

StateFeedbackController::StateFeedbackController(const Eigen::Ref<const Eigen::VectorXd>& gain)
    : law_(checked_state_feedback(gain)) {}

}  // namespace flexarm
