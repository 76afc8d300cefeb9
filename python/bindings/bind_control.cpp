#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "flexarm/control/controller.hpp"
#include "flexarm/control/delay_line.hpp"

namespace py = pybind11;

namespace flexarm::python {

void bind_control(py::module_& m) {
  m.def("delay_in_samples", &delay_in_samples, py::arg("tau_s"), py::arg("rate_hz"),
        "Delay tau (s) as whole samples at rate_hz; ValueError if not a whole number.");

  py::class_<OpenLoop>(m, "OpenLoop", "No feedback, u = 0.")
      .def(py::init<>())
      .def_property_readonly("name", &OpenLoop::name);

  py::class_<PdController>(m, "PdController",
                           "u = -(kp (theta - r) + kd (theta' - r')) (paper Sec. 4.3; r = 0 "
                           "without a reference).")
      .def(py::init<double, double>(), py::arg("kp"), py::arg("kd"))
      .def_property_readonly("kp", &PdController::kp)
      .def_property_readonly("kd", &PdController::kd)
      .def_property_readonly("name", &PdController::name)
      .def("step", py::overload_cast<double, double>(&runtime::Pd::step, py::const_),
           py::arg("theta"), py::arg("theta_dot"),
           "Torque (N m) from theta (rad) and theta' (rad/s).");

  using Dfs = runtime::DelayedFeedback<runtime::Dynamic>;
  py::class_<DelayedFeedbackController>(m, "DelayedFeedbackController",
                                        "u = -k (theta(t) - theta(t - d T)) (paper Eq. (8)).")
      .def(py::init<double, int>(), py::arg("k"), py::arg("delay_samples"))
      .def_property_readonly("gain", &DelayedFeedbackController::gain)
      .def_property_readonly("delay_samples", &DelayedFeedbackController::delay_samples)
      .def_property_readonly("name", &DelayedFeedbackController::name)
      .def("reset", py::overload_cast<double>(&Dfs::reset), py::arg("y0"),
           "Restart with the pre-history y(t) = y0 for t < 0.")
      .def("step", py::overload_cast<double>(&Dfs::step), py::arg("y"),
           "Torque (N m) from the measured y(t_k) (rad).");

  using Sf = runtime::StateFeedback<runtime::Dynamic>;
  py::class_<StateFeedbackController>(m, "StateFeedbackController",
                                      "u = -K (x - x_r), x_r = r e_theta + r' e_theta' (0 "
                                      "without a reference).")
      .def(py::init<const Eigen::Ref<const Eigen::VectorXd>&>(), py::arg("gain"))
      .def_property_readonly("gain", &StateFeedbackController::gain)
      .def_property_readonly("name", &StateFeedbackController::name)
      .def(
          "step",
          [](const StateFeedbackController& c, const Eigen::Ref<const Eigen::VectorXd>& x) {
            if (x.size() != c.gain().size()) {
              throw InvalidArgument("x must have " + std::to_string(c.gain().size()) +
                                    " entries, got " + std::to_string(x.size()));
            }
            return c.step(x);
          },
          py::arg("x"), "Torque (N m) from the state x.");

  py::class_<PdSaturatedController>(m, "PdSaturatedController",
                                    "u = clip(-(kp (theta - r) + kd (theta' - r')), -u_max, "
                                    "u_max): PD with actuator saturation.")
      .def(py::init<double, double, double>(), py::arg("kp"), py::arg("kd"), py::arg("u_max"))
      .def_property_readonly("kp", &PdSaturatedController::kp)
      .def_property_readonly("kd", &PdSaturatedController::kd)
      .def_property_readonly("u_max", &PdSaturatedController::u_max)
      .def_property_readonly("name", &PdSaturatedController::name);

  py::class_<SumController>(m, "SumController",
                            "u = the sum of its parts' outputs (e.g. PD plus DFS); each part "
                            "sees the same measurement and reference.")
      .def(py::init<std::vector<Controller>>(), py::arg("parts"),
           "parts : list of controllers, at least 2 (copied).")
      .def_property_readonly("parts", &SumController::parts)
      .def_property_readonly("name", &SumController::name);

  py::class_<PdFeedforwardController>(m, "PdFeedforwardController",
                                      "u = kp (r - theta) + kd (r' - theta') + J r'': PD on the "
                                      "tracking error with the rigid-body torque feed-forward "
                                      "(inertia J, kg m^2; 0: none).")
      .def(py::init<double, double, double>(), py::arg("kp"), py::arg("kd"), py::arg("inertia"))
      .def_property_readonly("kp", &PdFeedforwardController::kp)
      .def_property_readonly("kd", &PdFeedforwardController::kd)
      .def_property_readonly("inertia", &PdFeedforwardController::inertia)
      .def_property_readonly("name", &PdFeedforwardController::name);
}

}  // namespace flexarm::python
