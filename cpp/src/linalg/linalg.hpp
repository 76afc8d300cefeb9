#pragma once
// flexarm's private dense linear algebra (not installed): balancing, the real and complex Schur
// forms, the generalized (QZ) Schur form, eigenvalue reordering, eigenvalues, and the Lyapunov
// and Stein equations. One implementation of each, used by the Riccati solvers (control/), the
// delay analysis (analysis/) and the RK4 stability check (sim/). Eigen alone, no LAPACK.

#include <Eigen/Core>
#include <complex>
#include <limits>

namespace flexarm::linalg {

using Complex = std::complex<double>;
using MatrixRef = Eigen::Ref<const Eigen::MatrixXd>;

constexpr double kEps = std::numeric_limits<double>::epsilon();

/// max_j sum_i |M_ij| (0 for an empty matrix).
double norm1(const Eigen::MatrixXd& M);

/// Parlett-Reinsch diagonal balancing (LAPACK dgebal's scaling, no permutation): powers of 2
/// d_i with D^-1 M D having rows and columns of comparable 1-norms (diagonal excluded). Exact in
/// floating point.
Eigen::VectorXd balancing_scaling(const MatrixRef& M);

/// Balances A in place, A <- D^-1 A D, and returns diag(D) (balancing_scaling()).
Eigen::VectorXd balance(Eigen::MatrixXd& A);

/// Reduces a square matrix a to upper Hessenberg form in place by Householder reflectors
/// (LAPACK dgehd2); if q is not null it receives the orthogonal Q with a_in = Q a_out Q^T.
void hessenberg_reduce(Eigen::MatrixXd& a, Eigen::MatrixXd* q);

/// The Francis double-shift QR iteration on an upper Hessenberg H (LAPACK dlahqr): H becomes
/// quasi-triangular (1 x 1 and 2 x 2 diagonal blocks, the latter not standardised), and the
/// orthogonal transformations are applied to the columns of *z if z is not null.
/// @return false if an eigenvalue did not converge within 30 max(10, n) iterations.
bool hessenberg_qr(Eigen::MatrixXd& h, Eigen::MatrixXd* z);

/// Real Schur form A = Z T Z^T: hessenberg_reduce() and hessenberg_qr(); where that does not
/// converge (its shifts can cycle on nearly defective matrices, as LAPACK's can), Eigen's
/// RealSchur, whose shift strategy differs. Z may be null. @return false if neither converges.
bool real_schur(const MatrixRef& A, Eigen::MatrixXd& T, Eigen::MatrixXd* Z);

/// Turns a real Schur form A = U T U^T (T quasi-triangular with 2 x 2 blocks for complex pairs),
/// stored as complex matrices, into a complex Schur form A = U T U^H with T upper triangular, by
/// one complex Givens rotation per 2 x 2 block (MATLAB's rsf2csf).
void real_to_complex_schur(Eigen::MatrixXcd& T, Eigen::MatrixXcd& U);

/// Complex Schur form A = U T U^H of a real matrix (real_schur(), real_to_complex_schur()).
/// @throws NumericalError naming `what` if the QR iteration does not converge.
void complex_schur(const MatrixRef& A, Eigen::MatrixXcd& T, Eigen::MatrixXcd& U, const char* what);

/// Eigenvalues of a real square matrix, unsorted, from its real Schur form, without balancing.
/// @throws NumericalError naming `what` if the QR iteration does not converge.
Eigen::VectorXcd eigenvalues(const MatrixRef& A, const char* what);

/// Eigenvalues of A balanced first (balance()): the accurate route for a badly scaled A, such as
/// a model whose stiffness and inertia differ by many orders of magnitude.
/// @throws NumericalError naming `what` if the QR iteration does not converge.
Eigen::VectorXcd balanced_eigenvalues(Eigen::MatrixXd A, const char* what);

/// Which eigenvalues reorder_schur() moves to the front.
enum class Region {
  kOpenLeftHalfPlane,  ///< Re lambda < 0 (continuous-time stable)
  kOpenUnitDisc,       ///< |lambda| < 1 (discrete-time stable)
};

/// True if lambda lies in `region`.
bool in_region(Complex lambda, Region region);

/// Reorders a complex Schur form A = U T U^H so that the eigenvalues in `region` come first, by
/// swaps of adjacent diagonal entries with Givens rotations (LAPACK ztrexc's swap; docs/lqr.md,
/// Eq. (3)). T stays upper triangular and U unitary. Returns the number of eigenvalues in the
/// region. @param swap_count incremented by the number of swaps done.
/// @throws NumericalError if more than n^2 / 4 + n swaps would be needed (cannot happen for a
///   correct bubble order; the bound keeps a defect from looping).
int reorder_schur(Eigen::MatrixXcd& T, Eigen::MatrixXcd& U, Region region, int& swap_count);

/// Complex generalized Schur form of a real pencil (A, B): A V = W S, B V = W T with S, T upper
/// triangular and V, W unitary; only V is returned. Eigen's RealQZ (Moler-Stewart), whose 2 x 2
/// blocks (complex pairs) are then triangularised by one complex rotation on each side. The
/// eigenvalues are S(k, k) / T(k, k) (T(k, k) = 0: infinite).
/// @throws NumericalError naming `what` if the QZ iteration does not converge.
void complex_qz(const MatrixRef& A, const MatrixRef& B, Eigen::MatrixXcd& S, Eigen::MatrixXcd& T,
                Eigen::MatrixXcd& V, const char* what);

/// Reorders a complex generalized Schur form (complex_qz()) so that the eigenvalues inside the
/// unit circle, |S(k, k)| < |T(k, k)|, come first, by swaps of adjacent diagonal pairs with one
/// rotation on each side (LAPACK ztgex2's swap; docs/lqr.md, Eq. (14)). S and T stay upper
/// triangular, V unitary (columns rotated). Returns the number of eigenvalues inside.
/// @param swap_count incremented by the number of swaps done.
/// @throws NumericalError for a pair with S(k, k) = T(k, k) = 0 (a singular pencil), which has
///   no eigenvector to swap, or more than n^2 / 4 + n swaps (a defect).
int reorder_qz(Eigen::MatrixXcd& S, Eigen::MatrixXcd& T, Eigen::MatrixXcd& V, int& swap_count);

/// Solves op(T) Y + Y T = F for upper triangular T (n x n), op(T) = T^H if `conjugate`, else T^T.
/// @throws NumericalError if op(t_ii) + t_jj vanishes for some i, j.
Eigen::MatrixXcd solve_triangular_lyapunov(const Eigen::MatrixXcd& T, const Eigen::MatrixXcd& F,
                                           bool conjugate);

/// Solves the Lyapunov equation A^T X + X A + C = 0 for real A (n x n, no eigenvalues with
/// lambda_i + conj(lambda_j) = 0) and symmetric C, by Bartels-Stewart on the complex Schur form.
/// @throws NumericalError if the Schur iteration fails or the equation is singular.
Eigen::MatrixXd solve_lyapunov(const MatrixRef& A, const MatrixRef& C);

/// Solves T^H Y T - Y = F for upper triangular T (n x n) by column-wise substitution.
/// @throws NumericalError if conj(t_ii) t_jj = 1 for some i, j (to rounding).
Eigen::MatrixXcd solve_triangular_stein(const Eigen::MatrixXcd& T, const Eigen::MatrixXcd& F);

/// Solves the Stein (discrete Lyapunov) equation A^T X A - X + C = 0 for real A (n x n, no
/// eigenvalues with conj(lambda_i) lambda_j = 1) and symmetric C, on the complex Schur form.
/// @throws NumericalError if the Schur iteration fails or the equation is singular.
Eigen::MatrixXd solve_stein(const MatrixRef& A, const MatrixRef& C);

}  // namespace flexarm::linalg
