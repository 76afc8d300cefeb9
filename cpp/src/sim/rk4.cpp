#include "flexarm/sim/rk4.hpp"

#include <string>

#include "flexarm/core/error.hpp"

namespace flexarm {

Rk4Stepper::Rk4Stepper(const Eigen::Ref<const Eigen::MatrixXd>& A,
                       const Eigen::Ref<const Eigen::VectorXd>& b)
    : A_(A), b_(b) {
  if (A.rows() != A.cols() || A.rows() != b.size() || A.rows() == 0) {
    throw InvalidArgument("RK4 needs a square A and b of the same size, got A " +
                          std::to_string(A.rows()) + "x" + std::to_string(A.cols()) + " and b " +
                          std::to_string(b.size()));
  }
  const auto n = A.rows();
  k1_.setZero(n);
  k2_.setZero(n);
  k3_.setZero(n);
  k4_.setZero(n);
  stage_.setZero(n);
}

void Rk4Stepper::step(Eigen::Ref<Eigen::VectorXd> x, double u, double h) noexcept {
  // f(x) = A x + b u, evaluated stage by stage.
  k1_.noalias() = A_ * x;
  k1_ += b_ * u;
  stage_ = x + (0.5 * h) * k1_;
  k2_.noalias() = A_ * stage_;
  k2_ += b_ * u;
  stage_ = x + (0.5 * h) * k2_;
  k3_.noalias() = A_ * stage_;
  k3_ += b_ * u;
  stage_ = x + h * k3_;
  k4_.noalias() = A_ * stage_;
  k4_ += b_ * u;
  x += (h / 6.0) * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
}

}  // namespace flexarm
