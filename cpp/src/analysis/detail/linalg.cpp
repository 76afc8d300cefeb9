#include "linalg.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <cmath>
#include <string>

#include "flexarm/core/error.hpp"

namespace flexarm::detail {

Eigen::VectorXd balance(Eigen::MatrixXd& A) {
  const Eigen::Index n = A.rows();
  Eigen::VectorXd scale = Eigen::VectorXd::Ones(n);
  constexpr double radix = 2.0, radix2 = 4.0;
  bool done = false;
  for (int sweep = 0; !done && sweep < 100; ++sweep) {
    done = true;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double c = A.col(i).cwiseAbs().sum() - std::abs(A(i, i));
      const double r = A.row(i).cwiseAbs().sum() - std::abs(A(i, i));
      if (c == 0.0 || r == 0.0 || !std::isfinite(c) || !std::isfinite(r)) continue;
      // Numerical Recipes' balanc: cc tracks c f^2, so (cc + r) / f = c f + r / f is the
      // off-diagonal norm of row and column i after scaling by f.
      double f = 1.0, cc = c;
      const double s = c + r;
      double g = r / radix;
      while (cc < g && f < 1e150) {
        f *= radix;
        cc *= radix2;
      }
      g = r * radix;
      while (cc > g && f > 1e-150) {
        f /= radix;
        cc /= radix2;
      }
      if ((cc + r) / f < 0.95 * s) {
        done = false;
        scale(i) *= f;
        A.row(i) /= f;
        A.col(i) *= f;
      }
    }
  }
  return scale;
}

Eigen::VectorXcd balanced_eigenvalues(Eigen::MatrixXd A, const char* what) {
  if (A.rows() == 0) return Eigen::VectorXcd(0);
  balance(A);
  Eigen::EigenSolver<Eigen::MatrixXd> solver(A, /*computeEigenvectors=*/false);
  if (solver.info() != Eigen::Success) {
    throw NumericalError(std::string("the eigenvalue iteration for ") + what +
                         " did not converge (size " + std::to_string(A.rows()) +
                         "); try fewer collocation nodes or a smaller delay");
  }
  return solver.eigenvalues();
}

Eigen::MatrixXd deflate(const Eigen::MatrixXd& A, const Eigen::MatrixXd& V, double* residual) {
  const Eigen::Index n = A.rows(), m = V.cols();
  if (m == 0) {
    if (residual) *residual = 0.0;
    return A;
  }
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(V);
  Eigen::MatrixXd T = A;
  T.applyOnTheLeft(qr.householderQ().adjoint());
  T.applyOnTheRight(qr.householderQ());
  if (residual) {
    const double norm = A.norm();
    *residual = norm > 0.0 ? T.bottomLeftCorner(n - m, m).norm() / norm : 0.0;
  }
  return T.bottomRightCorner(n - m, n - m);
}

Eigen::MatrixXd null_space(const Eigen::MatrixXd& A, double rel_tol) {
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::VectorXd& sv = svd.singularValues();
  const Eigen::Index n = A.cols();
  const double top = sv.size() > 0 ? sv(0) : 0.0;
  Eigen::Index rank = 0;
  for (Eigen::Index i = 0; i < sv.size(); ++i) {
    if (sv(i) > rel_tol * top) ++rank;
  }
  if (top == 0.0) rank = 0;
  return svd.matrixV().rightCols(n - rank);
}

Eigen::MatrixXd chebyshev_differentiation(int M, Eigen::VectorXd* points) {
  const double pi = 3.14159265358979323846;
  Eigen::VectorXd x(M + 1);
  // sin form of cos(j pi / M): exactly antisymmetric points
  for (int j = 0; j <= M; ++j) x(j) = std::sin(pi * (M - 2.0 * j) / (2.0 * M));
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(M + 1, M + 1);
  for (int i = 0; i <= M; ++i) {
    const double ci = (i == 0 || i == M) ? 2.0 : 1.0;
    for (int j = 0; j <= M; ++j) {
      if (i == j) continue;
      const double cj = (j == 0 || j == M) ? 2.0 : 1.0;
      const double sign = ((i + j) % 2 == 0) ? 1.0 : -1.0;
      D(i, j) = ci / cj * sign / (x(i) - x(j));
    }
    D(i, i) = -D.row(i).sum();
  }
  if (points) *points = x;
  return D;
}

}  // namespace flexarm::detail
