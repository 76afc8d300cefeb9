// The two plant kinds (sim/plant.hpp): the general path (stage-by-stage RK4 on f(t, x, u, w))
// against the linear fast path (the RK4 step map), the AMM's tip-force column and sensor
// rows against the static cantilever (closed forms), and the nonlinear model as a general
// plant against the linear model at small motion.

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>

#include "flexarm/config.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/sim/plant.hpp"
#include "flexarm/sim/simulate.hpp"

namespace {

using flexarm::AmmModel;
using flexarm::Sensor;

AmmModel model(int n_modes = 2) {
  return AmmModel(flexarm::BeamParameters{}, flexarm::AmmOptions{n_modes});
}

Eigen::VectorXd paper_x0() {
  Eigen::VectorXd x0(6);
  x0 << 0, 0, 1e-3, 0, 1e-5, 0;
  return x0;
}

double scaled_difference(const flexarm::RowMatrixXd& a, const flexarm::RowMatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

// Stage-by-stage RK4 on f = A x + b u is the step map x+ = P x + G u in exact arithmetic
// (docs/theory.md, Eq. (5.1)), so the general path must reproduce the fast path to rounding.
TEST(GeneralPlant, RhsFormOfTheAmmMatchesTheLinearFastPathToRounding) {
  const AmmModel m = model();
  const flexarm::Plant general = flexarm::make_general_plant(m);
  const std::vector<flexarm::Controller> controllers = {
      flexarm::OpenLoop{}, flexarm::PdController(1.2, 0.8),
      flexarm::DelayedFeedbackController(55.0, 5)};
  for (int substeps : {1, 3}) {
    for (const auto& c : controllers) {
      const flexarm::SimulationOptions o{1000.0, 1.0, substeps};
      const auto fast = flexarm::simulate(m, c, paper_x0(), o);
      const auto rhs = flexarm::simulate(general, c, paper_x0(), o);
      EXPECT_LT(scaled_difference(rhs.states, fast.states), 1e-11)
          << flexarm::controller_name(c) << ", substeps " << substeps;
    }
  }
}

// A nonlinear general plant: the pendulum theta'' = -(g / l) sin(theta) + u. Its energy
// E = theta'^2 / 2 + (g / l)(1 - cos theta) is conserved in open loop; RK4's drift over a
// period falls as h^4 (the order of the method, not a number from this code).
TEST(GeneralPlant, PendulumConservesEnergyToRk4Order) {
  constexpr double g_over_l = 9.81;
  flexarm::GeneralPlant p;
  p.n = 2;
  p.rhs = [](double, const double* x, const double* u, double, double* dx) {
    dx[0] = x[1];
    dx[1] = -g_over_l * std::sin(x[0]) + u[0];
  };
  p.read_out.outputs = Eigen::MatrixXd::Zero(flexarm::kNumOutputs, 2);
  p.read_out.outputs(0, 0) = 1.0;
  p.read_out.outputs(1, 1) = 1.0;
  p.read_out.sensors = Eigen::MatrixXd::Zero(flexarm::kNumSensors, 2);
  p.read_out.sensors(0, 0) = 1.0;
  p.read_out.sensors(1, 1) = 1.0;
  p.read_out.sensor_rates = Eigen::MatrixXd::Zero(flexarm::kNumSensors, 2);
  p.read_out.hub_angle = 0;
  p.read_out.hub_rate = 1;
  const Eigen::Vector2d x0(2.0, 0.0);  // large swing: far from the linear regime
  auto energy = [](double theta, double rate) {
    return 0.5 * rate * rate + g_over_l * (1.0 - std::cos(theta));
  };
  const double e0 = energy(x0(0), x0(1));
  double drift[2];
  for (int i = 0; i < 2; ++i) {
    const auto r =
        flexarm::simulate(flexarm::Plant{p}, flexarm::OpenLoop{}, x0, {100.0, 2.0, 4 << i});
    const auto last = r.states.rows() - 1;
    drift[i] = std::abs(energy(r.states(last, 0), r.states(last, 1)) - e0) / e0;
  }
  EXPECT_LT(drift[0], 1e-5);
  EXPECT_NEAR(drift[0] / drift[1], 16.0, 3.0);  // h halved: error / 2^4
}

// Under a constant tip force F with the hub held by a PD law, the continuous closed loop's
// equilibrium has w(L) = phi(L)^T K_qq^-1 phi(L) F, which converges with the number of modes
// to the cantilever's F L^3 / (3 E I); the root strain to F L (h / 2) / (E I) (the bending
// moment F L at the clamp). This checks the tip-force column e and the strain row.
TEST(LinearPlant, TipForceAndRootStrainMatchTheStaticCantilever) {
  const double F = 0.5;
  double previous_strain_error = 1.0;
  for (int n : {4, 8}) {
    const AmmModel m = model(n);
    const flexarm::LinearPlant p = flexarm::make_plant(m);
    const double kp = 5.0, kd = 1.0;
    Eigen::MatrixXd closed = p.A;
    closed.col(0) -= p.B.col(0) * kp;
    closed.col(m.hub_velocity_index()) -= p.B.col(0) * kd;
    const Eigen::VectorXd x = -closed.fullPivLu().solve(p.e * F);
    const flexarm::BeamParameters& beam = m.beam();
    const double EI = beam.flexural_rigidity(), L = beam.length;
    const double deflection =
        p.read_out.sensors.row(static_cast<int>(Sensor::TipDeflection)).dot(x);
    const double strain = p.read_out.sensors.row(static_cast<int>(Sensor::RootStrain)).dot(x);
    EXPECT_NEAR(deflection / (F * L * L * L / (3 * EI)), 1.0, 1e-3) << n << " modes";
    const double strain_error = std::abs(strain / (F * L * beam.thickness / 2 / EI) - 1.0);
    EXPECT_LT(strain_error, n == 4 ? 0.05 : 0.02) << n << " modes";
    EXPECT_LT(strain_error, previous_strain_error);
    previous_strain_error = strain_error;
    EXPECT_NEAR(x(0), L * F / kp, 1e-12);  // hub: kp theta balances the moment L F
  }
}

// A plant in another state basis, x = T z: its hub sensors are no states, so the loop must
// not read them from z (the fast path's shortcut) but through their rows; the outputs are
// the AMM's to rounding, for a law on the hub sensors and one with a delay line.
TEST(LinearPlant, InAnotherStateBasisItRunsOnItsSensorRows) {
  const AmmModel m = model();
  const flexarm::LinearPlant amm = flexarm::make_plant(m);
  EXPECT_TRUE(flexarm::hub_sensors_are_states(amm.read_out));
  Eigen::MatrixXd T = Eigen::MatrixXd::Identity(6, 6);
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) T(i, j) += 0.1 * std::sin(1.0 + 3.0 * i + 7.0 * j);
  }
  const Eigen::MatrixXd Ti = T.inverse();
  flexarm::LinearPlant z = amm;
  z.A = Ti * amm.A * T;
  z.B = Ti * amm.B;
  z.e = Ti * amm.e;
  z.read_out.outputs = amm.read_out.outputs * T;
  z.read_out.sensors = amm.read_out.sensors * T;
  z.read_out.sensor_rates = amm.read_out.sensor_rates * T;
  EXPECT_FALSE(flexarm::hub_sensors_are_states(z.read_out));
  const Eigen::VectorXd z0 = Ti * paper_x0();
  const flexarm::SimulationOptions options{1000.0, 1.0, 1};
  for (const flexarm::Controller& law :
       {flexarm::Controller{flexarm::PdController(1.2, 0.8)},
        flexarm::Controller{flexarm::DelayedFeedbackController(55.0, 5)}}) {
    const auto a = flexarm::simulate(flexarm::Plant{amm}, law, paper_x0(), options);
    const auto b = flexarm::simulate(flexarm::Plant{z}, law, z0, options);
    EXPECT_LT(scaled_difference(b.outputs, a.outputs), 1e-9) << flexarm::controller_name(law);
    EXPECT_LT((b.control - a.control).cwiseAbs().maxCoeff(), 1e-9 * a.control.cwiseAbs().maxCoeff())
        << flexarm::controller_name(law);
  }
}

TEST(Plant, RejectsInconsistentPlants) {
  flexarm::LinearPlant p = flexarm::make_plant(model());
  p.e = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(flexarm::simulate(flexarm::Plant{p}, flexarm::OpenLoop{}, paper_x0(), {}),
               flexarm::InvalidArgument);
  flexarm::GeneralPlant g;
  g.n = 6;
  EXPECT_THROW(flexarm::validate(flexarm::Plant{g}), flexarm::InvalidArgument);
}

TEST(GeneralPlant, CvodeOnTheRhsFormMatchesCvodeOnTheLinearForm) {
  if (!flexarm::has_cvode()) GTEST_SKIP() << "built without CVODE";
  const AmmModel m = model();
  flexarm::SimulationOptions o{1000.0, 0.5, 1};
  o.integrator = flexarm::Integrator::Cvode;
  o.cvode.rtol = 1e-10;
  o.cvode.atol = 1e-14;
  const flexarm::PdController pd(1.2, 0.8);
  const auto linear = flexarm::simulate(m, pd, paper_x0(), o);
  const auto general = flexarm::simulate(flexarm::make_general_plant(m), pd, paper_x0(), o);
  EXPECT_LT(scaled_difference(general.states, linear.states), 1e-6);
}

// The nonlinear model's equations differ from the linear ones by terms cubic in the motion
// (theta'^2 H q, theta' q^T H q', q^T H q theta'': docs/theory.md, Eq. (6.6)-(6.8)), so the two
// plants' trajectories from a state of amplitude a differ by O(a^3): relative to the motion,
// by O(a^2), a quarter per halving of a. Checked on the fast path (no signals) and on the full
// path (a tip-force pulse, which also checks the nonlinear plant's tip-force column).
TEST(NonlinearPlant, DiffersFromTheLinearModelAtSecondOrderInTheAmplitude) {
  const AmmModel m = model();
  const flexarm::NonlinearModel nonlinear(m);
  const flexarm::Plant linear_plant{flexarm::make_plant(m)};
  const flexarm::Plant nonlinear_plant{flexarm::make_plant(nonlinear)};
  const flexarm::PdController pd(1.2, 0.8);
  const flexarm::SimulationOptions o{1000.0, 1.0, 1};
  for (bool with_force : {false, true}) {
    double previous = 0.0;
    for (double a : {2.0, 1.0, 0.5}) {
      Eigen::VectorXd x0 = Eigen::VectorXd::Zero(6);
      flexarm::Signals signals;
      if (with_force) {
        signals.tip_force = Eigen::VectorXd::Zero(1001);
        signals.tip_force.head(50).setConstant(0.5 * a);  // N, for 50 ms
        x0(3) = a;                                        // and a hub rate, rad/s
      } else {
        x0 << 0.0, 0.005 * a, 0.0, a, 0.0, 0.0;  // a deflection (m) and a hub rate (rad/s)
      }
      const auto lin = flexarm::simulate(linear_plant, pd, x0, o, signals);
      const auto nl = flexarm::simulate(nonlinear_plant, pd, x0, o, signals);
      const double difference = scaled_difference(nl.outputs, lin.outputs);
      std::printf("tip force %d, amplitude %g: relative difference %.3e\n", with_force, a,
                  difference);
      EXPECT_LT(difference, 0.01);
      if (previous > 0.0) {
        EXPECT_NEAR(previous / difference, 4.0, 0.6) << "amplitude " << a;
      }
      previous = difference;
    }
  }
}

// The general plant's fast path (no signals: fixed-size stage-by-stage RK4) and its full path
// (a zero reference, which the PD law reads as regulation to 0: dynamic sizes) are the same
// arithmetic on the same plant, so they agree to rounding.
TEST(NonlinearPlant, FastAndFullPathsAgreeToRounding) {
  for (int n : {1, 2, 5}) {
    const flexarm::NonlinearModel nonlinear(model(n));
    const flexarm::Plant plant{flexarm::make_plant(nonlinear)};
    Eigen::VectorXd x0 = Eigen::VectorXd::Zero(2 * (n + 1));
    x0(1) = 0.005;
    x0(n + 1) = 1.0;
    for (int substeps : {1, 2}) {
      const flexarm::SimulationOptions o{1000.0, 0.5, substeps};
      flexarm::Signals zero_reference;
      zero_reference.reference = Eigen::VectorXd::Zero(501);
      const flexarm::PdController pd(1.2, 0.8);
      const auto fast = flexarm::simulate(plant, pd, x0, o);
      const auto full = flexarm::simulate(plant, pd, x0, o, zero_reference);
      EXPECT_LT(scaled_difference(fast.states, full.states), 1e-12) << n << " modes";
    }
  }
}

// Far outside the second-order theory M(q) is not positive definite and f returns NaN: the
// loop stops there with NumericalError instead of returning a wrong trajectory.
TEST(NonlinearPlant, ADeflectionOutsideTheModelStopsTheRun) {
  const flexarm::NonlinearModel nonlinear(model(1));
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(4);
  x0(1) = 2.0;  // 2 m of tip deflection on a 0.9 m arm
  EXPECT_THROW(flexarm::simulate(flexarm::Plant{flexarm::make_plant(nonlinear)},
                                 flexarm::OpenLoop{}, x0, {1000.0, 0.1, 1}),
               flexarm::NumericalError);
}

}  // namespace
