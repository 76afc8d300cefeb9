#pragma once
/// @file
/// Private to the loop (cpp/src/sim): the sampled-data loop run_loop() and what simulate.cpp
/// (set-up, general plants, the full path) and fast_path.cpp (linear plants on the step map)
/// share to run it. Not installed.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "flexarm/runtime/input_shaper.hpp"
#include "flexarm/sim/plant.hpp"
#include "flexarm/sim/step_map.hpp"
#include "loop_internal.hpp"

namespace flexarm::detail {

/// The sensors of the fast path: read straight from the state.
constexpr SensorSet kDirectSensors =
    runtime::sensor_bit(Sensor::HubAngle) | runtime::sensor_bit(Sensor::HubRate);

/// What the loop reads besides the plant and controller, fixed before it runs.
struct Loop {
  const ReadOut* read_out = nullptr;
  const Signals* signals = nullptr;
  SensorSet fitted = 0;
  Eigen::Index n_steps = 0;
  double period = 0.0;
  double bound = std::numeric_limits<double>::max();  ///< on |x|_inf; inf and NaN fail it too
};

/// How the first bad sample was found.
struct Bad {
  Eigen::Index sample = -1;  ///< -1: none
  bool finite = true;        ///< the bad sample is finite but past the bound
};

/// |x|_inf <= bound, false for a NaN or infinite entry.
template <class Vector>
bool within(const Vector& x, double bound) noexcept {
  return x.cwiseAbs().template maxCoeff<Eigen::PropagateNaN>() <= bound;
}

/// Searches the stored samples 0..last for the first whose state is past the bound (or not
/// finite) or whose control is not finite; last + 1 if none is.
inline Bad first_bad(const TrajectoryView& out, Eigen::Index n, Eigen::Index last, double bound) {
  for (Eigen::Index k = 0; k <= last; ++k) {
    const Eigen::Map<const Eigen::VectorXd> x(out.states + k * n, n);
    const bool state_ok = within(x, bound);
    if (!state_ok || !std::isfinite(out.control[k])) {
      return {k, x.allFinite() && std::isfinite(out.control[k])};
    }
  }
  return {last + 1, true};
}

/// The sampled-data loop. At each sample k the sensors are read from x_k, the controller
/// gives u_k, x_k, u_k, C x_k (and y_k) are stored and `advance(x, u, w, t)` moves the plant
/// over one period with u and w held.
///   Full = false: the paper's loop (the fast path): the hub sensors read straight from a
///   state of N entries fixed at compile time where possible, no signals, no actuator.
///   Full = true: the measurement model, noise, reference, disturbances and actuator.
/// Returns the first sample past the bound or not finite (Bad::sample -1 if none).
template <int N, bool Full, class Law, class Advance, class Derivative>
Bad run_loop(const Loop& loop, Law& law, const Eigen::Ref<const Eigen::VectorXd>& x0,
             Advance&& advance, Derivative&& derivative, const TrajectoryView& out) {
  using Vector = Eigen::Matrix<double, N, 1>;
  const Eigen::Index n = x0.size();
  const ReadOut& ro = *loop.read_out;
  const Eigen::Matrix<double, kNumOutputs, N> C = ro.outputs;
  const int i_theta = ro.hub_angle, i_rate = ro.hub_rate;
  Vector x = x0;
  runtime::Measurement y;
  if (law.needs().full_state) {
    y.x = x.data();
    y.n_states = static_cast<int>(n);
  }
  // Full path only: the sensors fitted, the held inputs of the last period (for the
  // accelerometer) and the actuator's last output.
  int fitted[runtime::kNumSensors] = {};
  int n_fitted = 0;
  bool reads_rate = false;
  for (int s = 0; s < runtime::kNumSensors; ++s) {
    if ((loop.fitted >> s) & 1u) {
      fitted[n_fitted++] = s;
      reads_rate = reads_rate || !ro.sensor_rates.row(s).isZero(0.0);
    }
  }
  Vector xdot(n);
  double u_held = 0.0, w_held = 0.0, u_last = 0.0;
  const Signals* sig = loop.signals;
  const double max_step = Full ? sig->actuator.rate_limit * loop.period : 0.0;
  // Full path only: the input shaper, one block each for r, r' and r'' (the same weights, so
  // the shaped rate and acceleration are those of the shaped angle), built before the loop.
  std::optional<runtime::InputShaper<runtime::Dynamic>> shapers[3];
  if constexpr (Full) {
    if (sig->shaper_weights.size() != 0) {
      for (auto& shaper : shapers) shaper.emplace(sig->shaper_weights);
    }
  }
  // Full path only: the commands computed but not yet applied (the computation delay), a
  // ring of delay_samples entries, allocated here and only read and written in the loop.
  std::vector<double> pending(Full ? static_cast<std::size_t>(sig->actuator.delay_samples) : 0,
                              0.0);
  std::size_t next_pending = 0;

  // Periodic checks: a state past the bound (or non-finite) stays so under a growing map,
  // so checking every 64 steps and at the end finds every divergence on the fast path; the
  // exact first sample is searched only then.
  constexpr Eigen::Index kCheckEvery = Full ? 1 : 64;
  Eigen::Index written = loop.n_steps;
  bool diverged = false;
  for (Eigen::Index k = 0;; ++k) {
    const double t = static_cast<double>(k) * loop.period;
    runtime::Reference r;
    if constexpr (Full) {
      if (reads_rate) derivative(xdot, x, u_held, w_held, t);
      for (int j = 0; j < n_fitted; ++j) {
        const int s = fitted[j];
        double v = ro.sensors.row(s).dot(x);
        if (reads_rate) v += ro.sensor_rates.row(s).dot(xdot);
        if (sig->noise.std[s] != 0.0) {
          v += sig->noise.std[s] * detail::counter_normal(sig->noise.seed,
                                                          static_cast<std::uint64_t>(k),
                                                          static_cast<std::uint64_t>(s));
        }
        if (const double q = sig->quantization.step[s]; q != 0.0) v = q * std::round(v / q);
        y.y[s] = v;
      }
      if (sig->reference.size() != 0) r.angle = sig->reference(k);
      if (sig->reference_rate.size() != 0) r.rate = sig->reference_rate(k);
      if (sig->reference_acceleration.size() != 0) {
        r.acceleration = sig->reference_acceleration(k);
      }
      if (shapers[0]) {
        double* parts[3] = {&r.angle, &r.rate, &r.acceleration};
        for (int i = 0; i < 3; ++i) {
          if (k == 0) shapers[i]->reset(*parts[i]);  // at rest at r_0 before the run
          *parts[i] = shapers[i]->step(*parts[i]);
        }
      }
    } else {
      y.y[static_cast<int>(Sensor::HubAngle)] = x(i_theta);
      y.y[static_cast<int>(Sensor::HubRate)] = x(i_rate);
    }
    if (k == 0) law.reset(y);
    double u = law.step(y, r);
    if constexpr (Full) {
      if (!pending.empty()) {  // apply the command of delay_samples periods ago
        std::swap(u, pending[next_pending]);
        next_pending = (next_pending + 1) % pending.size();
      }
      u = std::clamp(u, -sig->actuator.saturation, sig->actuator.saturation);
      if (std::isfinite(max_step)) u = std::clamp(u, u_last - max_step, u_last + max_step);
      u_last = u;
      if (out.measurements != nullptr) {
        std::copy(y.y, y.y + runtime::kNumSensors, out.measurements + k * runtime::kNumSensors);
      }
    }
    Eigen::Map<Vector>(out.states + k * n, n) = x;
    Eigen::Map<Eigen::Matrix<double, kNumOutputs, 1>>(out.outputs + k * kNumOutputs) = C * x;
    out.control[k] = u;
    if (k == loop.n_steps) {
      diverged = !within(x, loop.bound) || !std::isfinite(u);
      break;
    }
    if constexpr (Full) {
      u_held = u + (sig->torque_disturbance.size() != 0 ? sig->torque_disturbance(k) : 0.0);
      w_held = sig->tip_force.size() != 0 ? sig->tip_force(k) : 0.0;
      advance(x, u_held, w_held, t);
    } else {
      advance(x, u, 0.0, t);
    }
    if (k % kCheckEvery == 0 && !within(x, loop.bound)) {
      written = k;
      diverged = true;
      break;
    }
  }
  if (!diverged) return {};
  return first_bad(out, n, written, loop.bound);
}

/// The law as the loop of N states runs it: itself, or for state feedback its fixed-size
/// runtime form (the gain unrolled against the fixed-size state, as firmware would run it).
template <int N, class Law>
decltype(auto) sized(Law& law) {
  if constexpr (N != Eigen::Dynamic && std::is_same_v<Law, StateFeedbackController>) {
    return runtime::StateFeedback<N>(law.gain());
  } else {
    return (law);
  }
}

/// run_loop() with the controller dispatched once, outside the loop: the one visit of the
/// law list that the loop needs.
template <int N, bool Full, class Advance, class Derivative>
Bad dispatch(const Loop& loop, Controller& active, const Eigen::Ref<const Eigen::VectorXd>& x0,
             Advance&& advance, Derivative&& derivative, const TrajectoryView& out) {
  return std::visit(
      [&](auto& law) {
        auto&& runnable = sized<N>(law);
        return run_loop<N, Full>(loop, runnable, x0, advance, derivative, out);
      },
      active);
}

/// `run(std::integral_constant<int, N>{})` with N the state count fixed at compile time for
/// 1..10 modes (4..22 states); Eigen::Dynamic for anything else.
template <class Run>
Bad with_fixed_size(Eigen::Index n_states, Run&& run) {
  switch (n_states) {
    case 4:
      return run(std::integral_constant<int, 4>{});
    case 6:
      return run(std::integral_constant<int, 6>{});
    case 8:
      return run(std::integral_constant<int, 8>{});
    case 10:
      return run(std::integral_constant<int, 10>{});
    case 12:
      return run(std::integral_constant<int, 12>{});
    case 14:
      return run(std::integral_constant<int, 14>{});
    case 16:
      return run(std::integral_constant<int, 16>{});
    case 18:
      return run(std::integral_constant<int, 18>{});
    case 20:
      return run(std::integral_constant<int, 20>{});
    case 22:
      return run(std::integral_constant<int, 22>{});
    default:
      return run(std::integral_constant<int, Eigen::Dynamic>{});
  }
}

/// The fast path of a linear plant on its RK4 step map (fast_path.cpp).
Bad run_fast(const Loop& loop, const StepMap& map, Controller& active,
             const Eigen::Ref<const Eigen::VectorXd>& x0, const TrajectoryView& out);

}  // namespace flexarm::detail
