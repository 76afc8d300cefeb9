#pragma once
/// @file
/// Every control law the loop can run, in one list (the Controller variant), and the
/// operations on a controller, each one generic visit over that list.
///
/// A law is a runtime class (flexarm/runtime/*.hpp) with
///   static Status check(args...)              its argument checks, in one place
///   const char* name() const noexcept
///   Needs needs() const noexcept              the sensors it reads, or the full state
///   void reset(const Measurement&) noexcept   at t = 0, from the first measurement
///   double step(const Measurement&, const Reference&) noexcept   u in N m, allocation-free
/// Checked<Law> (control/checked.hpp) is its throwing design-side form. Adding a law: its
/// runtime header, one alias and one entry in Controller below (docs/architecture.md).

#include <string>
#include <variant>
#include <vector>

#include "flexarm/control/checked.hpp"
#include "flexarm/runtime/delayed_feedback.hpp"
#include "flexarm/runtime/lqg.hpp"
#include "flexarm/runtime/measurement.hpp"
#include "flexarm/runtime/pd.hpp"
#include "flexarm/runtime/pd_feedforward.hpp"
#include "flexarm/runtime/pd_saturated.hpp"
#include "flexarm/runtime/state_feedback.hpp"

namespace flexarm {

using runtime::Measurement;
using runtime::Needs;
using runtime::Reference;
using runtime::Sensor;
using runtime::SensorSet;

/// No feedback: u = 0.
struct OpenLoop {
  const char* name() const noexcept { return "open"; }
  Needs needs() const noexcept { return {}; }
  void reset() noexcept {}
  void reset(const Measurement&) noexcept {}
  double step(const Measurement&, const Reference&) const noexcept { return 0.0; }
};

/// u = -(kp (theta - r) + kd (theta' - r')) (paper Sec. 4.3). runtime/pd.hpp.
using PdController = Checked<runtime::Pd>;
/// u = -k (theta(t_k) - theta(t_k - d T)) (paper Eq. (8)). runtime/delayed_feedback.hpp.
using DelayedFeedbackController = Checked<runtime::DelayedFeedback<runtime::Dynamic>>;
/// u = -K (x - x_r) (paper Eq. (17)). runtime/state_feedback.hpp.
using StateFeedbackController = Checked<runtime::StateFeedback<runtime::Dynamic>>;
/// u = clamp(-(kp (theta - r) + kd (theta' - r')), +-u_max). runtime/pd_saturated.hpp.
using PdSaturatedController = Checked<runtime::PdSaturated>;
/// u = kp (r - theta) + kd (r' - theta') + J r''. runtime/pd_feedforward.hpp.
using PdFeedforwardController = Checked<runtime::PdFeedforward>;
/// u = -K (x^ - x_r) with x^ from a Kalman filter on chosen sensors. runtime/lqg.hpp.
using LqgController = Checked<runtime::Lqg<runtime::Dynamic, runtime::Dynamic>>;

class SumController;

/// The controllers the loop can run: the one list of laws.
using Controller =
    std::variant<OpenLoop, PdController, DelayedFeedbackController, StateFeedbackController,
                 PdSaturatedController, SumController, PdFeedforwardController,
                 LqgController>;

/// u = sum of its parts' outputs (e.g. PD on the hub plus DFS); each part sees the same
/// measurement and reference. The parts are copied in the constructor; step() allocates
/// nothing.
class SumController {
 public:
  /// @throws InvalidArgument for fewer than two parts.
  explicit SumController(std::vector<Controller> parts);

  const std::vector<Controller>& parts() const noexcept { return parts_; }
  /// "pd+dfs" and so on.
  const char* name() const noexcept { return name_.c_str(); }
  Needs needs() const noexcept { return needs_; }
  void reset(const Measurement& y) noexcept;
  double step(const Measurement& y, const Reference& r) noexcept;

 private:
  std::vector<Controller> parts_;
  std::string name_;
  Needs needs_;
};

/// The controller's name: "open", "pd", "dfs", "state_feedback", or its parts joined by '+'.
inline const char* controller_name(const Controller& c) noexcept {
  return std::visit([](const auto& law) { return law.name(); }, c);
}

/// What the controller reads.
inline Needs controller_needs(const Controller& c) noexcept {
  return std::visit([](const auto& law) { return law.needs(); }, c);
}

}  // namespace flexarm
