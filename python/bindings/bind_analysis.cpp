#include <cmath>
#include <complex>

#include <pybind11/complex.h>
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "flexarm/analysis/delay_stability.hpp"
#include "flexarm/analysis/quasi_polynomial.hpp"
#include "flexarm/analysis/sampled_boundary.hpp"
#include "flexarm/analysis/sampled_delay_loop.hpp"
#include "flexarm/analysis/stability_chart.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/model/amm_model.hpp"

namespace py = pybind11;

namespace flexarm::python {

namespace {

RootOptions root_options(int count, int nodes, double residual_tolerance, int max_iterations) {
  RootOptions o;
  o.count = count;
  o.nodes = nodes;
  o.residual_tolerance = residual_tolerance;
  o.max_iterations = max_iterations;
  return o;
}

}  // namespace

void bind_analysis(py::module_& m) {
  py::class_<DelayLoop>(m, "DelayLoop", R"doc(
x' = A x + b u with u = -f^T x(t) - h^T x(t - tau) (docs/delay-stability.md, Eq. (D1)).

Build one with dfs_delay_loop, delay_loop or delay_loop_from_coefficients.
)doc")
      .def_readonly("A", &DelayLoop::A, "Plant matrix, n x n.")
      .def_readonly("b", &DelayLoop::b, "Plant input vector, n.")
      .def_readonly("f", &DelayLoop::f, "Instantaneous feedback row, n.")
      .def_readonly("h", &DelayLoop::h, "Delayed feedback row, n.")
      .def_property_readonly("size", &DelayLoop::size);

  m.def("dfs_delay_loop", &dfs_delay_loop, py::arg("model"), py::arg("k"),
        R"doc(
The DFS loop u = -k (theta(t) - theta(t - tau)) on the model (paper Sec. 4.1).

Parameters
----------
model : AmmModel
k : float
    DFS gain, N m/rad, non-zero.

Returns
-------
DelayLoop
)doc");

  m.def(
      "delay_loop",
      [](const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::VectorXd>& b,
         const Eigen::Ref<const Eigen::VectorXd>& c, double kp, double kd,
         double g) { return delay_loop(A, b, c, DelayedOutputFeedback{kp, kd, g}); },
      py::arg("A"), py::arg("b"), py::arg("c"), py::arg("kp"), py::arg("kd"), py::arg("g"),
      R"doc(
The loop of plant (A, b, c) under u = -(kp y + kd y') - g y(t - tau), y = c^T x.

Parameters
----------
A : ndarray, (n, n)
b, c : ndarray, (n,)
kp, kd : float
    Instantaneous proportional and derivative gains (kd needs c^T b = 0).
g : float
    Gain on the delayed output, non-zero.

Returns
-------
DelayLoop
)doc");

  m.def("delay_loop_from_coefficients", &delay_loop_from_coefficients, py::arg("P"), py::arg("Q"),
        R"doc(
A loop whose characteristic function is P(s) + Q(s) e^{-s tau}.

Parameters
----------
P, Q : ndarray
    Real coefficients, highest power first; deg Q < deg P.

Returns
-------
DelayLoop
)doc");

  py::class_<QuasiPolynomial>(m, "QuasiPolynomial", "Coefficients of P (monic) and Q.")
      .def_readonly("P", &QuasiPolynomial::P, "P, highest power first, n + 1 entries.")
      .def_readonly("Q", &QuasiPolynomial::Q, "Q, highest power first, n entries.")
      .def_readonly("radius", &QuasiPolynomial::radius, "Interpolation radius rho, rad/s.");

  m.def("characteristic_coefficients", &characteristic_coefficients, py::arg("loop"),
        R"doc(
Coefficients of P and Q by interpolation on a circle (docs, Eq. (D4)).

Parameters
----------
loop : DelayLoop

Returns
-------
QuasiPolynomial
)doc");

  m.def(
      "characteristic_value",
      [](const DelayLoop& loop, std::complex<double> s, double tau) {
        const CharacteristicValue v = characteristic_value(loop, s, tau);
        return py::make_tuple(v.delta_over_p, v.g, v.relative_residual);
      },
      py::arg("loop"), py::arg("s"), py::arg("tau"), R"doc(
Delta(s, tau) / P(s), G(s) and the relative residual |Delta| / (|P| + |Q e^{-s tau}|).

Parameters
----------
loop : DelayLoop
s : complex
    1/s.
tau : float
    Delay, s, >= 0.

Returns
-------
tuple of (complex, complex, float)
)doc");

  py::class_<Crossing>(m, "Crossing", "A crossing frequency (paper Eq. (13)-(15)).")
      .def_readonly("omega", &Crossing::omega, "rad/s")
      .def_readonly("beta", &Crossing::beta, "rad, in [0, 2 pi)")
      .def_readonly("direction", &Crossing::direction, "+1 towards instability, -1 back, 0 touch")
      .def_readonly("delays", &Crossing::delays, "tau_k, s")
      .def_readonly("root_speeds", &Crossing::root_speeds, "Re ds/dtau at each tau_k, 1/s^2")
      // the same fields under the names with units that flexarm.stability documents
      .def_property_readonly(
          "omega_rad_s", [](const Crossing& c) { return c.omega; }, "omega, rad/s")
      .def_property_readonly(
          "frequency_hz",
          // acos(-1) is the double nearest pi, as math.pi (no second pi constant here)
          [](const Crossing& c) { return c.omega / (2.0 * std::acos(-1.0)); }, "omega / 2 pi, Hz")
      .def_property_readonly(
          "beta_rad", [](const Crossing& c) { return c.beta; }, "beta, rad, in [0, 2 pi)")
      .def_property_readonly(
          "delays_s", [](const Crossing& c) { return c.delays; }, "tau_k, s");
  py::class_<ZeroRoot>(m, "ZeroRoot", "The root at s = 0 (docs, Sec. 2.3).")
      .def_readonly("persistent", &ZeroRoot::persistent)
      .def_readonly("multiplicity_at_zero_delay", &ZeroRoot::multiplicity_at_zero_delay)
      .def_readonly("departure_speed", &ZeroRoot::departure_speed, "1/s^2")
      .def_readonly("crossing_delay", &ZeroRoot::crossing_delay, "s (inf if none)")
      .def_readonly("crossing_direction", &ZeroRoot::crossing_direction)
      .def_property_readonly(
          "crossing_delay_s",
          [](const ZeroRoot& z) -> py::object {
            if (std::isfinite(z.crossing_delay)) return py::float_(z.crossing_delay);
            return py::none();
          },
          "s at which a real root passes through s = 0, or None");
  py::class_<DelayEvent>(m, "DelayEvent", "A critical delay.")
      .def_readonly("tau", &DelayEvent::tau, "s")
      .def_readonly("omega", &DelayEvent::omega, "rad/s")
      .def_readonly("direction", &DelayEvent::direction)
      .def_readonly("unstable_after", &DelayEvent::unstable_after);
  py::class_<DelayInterval>(m, "DelayInterval", "An open stable delay interval.")
      .def_readonly("lower", &DelayInterval::lower, "s")
      .def_readonly("upper", &DelayInterval::upper, "s (inf if unbounded)");
  py::class_<CrossingAnalysis>(m, "CrossingAnalysis", "Result of analyze_crossings.")
      .def_readonly("crossings", &CrossingAnalysis::crossings)
      .def_readonly("zero_root", &CrossingAnalysis::zero_root)
      .def_readonly("unstable_at_zero_delay", &CrossingAnalysis::unstable_at_zero_delay)
      .def_readonly("unstable_just_after_zero", &CrossingAnalysis::unstable_just_after_zero)
      .def_readonly("events", &CrossingAnalysis::events)
      .def_readonly("stable_intervals", &CrossingAnalysis::stable_intervals)
      .def_readonly("horizon", &CrossingAnalysis::horizon, "s");
  py::class_<CharacteristicRoot>(m, "CharacteristicRoot", "A Newton-refined root.")
      .def_readonly("s", &CharacteristicRoot::s, "1/s")
      .def_readonly("spectral", &CharacteristicRoot::spectral, "collocation estimate, 1/s")
      .def_readonly("residual", &CharacteristicRoot::residual)
      .def_readonly("iterations", &CharacteristicRoot::iterations)
      .def_readonly("converged", &CharacteristicRoot::converged);
  py::class_<RootsResult>(m, "RootsResult", "Rightmost roots at one delay.")
      .def_readonly("tau", &RootsResult::tau, "s")
      .def_readonly("nodes", &RootsResult::nodes)
      .def_readonly("roots", &RootsResult::roots)
      .def_readonly("persistent_zero_roots", &RootsResult::persistent_zero_roots)
      .def_readonly("spectral_abscissa", &RootsResult::spectral_abscissa, "1/s");
  py::class_<DelayStabilityResult>(m, "DelayStabilityResult", "analyze_delay_stability result.")
      .def_readonly("coefficients", &DelayStabilityResult::coefficients)
      .def_readonly("crossings", &DelayStabilityResult::crossings)
      .def_readonly("roots", &DelayStabilityResult::roots)
      .def_readonly("stable", &DelayStabilityResult::stable)
      .def_readonly("stable_by_roots", &DelayStabilityResult::stable_by_roots);

  m.def(
      "analyze_crossings",
      [](const DelayLoop& loop, double tau_max, double axis_tolerance) {
        return analyze_crossings(loop, CrossingOptions{tau_max, axis_tolerance});
      },
      py::arg("loop"), py::arg("tau_max") = 0.0, py::arg("axis_tolerance") = 1e-6, R"doc(
Crossing frequencies, critical delays, directions and stable delay intervals.

Parameters
----------
loop : DelayLoop
tau_max : float
    Report critical delays at least up to this delay, s.
axis_tolerance : float
    Relative distance from the imaginary axis of a Hamiltonian eigenvalue to be a candidate.

Returns
-------
CrossingAnalysis
)doc");

  m.def(
      "rightmost_roots",
      [](const DelayLoop& loop, double tau, int count, int nodes, double residual_tolerance,
         int max_iterations) {
        py::gil_scoped_release release;
        return rightmost_roots(loop, tau,
                               root_options(count, nodes, residual_tolerance, max_iterations));
      },
      py::arg("loop"), py::arg("tau"), py::arg("count") = 6, py::arg("nodes") = 0,
      py::arg("residual_tolerance") = 1e-10, py::arg("max_iterations") = 40, R"doc(
Rightmost characteristic roots by Chebyshev collocation of the infinitesimal generator,
refined by Newton on Delta(s, tau).

Parameters
----------
loop : DelayLoop
tau : float
    Delay, s, >= 0.
count : int
    Roots returned (Im s >= 0 representatives).
nodes : int
    Chebyshev nodes M (0: automatic).
residual_tolerance : float
    Relative residual a root must reach to count as converged.
max_iterations : int
    Newton iterations per root.

Returns
-------
RootsResult
)doc");

  m.def(
      "newton_root",
      [](const DelayLoop& loop, std::complex<double> s0, double tau, double residual_tolerance,
         int max_iterations) {
        return newton_root(loop, s0, tau, root_options(1, 0, residual_tolerance, max_iterations));
      },
      py::arg("loop"), py::arg("s0"), py::arg("tau"), py::arg("residual_tolerance") = 1e-10,
      py::arg("max_iterations") = 40, R"doc(
Newton on Delta(s, tau) from s0.

Parameters
----------
loop : DelayLoop
s0 : complex
tau : float
residual_tolerance : float
max_iterations : int

Returns
-------
CharacteristicRoot
)doc");

  m.def(
      "analyze_delay_stability",
      [](const DelayLoop& loop, double tau, double tau_max, double axis_tolerance, int count,
         int nodes, double residual_tolerance, int max_iterations) {
        py::gil_scoped_release release;
        return analyze_delay_stability(
            loop, tau, CrossingOptions{tau_max, axis_tolerance},
            root_options(count, nodes, residual_tolerance, max_iterations));
      },
      py::arg("loop"), py::arg("tau"), py::arg("tau_max") = 0.0, py::arg("axis_tolerance") = 1e-6,
      py::arg("count") = 6, py::arg("nodes") = 0, py::arg("residual_tolerance") = 1e-10,
      py::arg("max_iterations") = 40, R"doc(
Crossing analysis, rightmost roots at tau and the coefficients of P and Q.

Parameters
----------
loop : DelayLoop
tau : float
    Delay, s, >= 0.
tau_max, axis_tolerance :
    As in analyze_crossings.
count, nodes, residual_tolerance, max_iterations :
    As in rightmost_roots.

Returns
-------
DelayStabilityResult
)doc");

  py::class_<ZohDiscretization>(m, "ZohDiscretization", "x+ = Phi x + Gamma u (Eq. (D13)).")
      .def_readonly("Phi", &ZohDiscretization::Phi)
      .def_readonly("Gamma", &ZohDiscretization::Gamma)
      .def_readonly("period", &ZohDiscretization::period, "s");
  m.def("zoh_discretize", &zoh_discretize, py::arg("A"), py::arg("b"), py::arg("period"),
        R"doc(
Exact zero-order-hold discretisation over one period.

Parameters
----------
A : ndarray, (n, n)
b : ndarray, (n,)
period : float
    T, s.

Returns
-------
ZohDiscretization
)doc");
  m.def("lifted_loop_matrix", &lifted_loop_matrix, py::arg("loop"), py::arg("zoh"), py::arg("d"),
        py::arg("c") = 0,
        R"doc(
Lifted closed-loop matrix of the sampled loop with d samples of delay (Eq. (D14)) and c
samples of computation delay (Eq. (D15)).

Parameters
----------
loop : DelayLoop
zoh : ZohDiscretization
d : int
    Delay, samples, >= 1.
c : int
    Computation delay, samples, >= 0: the command computed at t_k is applied from t_(k+c).

Returns
-------
ndarray, (n + d + c, n + d + c)
)doc");

  py::class_<SampledLoopResult>(m, "SampledLoopResult", "The sampled loop (docs, Sec. 5).")
      .def_readonly("rate_hz", &SampledLoopResult::rate_hz)
      .def_readonly("delay_samples", &SampledLoopResult::delay_samples)
      .def_readonly("computation_delay_samples", &SampledLoopResult::computation_delay_samples)
      .def_readonly("eigenvalues", &SampledLoopResult::eigenvalues)
      .def_readonly("spectral_radius", &SampledLoopResult::spectral_radius)
      .def_readonly("persistent_unit_roots", &SampledLoopResult::persistent_unit_roots)
      .def_readonly("stable", &SampledLoopResult::stable)
      .def_readonly("radius_by_delay", &SampledLoopResult::radius_by_delay)
      .def_readonly("max_stable_delay_samples", &SampledLoopResult::max_stable_delay_samples)
      .def_readonly("max_stable_is_lower_bound", &SampledLoopResult::max_stable_is_lower_bound)
      .def_property_readonly(
          "max_stable_delay_s",
          [](const SampledLoopResult& r) { return r.max_stable_delay_samples / r.rate_hz; },
          "max_stable_delay_samples / rate_hz, s")
      .def_property_readonly(
          "equivalent_roots",
          [](const SampledLoopResult& r) {
            // log(z) rate_hz: the continuous exponents the sampled eigenvalues stand for
            Eigen::VectorXcd s(r.eigenvalues.size());
            for (Eigen::Index i = 0; i < s.size(); ++i) s[i] = std::log(r.eigenvalues[i]) * r.rate_hz;
            return s;
          },
          "log(z) rate_hz for each eigenvalue, 1/s");
  m.def(
      "analyze_sampled_loop",
      [](const DelayLoop& loop, int d, double rate_hz, int max_delay_samples,
         int computation_delay_samples) {
        py::gil_scoped_release release;
        return analyze_sampled_loop(
            loop, d, SampledOptions{rate_hz, max_delay_samples, computation_delay_samples});
      },
      py::arg("loop"), py::arg("d"), py::arg("rate_hz") = 1000.0, py::arg("max_delay_samples") = 0,
      py::arg("computation_delay_samples") = 0,
      R"doc(
The sampled loop at d samples and the scan for the largest stable delay.

Parameters
----------
loop : DelayLoop
d : int
    Delay, samples, >= 1.
rate_hz : float
    Sampling rate, Hz.
max_delay_samples : int
    Scan limit (0: automatic).
computation_delay_samples : int
    c, samples between measurement and actuation (Eq. (D15)); 0: none.

Returns
-------
SampledLoopResult
)doc");

  m.def(
      "sampled_spectral_radius",
      [](const DelayLoop& loop, int d, double rate_hz, int computation_delay_samples) {
        return sampled_spectral_radius(loop, d, rate_hz, computation_delay_samples);
      },
      py::arg("loop"), py::arg("d"), py::arg("rate_hz") = 1000.0,
      py::arg("computation_delay_samples") = 0,
      R"doc(
The spectral radius of the sampled loop at d samples: analyze_sampled_loop(...).spectral_radius,
the same number, without the eigenvalues and the scan over the delay.

Parameters
----------
loop : DelayLoop
d : int
    Delay, samples, >= 1.
rate_hz : float
    Sampling rate, Hz.
computation_delay_samples : int
    c, samples between measurement and actuation (Eq. (D15)); 0: none.

Returns
-------
float
)doc");

  py::class_<CriticalPoint>(m, "CriticalPoint", "A point of a critical-delay curve.")
      .def_readonly("gain", &CriticalPoint::gain)
      .def_readonly("tau", &CriticalPoint::tau, "s")
      .def_readonly("omega", &CriticalPoint::omega, "rad/s")
      .def_readonly("direction", &CriticalPoint::direction);
  py::class_<SampledGainBoundary>(
      m, "SampledGainBoundary",
      "The sampled loop's exact stability boundary in the gain at one delay of d samples.")
      .def_readonly("delay_samples", &SampledGainBoundary::delay_samples)
      .def_readonly("crossing_gains", &SampledGainBoundary::crossing_gains,
                    "gains at which a root is on the unit circle (sorted, 0 included)")
      .def_readonly("crossing_omegas", &SampledGainBoundary::crossing_omegas,
                    "rad/sample in [0, pi], one per crossing gain")
      .def_readonly("edges", &SampledGainBoundary::edges, "interval i is (edges[i], edges[i + 1])")
      .def_readonly("stable", &SampledGainBoundary::stable, "per interval")
      .def_readonly("radius", &SampledGainBoundary::radius,
                    "spectral radius at each interval's middle")
      .def("stable_at", &SampledGainBoundary::stable_at, py::arg("k"),
           "Whether the loop is stable at gain k (on a crossing: the interval above).");
  m.def(
      "sampled_gain_boundary",
      [](const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::VectorXd>& b,
         const Eigen::Ref<const Eigen::VectorXd>& f1, const Eigen::Ref<const Eigen::VectorXd>& h1,
         double rate_hz, int delay_samples, double k_lo, double k_hi) {
        detail::require_positive("rate_hz", rate_hz);
        py::gil_scoped_release release;
        const ZohDiscretization zoh = zoh_discretize(A, b, 1.0 / rate_hz);
        return sampled_gain_boundary(A, b, f1, h1, zoh, delay_samples, k_lo, k_hi);
      },
      py::arg("A"), py::arg("b"), py::arg("f1"), py::arg("h1"), py::arg("rate_hz"),
      py::arg("delay_samples"), py::arg("k_lo"), py::arg("k_hi"), R"doc(
The exact stability boundary in the gain of the sampled loop family {A, b, k f1, k h1} at a
delay of d samples, for gains in [k_lo, k_hi]: the gains at which a root of 1 + k G_d(z)
crosses the unit circle, and each interval between them classified by one spectral radius.

Returns
-------
SampledGainBoundary
)doc");
  py::class_<StabilityChart>(m, "StabilityChart", "Stability chart over gains x delays.")
      .def_readonly("gains", &StabilityChart::gains)
      .def_readonly("delays", &StabilityChart::delays)
      .def_readonly("spectral_abscissa", &StabilityChart::spectral_abscissa)
      .def_readonly("spectral_radius", &StabilityChart::spectral_radius)
      .def_readonly("delay_samples", &StabilityChart::delay_samples)
      .def_readonly("sampled_stable", &StabilityChart::sampled_stable)
      .def_readonly("sampled_boundaries", &StabilityChart::sampled_boundaries)
      .def_readonly("critical", &StabilityChart::critical);
  m.def(
      "stability_chart",
      [](const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::VectorXd>& b,
         const Eigen::Ref<const Eigen::VectorXd>& f1, const Eigen::Ref<const Eigen::VectorXd>& h1,
         const Eigen::Ref<const Eigen::VectorXd>& gains,
         const Eigen::Ref<const Eigen::VectorXd>& delays, double rate_hz, bool sampled, int nodes,
         bool continuous) {
        py::gil_scoped_release release;
        ChartOptions options{rate_hz, sampled, nodes};
        options.continuous = continuous;
        return stability_chart(A, b, f1, h1, gains, delays, options);
      },
      py::arg("A"), py::arg("b"), py::arg("f1"), py::arg("h1"), py::arg("gains"), py::arg("delays"),
      py::arg("rate_hz") = 1000.0, py::arg("sampled") = true, py::arg("nodes") = 0,
      py::arg("continuous") = true, R"doc(
Stability chart of the loop family {A, b, k f1, k h1} over gains x delays.

Parameters
----------
A : ndarray, (n, n)
b, f1, h1 : ndarray, (n,)
gains : ndarray
    Gains k, non-zero.
delays : ndarray
    Delays tau, s, >= 0.
rate_hz : float
    Sampling rate of the sampled loop, Hz.
sampled : bool
    Also compute the sampled loop: its exact gain boundary per delay (sampled_stable,
    sampled_boundaries) and, with continuous, its spectral radius at every point.
nodes : int
    Chebyshev nodes (0: automatic).
continuous : bool
    Compute the continuous loop; false with sampled: the sampled-only chart.

Returns
-------
StabilityChart
)doc");
}

}  // namespace flexarm::python
