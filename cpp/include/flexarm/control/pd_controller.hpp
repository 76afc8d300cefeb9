#pragma once
/// @file
/// Collocated PD feedback on hub angle and hub velocity (paper Sec. 4.3).

#include "flexarm/runtime/pd.hpp"

namespace flexarm {

/// u = -(kp theta + kd theta') (paper Sec. 4.3; defaults are the paper's Ziegler-Nichols
/// gains Kp = 1.2, Kd = 0.8). Regulates the hub to theta = 0. The law is runtime::Pd
/// (runtime/pd.hpp); this class always throws on bad input, whatever the runtime's build mode.
class PdController {
 public:
  /// @throws InvalidArgument if a gain is not finite.
  PdController(double kp, double kd);

  double kp() const noexcept { return law_.kp(); }
  double kd() const noexcept { return law_.kd(); }

  void reset() noexcept {}
  /// Torque in N m from theta (rad) and theta' (rad/s).
  double step(double theta, double theta_dot) const noexcept { return law_.step(theta, theta_dot); }

 private:
  runtime::Pd law_;
};

}  // namespace flexarm
