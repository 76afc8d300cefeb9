#pragma once
/// @file
/// Full-state feedback u = -K x (paper Sec. 4.2, Eq. (17)).

#include <Eigen/Core>

namespace flexarm {

/// u = -K x with a fixed gain row, e.g. an LQR gain. The state ordering is the model's
/// (AmmModel: [theta, q, theta', q']).
class StateFeedbackController {
 public:
  /// @param gain K, length n_states, finite. @throws InvalidArgument otherwise.
  explicit StateFeedbackController(const Eigen::Ref<const Eigen::VectorXd>& gain);

  const Eigen::VectorXd& gain() const noexcept { return gain_; }

  void reset() noexcept {}
  /// Torque in N m. x must have gain().size() entries (checked in debug builds only).
  double step(const Eigen::Ref<const Eigen::VectorXd>& x) const noexcept {
    return -gain_.dot(x);
  }

 private:
  Eigen::VectorXd gain_;
};

}  // namespace flexarm
