#include "flexarm/core/limits.hpp"

#include <cmath>
#include <cstdio>

#include "flexarm/core/error.hpp"

namespace flexarm::limits {

namespace {

// counts exactly (2147483648, not 2.14748e+09), anything else as format_number does
std::string number(double value) {
  if (std::isfinite(value) && std::floor(value) == value && std::abs(value) < 1e15) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.0f", value);
    return buffer;
  }
  return detail::format_number(value);
}

[[noreturn]] void refuse(const std::string& what, const std::string& limit) {
  throw InvalidArgument(what + "; the limit is " + limit + " (docs/limits.md)");
}

}  // namespace

double trajectory_bytes(double samples, int n_states) noexcept {
  return samples * (static_cast<double>(n_states) + 6.0) * 8.0;
}

std::string format_bytes(double bytes) {
  static const char* const units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  int unit = 0;
  while (bytes >= 1024.0 && unit < 6) {
    bytes /= 1024.0;
    ++unit;
  }
  char buffer[48];
  if (unit == 0) {
    std::snprintf(buffer, sizeof buffer, "%.0f B", bytes);
  } else {
    std::snprintf(buffer, sizeof buffer, "%.3g %s", bytes, units[unit]);
  }
  return buffer;
}

void check_run_size(double duration_s, double rate_hz, double substeps, int n_states, double runs) {
  const double samples = duration_s * rate_hz;
  // without the model's size, the smallest model (1 mode, 4 states) gives a lower bound
  const double bytes = trajectory_bytes(samples + 1.0, n_states > 0 ? n_states : 4) * runs;
  // the message is built only for a refusal: every run passes here, most more than once
  auto memory = [&] {
    return " would need " + std::string(n_states > 0 ? "" : "at least ") + format_bytes(bytes) +
           " for the trajectory" + (runs > 1.0 ? "s of " + number(runs) + " runs" : std::string());
  };
  if (!(samples >= 1.0)) {  // also here, so that every caller refuses before any work
    throw InvalidArgument("duration_s * rate_hz must be at least 1 sample, got " +
                          detail::format_number(samples));
  }
  if (!(samples <= kMaxSamples)) {
    refuse("duration_s * rate_hz = " + number(samples) + " samples" + memory(),
           number(kMaxSamples) + " samples (" + number(kMaxSamples / rate_hz) + " s at " +
               number(rate_hz) + " Hz)");
  }
  check_substeps(substeps);
  if (!(samples * substeps <= kMaxRk4Steps)) {
    refuse("duration_s * rate_hz * substeps = " + number(samples * substeps) + " RK4 steps",
           number(kMaxRk4Steps) + " steps");
  }
  if (n_states > 0 && !(bytes <= kMaxTrajectoryBytes)) {
    refuse("duration_s * rate_hz = " + number(samples) + " samples of " + std::to_string(n_states) +
               " states" + memory(),
           format_bytes(kMaxTrajectoryBytes));
  }
}

void check_substeps(double substeps) {
  if (!(substeps >= 1.0 && substeps <= kMaxSubsteps && std::floor(substeps) == substeps)) {
    if (!(substeps >= 1.0) || std::floor(substeps) != substeps) {
      throw InvalidArgument("substeps must be an integer >= 1, got " + number(substeps));
    }
    refuse("substeps = " + number(substeps) + " RK4 steps per period would need " +
               number(substeps) + " matrix products to build the step map",
           number(kMaxSubsteps));
  }
}

void check_shaper_samples(double samples, double duration_s, double sample_period) {
  if (!(samples <= kMaxShaperSamples)) {
    refuse("the digital shaper spans " + detail::format_number(duration_s) + " s = " +
               number(std::ceil(samples)) + " samples at " +
               detail::format_number(1.0 / sample_period) + " Hz and would need " +
               format_bytes(samples * 8.0) + " for its weights",
           number(kMaxShaperSamples) + " samples");
  }
}

void check_shaper_impulses(double impulses, int modes, const char* kind) {
  if (!(impulses <= kMaxShaperImpulses)) {
    refuse(std::string("a ") + kind + " shaper of " + std::to_string(modes) +
               " modes convolves to " + number(impulses) + " impulses",
           number(kMaxShaperImpulses) + " impulses; shape fewer modes or use a kind with " +
               "fewer impulses (zv)");
  }
}

void check_count(const char* name, double value, double lo, double hi, const char* what) {
  if (!(std::isfinite(value) && std::floor(value) == value && value >= lo)) {
    throw InvalidArgument(std::string(name) + " must be an integer >= " + number(lo) + ", got " +
                          number(value));
  }
  if (value > hi) {
    refuse(std::string(name) + " = " + number(value) + " is too large (" + what + ")", number(hi));
  }
}

namespace {

/// "an eigenproblem of 5006 unknowns (191 MiB for its matrix)"
std::string eigenproblem(double unknowns) {
  return "an eigenproblem of " + number(unknowns) + " unknowns (" +
         format_bytes(unknowns * unknowns * 8.0) + " for its matrix)";
}

}  // namespace

void check_nodes(double nodes) {
  if (!(std::isfinite(nodes) && std::floor(nodes) == nodes && nodes >= 0.0 && nodes != 1.0)) {
    // one node collocates nothing of the delay (the automatic choice is at least 20)
    throw InvalidArgument("nodes must be 0 (automatic) or an integer >= 2, got " +
                          number(nodes));
  }
  if (nodes > kMaxNodes) {
    refuse("nodes = " + number(nodes) + " Chebyshev nodes would need " + eigenproblem(nodes) +
               " at least",
           std::to_string(kMaxNodes) + " nodes");
  }
}

void check_delay_samples(const char* name, double d, int n) {
  if (d > kMaxDelaySamples) {
    refuse(std::string(name) + " = " + number(d) + " samples would need " + eigenproblem(d + n) +
               " for the sampled loop",
           std::to_string(kMaxDelaySamples) +
               " samples; analyse the continuous loop only (sampled=False, --no-sampled)");
  }
}

void check_delay_scan(double max_delay_samples, int n) {
  if (max_delay_samples > kMaxDelayScan) {
    refuse("max_delay_samples = " + number(max_delay_samples) + " would need one eigenproblem " +
               "per delay, up to " + eigenproblem(max_delay_samples + n),
           std::to_string(kMaxDelayScan));
  }
}

}  // namespace flexarm::limits
