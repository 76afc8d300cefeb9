#include "flexarm/sim/step_map.hpp"

#include <string>

#include "flexarm/core/error.hpp"
#include "flexarm/core/limits.hpp"

namespace flexarm {

StepMap rk4_step_map(const Eigen::Ref<const Eigen::MatrixXd>& A,
                     const Eigen::Ref<const Eigen::VectorXd>& b, double h, int substeps) {
  if (A.rows() == 0 || A.rows() != A.cols() || b.size() != A.rows()) {
    throw InvalidArgument("rk4_step_map needs a square A and b of the same size, got A " +
                          std::to_string(A.rows()) + "x" + std::to_string(A.cols()) + " and b " +
                          std::to_string(b.size()));
  }
  if (!A.allFinite() || !b.allFinite()) {
    throw InvalidArgument("rk4_step_map needs finite A and b");
  }
  detail::require_positive("RK4 step h (s)", h);
  limits::check_substeps(substeps);  // before the substeps matrix products

  const auto n = A.rows();
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  const Eigen::MatrixXd Z = h * A;
  // R(Z) = I + (Z/2)(I + (Z/3)(I + Z/4)), Eq. (5.1) in Horner form.
  Eigen::MatrixXd R = I + Z / 4.0;
  R = I + (Z / 3.0) * R;
  R = I + (Z / 2.0) * R;
  const Eigen::MatrixXd P1 = I + Z * R;
  const Eigen::VectorXd G1 = h * (R * b);

  StepMap map;
  map.h = h;
  map.substeps = substeps;
  map.P = P1;
  map.G = G1;
  for (int s = 1; s < substeps; ++s) {  // x_{s+1} = P1 x_s + G1 u
    map.G = P1 * map.G + G1;
    map.P = P1 * map.P;
  }
  return map;
}

namespace detail {

void require_plant_size(int N, Eigen::Index n) {
  if (N != runtime::Dynamic && n != N) {
    throw InvalidArgument("a fixed-size plant step PlantStep<" + std::to_string(N) +
                          "> needs a model with " + std::to_string(N) + " states, got " +
                          std::to_string(n) + "; use PlantStep<" + std::to_string(n) +
                          "> or PlantStep<Dynamic>");
  }
}

}  // namespace detail
}  // namespace flexarm
