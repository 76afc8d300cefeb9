#pragma once
/// @file
/// What a controller sees at a control instant: the sensor readings y (and the full state x
/// only for laws declared full-state) and the reference r(t). Every law's step() takes these
/// two, so one loop, one variant and one visitor serve every law (docs/architecture.md).
/// Fixed size, no allocation.

namespace flexarm::runtime {

/// The sensors of the arm, indices into Measurement::y (docs/theory.md, Sec. 7).
enum class Sensor : int {
  HubAngle = 0,         ///< hub encoder theta, rad
  HubRate = 1,          ///< hub rate theta', rad/s
  TipDeflection = 2,    ///< elastic tip deflection w(L) = sum phi_i(L) q_i, m
  RootStrain = 3,       ///< surface strain at the root (h / 2) w''(0), dimensionless
  TipAcceleration = 4,  ///< total tip acceleration L theta'' + w''(L, t) (d^2/dt^2), m/s^2
};
inline constexpr int kNumSensors = 5;

/// A set of sensors, bit i for Sensor i.
using SensorSet = unsigned;
constexpr SensorSet sensor_bit(Sensor s) noexcept { return 1u << static_cast<int>(s); }
inline constexpr SensorSet kAllSensors = (1u << kNumSensors) - 1u;

/// The readings of one control instant. y holds the fitted sensors (the others are 0); x is
/// the true state (the model's ordering, AmmModel: [theta, q_1..q_n, theta', q_1'..q_n']) for
/// a law that declares itself full-state, and null for every other law.
struct Measurement {
  double y[kNumSensors] = {};
  const double* x = nullptr;
  int n_states = 0;  ///< entries of x

  double operator[](Sensor s) const noexcept { return y[static_cast<int>(s)]; }
};

/// The hub-angle reference r(t_k), rad, its rate r'(t_k), rad/s, and its acceleration
/// r''(t_k), rad/s^2, for a feed-forward (all 0: regulation).
struct Reference {
  double angle = 0.0;
  double rate = 0.0;
  double acceleration = 0.0;
};

/// What a law reads: the sensors it needs, and whether it needs the full state.
struct Needs {
  SensorSet sensors = 0;
  bool full_state = false;
};

}  // namespace flexarm::runtime
