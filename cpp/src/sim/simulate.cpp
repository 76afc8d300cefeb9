#include "flexarm/sim/simulate.hpp"

#include <cmath>
#include <string>

#include "flexarm/core/error.hpp"
#include "flexarm/sim/rk4.hpp"

namespace flexarm {

namespace {

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

void validate(const SimulationOptions& options) {
  detail::require_positive("rate_hz", options.rate_hz);
  detail::require_positive("duration_s", options.duration_s);
  detail::require(options.substeps >= 1, "substeps", "an integer >= 1", options.substeps);
  detail::require(options.duration_s * options.rate_hz >= 1.0 &&
                      options.duration_s * options.rate_hz <= 1e9,
                  "duration_s * rate_hz", "between 1 and 1e9 samples",
                  options.duration_s * options.rate_hz);
}

}  // namespace

const char* controller_name(const Controller& controller) noexcept {
  return std::visit(Overloaded{[](const OpenLoop&) { return "open"; },
                               [](const PdController&) { return "pd"; },
                               [](const DelayedFeedbackController&) { return "dfs"; },
                               [](const StateFeedbackController&) { return "state_feedback"; }},
                    controller);
}

SimulationResult simulate(const AmmModel& model, const Controller& controller,
                          const Eigen::Ref<const Eigen::VectorXd>& x0,
                          const SimulationOptions& options) {
  validate(options);
  const int nx = model.n_states();
  if (x0.size() != nx) {
    throw InvalidArgument("x0 must have n_states = " + std::to_string(nx) + " entries, got " +
                          std::to_string(x0.size()));
  }
  if (!x0.allFinite()) throw InvalidArgument("x0 must be finite");
  if (const auto* sf = std::get_if<StateFeedbackController>(&controller)) {
    if (sf->gain().size() != nx) {
      throw InvalidArgument("state feedback gain K must have n_states = " + std::to_string(nx) +
                            " entries, got " + std::to_string(sf->gain().size()));
    }
  }

  const auto n_steps = static_cast<Eigen::Index>(std::llround(options.duration_s * options.rate_hz));
  const double period = 1.0 / options.rate_hz;
  const double h = period / options.substeps;
  const StateSpace& ss = model.state_space();
  const int theta = AmmModel::hub_angle_index();
  const int theta_dot = model.hub_velocity_index();

  Controller active = controller;
  std::visit(Overloaded{[&](DelayedFeedbackController& c) { c.reset(x0(theta)); },
                        [](auto& c) { c.reset(); }},
             active);
  auto control = [&](const Eigen::VectorXd& x) {
    return std::visit(
        Overloaded{[](OpenLoop&) { return 0.0; },
                   [&](PdController& c) { return c.step(x(theta), x(theta_dot)); },
                   [&](DelayedFeedbackController& c) { return c.step(x(theta)); },
                   [&](StateFeedbackController& c) { return c.step(x); }},
        active);
  };

  SimulationResult result;
  result.time.resize(n_steps + 1);
  result.states.resize(n_steps + 1, nx);
  result.control.resize(n_steps + 1);
  Rk4Stepper rk4(ss.A, ss.B.col(0));
  Eigen::VectorXd x = x0;
  for (Eigen::Index k = 0;; ++k) {
    const double u = control(x);
    result.time(k) = static_cast<double>(k) * period;
    result.states.row(k) = x.transpose();
    result.control(k) = u;
    if (k == n_steps) break;
    for (int s = 0; s < options.substeps; ++s) rk4.step(x, u, h);
    if (!x.allFinite() || !std::isfinite(u)) {
      throw NumericalError("the state became non-finite at t = " +
                           detail::format_number(static_cast<double>(k + 1) * period) +
                           " s under controller '" + controller_name(controller) +
                           "'; the loop is unstable or the step is too large (try more "
                           "substeps or a higher rate)");
    }
  }
  result.outputs = result.states * ss.C.transpose();
  return result;
}

}  // namespace flexarm
