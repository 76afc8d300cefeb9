#pragma once
/// @file
/// The algebraic Riccati equations of LQR and Kalman filter design, on Eigen alone (no LAPACK).
/// Methods, equation numbers and limitations: docs/lqr.md.
///
/// Continuous (CARE, paper Sec. 4.2, Eq. (16)-(18)), by Laub's Hamiltonian Schur method:
///   A^T X + X A - (X B + N) R^-1 (B^T X + N^T) + Q = 0,   K = R^-1 (B^T X + N^T)   (lqr.md (1))
/// Discrete (DARE), by the ordered Schur method on the Cayley-transformed symplectic pencil where
/// R is well conditioned, by ordered QZ on the extended (2n + m) pencil otherwise (R singular):
///   A^T X A - E^T X E - (A^T X B + S) (R + B^T X B)^-1 (B^T X A + S^T) + Q = 0,
///   K = (R + B^T X B)^-1 (B^T X A + S^T)                                           (lqr.md (10))
///
/// The solution returned is the stabilising one: every eigenvalue of A - B K has Re < 0
/// (continuous), or every eigenvalue of the pencil (A - B K, E) has modulus < 1 (discrete).
/// Q need not be semidefinite: any problem with a stabilising solution is solved, as SciPy,
/// SLICOT and MATLAB do. A semidefinite cost is what LQR design asks; flexarm.lqr checks it.

#include <Eigen/Core>
#include <optional>
#include <string>

#include "flexarm/core/error.hpp"

namespace flexarm {

/// (A, B) has an eigenvalue with Re >= 0 (discrete: |lambda| >= 1) that B cannot move (PBH rank test). The message names
/// the eigenvalue. Bad input: a subclass of InvalidArgument.
class NotStabilizable : public InvalidArgument {
 public:
  using InvalidArgument::InvalidArgument;
};

/// (Q, A) (with N: (Q - N R^-1 N^T, A - B R^-1 N^T)) has a mode on the imaginary axis
/// (discrete: on the unit circle) that the cost does not see, so the Hamiltonian (symplectic
/// pencil) has eigenvalues there and no stabilising solution exists. The message names the eigenvalue. Bad input: a subclass of InvalidArgument.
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
  Eigen::MatrixXd X;  ///< n x n symmetric; positive semidefinite when [Q N; N^T R] >= 0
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
/// @param A n x n, B n x m, Q n x n symmetric (indefinite allowed), R m x m symmetric positive
///   definite, N n x m cross weight (cost x^T Q x + 2 x^T N u + u^T R u).
///   Symmetry is checked to a relative 1e-10 and then enforced.
/// @throws InvalidArgument for sizes that do not match, non-finite entries, Q or R not symmetric,
///   R not positive definite.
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

/// How solve_dare() computes the stable deflating subspace (docs/lqr.md, Sec. 10).
enum class DareMethod {
  /// The Cayley path where R is positive definite with cond(R) <= 1e8, and the extended
  /// pencil where it is not, where the Cayley path fails, or where its residual stays above
  /// 1e-12 (then the better of the two is returned).
  kAuto,
  kCayley,  ///< only the Cayley path (fast; needs R positive definite)
  kPencil,  ///< only the extended pencil (ordered QZ; any R >= 0)
};

/// Options of solve_dare(). The defaults suit well-posed problems of any scaling.
struct DareOptions {
  DareMethod method = DareMethod::kAuto;
  /// Symplectic diagonal balancing of the transformed pencil (docs/lqr.md, Sec. 10); on the
  /// extended pencil, where the balanced pencil is refused, the unbalanced one is tried.
  bool balance = true;
  /// X = rho Y with rho = 2^round(log2 sqrt(||Q|| / ||G||)), as CareOptions::scale (Cayley path).
  bool scale = true;
  /// Bound on the Newton (Hewer) correction steps tried on the Schur solution; each is kept
  /// only if it lowers the relative residual. 0 returns the Schur solution as it is.
  int max_refinement_steps = 10;
  /// The largest relative residual (docs/lqr.md, Eq. (12)) accepted.
  double max_residual = 1e-6;
  /// Relative tolerance of the unit-circle test: a pencil eigenvalue lambda with
  /// |Re mu| <= circle_tolerance * ||W||_1, mu = (lambda - 1) / (lambda + 1) the eigenvalue of
  /// the Cayley-transformed matrix W (fast path), or lambda = alpha / beta of the extended
  /// pencil with ||alpha| - |beta|| <= circle_tolerance * max(|alpha|, |beta|) (QZ path),
  /// counts as on the unit circle.
  double circle_tolerance = 1e-10;
  /// Relative tolerance of the PBH rank tests, as CareOptions::rank_tolerance.
  double rank_tolerance = 1e-10;
};

/// The stabilising solution of the DARE and how good it is.
struct DareResult {
  Eigen::MatrixXd X;  ///< n x n symmetric; positive semidefinite when [Q S; S^T R] >= 0
  Eigen::MatrixXd K;  ///< m x n optimal gain, u_k = -K x_k
  /// Eigenvalues of the pencil (A - B K, E) (of A - B K without E), n values, |lambda| < 1,
  /// sorted by ascending modulus, then imaginary part.
  Eigen::VectorXcd closed_loop_eigenvalues;
  /// ||res||_F / (||A^T X A||_F + ||E^T X E||_F + ||(A^T X B + S) K||_F + ||Q||_F) of the
  /// returned X (docs/lqr.md, Eq. (12)).
  double residual = 0.0;
  double schur_residual = 0.0;  ///< the same, of the Schur solution before refinement
  /// 1-norm condition number of U11 in X = U21 U11^-1, as CareResult::u11_condition.
  double u11_condition = 0.0;
  /// 1-norm condition number of L + M, the matrix inverted by the Cayley transform (docs/lqr.md,
  /// Eq. (11)): large when the pencil has eigenvalues near -1. 0 where method is "pencil".
  double cayley_condition = 0.0;
  /// The path that gave X: "cayley" (the fast path) or "pencil" (ordered QZ on the extended
  /// pencil), as chosen by DareOptions::method (docs/lqr.md, Sec. 10).
  std::string method = "cayley";
  double scaling = 1.0;      ///< rho of DareOptions::scale, a power of 2
  int refinement_steps = 0;  ///< refinement steps kept
  int schur_swaps = 0;       ///< adjacent swaps done by the Schur (or QZ) reordering
};

/// Solves the DARE (docs/lqr.md, Eq. (10)) for its stabilising solution.
/// @param A n x n, B n x m, Q n x n symmetric (indefinite allowed), R m x m symmetric positive
///   semidefinite (singular allowed: only R + B^T X B must be invertible), S n x m cross weight
///   (cost sum x^T Q x + 2 x^T S u + u^T R u), E n x n nonsingular (descriptor
///   E x_{k+1} = A x_k + B u_k). Symmetry is checked to a relative 1e-10 and then enforced.
///   By default R positive definite with cond(R) <= 1e8 takes the fast (Cayley) path; any other
///   R, or a fast path that fails, the extended pencil (DareOptions::method).
/// @throws InvalidArgument for sizes that do not match, non-finite entries, Q or R not symmetric,
///   R with a negative eigenvalue, E singular, DareMethod::kCayley with R not positive definite.
/// @throws NotStabilizable if an eigenvalue of (A, E) with |lambda| >= 1 is uncontrollable.
/// @throws NotDetectable if an eigenvalue on the unit circle is unobservable from the cost.
/// @throws NoStabilizingSolution for pencil eigenvalues on the unit circle, a singular pencil,
///   an input with neither effect nor cost, R + B^T X B singular, a Schur/QZ iteration or
///   reordering that does not converge, a singular U11, a gain that does not stabilise, or a
///   residual above DareOptions::max_residual.
DareResult solve_dare(const Eigen::Ref<const Eigen::MatrixXd>& A,
                      const Eigen::Ref<const Eigen::MatrixXd>& B,
                      const Eigen::Ref<const Eigen::MatrixXd>& Q,
                      const Eigen::Ref<const Eigen::MatrixXd>& R,
                      const std::optional<Eigen::MatrixXd>& S = std::nullopt,
                      const std::optional<Eigen::MatrixXd>& E = std::nullopt,
                      const DareOptions& options = DareOptions{});

/// The relative residual of docs/lqr.md, Eq. (12) for any symmetric X (no input checks beyond
/// sizes). @throws InvalidArgument for sizes that do not match.
double dare_residual(const Eigen::Ref<const Eigen::MatrixXd>& A,
                     const Eigen::Ref<const Eigen::MatrixXd>& B,
                     const Eigen::Ref<const Eigen::MatrixXd>& Q,
                     const Eigen::Ref<const Eigen::MatrixXd>& R,
                     const std::optional<Eigen::MatrixXd>& S,
                     const std::optional<Eigen::MatrixXd>& E,
                     const Eigen::Ref<const Eigen::MatrixXd>& X);

}  // namespace flexarm
