#include <pybind11/eigen.h>

#include "bindings.hpp"
#include "flexarm/control/delay_line.hpp"
#include "flexarm/control/delayed_feedback.hpp"
#include "flexarm/control/pd_controller.hpp"
#include "flexarm/control/state_feedback.hpp"
#include "flexarm/sim/simulate.hpp"

namespace py = pybind11;

namespace flexarm::python {

void bind_control(py::module_& m) {
  m.def("delay_in_samples", &delay_in_samples, py::arg("tau_s"), py::arg("rate_hz"),
        "Delay tau (s) as whole samples at rate_hz; ValueError if not a whole number.");

  py::class_<OpenLoop>(m, "OpenLoop", "No feedback, u = 0.").def(py::init<>());

  py::class_<PdController>(m, "PdController", "u = -(kp theta + kd theta') (paper Sec. 4.3).")
      .def(py::init<double, double>(), py::arg("kp"), py::arg("kd"))
      .def_property_readonly("kp", &PdController::kp)
      .def_property_readonly("kd", &PdController::kd)
      .def("step", &PdController::step, py::arg("theta"), py::arg("theta_dot"),
           "Torque (N m) from theta (rad) and theta' (rad/s).");

  py::class_<DelayedFeedbackController>(m, "DelayedFeedbackController",
                                        "u = -k (theta(t) - theta(t - d T)) (paper Eq. (8)).")
      .def(py::init<double, int>(), py::arg("k"), py::arg("delay_samples"))
      .def_property_readonly("gain", &DelayedFeedbackController::gain)
      .def_property_readonly("delay_samples", &DelayedFeedbackController::delay_samples)
      .def("reset", &DelayedFeedbackController::reset, py::arg("y0"),
           "Restart with the pre-history y(t) = y0 for t < 0.")
      .def("step", &DelayedFeedbackController::step, py::arg("y"),
           "Torque (N m) from the measured y(t_k) (rad).");

  py::class_<StateFeedbackController>(m, "StateFeedbackController", "u = -K x.")
      .def(py::init<const Eigen::Ref<const Eigen::VectorXd>&>(), py::arg("gain"))
      .def_property_readonly("gain", &StateFeedbackController::gain)
      .def("step", &StateFeedbackController::step, py::arg("x"), "Torque (N m) from the state x.");
}

}  // namespace flexarm::python
