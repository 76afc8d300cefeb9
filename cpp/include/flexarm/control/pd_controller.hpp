#pragma once
/// @file
/// Collocated PD feedback on hub angle and hub velocity (paper Sec. 4.3).

namespace flexarm {

/// u = -(kp theta + kd theta') (paper Sec. 4.3; defaults are the paper's Ziegler-Nichols
/// gains Kp = 1.2, Kd = 0.8). Regulates the hub to theta = 0.
class PdController {
 public:
  /// @throws InvalidArgument if a gain is not finite.
  PdController(double kp, double kd);

  double kp() const noexcept { return kp_; }
  double kd() const noexcept { return kd_; }

  void reset() noexcept {}
  /// Torque in N m from theta (rad) and theta' (rad/s).
  double step(double theta, double theta_dot) const noexcept {
    return -(kp_ * theta + kd_ * theta_dot);
  }

 private:
  double kp_, kd_;
};

}  // namespace flexarm
