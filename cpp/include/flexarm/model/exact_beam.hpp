#pragma once
/// @file
/// Exact natural frequencies of the Euler-Bernoulli beam clamped to a hub that is free to
/// rotate, with a tip payload (point mass and rotary inertia): the continuous problem the
/// assumed-mode model approximates. Derivation, equation numbers and limitations:
/// docs/fidelity.md, Sec. 1.

#include <Eigen/Core>

#include "flexarm/model/beam.hpp"

namespace flexarm {

/// The three dimensionless numbers the eigenvalues b_n = beta_n L depend on
/// (docs/fidelity.md, Eq. (1.4)).
struct ExactBeamRatios {
  double hub = 0.0;              ///< I_h / (rho A L^3); 0 = pinned-free, -> infinity = clamped-free
  double payload_mass = 0.0;     ///< m_p / (rho A L), the payload mass over the beam mass
  double payload_inertia = 0.0;  ///< J_p / (rho A L^3)
};

/// The ratios of a beam. @throws InvalidArgument for a bad beam parameter (see validate()).
ExactBeamRatios exact_beam_ratios(const BeamParameters& beam);

/// The frequency determinant Delta(b) of docs/fidelity.md, Eq. (1.7): the 4 x 4 boundary-
/// condition determinant in the basis cos(b xi), sin(b xi), e^(-b xi), e^(b (xi - 1)), with
/// each row scaled by a positive factor so that every entry is bounded by 1 for every b > 0
/// and every ratio (no cosh/sinh overflow, no cancellation between them). Its zeros b > 0 are
/// exactly the eigenvalues beta_n L; b = 0 (the rigid-body rotation) is a trivial zero.
/// @param b beta L, > 0. @throws InvalidArgument for b not finite and > 0 or a bad ratio.
double frequency_determinant(double b, const ExactBeamRatios& ratios);

/// The first n eigenvalues b_n = beta_n L > 0, ascending, of the hub-beam-payload problem:
/// sign changes of Delta(b) bracketed on a grid of step 0.02 from b = 0.01, each refined by
/// Brent's method to a few ulp (docs/fidelity.md, Sec. 1.3). Limits: hub = 0 gives the
/// pinned-free roots of tan b = tanh b (3.92660231, ...); hub -> infinity the clamped-free
/// roots of 1 + cos b cosh b = 0 (1.87510407, ...).
/// @param ratios every ratio finite and >= 0. @param n number of eigenvalues, 1..1000.
/// @throws InvalidArgument for a negative or non-finite ratio or n out of range.
/// @throws NumericalError if fewer than n roots are found below (n + 2) pi (never seen).
Eigen::VectorXd exact_eigenvalues(const ExactBeamRatios& ratios, int n);

/// The first n exact natural frequencies of the flexible modes, rad/s, ascending:
/// omega_n = (b_n / L)^2 sqrt(E I / (rho A)) (docs/fidelity.md, Eq. (1.2)). The rigid-body
/// mode (omega = 0) is left out, as in AmmModel::natural_frequencies().
/// @throws InvalidArgument for a bad beam parameter or n out of range.
Eigen::VectorXd exact_natural_frequencies(const BeamParameters& beam, int n);

}  // namespace flexarm
