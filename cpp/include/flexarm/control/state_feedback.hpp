#pragma once
/// @file
/// Full-state feedback u = -K x (paper Sec. 4.2, Eq. (17)).

#include <Eigen/Core>

#include "flexarm/runtime/state_feedback.hpp"

namespace flexarm {

/// u = -K x with a fixed gain row, e.g. an LQR gain. The state ordering is the model's
/// (AmmModel: [theta, q, theta', q']). The law is runtime::StateFeedback<runtime::Dynamic>
/// (runtime/state_feedback.hpp; fixed-size ones for firmware are there too); this class always
/// throws on bad input.
class StateFeedbackController {
 public:
  /// @param gain K, length n_states, finite. @throws InvalidArgument otherwise.
  explicit StateFeedbackController(const Eigen::Ref<const Eigen::VectorXd>& gain);

  const Eigen::VectorXd& gain() const noexcept { return law_.gain(); }

  void reset() noexcept {}
  /// Torque in N m. x must have gain().size() entries (checked in debug builds only).
  double step(const Eigen::Ref<const Eigen::VectorXd>& x) const noexcept { return law_.step(x); }

 private:
  runtime::StateFeedback<runtime::Dynamic> law_;
};

}  // namespace flexarm
