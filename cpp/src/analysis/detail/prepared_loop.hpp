#pragma once
// Private: a DelayLoop checked, balanced and with its persistent zero root found, shared by
// the analysis sources (not installed).

#include <Eigen/Core>
#include <Eigen/LU>
#include <complex>

#include "flexarm/analysis/delay_stability.hpp"
#include "flexarm/analysis/quasi_polynomial.hpp"

namespace flexarm::detail {

struct PreparedLoop {
  int n = 0;
  Eigen::MatrixXd Ap;                       // D^-1 A_P D (balanced)
  Eigen::VectorXd b, h;                     // D^-1 b, D h
  Eigen::VectorXd scaling;                  // diagonal of D
  double scale = 1.0;                       // rho: geometric mean of the non-zero |eig(A_P)|, rad/s
  Eigen::VectorXcd zero_delay_eigenvalues;  // eig(A_P - b h^T)
  // Null space of A_P - b h^T in balanced coordinates (the persistent s = 0 eigenvectors)
  // and in the loop's own coordinates.
  Eigen::MatrixXd persistent;
  Eigen::MatrixXd persistent_original;
};

PreparedLoop prepare(const DelayLoop& loop);

// characteristic_coefficients on an already prepared loop.
QuasiPolynomial coefficients(const PreparedLoop& p);

// G(s) = h^T (sI - A_P)^{-1} b and G'(s), from one LU factorisation.
struct TransferValue {
  std::complex<double> g, dg;
  bool finite = true;
};
TransferValue transfer(const PreparedLoop& p, std::complex<double> s);

CharacteristicValue evaluate(const PreparedLoop& p, std::complex<double> s, double tau);

// Newton on Delta(s, tau) (Eq. (D12)).
CharacteristicRoot newton(const PreparedLoop& p, std::complex<double> s0, double tau,
                          double residual_tolerance, int max_iterations);

}  // namespace flexarm::detail
