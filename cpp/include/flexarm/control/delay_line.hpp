#pragma once
/// @file
/// A fixed-capacity delay line of scalar samples: the memory of the delayed-feedback law.

#include "flexarm/runtime/delay_line.hpp"

namespace flexarm {

/// Converts a delay in seconds to whole samples at rate_hz. A delay that is not a whole
/// number of samples (to 1e-9 of a sample) is refused rather than silently rounded.
/// @throws InvalidArgument if tau_s is not finite and > 0, rate_hz not finite and > 0, or
/// tau_s * rate_hz is not an integer.
int delay_in_samples(double tau_s, double rate_hz);

/// Ring buffer returning the sample pushed `delay` pushes ago. All storage is allocated in
/// the constructor; push() and reset() allocate nothing and cannot fail. The ring is
/// runtime::DelayLine<runtime::Dynamic> (runtime/delay_line.hpp; a fixed-capacity one for
/// firmware is there too); this class always throws on bad input.
class DelayLine {
 public:
  /// @param delay_samples d >= 1. @throws InvalidArgument otherwise.
  explicit DelayLine(int delay_samples);

  int delay() const noexcept { return line_.delay(); }

  /// Fills the pre-history: y(t) = value for every t < 0.
  void reset(double value) noexcept { line_.reset(value); }

  /// Stores y(t_k) and returns y(t_{k-d}).
  double push(double value) noexcept { return line_.push(value); }

 private:
  runtime::DelayLine<runtime::Dynamic> line_;
};

}  // namespace flexarm
