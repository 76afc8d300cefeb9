#include "flexarm/core/error.hpp"

#include <cmath>
#include <cstdio>

namespace flexarm::detail {

std::string format_number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", value);
  return buffer;
}

void require(bool ok, const char* name, const char* requirement, double value) {
  if (!ok) {
    throw InvalidArgument(std::string(name) + " must be " + requirement + ", got " +
                          format_number(value));
  }
}

void require_positive(const char* name, double value) {
  require(std::isfinite(value) && value > 0.0, name, "finite and > 0", value);
}

void require_non_negative(const char* name, double value) {
  require(std::isfinite(value) && value >= 0.0, name, "finite and >= 0", value);
}

}  // namespace flexarm::detail
