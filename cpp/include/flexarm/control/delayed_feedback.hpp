#pragma once
/// @file
/// Delayed feedback signal (DFS) controller (paper Eq. (8) and Sec. 4.1).

#include "flexarm/control/delay_line.hpp"
#include "flexarm/runtime/delayed_feedback.hpp"

namespace flexarm {

/// u(t_k) = -k (y(t_k) - y(t_k - d T)) with d whole samples of period T. The paper writes
/// Eq. (8) as u = k (y - y_tau) but uses u = -55 (theta(t) - theta(t - 0.005)) and
/// Eq. (10) with + k B C (1 - e^{-s tau}), i.e. the negative sign; flexarm uses that.
/// Pre-history: y(t) = y(0) for t < 0 (the arm at rest before t = 0), so u(0) = 0.
/// The law is runtime::DelayedFeedback<runtime::Dynamic> (runtime/delayed_feedback.hpp); this
/// class always throws on bad input.
class DelayedFeedbackController {
 public:
  /// @param k gain, N m/rad, finite and != 0. @param delay_samples d >= 1.
  /// @throws InvalidArgument for a bad gain or delay.
  DelayedFeedbackController(double k, int delay_samples);

  double gain() const noexcept { return law_.gain(); }
  int delay_samples() const noexcept { return law_.delay_samples(); }

  /// Restarts with the pre-history y(t) = y0 for t < 0.
  void reset(double y0) noexcept { law_.reset(y0); }
  /// Torque in N m from the measured output y(t_k) (rad).
  double step(double y) noexcept { return law_.step(y); }

 private:
  runtime::DelayedFeedback<runtime::Dynamic> law_;
};

}  // namespace flexarm
