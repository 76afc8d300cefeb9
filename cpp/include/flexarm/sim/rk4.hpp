#pragma once
/// @file
/// Classical fourth-order Runge-Kutta for the linear plant x' = A x + B u with u held
/// constant over the step (paper Sec. 5; docs/theory.md, Sec. 5).

#include <Eigen/Core>

namespace flexarm {

/// Fixed-step RK4 on x' = A x + b u. The stage vectors are allocated in the constructor;
/// step() allocates nothing.
class Rk4Stepper {
 public:
  /// @param A n x n, @param b n x 1. @throws InvalidArgument if the sizes do not match.
  Rk4Stepper(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::VectorXd>& b);

  int size() const noexcept { return static_cast<int>(A_.rows()); }

  /// Advances x (size n) by one step h (s) with the input u held.
  void step(Eigen::Ref<Eigen::VectorXd> x, double u, double h) noexcept;

 private:
  Eigen::MatrixXd A_;
  Eigen::VectorXd b_;
  Eigen::VectorXd k1_, k2_, k3_, k4_, stage_;
};

}  // namespace flexarm
