#pragma once
// The paper's scenario as python/flexarm/scenarios/paper.toml states it (beam, 2 unit-tip
// modes, zeta1 = 0.01 stiffness-proportional damping, x0 in block order, 1 kHz for 2 s, RK4
// with 1 substep, PD 1.2/0.8, DFS k = 55 with tau = 5 ms, LQR Q = blkdiag(10 I, 0 I), R = 1),
// for the tests that compare the runtime loop with flexarm::simulate().

#include <Eigen/Core>

#include "flexarm/control/riccati.hpp"
#include "flexarm/model/amm_model.hpp"
#include "flexarm/sim/simulate.hpp"

namespace flexarm::test {

inline AmmModel paper_model() {
  BeamParameters beam;  // the defaults are the paper's arm; paper.toml repeats them
  beam.length = 0.9;
  beam.width = 0.019008;
  beam.thickness = 0.0032004;
  beam.youngs_modulus = 71e9;
  beam.density = 2710.0;
  beam.hub_inertia = 5.8598e-4;
  AmmOptions options;
  options.n_modes = 2;
  options.normalization = ModeNormalization::UnitTip;
  options.damping = Damping::stiffness_ratio(0.01);
  return AmmModel(beam, options);
}

/// [theta, q1, q2, theta', q1', q2'] = [0, 0, 1e-3, 0, 1e-5, 0] (paper.toml, order "block").
inline Eigen::VectorXd paper_x0() {
  Eigen::VectorXd x0(6);
  x0 << 0.0, 0.0, 1e-3, 0.0, 1e-5, 0.0;
  return x0;
}

inline SimulationOptions paper_options() {
  SimulationOptions options;
  options.rate_hz = 1000.0;
  options.duration_s = 2.0;
  options.substeps = 1;
  return options;
}

constexpr double kPdKp = 1.2, kPdKd = 0.8, kDfsK = 55.0;
constexpr int kDfsDelaySamples = 5;

/// LQR gain with Q = blkdiag(10 I_3, 0 I_3), R = 1 (paper Sec. 4.2; paper.toml [controllers.lqr]).
inline Eigen::VectorXd paper_lqr_gain(const AmmModel& model) {
  const StateSpace& ss = model.state_space();
  const int n = model.n_states();
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(n, n);
  Q.topLeftCorner(n / 2, n / 2).diagonal().setConstant(10.0);
  const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(1, 1);
  return solve_care(ss.A, ss.B, Q, R).K.row(0).transpose();
}

}  // namespace flexarm::test
