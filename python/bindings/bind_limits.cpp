#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "flexarm/core/limits.hpp"

namespace py = pybind11;

namespace flexarm::python {

void bind_limits(py::module_& m) {
  py::module_ l = m.def_submodule("limits", R"doc(
Every size a user can set, with its limit (cpp/include/flexarm/core/limits.hpp,
docs/limits.md). The Python package checks with these numbers and functions, so a size is
refused with the same message before Python or C++ allocates anything.
)doc");
  l.attr("MAX_SAMPLES") = limits::kMaxSamples;
  l.attr("MAX_TRAJECTORY_BYTES") = limits::kMaxTrajectoryBytes;
  l.attr("MAX_SUBSTEPS") = limits::kMaxSubsteps;
  l.attr("MAX_RK4_STEPS") = limits::kMaxRk4Steps;
  l.attr("MAX_MODES") = limits::kMaxModes;
  l.attr("MAX_STATES") = limits::kMaxStates;
  l.attr("MAX_SWEEP_POINTS") = limits::kMaxSweepPoints;
  l.attr("MAX_SWEEP_SAMPLES") = limits::kMaxSweepSamples;
  l.attr("MAX_CHART_POINTS") = limits::kMaxChartPoints;
  l.attr("MAX_NODES") = limits::kMaxNodes;
  l.attr("MAX_ROOTS") = limits::kMaxRoots;
  l.attr("MAX_DELAY_SAMPLES") = limits::kMaxDelaySamples;
  l.attr("MAX_DELAY_SCAN") = limits::kMaxDelayScan;
  l.attr("MAX_SHAPER_SAMPLES") = limits::kMaxShaperSamples;
  l.attr("MAX_SHAPER_IMPULSES") = limits::kMaxShaperImpulses;
  l.attr("MAX_DELAY_LINE") = limits::kMaxDelayLine;
  l.def("trajectory_bytes", &limits::trajectory_bytes, py::arg("samples"), py::arg("n_states"),
        "Bytes of one run's trajectory: samples x (n_states + 6) doubles.");
  l.def("format_bytes", &limits::format_bytes, py::arg("bytes"), "'44.7 GiB', '3.2 MiB'.");
  l.def("check_run_size", &limits::check_run_size, py::arg("duration_s"), py::arg("rate_hz"),
        py::arg("substeps"), py::arg("n_states") = 0, py::arg("runs") = 1.0,
        R"doc(
Refuse runs too large for the limits: samples, substeps, RK4 steps, trajectory memory.

Parameters
----------
duration_s, rate_hz : float
    Simulated time, s, and control rate, Hz (finite, > 0).
substeps : float
    RK4 steps per control period.
n_states : int
    States of the model (0: not known yet; memory is then not checked).
runs : float
    Runs held in memory at once.

Raises
------
InvalidParameterError
    Naming the size, the memory or work it would need and the limit.
)doc");
  l.def("check_nodes", &limits::check_nodes, py::arg("nodes"),
        "Refuse more Chebyshev nodes than MAX_NODES (InvalidParameterError).");
  l.def("check_delay_samples", &limits::check_delay_samples, py::arg("name"), py::arg("d"),
        py::arg("n"),
        "Refuse a sampled-loop delay of more than MAX_DELAY_SAMPLES samples (n: loop states).");
  l.def("check_delay_scan", &limits::check_delay_scan, py::arg("max_delay_samples"), py::arg("n"),
        "Refuse a delay scan past MAX_DELAY_SCAN samples (n: loop states).");
  l.def("check_count", &limits::check_count, py::arg("name"), py::arg("value"), py::arg("lo"),
        py::arg("hi"), py::arg("what"),
        R"doc(
Refuse a count that is not an integer in [lo, hi]; ``what`` says what the count would need.

Raises
------
InvalidParameterError
)doc");
}

}  // namespace flexarm::python
