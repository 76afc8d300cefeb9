#pragma once
/// @file
/// The complete single-link model: the assumed-mode arm of amm_model.hpp with the beam's
/// foreshortening kept in the kinetic energy, so that the hub inertia depends on the deflection,
/// the hub rate couples into the beam through centrifugal and Coriolis terms, and the centrifugal
/// axial force stiffens the beam. Derivation: docs/theory.md, Sec. 6, Eq. (6.1)-(6.14); checks:
/// docs/nonlinear.md.

#include <Eigen/Core>

#include "flexarm/model/amm_model.hpp"
#include "flexarm/model/beam.hpp"

namespace flexarm {

namespace detail {
struct NonlinearKernelData;  // the kernels' view of the model (nonlinear_model.cpp)
}  // namespace detail

/// What the nonlinear model adds to AmmOptions.
struct NonlinearOptions {
  /// true: the complete model (Eq. (6.5)-(6.7)). false: the "conventional" model that drops the
  /// foreshortening (K_G = 0 in Eq. (6.5)-(6.7)): its hub inertia grows as J0 + q^T G q and a beam
  /// spun faster than its first frequency softens without bound (docs/theory.md, Sec. 6.3, 6.10).
  bool geometric_stiffening = true;
  /// g, m/s^2, >= 0: gravity in the plane of motion (an arm moving in a vertical plane), acting
  /// along -Y with theta = 0 the horizontal arm. 0 (default): the horizontal plane of the paper.
  double gravity = 0.0;
};

/// The immutable nonlinear model. Coordinates Q = [theta, q_1..q_n] and state
/// x = [theta, q, theta', q'] as in AmmModel. Equations of motion (docs/theory.md, Eq. (6.8)):
///
///   M(q) Q'' = F(x, u),   M(q) = M_AMM + e_0 e_0^T q^T H q,   H = G - K_G,
///
/// with M_AMM, K and D the linear model's matrices. rhs() is allocation-free: it runs a kernel
/// with fixed-size matrices for each n = 1..kMaxModes.
class NonlinearModel {
 public:
  /// The sizes the fixed-size kernel is compiled for (the linear fast path's 1..10 modes).
  static constexpr int kMaxModes = 10;

  /// @throws InvalidArgument for anything AmmModel rejects, n_modes outside 1..kMaxModes, or a
  /// gravity that is negative or not finite.
  NonlinearModel(const BeamParameters& beam, const AmmOptions& options,
                 const NonlinearOptions& nonlinear = {});
  /// The nonlinear model of an existing linear model (same beam, modes and damping).
  /// @throws InvalidArgument as above.
  explicit NonlinearModel(const AmmModel& linear, const NonlinearOptions& nonlinear = {});

  /// The linear AMM of the same arm: M_AMM, K, D, the modes and the output matrix C.
  const AmmModel& linear() const noexcept { return linear_; }
  const NonlinearOptions& options() const noexcept { return options_; }
  int n_modes() const noexcept { return linear_.n_modes(); }
  int n_coordinates() const noexcept { return linear_.n_coordinates(); }
  int n_states() const noexcept { return linear_.n_states(); }

  /// G = rho A int phi phi^T + m_p phi(L) phi(L)^T, n x n, kg (unit_tip): the growth of the hub
  /// inertia with the lateral deflection (Eq. (6.3)).
  const Eigen::MatrixXd& lateral_inertia() const noexcept { return lateral_inertia_; }
  /// K_G = int_0^L N(x) phi' phi'^T dx with N(x) = rho A (L^2 - x^2) / 2 + m_p L, n x n, kg: the
  /// geometric stiffness per unit Omega^2, from the foreshortening (Eq. (6.4)). Computed whatever
  /// geometric_stiffening says.
  const Eigen::MatrixXd& geometric_stiffness() const noexcept { return geometric_stiffness_; }
  /// H = G - K_G (complete) or G (conventional): J(q) = J0 + q^T H q (Eq. (6.5)).
  const Eigen::MatrixXd& hub_inertia_change() const noexcept { return hub_inertia_change_; }
  /// K_S = int_0^L (rho A (L - x) + m_p) phi' phi'^T dx, n x n, kg/m: the geometric stiffness
  /// per unit g sin(theta) of the axial weight (Eq. (6.9)).
  const Eigen::MatrixXd& gravity_stiffness() const noexcept { return gravity_stiffness_; }
  /// s = rho A int phi + m_p phi(L), n, kg: the static moments of the modes (Eq. (6.9)).
  const Eigen::VectorXd& static_moments() const noexcept { return static_moments_; }

  /// M(q), (n+1) x (n+1) (Eq. (6.5)). @throws InvalidArgument if x has not n_states() entries.
  Eigen::MatrixXd mass_matrix(const Eigen::Ref<const Eigen::VectorXd>& x) const;

  /// x' = f(x, u, w) (Eq. (6.8)) for the hub torque u, N m, and the transverse tip force w, N
  /// (its generalised force [L, phi(L)] w, to first order in the deflection as in the linear
  /// model, docs/theory.md Eq. (7.1)). noexcept and allocation-free. x and x_dot have
  /// n_states() entries (not checked: use derivative() for checked input).
  /// @return false, with x_dot set to NaN, if M(q) is not positive definite at x: the deflection
  ///   is far outside the range of the second-order theory (Sec. 6.5).
  bool rhs(const Eigen::Ref<const Eigen::VectorXd>& x, double u, Eigen::Ref<Eigen::VectorXd> x_dot,
           double tip_force = 0.0) const noexcept;
  /// rhs() on raw arrays of n_states() doubles: what the loop's general plant calls.
  bool rhs(const double* x, double u, double tip_force, double* x_dot) const noexcept;
  /// rhs() with checks. @throws InvalidArgument for a wrong size or a non-finite entry,
  /// NumericalError if M(q) is not positive definite at x.
  Eigen::VectorXd derivative(const Eigen::Ref<const Eigen::VectorXd>& x, double u) const;

  /// The beam alone with the hub motion prescribed: theta(t), theta'(t), theta''(t) given, the
  /// state xb = [q, q'] (2n) (Eq. (6.10)); the hub torque that drives it is not needed.
  /// noexcept and allocation-free; sizes not checked.
  void rhs_prescribed_hub(const Eigen::Ref<const Eigen::VectorXd>& xb, double hub_angle,
                          double hub_rate, double hub_acceleration,
                          Eigen::Ref<Eigen::VectorXd> xb_dot) const noexcept;

  /// Total energy T + V, J (Eq. (6.11)): kinetic, strain and (with gravity) potential.
  /// @throws InvalidArgument if x has not n_states() entries.
  double energy(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  /// Angular momentum about the hub axis dT/dtheta' = J(q) theta' + m0^T q', kg m^2/s
  /// (Eq. (6.12)); conserved without torque, gravity and alpha damping.
  /// @throws InvalidArgument if x has not n_states() entries.
  double angular_momentum(const Eigen::Ref<const Eigen::VectorXd>& x) const;

  /// The state space about (x_eq, u_eq) from the analytic Jacobians of f (Eq. (6.13)):
  /// A = df/dx, B = df/du, with C the linear model's output matrix and D = 0. At rest without
  /// gravity it is the linear AMM's (A, B).
  /// @throws InvalidArgument for a wrong size or a non-finite entry, NumericalError if M(q) is
  /// not positive definite at x_eq.
  StateSpace linearize(const Eigen::Ref<const Eigen::VectorXd>& x_eq, double u_eq) const;

  /// Undamped frequencies of small in-plane vibration about the steady rotation with the hub
  /// driven at the constant rate omega (rad/s): the square roots of the eigenvalues of
  /// (K + omega^2 (K_G - G)) v = w^2 M_qq v, rad/s, ascending (Eq. (6.14)); without gravity.
  /// @throws InvalidArgument for a non-finite omega; NumericalError if an eigenvalue is negative
  /// (the conventional model buckles once omega passes its first frequency).
  Eigen::VectorXd spin_frequencies(double omega) const;

 private:
  void build();
  detail::NonlinearKernelData kernel_data() const noexcept;

  AmmModel linear_;
  NonlinearOptions options_;
  Eigen::MatrixXd lateral_inertia_, geometric_stiffness_, hub_inertia_change_, gravity_stiffness_;
  Eigen::VectorXd static_moments_;
  Eigen::VectorXd tip_values_;  // phi(L)
  // Constant pieces of the kernel (Eq. (6.8)): M_qq^-1, r = M_qq^-1 m0, the hub's Schur
  // complement s0 = J0 - m0^T r, and the coupling m0.
  Eigen::MatrixXd stiffness_qq_, mqq_inverse_;
  Eigen::VectorXd coupling_, coupling_solved_;
  double schur0_ = 0.0;
  double static_moment0_ = 0.0;  // S0 = rho A L^2 / 2 + m_p L
};

}  // namespace flexarm
