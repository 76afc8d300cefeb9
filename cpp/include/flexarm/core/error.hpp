#pragma once
/// @file
/// The three kinds of failure in flexarm, defined once (see CONVENTIONS.md):
/// bad input at set-up -> InvalidArgument; numerical failure -> NumericalError;
/// internal invariants -> debug-only assert.

#include <stdexcept>
#include <string>

namespace flexarm {

/// Bad input detected at set-up. The message says what was wrong, what was expected,
/// what was given and what to do. pybind11 maps it to ValueError.
class InvalidArgument : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// A computation that could not produce a trustworthy result (a diverged simulation, a
/// Riccati equation without a stabilising solution, ...). The message says why and what
/// to change.
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace detail {

/// Formats a number with enough digits to be reproduced (%.17g shortened to %.6g where
/// that round-trips poorly matters less than readability in messages).
std::string format_number(double value);

/// Throws InvalidArgument "<name> must be <requirement>, got <value>" unless ok.
void require(bool ok, const char* name, const char* requirement, double value);

/// Throws unless value is finite and > 0.
void require_positive(const char* name, double value);

/// Throws unless value is finite and >= 0.
void require_non_negative(const char* name, double value);

}  // namespace detail
}  // namespace flexarm
