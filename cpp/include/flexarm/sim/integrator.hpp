#pragma once
/// @file
/// Which integrator advances the plant between control instants, and the settings of the
/// optional SUNDIALS CVODE integrator (docs/fidelity.md, Sec. 3). Available in every build;
/// whether CVODE itself is compiled in is FLEXARM_HAS_CVODE in flexarm/config.hpp.

namespace flexarm {

/// The plant integrator of the sampled-data loop.
enum class Integrator {
  Rk4,    ///< fixed-step classical RK4, SimulationOptions::substeps steps per period (default)
  Cvode,  ///< SUNDIALS CVODE, adaptive, re-initialised at every control instant
};

/// CVODE's linear multistep family.
enum class CvodeMethod {
  Bdf,    ///< backward differentiation formulas, orders 1-5 (stiff problems; default)
  Adams,  ///< Adams-Moulton, orders 1-12 (non-stiff problems)
};

/// Settings of the CVODE integrator. Both methods use Newton iteration with a dense direct
/// linear solver and the exact (constant) Jacobian A.
struct CvodeOptions {
  CvodeMethod method = CvodeMethod::Bdf;
  double rtol = 1e-8;       ///< relative tolerance, in [1e-14, 1e-2]
  double atol = 1e-12;      ///< absolute tolerance on every state (SI units), finite and > 0
  long max_steps = 100000;  ///< internal steps allowed per control period, >= 1
};

/// Parses "rk4" or "cvode". @throws InvalidArgument otherwise.
Integrator parse_integrator(const char* name);
/// Parses "bdf" or "adams". @throws InvalidArgument otherwise.
CvodeMethod parse_cvode_method(const char* name);
/// The names the parsers accept.
const char* to_string(Integrator integrator) noexcept;
const char* to_string(CvodeMethod method) noexcept;

/// True when flexarm was built with SUNDIALS CVODE (FLEXARM_HAS_CVODE).
bool has_cvode() noexcept;

}  // namespace flexarm
