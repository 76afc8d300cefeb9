#include "flexarm/sim/integrator.hpp"

#include <cstring>
#include <string>

#include "flexarm/config.hpp"
#include "flexarm/core/error.hpp"

namespace flexarm {

Integrator parse_integrator(const char* name) {
  if (std::strcmp(name, "rk4") == 0) return Integrator::Rk4;
  if (std::strcmp(name, "cvode") == 0) return Integrator::Cvode;
  throw InvalidArgument(std::string("integrator must be 'rk4' or 'cvode', got '") + name + "'");
}

CvodeMethod parse_cvode_method(const char* name) {
  if (std::strcmp(name, "bdf") == 0) return CvodeMethod::Bdf;
  if (std::strcmp(name, "adams") == 0) return CvodeMethod::Adams;
  throw InvalidArgument(std::string("CVODE method must be 'bdf' or 'adams', got '") + name + "'");
}

const char* to_string(Integrator integrator) noexcept {
  switch (integrator) {
    case Integrator::Rk4: return "rk4";
    case Integrator::Cvode: return "cvode";
  }
  return "unknown";
}

const char* to_string(CvodeMethod method) noexcept {
  switch (method) {
    case CvodeMethod::Bdf: return "bdf";
    case CvodeMethod::Adams: return "adams";
  }
  return "unknown";
}

bool has_cvode() noexcept { return FLEXARM_HAS_CVODE != 0; }

}  // namespace flexarm
