#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "flexarm/model/amm_model.hpp"
#include "flexarm/model/beam.hpp"
#include "flexarm/model/exact_beam.hpp"
#include "flexarm/model/mode_shapes.hpp"

namespace py = pybind11;

namespace flexarm::python {

void bind_model(py::module_& m) {
  py::class_<BeamParameters>(m, "BeamParameters", R"doc(
Beam, hub and payload parameters in SI units (defaults: the paper's aluminium arm).

Attributes
----------
length, width, thickness : float
    Beam length L and rectangular section b x h, m.
youngs_modulus : float
    E, N/m^2.
density : float
    rho, kg/m^3.
hub_inertia : float
    I_h, kg m^2.
payload_mass : float
    Tip point mass m_p, kg.
payload_inertia : float
    Rotary inertia J_p of the payload about its centre, kg m^2.
)doc")
      .def(py::init([](double length, double width, double thickness, double youngs_modulus,
                       double density, double hub_inertia, double payload_mass,
                       double payload_inertia) {
             return BeamParameters{length,      width,       thickness,    youngs_modulus,
                                   density,     hub_inertia, payload_mass, payload_inertia};
           }),
           py::kw_only(), py::arg("length") = BeamParameters{}.length,
           py::arg("width") = BeamParameters{}.width,
           py::arg("thickness") = BeamParameters{}.thickness,
           py::arg("youngs_modulus") = BeamParameters{}.youngs_modulus,
           py::arg("density") = BeamParameters{}.density,
           py::arg("hub_inertia") = BeamParameters{}.hub_inertia,
           py::arg("payload_mass") = BeamParameters{}.payload_mass,
           py::arg("payload_inertia") = BeamParameters{}.payload_inertia,
           "The paper's arm, with any parameter given by keyword (SI units); checked when a "
           "model is built, or by validate().")
      .def_readwrite("length", &BeamParameters::length)
      .def_readwrite("width", &BeamParameters::width)
      .def_readwrite("thickness", &BeamParameters::thickness)
      .def_readwrite("youngs_modulus", &BeamParameters::youngs_modulus)
      .def_readwrite("density", &BeamParameters::density)
      .def_readwrite("hub_inertia", &BeamParameters::hub_inertia)
      .def_readwrite("payload_mass", &BeamParameters::payload_mass)
      .def_readwrite("payload_inertia", &BeamParameters::payload_inertia)
      .def_property_readonly("area", &BeamParameters::area, "Cross-section area b h, m^2.")
      .def_property_readonly("second_moment", &BeamParameters::second_moment,
                             "Area moment b h^3 / 12, m^4.")
      .def_property_readonly("flexural_rigidity", &BeamParameters::flexural_rigidity, "E I, N m^2.")
      .def_property_readonly("mass_per_length", &BeamParameters::mass_per_length, "rho A, kg/m.")
      .def_property_readonly("beam_mass", &BeamParameters::beam_mass, "rho A L, kg.")
      .def_property_readonly("beam_inertia", &BeamParameters::beam_inertia,
                             "rho A L^3 / 3, kg m^2.")
      .def("validate", [](const BeamParameters& b) { validate(b); },
           "Raise ValueError naming the first bad parameter.");

  py::enum_<ModeNormalization>(m, "ModeNormalization")
      .value("UNIT_TIP", ModeNormalization::UnitTip)
      .value("MASS", ModeNormalization::Mass)
      .value("CLASSICAL", ModeNormalization::Classical);

  m.def("clamped_free_eigenvalue", &clamped_free_eigenvalue, py::arg("i"),
        R"doc(i-th root beta_i L of 1 + cos(b) cosh(b) = 0 (i >= 1).)doc");

  py::class_<Damping>(m, "Damping", "The damping matrix: Rayleigh D = alpha M + beta K, or modal.")
      .def_static("rayleigh", &Damping::rayleigh, py::arg("alpha"), py::arg("beta"),
                  "alpha (1/s) and beta (s) given directly.")
      .def_static("stiffness_ratio", &Damping::stiffness_ratio, py::arg("zeta1"),
                  "alpha = 0; beta so that flexible mode 1 has damping ratio zeta1.")
      .def_static("modal_ratios", &Damping::modal_ratios, py::arg("zeta1"), py::arg("zeta2"),
                  "alpha, beta so that flexible modes 1 and 2 have zeta1, zeta2.")
      .def_static("modal", &Damping::modal, py::arg("ratios"),
                  "Modal damping: flexible mode i has damping ratio ratios[i] (one per mode, "
                  "or one for every mode), the rigid mode none (docs/theory.md, Eq. (3.7)).");

  py::class_<AmmModel>(m, "AmmModel", R"doc(
Assumed-mode model of the flexible arm (paper Eq. (3)-(7)).

Parameters
----------
beam : BeamParameters
n_modes : int
    Number of clamped-free assumed modes, >= 1.
normalization : str
    'unit_tip' (phi_i(L) = 1), 'mass' or 'classical'.
damping : Damping
)doc")
      .def(py::init([](const BeamParameters& beam, int n_modes, const std::string& normalization,
                       const Damping& damping) {
             return AmmModel(beam, AmmOptions{n_modes,
                                              parse_mode_normalization(normalization.c_str()),
                                              damping});
           }),
           py::arg("beam"), py::arg("n_modes") = 2, py::arg("normalization") = "unit_tip",
           py::arg_v("damping", Damping{}, "Damping.stiffness_ratio(0.01)"))
      .def_property_readonly("beam", &AmmModel::beam)
      .def_property_readonly("n_modes", &AmmModel::n_modes)
      .def_property_readonly("n_states", &AmmModel::n_states)
      .def_property_readonly("normalization",
                             [](const AmmModel& s) { return to_string(s.options().normalization); })
      .def_property_readonly("mass", &AmmModel::mass, "Mass matrix M, (n+1) x (n+1).")
      .def_property_readonly("stiffness", &AmmModel::stiffness, "Stiffness matrix K.")
      .def_property_readonly("damping", &AmmModel::damping, "Damping matrix D.")
      .def_property_readonly("rayleigh_alpha", &AmmModel::rayleigh_alpha, "Effective alpha, 1/s.")
      .def_property_readonly("rayleigh_beta", &AmmModel::rayleigh_beta, "Effective beta, s.")
      .def_property_readonly("natural_frequencies", &AmmModel::natural_frequencies,
                             "Undamped flexible-mode frequencies, rad/s.")
      .def_property_readonly("damping_ratios", &AmmModel::damping_ratios,
                             "Modal damping ratios of the flexible modes.")
      .def_property_readonly("A", [](const AmmModel& s) { return s.state_space().A; })
      .def_property_readonly("B", [](const AmmModel& s) { return s.state_space().B; })
      .def_property_readonly("C", [](const AmmModel& s) { return s.state_space().C; },
                             "Output matrix, rows: hub angle, hub velocity, tip deflection, "
                             "tip displacement.")
      .def_property_readonly("D", [](const AmmModel& s) { return s.state_space().D; })
      .def_property_readonly("hub_velocity_index", &AmmModel::hub_velocity_index)
      .def_property_readonly("beta", [](const AmmModel& s) {
             Eigen::VectorXd b(s.n_modes());
             for (int i = 0; i < s.n_modes(); ++i) b(i) = s.modes().beta(i);
             return b;
           }, "beta_i of the assumed modes, 1/m.")
      .def("mode_shape",
           [](const AmmModel& s, const Eigen::Ref<const Eigen::VectorXd>& x, int order) {
             Eigen::MatrixXd out(x.size(), s.n_modes());
             for (Eigen::Index r = 0; r < x.size(); ++r)
               for (int i = 0; i < s.n_modes(); ++i) out(r, i) = s.modes().evaluate(i, x(r), order);
             return out;
           },
           py::arg("x"), py::arg("order") = 0,
           "d^order phi_i/dx^order at the points x (m); array len(x) x n_modes.");

  // Exact Euler-Bernoulli frequencies of the hub-beam-payload system (docs/fidelity.md, Sec. 1).
  m.def(
      "exact_beam_ratios",
      [](const BeamParameters& beam) {
        const ExactBeamRatios r = exact_beam_ratios(beam);
        return py::make_tuple(r.hub, r.payload_mass, r.payload_inertia);
      },
      py::arg("beam"),
      R"doc(
The dimensionless numbers the exact eigenvalues depend on.

Returns
-------
tuple of float
    (I_h / (rho A L^3), m_p / (rho A L), J_p / (rho A L^3)).
)doc");
  m.def(
      "exact_eigenvalues",
      [](double hub_ratio, double payload_mass_ratio, double payload_inertia_ratio, int n) {
        return exact_eigenvalues({hub_ratio, payload_mass_ratio, payload_inertia_ratio}, n);
      },
      py::arg("hub_ratio"), py::arg("payload_mass_ratio") = 0.0,
      py::arg("payload_inertia_ratio") = 0.0, py::arg("n") = 5,
      R"doc(
The first n eigenvalues b_n = beta_n L of the beam on a free hub with a tip payload.

Parameters
----------
hub_ratio : float
    I_h / (rho A L^3), >= 0 (0: pinned-free; large: clamped-free).
payload_mass_ratio : float
    m_p / (rho A L), >= 0.
payload_inertia_ratio : float
    J_p / (rho A L^3), >= 0.
n : int
    Number of eigenvalues, 1..1000.

Returns
-------
ndarray, shape (n,)
    Ascending; the rigid-body root b = 0 is left out.
)doc");
  m.def("frequency_determinant",
        [](double b, double hub_ratio, double payload_mass_ratio, double payload_inertia_ratio) {
          return frequency_determinant(b, {hub_ratio, payload_mass_ratio, payload_inertia_ratio});
        },
        py::arg("b"), py::arg("hub_ratio"), py::arg("payload_mass_ratio") = 0.0,
        py::arg("payload_inertia_ratio") = 0.0,
        R"doc(
The bounded frequency determinant Delta(b) (docs/fidelity.md, Eq. (1.7)); zero at b = beta_n L.

Parameters
----------
b : float
    beta L, > 0.
hub_ratio, payload_mass_ratio, payload_inertia_ratio : float
    As for :func:`exact_eigenvalues`.

Returns
-------
float
)doc");
  m.def("exact_frequencies", &exact_natural_frequencies, py::arg("beam"), py::arg("n"),
        R"doc(
Exact natural frequencies of the flexible modes of the Euler-Bernoulli beam on a hub free to
rotate, with the tip payload: omega_n = (b_n / L)^2 sqrt(E I / (rho A)).

Parameters
----------
beam : BeamParameters
n : int
    Number of frequencies, 1..1000.

Returns
-------
ndarray, shape (n,)
    rad/s, ascending (the rigid-body mode at 0 is left out, as in
    ``AmmModel.natural_frequencies``).
)doc");
}

}  // namespace flexarm::python
