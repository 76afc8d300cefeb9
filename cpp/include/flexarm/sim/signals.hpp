#pragma once
/// @file
/// The signals into the sampled-data loop, each optional and sampled at the control rate
/// (one value per control instant t_k, k = 0..N, held over [t_k, t_k+1)), the measurement
/// noise and the actuator limits (docs/architecture.md; docs/theory.md, Sec. 7). The loop
/// reads them in place: nothing is allocated while it runs.

#include <Eigen/Core>
#include <cstdint>
#include <limits>

#include "flexarm/runtime/measurement.hpp"

namespace flexarm {

/// Gaussian measurement noise: sensor s reads y_s + std[s] n_{k,s}, with n_{k,s} a standard
/// normal drawn by a counter-based generator from (seed, k, s) alone, so a run is
/// reproducible and independent of the thread it runs on.
struct NoiseOptions {
  double std[runtime::kNumSensors] = {};  ///< per sensor, in its unit, finite and >= 0
  std::uint64_t seed = 0;
  bool any() const noexcept;
};

/// The actuator between controller and plant: the commanded torque is clipped to
/// [-saturation, saturation] and then moved towards it by at most rate_limit T per period
/// (from 0 before t = 0). Infinite: no limit.
struct Actuator {
  double saturation = std::numeric_limits<double>::infinity();  ///< N m, > 0
  double rate_limit = std::numeric_limits<double>::infinity();  ///< N m/s, > 0
  bool limits() const noexcept;
};

/// Every optional input of one run. An empty vector is an absent signal; a present one has
/// one sample per control instant (duration * rate + 1).
struct Signals {
  Eigen::VectorXd reference;       ///< hub-angle reference r(t_k), rad
  Eigen::VectorXd reference_rate;  ///< its rate r'(t_k), rad/s (absent: 0)
  /// Its acceleration r''(t_k), rad/s^2, read by a feed-forward (absent: 0).
  Eigen::VectorXd reference_acceleration;
  /// Input shaper weights w_0..w_{L-1} at the control period (flexarm::digitize(), weights
  /// summing to 1): the loop shapes r, r' and r'' by runtime::InputShaper, y_k = sum_j w_j
  /// r_{k-j} with r_{k<0} = r_0, before the controller reads them. Empty: no shaper.
  Eigen::VectorXd shaper_weights;
  Eigen::VectorXd torque_disturbance;  ///< added to the hub torque, N m
  Eigen::VectorXd tip_force;           ///< transverse force at the tip, N (Eq. (7.1))
  NoiseOptions noise;
  Actuator actuator;
  /// The sensors fitted, a runtime::SensorSet; 0: exactly those the controller reads. A
  /// controller must find every sensor it reads among them.
  runtime::SensorSet sensors = 0;

  /// True when the run needs only what the paper's loop has (the fast path).
  bool empty() const noexcept;
};

}  // namespace flexarm
