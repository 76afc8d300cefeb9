#pragma once
// Composite Gauss-Legendre quadrature: an independent reference for the closed-form
// integrals of the model.

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <cmath>

namespace flexarm_test {

/// Integral of f over [a, b] with `panels` panels of a 20-point Gauss-Legendre rule whose
/// nodes come from the Golub-Welsch eigenvalue problem.
template <class F>
double integrate(F f, double a, double b, int panels = 64) {
  constexpr int n = 20;
  Eigen::MatrixXd jacobi = Eigen::MatrixXd::Zero(n, n);
  for (int k = 1; k < n; ++k) {
    const double off = k / std::sqrt(4.0 * k * k - 1.0);
    jacobi(k, k - 1) = off;
    jacobi(k - 1, k) = off;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(jacobi);
  const Eigen::VectorXd nodes = eig.eigenvalues();
  const Eigen::VectorXd weights = 2.0 * eig.eigenvectors().row(0).array().square();
  double total = 0.0;
  const double h = (b - a) / panels;
  for (int p = 0; p < panels; ++p) {
    const double mid = a + (p + 0.5) * h;
    for (int k = 0; k < n; ++k) total += 0.5 * h * weights(k) * f(mid + 0.5 * h * nodes(k));
  }
  return total;
}

}  // namespace flexarm_test
