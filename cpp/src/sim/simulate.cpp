#include "flexarm/sim/simulate.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "flexarm/core/error.hpp"
#include "flexarm/core/limits.hpp"
#include "flexarm/runtime/input_shaper.hpp"
#include "flexarm/sim/cvode_integrator.hpp"
#include "flexarm/sim/rk4_stability.hpp"
#include "flexarm/sim/step_map.hpp"
#include "loop_internal.hpp"
#include "step_kernel.hpp"

namespace flexarm {

namespace {

using runtime::sensor_bit;

void validate_options(const SimulationOptions& options) {
  detail::require_positive("rate_hz", options.rate_hz);
  detail::require_positive("duration_s", options.duration_s);
  detail::require(options.substeps >= 1, "substeps", "an integer >= 1", options.substeps);
  detail::require(options.duration_s * options.rate_hz >= 1.0, "duration_s * rate_hz",
                  "at least 1 sample", options.duration_s * options.rate_hz);
  limits::check_run_size(options.duration_s, options.rate_hz, options.substeps);
  detail::require(std::isfinite(options.divergence_factor) && options.divergence_factor >= 0.0,
                  "divergence_factor", "finite and >= 0 (0: stop only at a non-finite state)",
                  options.divergence_factor);
}

const char* sensor_name(int s) {
  static const char* const names[runtime::kNumSensors] = {"hub_angle", "hub_rate", "tip_deflection",
                                                          "root_strain", "tip_acceleration"};
  return names[s];
}

/// The sensors of the fast path: read straight from the state.
constexpr SensorSet kDirectSensors = sensor_bit(Sensor::HubAngle) | sensor_bit(Sensor::HubRate);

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

/// A state feedback law, alone or in a sum, must have one gain per state.
void check_gains(const Controller& c, int nx) {
  if (const auto* sf = std::get_if<StateFeedbackController>(&c)) {
    if (sf->gain().size() != nx) {
      throw InvalidArgument("state feedback gain K must have n_states = " + std::to_string(nx) +
                            " entries, got " + std::to_string(sf->gain().size()));
    }
  } else if (const auto* sum = std::get_if<SumController>(&c)) {
    for (const Controller& part : sum->parts()) check_gains(part, nx);
  }
}

/// Searches the stored samples 0..last for the first whose state is past the bound (or not
/// finite) or whose control is not finite; last + 1 if none is.
Bad first_bad(const detail::TrajectoryView& out, Eigen::Index n, Eigen::Index last, double bound) {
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
             Advance&& advance, Derivative&& derivative, const detail::TrajectoryView& out) {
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
             Advance&& advance, Derivative&& derivative, const detail::TrajectoryView& out) {
  return std::visit(
      [&](auto& law) {
        auto&& runnable = sized<N>(law);
        return run_loop<N, Full>(loop, runnable, x0, advance, derivative, out);
      },
      active);
}

/// Whether the fast path may run on the AVX2 kernel (a test switch: both give the same bits).
std::atomic<bool> avx2_kernel_allowed{true};

// The fast path's loop on a step kernel (step_kernel.hpp): run_loop<N, false> sample for
// sample, with the state and the carried outputs in the kernel's vector. It is written twice,
// run_portable and run_avx2, because GCC inlines AVX2 code only into functions compiled for
// AVX2 as a whole; the two are the same line for line, and the tests hold them to the same
// bits for every law.

/// The fast-path loop on PortableStepKernel<N>.
template <int N, class Law>
Bad run_portable(const Loop& loop, const detail::PortableStepKernel<N>& kernel, Law& law,
                 const double* v0, const detail::TrajectoryView& out) {
  using Kernel = detail::PortableStepKernel<N>;
  const ReadOut& ro = *loop.read_out;
  const int i_theta = ro.hub_angle, i_rate = ro.hub_rate;
  double* const states = out.states;  // in locals: stores through them could alias members
  double* const outputs = out.outputs;
  double* const control = out.control;
  const Eigen::Index n_steps = loop.n_steps;
  const double bound = loop.bound;
  typename Kernel::State v = Kernel::load(v0);
  runtime::Measurement y;
  const bool full_state = law.needs().full_state;
  if (full_state) y.n_states = N;
  Eigen::Index written = n_steps;
  bool diverged = false;
  for (Eigen::Index k = 0;; ++k) {
    double* row = states + k * N;  // x_k, stored first: the sensors read it from there
    Kernel::store_state(v, row);
    double* y_row = outputs + k * kNumOutputs;
    y_row[0] = y.y[static_cast<int>(Sensor::HubAngle)] = row[i_theta];
    y_row[1] = y.y[static_cast<int>(Sensor::HubRate)] = row[i_rate];
    Kernel::store_carried(v, y_row);
    if (full_state) y.x = row;
    if (k == 0) law.reset(y);
    const double u = law.step(y, runtime::Reference{});
    control[k] = u;
    if (k == n_steps) {
      diverged = !Kernel::within(v, bound) || !std::isfinite(u);
      break;
    }
    kernel.advance(v, u);
    if (k % 64 == 0 && !Kernel::within(v, bound)) {  // as in run_loop
      written = k;
      diverged = true;
      break;
    }
  }
  if (!diverged) return {};
  return first_bad(out, N, written, loop.bound);
}

#if FLEXARM_HAS_AVX2_KERNEL
/// The fast-path loop on Avx2StepKernel<N>: run_portable, line for line.
template <int N, class Law>
FLEXARM_AVX2_LOOP Bad run_avx2(const Loop& loop, const detail::Avx2StepKernel<N>& kernel, Law& law,
                               const double* v0, const detail::TrajectoryView& out) {
  using Kernel = detail::Avx2StepKernel<N>;
  const ReadOut& ro = *loop.read_out;
  const int i_theta = ro.hub_angle, i_rate = ro.hub_rate;
  double* const states = out.states;
  double* const outputs = out.outputs;
  double* const control = out.control;
  const Eigen::Index n_steps = loop.n_steps;
  const double bound = loop.bound;
  typename Kernel::State v = Kernel::load(v0);
  runtime::Measurement y;
  const bool full_state = law.needs().full_state;
  if (full_state) y.n_states = N;
  Eigen::Index written = n_steps;
  bool diverged = false;
  for (Eigen::Index k = 0;; ++k) {
    double* row = states + k * N;
    Kernel::store_state(v, row);
    double* y_row = outputs + k * kNumOutputs;
    y_row[0] = y.y[static_cast<int>(Sensor::HubAngle)] = row[i_theta];
    y_row[1] = y.y[static_cast<int>(Sensor::HubRate)] = row[i_rate];
    Kernel::store_carried(v, y_row);
    if (full_state) y.x = row;
    if (k == 0) law.reset(y);
    const double u = law.step(y, runtime::Reference{});
    control[k] = u;
    if (k == n_steps) {
      diverged = !Kernel::within(v, bound) || !std::isfinite(u);
      break;
    }
    kernel.advance(v, u);
    if (k % 64 == 0 && !Kernel::within(v, bound)) {
      written = k;
      diverged = true;
      break;
    }
  }
  if (!diverged) return {};
  return first_bad(out, N, written, loop.bound);
}
#endif

/// The fast path: a linear plant on the precomputed RK4 step map x+ = P x + G u
/// (docs/theory.md, Eq. (5.1)). N states fixed at compile time run on a step kernel
/// (step_kernel.hpp: pairwise column sums, the tip outputs carried in the step), the AVX2 one
/// where the CPU has it; more states (Eigen::Dynamic), or a read-out whose hub rows are not
/// states, in run_loop with the same step arithmetic (step_any_size), on every CPU.
template <int N>
Bad run_step_map(const Loop& loop, const StepMap& map, Controller& active,
                 const Eigen::Ref<const Eigen::VectorXd>& x0, const detail::TrajectoryView& out) {
  const ReadOut& ro = *loop.read_out;
  if constexpr (N != Eigen::Dynamic) {
    if (detail::hub_outputs_are_states(ro.outputs, ro.hub_angle, ro.hub_rate)) {
      const detail::StepMatrices<N> matrices(map.P, map.G, ro.outputs);
      double v0[N + detail::kCarriedOutputs];  // x0 and its carried outputs, C x0 as run_loop
      const Eigen::Matrix<double, kNumOutputs, 1> y0 =
          Eigen::Matrix<double, kNumOutputs, N>(ro.outputs) * Eigen::Matrix<double, N, 1>(x0);
      std::copy(x0.data(), x0.data() + N, v0);
      v0[N] = y0(detail::kFirstCarried);
      v0[N + 1] = y0(detail::kFirstCarried + 1);
#if FLEXARM_HAS_AVX2_KERNEL
      if (detail::avx2_kernel_available() && avx2_kernel_allowed.load(std::memory_order_relaxed)) {
        const detail::Avx2StepKernel<N> kernel(matrices);
        return std::visit(
            [&](auto& law) {
              auto&& runnable = sized<N>(law);
              return run_avx2<N>(loop, kernel, runnable, v0, out);
            },
            active);
      }
#endif
      const detail::PortableStepKernel<N> kernel(matrices);
      return std::visit(
          [&](auto& law) {
            auto&& runnable = sized<N>(law);
            return run_portable<N>(loop, kernel, runnable, v0, out);
          },
          active);
    }
  }
  Eigen::VectorXd next(x0.size());
  auto advance = [&](Eigen::VectorXd& x, double u, double, double) {
    detail::step_any_size(map.P, map.G, x, u, next);
  };
  auto no_derivative = [](Eigen::VectorXd&, const Eigen::VectorXd&, double, double, double) {};
  return dispatch<Eigen::Dynamic, false>(loop, active, x0, advance, no_derivative, out);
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

Bad run_fast(const Loop& loop, const StepMap& map, Controller& active,
             const Eigen::Ref<const Eigen::VectorXd>& x0, const detail::TrajectoryView& out) {
  return with_fixed_size(x0.size(), [&](auto size) {
    return run_step_map<decltype(size)::value>(loop, map, active, x0, out);
  });
}

/// x' of the plant, for the accelerometer.
void plant_derivative(const Plant& plant, Eigen::VectorXd& dx, const Eigen::VectorXd& x, double u,
                      double w, double t) noexcept {
  if (const auto* p = std::get_if<LinearPlant>(&plant)) {
    dx.noalias() = p->A * x;
    dx += p->b * u + p->e * w;
  } else {
    std::get<GeneralPlant>(plant).rhs(t, x.data(), u, w, dx.data());
  }
}

/// Stage-by-stage classical RK4 on x' = f(t, x, u, w), `substeps` steps per period, on
/// vectors of N entries (Eigen::Dynamic: any size, allocated here once).
template <int N>
class GeneralRk4 {
 public:
  using Vector = Eigen::Matrix<double, N, 1>;

  GeneralRk4(const GeneralPlant& plant, double period, int substeps)
      : f_(plant.rhs),
        h_(period / substeps),
        substeps_(substeps),
        k1_(plant.n),
        k2_(plant.n),
        k3_(plant.n),
        k4_(plant.n),
        stage_(plant.n) {}

  void advance(Vector& x, double u, double w, double t0) noexcept {
    for (int s = 0; s < substeps_; ++s) {
      const double t = t0 + s * h_;
      f_(t, x.data(), u, w, k1_.data());
      stage_ = x + (0.5 * h_) * k1_;
      f_(t + 0.5 * h_, stage_.data(), u, w, k2_.data());
      stage_ = x + (0.5 * h_) * k2_;
      f_(t + 0.5 * h_, stage_.data(), u, w, k3_.data());
      stage_ = x + h_ * k3_;
      f_(t + h_, stage_.data(), u, w, k4_.data());
      x += (h_ / 6.0) * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
    }
  }

 private:
  const GeneralPlant::Rhs& f_;
  double h_;
  int substeps_;
  Vector k1_, k2_, k3_, k4_, stage_;
};

/// The fast path of a general plant: the paper's loop (no signals, hub sensors) on
/// stage-by-stage RK4 with N states fixed at compile time.
template <int N>
Bad run_general_rk4(const Loop& loop, const GeneralPlant& plant, int substeps, Controller& active,
                    const Eigen::Ref<const Eigen::VectorXd>& x0,
                    const detail::TrajectoryView& out) {
  using Vector = typename GeneralRk4<N>::Vector;
  GeneralRk4<N> rk4(plant, loop.period, substeps);
  auto advance = [&](Vector& x, double u, double w, double t) { rk4.advance(x, u, w, t); };
  auto no_derivative = [](Vector&, const Vector&, double, double, double) {};
  return dispatch<N, false>(loop, active, x0, advance, no_derivative, out);
}

/// The full path, any plant and integrator, dynamic sizes.
Bad run_full(const Loop& loop, const Plant& plant, const SimulationOptions& options,
             const std::optional<StepMap>& map, Controller& active,
             const Eigen::Ref<const Eigen::VectorXd>& x0, const detail::TrajectoryView& out) {
  auto derivative = [&](Eigen::VectorXd& dx, const Eigen::VectorXd& x, double u, double w,
                        double t) { plant_derivative(plant, dx, x, u, w, t); };
  if (options.integrator == Integrator::Cvode) {
    CvodeStepper cvode(plant, options.cvode);  // throws here, at set-up, if CVODE is not built
    auto advance = [&](Eigen::VectorXd& x, double u, double w, double t) {
      cvode.advance(x, u, w, loop.period, t);
    };
    return dispatch<Eigen::Dynamic, true>(loop, active, x0, advance, derivative, out);
  }
  if (const auto* linear = std::get_if<LinearPlant>(&plant)) {
    const Eigen::VectorXd Gw = linear->e.isZero(0.0)
                                   ? Eigen::VectorXd::Zero(x0.size())
                                   : rk4_step_map(linear->A, linear->e, map->h, map->substeps).G;
    Eigen::VectorXd next(x0.size());
    auto advance = [&](Eigen::VectorXd& x, double u, double w, double) {
      detail::step_any_size(map->P, map->G, x, u, next);  // the fast path's bits
      if (w != 0.0) x += Gw * w;
    };
    return dispatch<Eigen::Dynamic, true>(loop, active, x0, advance, derivative, out);
  }
  GeneralRk4<Eigen::Dynamic> rk4(std::get<GeneralPlant>(plant), loop.period, options.substeps);
  auto advance = [&](Eigen::VectorXd& x, double u, double w, double t) { rk4.advance(x, u, w, t); };
  return dispatch<Eigen::Dynamic, true>(loop, active, x0, advance, derivative, out);
}

/// The RK4 stability check and step map of a linear plant, remembered for the last plant
/// this thread ran: sweeps and batches run one model many times, and the check's
/// eigenvalues cost more than a short run's loop (docs/performance.md). The same inputs
/// (compared bit for bit) give the same map, so the result does not depend on the memo.
/// @throws InvalidArgument as require_rk4_stable() and rk4_step_map().
StepMap checked_step_map(const LinearPlant& plant, const SimulationOptions& options,
                         double period) {
  struct Last {
    Eigen::MatrixXd A;
    Eigen::VectorXd b;
    double rate_hz = 0.0;
    int substeps = 0;
    StepMap map;
  };
  thread_local Last last;
  auto same = [](const auto& a, const auto& b) {
    return a.rows() == b.rows() && a.cols() == b.cols() &&
           std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) ==
               0;
  };
  if (last.substeps == options.substeps && last.rate_hz == options.rate_hz &&
      same(last.A, plant.A) && same(last.b, plant.b)) {
    return last.map;
  }
  require_rk4_stable(plant.A, options.rate_hz, options.substeps);
  last.map = rk4_step_map(plant.A, plant.b, period / options.substeps, options.substeps);
  last.A = plant.A;
  last.b = plant.b;
  last.rate_hz = options.rate_hz;
  last.substeps = options.substeps;
  return last.map;
}

/// The run's scale for the divergence bound: max(1, |x0|, |r|, |r'|) (SI units).
double divergence_scale(const Eigen::Ref<const Eigen::VectorXd>& x0, const Signals& signals) {
  double scale = std::max(1.0, x0.cwiseAbs().maxCoeff());
  if (signals.reference.size() != 0)
    scale = std::max(scale, signals.reference.cwiseAbs().maxCoeff());
  if (signals.reference_rate.size() != 0) {
    scale = std::max(scale, signals.reference_rate.cwiseAbs().maxCoeff());
  }
  return scale;
}

}  // namespace

Eigen::Index sample_count(const SimulationOptions& options) {
  validate_options(options);
  return static_cast<Eigen::Index>(std::llround(options.duration_s * options.rate_hz)) + 1;
}

const Eigen::VectorXd& sample_times(double rate_hz, Eigen::Index samples) {
  detail::require_positive("rate_hz", rate_hz);
  detail::require(samples >= 1, "samples", "an integer >= 1", static_cast<double>(samples));
  thread_local Eigen::VectorXd times;
  thread_local double times_rate = 0.0;
  if (times_rate != rate_hz || times.size() != samples) {
    times.resize(samples);
    for (Eigen::Index k = 0; k < samples; ++k) times(k) = static_cast<double>(k) / rate_hz;
    times_rate = rate_hz;
  }
  return times;
}

namespace detail {

void allow_avx2_kernel(bool allowed) noexcept {
  avx2_kernel_allowed.store(allowed, std::memory_order_relaxed);
}

RunEnd run_into(const Plant& plant, const Controller& controller,
                const Eigen::Ref<const Eigen::VectorXd>& x0, const SimulationOptions& options,
                const Signals& signals, const TrajectoryView& out) {
  const Eigen::Index samples = sample_count(options);
  flexarm::validate(plant);
  detail::validate(signals, samples);
  const int nx = plant_states(plant);
  if (x0.size() != nx) {
    throw InvalidArgument("x0 must have n_states = " + std::to_string(nx) + " entries, got " +
                          std::to_string(x0.size()));
  }
  if (!x0.allFinite()) throw InvalidArgument("x0 must be finite");
  check_gains(controller, nx);
  const Needs needs = controller_needs(controller);
  const SensorSet fitted = signals.sensors != 0 ? signals.sensors : needs.sensors;
  for (int s = 0; s < runtime::kNumSensors; ++s) {
    if (((needs.sensors & ~fitted) >> s) & 1u) {
      throw InvalidArgument(std::string("controller '") + controller_name(controller) +
                            "' reads the sensor " + sensor_name(s) +
                            ", which is not among the fitted sensors; fit it or leave the "
                            "sensors to the controller");
    }
  }

  Loop loop;
  loop.read_out = &plant_read_out(plant);
  loop.signals = &signals;
  loop.fitted = fitted;
  loop.n_steps = samples - 1;
  loop.period = 1.0 / options.rate_hz;
  if (options.divergence_factor > 0.0) {
    loop.bound = options.divergence_factor * divergence_scale(x0, signals);
  }

  const auto* linear = std::get_if<LinearPlant>(&plant);
  std::optional<StepMap> map;
  if (options.integrator == Integrator::Rk4) {
    if (linear != nullptr) map = checked_step_map(*linear, options, loop.period);
  } else if (!has_cvode()) {
    CvodeStepper(plant, options.cvode);  // throws, saying how to build it
  }

  // The fast paths: the paper's loop (no signals, hub sensors only) on RK4, by the step map
  // for a linear plant and by fixed-size stage-by-stage RK4 for a general one.
  const bool paper_loop = options.integrator == Integrator::Rk4 && signals.empty() &&
                          (needs.sensors & ~kDirectSensors) == 0;
  if (out.measurements != nullptr) {
    std::fill(out.measurements, out.measurements + samples * runtime::kNumSensors, 0.0);
  }
  Controller active = controller;
  Bad bad;
  if (paper_loop && linear != nullptr) {
    bad = run_fast(loop, *map, active, x0, out);
  } else if (paper_loop) {
    bad = with_fixed_size(nx, [&](auto size) {
      return run_general_rk4<decltype(size)::value>(loop, std::get<GeneralPlant>(plant),
                                                    options.substeps, active, x0, out);
    });
  } else {
    bad = run_full(loop, plant, options, map, active, x0, out);
  }
  if (bad.sample < 0) return {};

  RunEnd end;
  end.valid_samples = bad.sample;
  const std::string at = "t = " + format_number(static_cast<double>(bad.sample) * loop.period) +
                         " s under controller '" + controller_name(controller) + "'";
  if (options.divergence_factor > 0.0) {
    end.kind = RunEnd::Kind::Divergent;
    end.message = "the state grew past the divergence bound " + format_number(loop.bound) +
                  " (divergence_factor " + format_number(options.divergence_factor) +
                  " times the run's scale " +
                  format_number(loop.bound / options.divergence_factor) + ", SI units)" +
                  (bad.finite ? "" : " or became non-finite") + " at " + at +
                  "; the loop is unstable or the step is too large (try more substeps or a "
                  "higher rate)";
  } else {
    end.kind = RunEnd::Kind::NonFinite;
    end.message = "the state (or the control computed from it) became non-finite at " + at +
                  "; the loop is unstable or the step is too large (try more substeps or a "
                  "higher rate)";
  }
  return end;
}

}  // namespace detail

SimulationResult simulate(const Plant& plant, const Controller& controller,
                          const Eigen::Ref<const Eigen::VectorXd>& x0,
                          const SimulationOptions& options, const Signals& signals) {
  const Eigen::Index samples = sample_count(options);
  SimulationResult result;
  result.time = sample_times(options.rate_hz, samples);
  result.states.resize(samples, plant_states(plant));
  result.control.resize(samples);
  result.outputs.resize(samples, kNumOutputs);
  if (!signals.empty()) result.measurements.resize(samples, runtime::kNumSensors);
  const RunEnd end =
      detail::run_into(plant, controller, x0, options, signals,
                       {result.states.data(), result.control.data(), result.outputs.data(),
                        signals.empty() ? nullptr : result.measurements.data()});
  if (end.kind != RunEnd::Kind::Completed) throw NumericalError(end.message);
  return result;
}

SimulationResult simulate(const AmmModel& model, const Controller& controller,
                          const Eigen::Ref<const Eigen::VectorXd>& x0,
                          const SimulationOptions& options, const Signals& signals) {
  return simulate(Plant{make_plant(model)}, controller, x0, options, signals);
}

}  // namespace flexarm
