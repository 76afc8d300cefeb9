#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <string>

#include "bindings.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/model/amm_model.hpp"
#include "flexarm/model/nonlinear_model.hpp"

namespace py = pybind11;

namespace flexarm::python {

namespace {

NonlinearOptions nonlinear_options(bool geometric_stiffening, double gravity) {
  NonlinearOptions o;
  o.geometric_stiffening = geometric_stiffening;
  o.gravity = gravity;
  return o;
}

}  // namespace

void bind_nonlinear(py::module_& m) {
  py::class_<NonlinearModel> cls(m, "NonlinearModel", R"doc(
The complete single-link model: the AMM arm with the beam's foreshortening (docs/theory.md,
Sec. 6): deflection-dependent hub inertia, Coriolis and centrifugal terms, geometric stiffness
from the centrifugal axial force, optional gravity in the plane of motion.

State x = [theta, q_1..q_n, theta', q_1'..q_n'] as for AmmModel.

Parameters
----------
beam : BeamParameters
n_modes : int
    Number of clamped-free assumed modes, 1..10.
normalization : str
    'unit_tip' (phi_i(L) = 1), 'mass' or 'classical'.
damping : Damping
    The linear model's Rayleigh damping D = alpha M + beta K, applied to Q'.
geometric_stiffening : bool
    True: the complete model. False: the conventional model without the foreshortening, whose
    spinning beam softens and diverges past its first frequency.
gravity : float
    g, m/s^2, >= 0, in the plane of motion (theta = 0 horizontal); 0: horizontal plane.
)doc");
  cls.attr("MAX_MODES") = NonlinearModel::kMaxModes;
  cls.def(py::init([](const BeamParameters& beam, int n_modes, const std::string& normalization,
                      const Damping& damping, bool geometric_stiffening, double gravity) {
            return NonlinearModel(
                beam, AmmOptions{n_modes, parse_mode_normalization(normalization.c_str()), damping},
                nonlinear_options(geometric_stiffening, gravity));
          }),
          py::arg("beam"), py::arg("n_modes") = 2, py::arg("normalization") = "unit_tip",
          py::arg_v("damping", Damping{}, "Damping.stiffness_ratio(0.01)"),
          py::arg("geometric_stiffening") = true, py::arg("gravity") = 0.0)
      .def_static(
          "from_linear",
          [](const AmmModel& linear, bool geometric_stiffening, double gravity) {
            return NonlinearModel(linear, nonlinear_options(geometric_stiffening, gravity));
          },
          py::arg("linear"), py::arg("geometric_stiffening") = true, py::arg("gravity") = 0.0,
          R"doc(
The nonlinear model of an AmmModel: the same beam, modes, normalisation and damping.

Parameters
----------
linear : AmmModel
    With 1..10 modes.
geometric_stiffening : bool
gravity : float
    m/s^2, >= 0.

Returns
-------
NonlinearModel
)doc")
      .def_property_readonly("linear", &NonlinearModel::linear,
                             "The linear AMM of the same arm (M, K, D, C, modes).")
      .def_property_readonly("n_modes", &NonlinearModel::n_modes)
      .def_property_readonly("n_states", &NonlinearModel::n_states)
      .def_property_readonly(
          "geometric_stiffening",
          [](const NonlinearModel& s) { return s.options().geometric_stiffening; })
      .def_property_readonly(
          "gravity", [](const NonlinearModel& s) { return s.options().gravity; }, "g, m/s^2.")
      .def_property_readonly("lateral_inertia", &NonlinearModel::lateral_inertia,
                             "G = rho A int phi phi^T + m_p phi(L) phi(L)^T (Eq. (6.3)).")
      .def_property_readonly("geometric_stiffness", &NonlinearModel::geometric_stiffness,
                             "K_G = int N(x) phi' phi'^T dx per unit Omega^2 (Eq. (6.4)).")
      .def_property_readonly("hub_inertia_change", &NonlinearModel::hub_inertia_change,
                             "H = G - K_G (complete) or G: J(q) = J0 + q^T H q (Eq. (6.5)).")
      .def_property_readonly("gravity_stiffness", &NonlinearModel::gravity_stiffness,
                             "K_S = int (rho A (L - x) + m_p) phi' phi'^T dx (Eq. (6.9)).")
      .def_property_readonly("static_moments", &NonlinearModel::static_moments,
                             "s = rho A int phi + m_p phi(L) (Eq. (6.9)).")
      .def("mass_matrix", &NonlinearModel::mass_matrix, py::arg("x"),
           "M(q), (n+1) x (n+1), at the state x (Eq. (6.5)).")
      .def("rhs", &NonlinearModel::derivative, py::arg("x"), py::arg("u") = 0.0, R"doc(
x' = f(x, u) (docs/theory.md, Eq. (6.8)).

Parameters
----------
x : ndarray, shape (n_states,)
    State [theta (rad), q, theta' (rad/s), q'].
u : float
    Hub torque, N m.

Returns
-------
ndarray, shape (n_states,)

Raises
------
InvalidParameterError
    For a wrong size or a non-finite entry.
NumericalError
    If M(q) is not positive definite at x (a deflection far outside the model's range).
)doc")
      .def(
          "rhs_prescribed_hub",
          [](const NonlinearModel& s, const Eigen::Ref<const Eigen::VectorXd>& xb, double hub_angle,
             double hub_rate, double hub_acceleration) {
            if (xb.size() != 2 * s.n_modes()) {
              throw InvalidArgument("xb must have 2 n_modes = " + std::to_string(2 * s.n_modes()) +
                                    " entries [q, q'], got " + std::to_string(xb.size()));
            }
            Eigen::VectorXd out(xb.size());
            s.rhs_prescribed_hub(xb, hub_angle, hub_rate, hub_acceleration, out);
            return out;
          },
          py::arg("xb"), py::arg("hub_angle"), py::arg("hub_rate"), py::arg("hub_acceleration"),
          R"doc(
The beam's right-hand side with the hub motion prescribed (Eq. (6.10)).

Parameters
----------
xb : ndarray, shape (2 n_modes,)
    [q, q'].
hub_angle, hub_rate, hub_acceleration : float
    theta (rad), theta' (rad/s), theta'' (rad/s^2) at this instant.

Returns
-------
ndarray, shape (2 n_modes,)
    [q', q''].
)doc")
      .def("energy", &NonlinearModel::energy, py::arg("x"),
           "Total energy T + V at the state x, J (Eq. (6.11)).")
      .def("angular_momentum", &NonlinearModel::angular_momentum, py::arg("x"),
           "Angular momentum about the hub axis J(q) theta' + m0^T q', kg m^2/s (Eq. (6.12)).")
      .def(
          "linearize",
          [](const NonlinearModel& s, const Eigen::Ref<const Eigen::VectorXd>& x_eq, double u_eq) {
            const StateSpace ss = s.linearize(x_eq, u_eq);
            return py::make_tuple(ss.A, ss.B);
          },
          py::arg("x_eq"), py::arg("u_eq") = 0.0, R"doc(
The state space about (x_eq, u_eq) from the analytic Jacobians (Eq. (6.13)).

Parameters
----------
x_eq : ndarray, shape (n_states,)
u_eq : float
    N m.

Returns
-------
tuple of ndarray
    (A, B): A = df/dx, n_states x n_states; B = df/du, n_states x 1. At rest without gravity
    they are the linear AMM's.
)doc")
      .def("spin_frequencies", &NonlinearModel::spin_frequencies, py::arg("omega"), R"doc(
Frequencies of small in-plane vibration with the hub driven at the constant rate omega.

Parameters
----------
omega : float
    Hub rate, rad/s.

Returns
-------
ndarray, shape (n_modes,)
    rad/s, ascending (Eq. (6.14)).

Raises
------
NumericalError
    If the spinning beam diverges (the conventional model past its first frequency).
)doc");
}

}  // namespace flexarm::python
