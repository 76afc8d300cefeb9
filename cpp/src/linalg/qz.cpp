// The generalized Schur (QZ) form of a real pencil in complex triangular form, and its
// reordering by the unit circle: the extended-pencil path of the DARE (docs/lqr.md, Sec. 10).
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <string>

#include "flexarm/core/error.hpp"
#include "linalg.hpp"

namespace flexarm::linalg {

using Eigen::Index;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;

namespace {

/// [x; y] / ||[x; y]||_2; false if both vanish (or are not finite).
bool normalize(Complex& x, Complex& y) {
  const double r = std::hypot(std::abs(x), std::abs(y));
  if (!(r > 0.0) || !std::isfinite(r)) return false;
  x /= r;
  y /= r;
  return true;
}

/// The unitary G = [c1, -conj(c2); c2, conj(c1)] (first column (c1, c2), |c1|^2 + |c2|^2 = 1)
/// applied from the right to columns i, j of M, rows 0 .. rows - 1: [M_i M_j] <- [M_i M_j] G.
void rotate_columns(MatrixXcd& M, Index i, Index j, Index rows, Complex c1, Complex c2) {
  const Complex d1 = std::conj(c1), d2 = std::conj(c2);
  for (Index r = 0; r < rows; ++r) {
    const Complex x = M(r, i), y = M(r, j);
    M(r, i) = x * c1 + y * c2;
    M(r, j) = y * d1 - x * d2;
  }
}

/// G^H (G as in rotate_columns) applied from the left to rows i, j of M, columns from `first`.
void rotate_rows(MatrixXcd& M, Index i, Index j, Index first, Complex c1, Complex c2) {
  const Complex d1 = std::conj(c1), d2 = std::conj(c2);
  for (Index col = first; col < M.cols(); ++col) {
    const Complex x = M(i, col), y = M(j, col);
    M(i, col) = d1 * x + d2 * y;
    M(j, col) = c1 * y - c2 * x;
  }
}

/// Makes the 2 x 2 diagonal block (i, i + 1) of the pencil (S, T) upper triangular, given a
/// unit right eigenvector z of the block for the eigenvalue to put first: the right rotation
/// has first column z, the left one first column along S_b z (or T_b z, whichever is better
/// determined; the two are parallel), so the (i + 1, i) entries vanish.
void triangularize_block(MatrixXcd& S, MatrixXcd& T, MatrixXcd& V, Index i, Complex z1,
                         Complex z2) {
  const Index j = i + 1;
  const Complex s1 = S(i, i) * z1 + S(i, j) * z2, s2 = S(j, i) * z1 + S(j, j) * z2;
  const Complex t1 = T(i, i) * z1 + T(i, j) * z2, t2 = T(j, i) * z1 + T(j, j) * z2;
  const double s_norm = S.block(i, i, 2, 2).norm(), t_norm = T.block(i, i, 2, 2).norm();
  const double s_size = s_norm > 0.0 ? std::hypot(std::abs(s1), std::abs(s2)) / s_norm : 0.0;
  const double t_size = t_norm > 0.0 ? std::hypot(std::abs(t1), std::abs(t2)) / t_norm : 0.0;
  Complex w1 = s_size >= t_size ? s1 : t1, w2 = s_size >= t_size ? s2 : t2;
  if (!normalize(w1, w2)) {
    w1 = 1.0;
    w2 = 0.0;
  }
  rotate_columns(S, i, j, j + 1, z1, z2);
  rotate_columns(T, i, j, j + 1, z1, z2);
  rotate_columns(V, i, j, V.rows(), z1, z2);
  rotate_rows(S, i, j, i, w1, w2);
  rotate_rows(T, i, j, i, w1, w2);
  S(j, i) = 0.0;
  T(j, i) = 0.0;
}

}  // namespace

void complex_qz(const MatrixRef& A, const MatrixRef& B, MatrixXcd& S, MatrixXcd& T, MatrixXcd& V,
                const char* what) {
  const Index n = A.rows();
  Eigen::RealQZ<MatrixXd> qz(n);
  qz.setMaxIterations(30 * std::max<Index>(10, n));
  qz.compute(A, B, true);
  if (qz.info() != Eigen::Success) {
    throw NumericalError(std::string("the QZ iteration on ") + what + " did not converge (size " +
                         std::to_string(n) + ")");
  }
  // Eigen: A = Q S Z, B = Q T Z, so A Z^T = Q S: the right Schur vectors are Z^T.
  S = qz.matrixS().cast<Complex>();
  T = qz.matrixT().cast<Complex>();
  V = qz.matrixZ().transpose().cast<Complex>();
  for (Index c = 0; c < n; ++c) {  // exact zeros below the (block) diagonal
    for (Index r = c + 2; r < n; ++r) S(r, c) = 0.0;
    for (Index r = c + 1; r < n; ++r) T(r, c) = 0.0;
  }
  // Each 2 x 2 block (a complex pair, T_b nonsingular): the eigenvalue lambda with Im > 0 of
  // det(S_b - lambda T_b) = 0, and z with (S_b - lambda T_b) z = 0 from its larger row.
  for (Index i = 0; i + 1 < n; ++i) {
    const Index j = i + 1;
    if (S(j, i) == 0.0) continue;
    const double s11 = S(i, i).real(), s12 = S(i, j).real(), s21 = S(j, i).real();
    const double s22 = S(j, j).real(), t11 = T(i, i).real(), t12 = T(i, j).real();
    const double t22 = T(j, j).real();
    const double a = t11 * t22;
    const double b = -(s11 * t22 + s22 * t11 - s21 * t12);
    const double c = s11 * s22 - s12 * s21;
    Complex lambda;
    if (a != 0.0) {
      const Complex root = std::sqrt(Complex(b * b - 4.0 * a * c, 0.0));
      lambda = (-b + (root.imag() >= 0.0 ? root : -root)) / (2.0 * a);
    } else {
      lambda = b != 0.0 ? Complex(-c / b) : Complex(0.0);  // cannot be a complex pair; harmless
    }
    const Complex m11 = s11 - lambda * t11, m12 = s12 - lambda * t12;
    const Complex m21 = s21, m22 = s22 - lambda * t22;
    const bool first = std::norm(m11) + std::norm(m12) >= std::norm(m21) + std::norm(m22);
    Complex z1 = first ? m12 : m22, z2 = first ? -m11 : -m21;
    if (!normalize(z1, z2)) continue;
    triangularize_block(S, T, V, i, z1, z2);
    ++i;  // the block's second row is done
  }
}

int reorder_qz(MatrixXcd& S, MatrixXcd& T, MatrixXcd& V, int& swap_count) {
  const Index n = S.rows();
  const long max_swaps = static_cast<long>(n) * n / 4 + n;
  long swaps = 0;
  Index inside = 0;
  auto is_inside = [&](Index k) { return std::abs(S(k, k)) < std::abs(T(k, k)); };
  for (Index k = 0; k < n; ++k) {
    if (!is_inside(k)) continue;
    for (Index j = k; j > inside; --j) {
      if (++swaps > max_swaps) {
        throw NumericalError("the QZ reordering exceeded its bound of " +
                             std::to_string(max_swaps) + " swaps (n = " + std::to_string(n) +
                             "); this is a defect, please report it");
      }
      // Swap the pairs (a1, b1) at i and (a2, b2) at j: z with (b2 S_b - a2 T_b) z = 0 is the
      // eigenvector of the second; its first row is [f, g], so z = [g; -f] (ztgex2's rotation).
      const Index i = j - 1;
      const Complex a1 = S(i, i), b1 = T(i, i), a2 = S(j, j), b2 = T(j, j);
      const Complex f = b2 * a1 - a2 * b1;
      const Complex g = b2 * S(i, j) - a2 * T(i, j);
      Complex z1 = g, z2 = -f;
      if (!normalize(z1, z2)) {
        throw NumericalError(
            "the QZ reordering met a pair with S(k, k) = T(k, k) = 0 or two equal eigenvalues "
            "with a coupling of zero: the pencil is singular");
      }
      triangularize_block(S, T, V, i, z1, z2);
    }
    ++inside;
  }
  swap_count += static_cast<int>(swaps);
  return static_cast<int>(inside);
}

}  // namespace flexarm::linalg
