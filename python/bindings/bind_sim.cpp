#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "flexarm/sim/simulate.hpp"

namespace py = pybind11;

namespace flexarm::python {

void bind_sim(py::module_& m) {
  m.def(
      "simulate",
      [](const AmmModel& model, const Controller& controller,
         const Eigen::Ref<const Eigen::VectorXd>& x0, double rate_hz, double duration_s,
         int substeps) {
        SimulationResult r;
        {
          py::gil_scoped_release release;
          r = simulate(model, controller, x0, SimulationOptions{rate_hz, duration_s, substeps});
        }
        py::dict out;
        out["time"] = std::move(r.time);
        out["states"] = std::move(r.states);
        out["control"] = std::move(r.control);
        out["outputs"] = std::move(r.outputs);
        return out;
      },
      py::arg("model"), py::arg("controller"), py::arg("x0"), py::arg("rate_hz") = 1000.0,
      py::arg("duration_s") = 2.0, py::arg("substeps") = 1,
      R"doc(
Sampled-data closed loop: fixed-step RK4, control held over each period.

Parameters
----------
model : AmmModel
controller : OpenLoop | PdController | DelayedFeedbackController | StateFeedbackController
x0 : ndarray, shape (n_states,)
    Initial state in the model's ordering [theta, q, theta', q'].
rate_hz : float
    Control rate, Hz.
duration_s : float
    Simulated time, s.
substeps : int
    RK4 plant steps per control period.

Returns
-------
dict
    'time' (N+1,), 's'; 'states' (N+1, n_states); 'control' (N+1,), N m;
    'outputs' (N+1, 4): hub angle, hub velocity, tip deflection, tip displacement.
)doc");
}

}  // namespace flexarm::python
