#pragma once
/// @file
/// Clamped-free (cantilever) beam modes, the assumed modes of the AMM (docs/theory.md, Sec. 2).

#include <Eigen/Core>

namespace flexarm {

/// How each mode shape phi_i is scaled (docs/theory.md, Eq. (2.4)).
enum class ModeNormalization {
  /// phi_i(L) = 1: q_i is the tip deflection contributed by mode i, in metres. Default.
  UnitTip,
  /// rho A * integral of phi_i^2 over [0, L] = 1 (beam alone, without the payload).
  Mass,
  /// The textbook form cosh - cos - sigma (sinh - sin): integral of phi_i^2 = L, |phi_i(L)| = 2.
  Classical,
};

/// Parses "unit_tip", "mass" or "classical". @throws InvalidArgument otherwise.
ModeNormalization parse_mode_normalization(const char* name);
/// The name parse_mode_normalization accepts.
const char* to_string(ModeNormalization normalization) noexcept;

/// i-th root (i = 1, 2, ...) of the clamped-free frequency equation 1 + cos(b) cosh(b) = 0,
/// b = beta_i L: 1.87510407, 4.69409113, 7.85475744, ... (docs/theory.md, Eq. (2.2)).
/// @throws InvalidArgument if i < 1.
double clamped_free_eigenvalue(int i);

/// The first n clamped-free mode shapes of a beam of length L, evaluated in a form free of
/// the cosh/sinh cancellation that ruins the textbook formula for large beta x
/// (docs/theory.md, Eq. (2.3)).
class ClampedFreeModes {
 public:
  /// @param n_modes number of modes, >= 1. @param length beam length L, m, > 0.
  /// @param mass_per_length rho A, kg/m, > 0 (only used by ModeNormalization::Mass).
  /// @throws InvalidArgument for a bad argument.
  ClampedFreeModes(int n_modes, double length, double mass_per_length,
                   ModeNormalization normalization);

  int size() const noexcept { return static_cast<int>(beta_.size()); }
  double length() const noexcept { return length_; }
  ModeNormalization normalization() const noexcept { return normalization_; }

  /// beta_i, 1/m (index i from 0).
  double beta(int i) const { return beta_(i); }
  /// Scale factor applied to the classical shape.
  double scale(int i) const { return scale_(i); }

  /// d^order phi_i / dx^order at x (order 0..3), with the chosen normalisation.
  double evaluate(int i, double x, int order = 0) const;

  /// phi_i(L) and phi_i'(L) for all modes.
  Eigen::VectorXd tip_values() const;
  Eigen::VectorXd tip_slopes() const;

  /// Integral of phi_i^2 over [0, L] (the shapes are orthogonal, so this is the whole Gram
  /// matrix), closed form.
  Eigen::VectorXd integral_of_square() const;
  /// Integral of x phi_i(x) over [0, L] = phi_i''(0) / beta_i^4, closed form.
  Eigen::VectorXd first_moment() const;

 private:
  double length_;
  ModeNormalization normalization_;
  Eigen::VectorXd beta_;
  Eigen::VectorXd sigma_;
  Eigen::VectorXd growth_;  // (1 - sigma_i) e^(beta_i L)
  Eigen::VectorXd scale_;
};

}  // namespace flexarm
