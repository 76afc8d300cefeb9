#pragma once
// Private linear-algebra helpers of the delay-stability analysis (not installed).

#include <Eigen/Core>
#include <complex>

namespace flexarm::detail {

/// Parlett-Reinsch balancing (LAPACK xGEBAL without permutations, radix 2): on return
/// A <- D^-1 A D; the diagonal of D is returned. Exact in floating point (powers of two).
Eigen::VectorXd balance(Eigen::MatrixXd& A);

/// Eigenvalues of A, balanced first (Eigen's EigenSolver does not balance).
/// @throws NumericalError naming `what` if the QR iteration does not converge.
Eigen::VectorXcd balanced_eigenvalues(Eigen::MatrixXd A, const char* what);

/// Removes the invariant subspace spanned by the columns of V (orthonormalised here) from A:
/// with the Householder Q of V, Q^T A Q = [X, Y; E, A22], and A22 is returned; the eigenvalues
/// of A are those of X and of A22. `residual` receives ||E|| / ||A|| (0 for an exact
/// invariant subspace).
Eigen::MatrixXd deflate(const Eigen::MatrixXd& A, const Eigen::MatrixXd& V, double* residual);

/// Orthonormal basis of the numerical null space of A: right singular vectors whose singular
/// value is <= rel_tol * sigma_max (an n x 0 matrix if there is none).
Eigen::MatrixXd null_space(const Eigen::MatrixXd& A, double rel_tol);

/// Chebyshev differentiation matrix on the M + 1 points x_j = cos(j pi / M), j = 0..M
/// (x_0 = 1), with the diagonal from the negative-sum trick so that each row sums to zero
/// (Trefethen, Spectral Methods in MATLAB, ch. 6).
Eigen::MatrixXd chebyshev_differentiation(int M, Eigen::VectorXd* points);

}  // namespace flexarm::detail
