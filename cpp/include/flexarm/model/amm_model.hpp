#pragma once
/// @file
/// The assumed-mode model of the flexible arm: M Q'' + D Q' + K Q = F (paper Eq. (3)) and its
/// state-space form (paper Eq. (6)-(7)); derivation in docs/theory.md, Sec. 3-4.

#include <Eigen/Core>
#include <utility>

#include "flexarm/model/beam.hpp"
#include "flexarm/model/mode_shapes.hpp"

namespace flexarm {

/// The damping matrix D: Rayleigh damping D = alpha M + beta K (paper Sec. 3), given directly
/// or from modal damping ratios of the flexible modes (docs/theory.md, Eq. (3.6)); or modal
/// damping, one ratio per flexible mode, which no Rayleigh D can give for more than two modes
/// (docs/theory.md, Eq. (3.7)).
struct Damping {
  enum class Kind {
    Rayleigh,        ///< alpha and beta as given
    StiffnessRatio,  ///< alpha = 0, beta so that flexible mode 1 has damping ratio zeta1
    ModalRatios,     ///< alpha and beta so that flexible modes 1 and 2 have zeta1 and zeta2
    Modal,           ///< flexible mode i has damping ratio ratios[i], the rigid mode none
  };
  Kind kind = Kind::StiffnessRatio;
  double alpha = 0.0;   ///< 1/s (Rayleigh only)
  double beta = 0.0;    ///< s (Rayleigh only)
  double zeta1 = 0.01;  ///< damping ratio of flexible mode 1 (ratio kinds)
  double zeta2 = 0.01;  ///< damping ratio of flexible mode 2 (ModalRatios only)
  /// Modal only: one ratio per flexible mode, or a single one for every mode.
  Eigen::VectorXd ratios;

  static Damping rayleigh(double alpha, double beta) {
    return {Kind::Rayleigh, alpha, beta, 0, 0, {}};
  }
  static Damping stiffness_ratio(double zeta1) {
    return {Kind::StiffnessRatio, 0, 0, zeta1, 0, {}};
  }
  static Damping modal_ratios(double zeta1, double zeta2) {
    return {Kind::ModalRatios, 0, 0, zeta1, zeta2, {}};
  }
  static Damping modal(Eigen::VectorXd ratios) {
    return {Kind::Modal, 0, 0, 0, 0, std::move(ratios)};
  }
};

/// Rows of AmmModel::output_matrix(), in this order.
enum class Output : int {
  HubAngle = 0,         ///< theta, rad
  HubVelocity = 1,      ///< theta', rad/s
  TipDeflection = 2,    ///< elastic tip deflection w(L, t) = sum phi_i(L) q_i, m
  TipDisplacement = 3,  ///< total tip displacement L theta + w(L, t), m
};
constexpr int kNumOutputs = 4;

/// Model options the paper leaves open; the defaults and the reasons for them are in
/// docs/modelling-choices.md.
struct AmmOptions {
  int n_modes = 2;
  ModeNormalization normalization = ModeNormalization::UnitTip;
  Damping damping{};
};

/// Continuous-time linear state space x' = A x + B u, y = C x + D u.
struct StateSpace {
  Eigen::MatrixXd A, B, C, D;
};

/// The immutable AMM model with n clamped-free modes, hub inertia and tip payload.
/// Generalised coordinates Q = [theta, q_1..q_n] (paper Eq. (4)); state
/// x = [theta, q_1..q_n, theta', q_1'..q_n'] (the block structure of paper Eq. (7)).
class AmmModel {
 public:
  /// @throws InvalidArgument for a bad beam parameter, n_modes < 1, a bad damping ratio or
  /// coefficient, ratios that would need alpha < 0 or beta < 0, or modal ratios whose number
  /// is neither 1 nor n_modes.
  AmmModel(const BeamParameters& beam, const AmmOptions& options);

  const BeamParameters& beam() const noexcept { return beam_; }
  const AmmOptions& options() const noexcept { return options_; }
  const ClampedFreeModes& modes() const noexcept { return modes_; }
  int n_modes() const noexcept { return modes_.size(); }
  /// n + 1 generalised coordinates.
  int n_coordinates() const noexcept { return n_modes() + 1; }
  /// 2 (n + 1) states.
  int n_states() const noexcept { return 2 * n_coordinates(); }

  /// Mass, stiffness and damping matrices, (n+1) x (n+1) (docs/theory.md, Eq. (3.3)-(3.5)).
  const Eigen::MatrixXd& mass() const noexcept { return mass_; }
  const Eigen::MatrixXd& stiffness() const noexcept { return stiffness_; }
  const Eigen::MatrixXd& damping() const noexcept { return damping_; }

  /// Effective Rayleigh coefficients, whatever way the damping was specified (0 for modal
  /// damping, which is not of the Rayleigh form).
  double rayleigh_alpha() const noexcept { return alpha_; }
  double rayleigh_beta() const noexcept { return beta_; }

  /// Undamped natural frequencies of the n flexible modes, rad/s, ascending (the rigid-body
  /// mode at 0 is left out).
  const Eigen::VectorXd& natural_frequencies() const noexcept { return omega_; }
  /// Modal damping ratios of the flexible modes: alpha / (2 w) + beta w / 2, or the given
  /// ones (modal damping).
  const Eigen::VectorXd& damping_ratios() const noexcept { return zeta_; }

  /// Paper Eq. (7): A = [0 I; -M^-1 K, -M^-1 D], B = [0; M^-1 e_1], with C the
  /// kNumOutputs x n_states() output matrix (rows in the order of Output) and D = 0.
  const StateSpace& state_space() const noexcept { return ss_; }

  /// Indices of theta and theta' in the state vector.
  static constexpr int hub_angle_index() noexcept { return 0; }
  int hub_velocity_index() const noexcept { return n_coordinates(); }

 private:
  BeamParameters beam_;
  AmmOptions options_;
  ClampedFreeModes modes_;
  Eigen::MatrixXd mass_, stiffness_, damping_;
  double alpha_ = 0.0, beta_ = 0.0;
  Eigen::VectorXd omega_, zeta_;
  StateSpace ss_;
};

}  // namespace flexarm
