#include <cmath>

#include "flexarm/control/delayed_feedback.hpp"
#include "flexarm/control/pd_controller.hpp"
#include "flexarm/control/state_feedback.hpp"
#include "flexarm/core/error.hpp"

namespace flexarm {

PdController::PdController(double kp, double kd) : kp_(kp), kd_(kd) {
  detail::require(std::isfinite(kp), "pd.kp", "finite", kp);
  detail::require(std::isfinite(kd), "pd.kd", "finite", kd);
}

DelayedFeedbackController::DelayedFeedbackController(double k, int delay_samples)
    : k_(k), line_(delay_samples) {
  detail::require(std::isfinite(k) && k != 0.0, "dfs.k", "finite and non-zero", k);
}

StateFeedbackController::StateFeedbackController(const Eigen::Ref<const Eigen::VectorXd>& gain)
    : gain_(gain) {
  if (gain_.size() == 0) throw InvalidArgument("state feedback gain K must not be empty");
  for (Eigen::Index i = 0; i < gain_.size(); ++i) {
    if (!std::isfinite(gain_(i))) {
      throw InvalidArgument("state feedback gain K[" + std::to_string(i) +
                            "] must be finite, got " + detail::format_number(gain_(i)));
    }
  }
}

}  // namespace flexarm
