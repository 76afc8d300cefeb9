#pragma once
/// @file
/// The continuous-time algebraic Riccati equation (CARE) of the LQR design (paper Sec. 4.2,
/// Eq. (16)-(18)), solved by Laub's Hamiltonian Schur method on Eigen alone (no LAPACK).
/// Method, equation numbers and limitations: docs/lqr.md.
///
///   A^T X + X A - (X B + N) R^-1 (B^T X + N^T) + Q = 0,   K = R^-1 (B^T X + N^T)   (lqr.md (1))
///
/// The solution returned is the stabilising one: every eigenvalue of A - B K has Re < 0.

#include <Eigen/Core>
#include <optional>

#include "flexarm/core/error.hpp"

namespace flexarm {

/// (A, B) has an eigenvalue with Re >= 0 that B cannot move (PBH rank test). The message names
/// the eigenvalue. Bad input: a subclass of InvalidArgument.
class NotStabilizable : public InvalidArgument {
 public:
  using InvalidArgument::InvalidArgument;
};

/// (Q, A) (with N: (Q - N R^-1 N^T, A - B R^-1 N^T)) has a mode on the imaginary axis that the
/// cost does not see, so the Hamiltonian has imaginary eigenvalues and no stabilising solution
/// exists. The message names the eigenvalue. Bad input: a subclass of InvalidArgument.
class NotDetectable : public InvalidArgument {
 public:
  using InvalidArgument::InvalidArgument;
};

/// The Hamiltonian has eigenvalues on (or, to the tolerance, at) the imaginary axis, the Schur
/// reordering did not finish within its bound, or U11 is singular: there is no stabilising
/// solution that can be trusted. The message names the cause and what to change.
class NoStabilizingSolution : public NumericalError {
 public:
  using NumericalError::NumericalError;
};

/// Options of solve_care(). The defaults suit well-posed problems of any scaling.
struct CareOptions {
  /// Symplectic diagonal balancing of the Hamiltonian, D = diag(2^s_i) (docs/lqr.md, Eq. (5)).
  bool balance = true;
  /// Scale X = rho Y with rho = 2^round(log2 sqrt(||Q|| / ||G||)), G = B R^-1 B^T, so that the two
  /// off-diagonal blocks of the Hamiltonian have equal norms (docs/lqr.md, Eq. (6)). rho stays 1
  /// where the norms are within a factor of 2 of each other.
  bool scale = true;
  /// Bound on the Newton (Kleinman) correction steps tried on the Schur solution (docs/lqr.md,
  /// Sec. 5): each is kept only if it lowers the relative residual; they stop at the rounding
  /// level. 0 returns the Schur solution as it is.
  int max_refinement_steps = 10;
  /// The largest relative residual (Eq. (7)) accepted: a result above it is too far from any
  /// solution to be returned (ill-conditioned problems, typically R tiny beside a cross term N).
  double max_residual = 1e-6;
  /// Relative tolerance of the imaginary-axis test: an eigenvalue lambda of the (balanced,
  /// scaled) Hamiltonian H with |Re lambda| <= axis_tolerance * ||H||_1 counts as on the axis.
  double axis_tolerance = 1e-10;
  /// Relative tolerance of the PBH rank tests: a mode is uncontrollable (undetectable) when the
  /// smallest singular value of the normalised [A - lambda I, B] ([A - lambda I; Q]) is below it.
  double rank_tolerance = 1e-10;
};

/// The stabilising solution and how good it is.
struct CareResult {
  Eigen::MatrixXd X;  ///< n x n, symmetric positive semidefinite when [Q N; N^T R] >= 0
  Eigen::MatrixXd K;  ///< m x n optimal gain, u = -K x
  /// eig(A - B K), n values, Re < 0, sorted by ascending modulus, then imaginary part.
  Eigen::VectorXcd closed_loop_eigenvalues;
  /// ||A^T X + X A - (X B + N) K + Q||_F / (||A^T X||_F + ||X A||_F + ||(X B + N) K||_F + ||Q||_F),
  /// of the returned X (docs/lqr.md, Eq. (7)).
  double residual = 0.0;
  double schur_residual = 0.0;  ///< the same, of the Schur solution before refinement
  /// 1-norm condition number ||U11||_1 ||U11^-1||_1 of U11 in X = U21 U11^-1 (docs/lqr.md,
  /// Eq. (4)): near 1 for a well-conditioned basis, large when X is large or nearly undefined.
  double u11_condition = 0.0;
  double scaling = 1.0;      ///< rho of CareOptions::scale, a power of 2
  int refinement_steps = 0;  ///< refinement steps kept
  int schur_swaps = 0;       ///< adjacent swaps done by the Schur reordering
};

/// Solves the CARE (docs/lqr.md, Eq. (1)) for its stabilising solution.
/// @param A n x n, B n x m, Q n x n symmetric positive semidefinite, R m x m symmetric positive
///   definite, N n x m cross weight (cost x^T Q x + 2 x^T N u + u^T R u) with [Q N; N^T R] >= 0.
///   Symmetry is checked to a relative 1e-10 and then enforced.
/// @throws InvalidArgument for sizes that do not match, non-finite entries, Q or R not symmetric,
///   Q (or [Q N; N^T R]) not positive semidefinite, R not positive definite.
/// @throws NotStabilizable if an eigenvalue of A with Re >= 0 is uncontrollable.
/// @throws NotDetectable if an eigenvalue on the imaginary axis is unobservable from the cost.
/// @throws NoStabilizingSolution for Hamiltonian eigenvalues on the imaginary axis, a Schur
///   iteration or reordering that does not converge, a singular U11, a gain that does not
///   stabilise A - B K, or a residual above CareOptions::max_residual.
CareResult solve_care(const Eigen::Ref<const Eigen::MatrixXd>& A,
                      const Eigen::Ref<const Eigen::MatrixXd>& B,
                      const Eigen::Ref<const Eigen::MatrixXd>& Q,
                      const Eigen::Ref<const Eigen::MatrixXd>& R,
                      const std::optional<Eigen::MatrixXd>& N = std::nullopt,
                      const CareOptions& options = CareOptions{});

/// The relative residual of docs/lqr.md, Eq. (7) for any symmetric X (no input checks beyond
/// sizes). @throws InvalidArgument for sizes that do not match or R not positive definite.
double care_residual(const Eigen::Ref<const Eigen::MatrixXd>& A,
                     const Eigen::Ref<const Eigen::MatrixXd>& B,
                     const Eigen::Ref<const Eigen::MatrixXd>& Q,
                     const Eigen::Ref<const Eigen::MatrixXd>& R,
                     const std::optional<Eigen::MatrixXd>& N,
                     const Eigen::Ref<const Eigen::MatrixXd>& X);

namespace detail {

/// Reduces a square matrix a to upper Hessenberg form in place by Householder reflectors
/// (LAPACK dgehd2); if q is not null it receives the orthogonal Q with a_in = Q a_out Q^T.
void hessenberg_reduce(Eigen::MatrixXd& a, Eigen::MatrixXd* q);

/// The Francis double-shift QR iteration on an upper Hessenberg H (LAPACK dlahqr): H becomes
/// quasi-triangular (1 x 1 and 2 x 2 diagonal blocks, the latter not standardised), and the
/// orthogonal transformations are applied to the columns of *z if z is not null.
/// @return false if an eigenvalue did not converge within 30 max(10, n) iterations.
bool hessenberg_qr(Eigen::MatrixXd& h, Eigen::MatrixXd* z);

/// Eigenvalues of a real square matrix (Hessenberg reduction and hessenberg_qr), unsorted.
/// @throws NumericalError if the QR iteration does not converge; `what` names the matrix.
Eigen::VectorXcd eigenvalues(const Eigen::Ref<const Eigen::MatrixXd>& A, const char* what);

/// Turns a real Schur form A = U T U^T (T quasi-triangular with 2 x 2 blocks for complex pairs),
/// stored as complex matrices, into a complex Schur form A = U T U^H with T upper triangular, by
/// one complex Givens rotation per 2 x 2 block (MATLAB's rsf2csf).
void real_to_complex_schur(Eigen::MatrixXcd& T, Eigen::MatrixXcd& U);

/// Reorders a complex Schur form A = U T U^H so that the eigenvalues with Re < 0 come first,
/// by swaps of adjacent diagonal entries with Givens rotations (LAPACK ztrexc's swap; docs/lqr.md,
/// Eq. (3)). T stays upper triangular and U unitary. Returns the number of stable eigenvalues.
/// @param swap_count incremented by the number of swaps done.
/// @throws NoStabilizingSolution if more than n^2 / 4 + n swaps would be needed (cannot happen
///   for a correct bubble order; the bound keeps a defect from looping).
int reorder_schur_stable_first(Eigen::MatrixXcd& T, Eigen::MatrixXcd& U, int& swap_count);

/// Solves the Lyapunov equation A^T X + X A + C = 0 for real A (n x n, no eigenvalues with
/// lambda_i + conj(lambda_j) = 0) and symmetric C, by Bartels-Stewart on the complex Schur form.
/// @throws NumericalError if the Schur iteration fails or the equation is singular.
Eigen::MatrixXd solve_lyapunov(const Eigen::Ref<const Eigen::MatrixXd>& A,
                               const Eigen::Ref<const Eigen::MatrixXd>& C);

/// Solves op(T) Y + Y T = F for upper triangular T (n x n), op(T) = T^H if `conjugate`, else T^T.
/// @throws NumericalError if op(t_ii) + t_jj vanishes for some i, j.
Eigen::MatrixXcd solve_triangular_lyapunov(const Eigen::MatrixXcd& T, const Eigen::MatrixXcd& F,
                                           bool conjugate);

/// Parlett-Reinsch diagonal balancing (LAPACK dgebal's scaling, no permutation): powers of 2
/// d_i with D^-1 M D having rows and columns of comparable 1-norms (diagonal excluded).
Eigen::VectorXd balancing_scaling(const Eigen::Ref<const Eigen::MatrixXd>& M);

}  // namespace detail
}  // namespace flexarm
