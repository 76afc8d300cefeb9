#include "flexarm/control/delay_line.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "flexarm/core/error.hpp"
#include "flexarm/core/limits.hpp"

namespace flexarm {

int delay_in_samples(double tau_s, double rate_hz) {
  detail::require_positive("delay tau (s)", tau_s);
  detail::require_positive("rate (Hz)", rate_hz);
  const double samples = tau_s * rate_hz;
  const double whole = std::round(samples);
  if (samples > limits::kMaxDelayLine + 0.5) {
    throw InvalidArgument("delay tau = " + detail::format_number(tau_s) + " s is " +
                          detail::format_number(samples) + " samples at " +
                          detail::format_number(rate_hz) + " Hz; the limit is " +
                          std::to_string(limits::kMaxDelayLine) +
                          " samples (the delay line's memory; docs/limits.md)");
  }
  if (std::abs(samples - whole) > 1e-9 * std::max(1.0, samples)) {
    throw InvalidArgument("delay tau = " + detail::format_number(tau_s) + " s is " +
                          detail::format_number(samples) + " samples at " +
                          detail::format_number(rate_hz) +
                          " Hz; it must be a whole number of samples (choose tau = d / rate)");
  }
  return static_cast<int>(whole);
}

}  // namespace flexarm
