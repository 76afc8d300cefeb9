#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <complex>

#include "flexarm/analysis/delay_stability.hpp"
#include "flexarm/analysis/sampled_delay_loop.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/model/amm_model.hpp"
#include "flexarm/sim/signals.hpp"
#include "flexarm/sim/simulate.hpp"

namespace {

using cd = std::complex<double>;

flexarm::AmmModel paper_model() {
  return flexarm::AmmModel(flexarm::BeamParameters{}, flexarm::AmmOptions{});
}

Eigen::VectorXd paper_x0() {
  Eigen::VectorXd x0(6);
  x0 << 0, 0, 1e-3, 0, 1e-5, 0;
  return x0;
}

// Size of the motion at sample `row`: |x_{k+1} - x_k|, blind to the persistent mode (a constant
// hub angle, the free hub's final position) and to nothing else.
double moving_norm(const flexarm::RowMatrixXd& states, Eigen::Index row) {
  return (states.row(row + 1) - states.row(row)).norm();
}

TEST(SampledDelayLoop, ZeroOrderHoldMatchesClosedForms) {
  const double T = 1e-3, a = 3.0;
  const auto z1 =
      flexarm::zoh_discretize(Eigen::MatrixXd::Constant(1, 1, -a), Eigen::VectorXd::Ones(1), T);
  EXPECT_NEAR(z1.Phi(0, 0), std::exp(-a * T), 1e-15);
  EXPECT_NEAR(z1.Gamma(0), -std::expm1(-a * T) / a, 1e-15 * T);
  Eigen::MatrixXd A(2, 2);
  A << 0, 1, 0, 0;
  const auto z2 = flexarm::zoh_discretize(A, Eigen::Vector2d(0, 1), T);
  EXPECT_NEAR(z2.Phi(0, 1), T, 1e-18);
  EXPECT_NEAR(z2.Gamma(0), T * T / 2, 1e-20);
  EXPECT_NEAR(z2.Gamma(1), T, 1e-18);
}

TEST(SampledDelayLoop, LiftedMapReproducesTheSimulatedLoop) {
  // simulate() with RK4 at many substeps against z_{k+1} = L z_k, z_0 = [x0; h^T x0 ...]
  // (pre-history theta(t < 0) = theta(0)).
  const auto model = paper_model();
  const double k = 55.0, rate = 1000.0;
  const int d = 5;
  const auto loop = flexarm::dfs_delay_loop(model, k);
  const auto zoh = flexarm::zoh_discretize(loop.A, loop.b, 1.0 / rate);
  const Eigen::MatrixXd L = flexarm::lifted_loop_matrix(loop, zoh, d);
  flexarm::SimulationOptions opt;
  opt.rate_hz = rate;
  opt.duration_s = 0.3;
  opt.substeps = 40;
  const auto sim =
      flexarm::simulate(model, flexarm::DelayedFeedbackController(k, d), paper_x0(), opt);
  Eigen::VectorXd z(6 + d);
  z.head(6) = paper_x0();
  z.tail(d).setConstant(loop.h.dot(paper_x0()));
  double worst = 0.0, scale = 0.0;
  for (Eigen::Index i = 0; i < sim.time.size(); ++i) {
    const Eigen::VectorXd x = sim.states.row(i).transpose();
    worst = std::max(worst, (x - z.head(6)).cwiseAbs().maxCoeff());
    scale = std::max(scale, x.cwiseAbs().maxCoeff());
    // the control the simulation applied is the lifted map's u_k
    EXPECT_NEAR(sim.control(i), -loop.f.dot(z.head(6)) - z(6 + d - 1), 1e-9 * k * 1e-3);
    z = L * z;
  }
  EXPECT_LT(worst, 1e-9 * scale);
}

TEST(SampledDelayLoop, LiftedMapWithComputationDelayReproducesTheSimulatedLoop) {
  // Eq. (D15) against simulate() with Actuator::delay_samples = c: the command buffer starts
  // at 0 N m, as the actuator does. d = 3, where c = 1 and 2 are stable (an unstable loop
  // would amplify the integrators' difference).
  const auto model = paper_model();
  const double k = 55.0, rate = 1000.0;
  const int d = 3;
  const auto loop = flexarm::dfs_delay_loop(model, k);
  const auto zoh = flexarm::zoh_discretize(loop.A, loop.b, 1.0 / rate);
  flexarm::SimulationOptions opt;
  opt.rate_hz = rate;
  opt.duration_s = 0.3;
  opt.substeps = 40;
  for (const int c : {1, 2}) {
    const Eigen::MatrixXd L = flexarm::lifted_loop_matrix(loop, zoh, d, c);
    ASSERT_EQ(L.rows(), 6 + d + c);
    flexarm::Signals signals;
    signals.actuator.delay_samples = c;
    const auto sim = flexarm::simulate(model, flexarm::DelayedFeedbackController(k, d), paper_x0(),
                                       opt, signals);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(6 + d + c);
    z.head(6) = paper_x0();
    z.segment(6, d).setConstant(loop.h.dot(paper_x0()));
    double worst = 0.0, scale = 0.0;
    // u = -k (theta_i - theta_{i-d}): twice k times the states' tolerance below
    const double peak = 2.0 * k * sim.states.cwiseAbs().maxCoeff();
    for (Eigen::Index i = 0; i < sim.time.size(); ++i) {
      const Eigen::VectorXd x = sim.states.row(i).transpose();
      worst = std::max(worst, (x - z.head(6)).cwiseAbs().maxCoeff());
      scale = std::max(scale, x.cwiseAbs().maxCoeff());
      EXPECT_NEAR(sim.control(i), z(6 + d + c - 1), 1e-9 * peak);  // the applied v_{k-c}
      z = L * z;
    }
    EXPECT_LT(worst, 1e-9 * scale) << "c = " << c;
  }
}

TEST(SampledDelayLoop, ComputationDelayAddsPowersOfZToTheRigidInertiaPolynomial) {
  // theta'' = u, DFS at d samples applied c samples late:
  // (z - 1)^2 z^(d + c) + k T^2 / 2 (z + 1)(z^d - 1) = 0, z = 1 always.
  const double k = 3.0, T = 0.05;
  Eigen::MatrixXd A(2, 2);
  A << 0, 1, 0, 0;
  const auto loop =
      flexarm::delay_loop(A, Eigen::Vector2d(0, 1), Eigen::Vector2d(1, 0), {k, 0.0, -k});
  for (const int d : {1, 4}) {
    for (const int c : {1, 2}) {
      const auto r = flexarm::analyze_sampled_loop(loop, d, {1.0 / T, 20, c});
      EXPECT_EQ(r.computation_delay_samples, c);
      EXPECT_EQ(r.persistent_unit_roots, 1);
      ASSERT_EQ(r.eigenvalues.size(), d + c + 1);
      for (Eigen::Index i = 0; i < r.eigenvalues.size(); ++i) {
        const cd z = r.eigenvalues(i);
        const cd f = (z - 1.0) * (z - 1.0) * std::pow(z, d + c) +
                     k * T * T / 2 * (z + 1.0) * (std::pow(z, d) - 1.0);
        EXPECT_LT(std::abs(f), 1e-12) << d << " " << c << " " << z;
      }
    }
  }
}

TEST(SampledDelayLoop, RigidInertiaEigenvaluesSolveTheSampledCharacteristicPolynomial) {
  // theta'' = u, DFS at d samples: (z - 1)^2 z^d + k T^2 / 2 (z + 1)(z^d - 1) = 0, z = 1 always.
  const double k = 3.0, T = 0.05;
  Eigen::MatrixXd A(2, 2);
  A << 0, 1, 0, 0;
  const auto loop =
      flexarm::delay_loop(A, Eigen::Vector2d(0, 1), Eigen::Vector2d(1, 0), {k, 0.0, -k});
  for (const int d : {1, 3, 6}) {
    const auto r = flexarm::analyze_sampled_loop(loop, d, {1.0 / T, 20});
    EXPECT_EQ(r.persistent_unit_roots, 1);
    ASSERT_EQ(r.eigenvalues.size(), d + 1);
    double rho = 0.0;
    for (Eigen::Index i = 0; i < r.eigenvalues.size(); ++i) {
      const cd z = r.eigenvalues(i);
      const cd f = (z - 1.0) * (z - 1.0) * std::pow(z, d) +
                   k * T * T / 2 * (z + 1.0) * (std::pow(z, d) - 1.0);
      EXPECT_LT(std::abs(f), 1e-12) << d << " " << z;
      rho = std::max(rho, std::abs(z));
    }
    EXPECT_DOUBLE_EQ(r.spectral_radius, rho);
  }
}

TEST(SampledDelayLoop, PaperPointDecaysAndTheLargestStableDelayIsSharp) {
  // The largest stable d at 1 kHz: the loop decays at d* and grows at d* + 1 in simulation.
  const auto model = paper_model();
  const double k = 55.0, rate = 1000.0;
  const auto loop = flexarm::dfs_delay_loop(model, k);
  const auto paper = flexarm::analyze_sampled_loop(loop, 5, {rate, 0});
  EXPECT_TRUE(paper.stable);
  EXPECT_EQ(paper.persistent_unit_roots, 1);
  const int dstar = paper.max_stable_delay_samples;
  ASSERT_GE(dstar, 5);
  EXPECT_FALSE(paper.max_stable_is_lower_bound);
  ASSERT_EQ(paper.radius_by_delay.size(), static_cast<std::size_t>(dstar + 1));
  EXPECT_LT(paper.radius_by_delay[static_cast<std::size_t>(dstar - 1)], 1.0);
  EXPECT_GE(paper.radius_by_delay[static_cast<std::size_t>(dstar)], 1.0);
  flexarm::SimulationOptions opt;
  opt.rate_hz = rate;
  opt.duration_s = 1.5;
  opt.substeps = 10;
  for (const int d : {5, dstar, dstar + 1}) {
    const auto sim =
        flexarm::simulate(model, flexarm::DelayedFeedbackController(k, d), paper_x0(), opt);
    const Eigen::Index last = sim.time.size() - 2, mid = last / 2;
    const double ratio = moving_norm(sim.states, last) / moving_norm(sim.states, 100);
    const double rho = flexarm::analyze_sampled_loop(loop, d, {rate, d}).spectral_radius;
    if (d <= dstar) {
      EXPECT_LT(ratio, 0.1) << "d = " << d;
    } else {
      EXPECT_GT(ratio, 10.0) << "d = " << d;
    }
    // once the dominant mode has taken over, at the rate the spectral radius predicts. The
    // persistent mode (a constant hub angle) is removed with the left eigenvector w of the
    // lifted matrix for z = 1 (from Eigen's solver on L^T, not from the code under test); the
    // envelope (max over 100 samples) follows the dominant |z|^k.
    const auto zoh = flexarm::zoh_discretize(loop.A, loop.b, 1.0 / rate);
    const Eigen::MatrixXd L = flexarm::lifted_loop_matrix(loop, zoh, d);
    const Eigen::EigenSolver<Eigen::MatrixXd> left(L.transpose());
    Eigen::Index one = 0;
    (left.eigenvalues().array() - 1.0).abs().minCoeff(&one);
    Eigen::VectorXd w = left.eigenvectors().col(one).real();
    Eigen::VectorXd v(6 + d);  // right eigenvector: theta = 1, buffer = h^T e_theta
    v.setZero();
    v(0) = 1.0;
    v.tail(d).setConstant(loop.h(0));
    w /= w.dot(v);
    const auto deviation = [&](Eigen::Index i) {
      Eigen::VectorXd z(6 + d);
      z.head(6) = sim.states.row(i).transpose();
      for (int j = 1; j <= d; ++j) {
        z(5 + j) = loop.h.dot(i - j >= 0 ? sim.states.row(i - j).transpose() : paper_x0());
      }
      return (z - w.dot(z) * v).norm();
    };
    const auto envelope = [&](Eigen::Index end) {
      double e = 0.0;
      for (Eigen::Index i = end - 100; i < end; ++i) e = std::max(e, deviation(i));
      return e;
    };
    const double slope = std::log(envelope(last) / envelope(mid)) / static_cast<double>(last - mid);
    EXPECT_NEAR(slope, std::log(rho), 0.15 * std::abs(std::log(rho))) << "d = " << d;
  }
}

TEST(SampledDelayLoop, ContinuousCriticalDelayIsSeenByAFastSampledSimulation) {
  // At 20 kHz the sampled loop is close to the continuous one: inside the stable interval it
  // decays, just past the first destabilising critical delay it grows.
  const auto model = paper_model();
  const double k = 55.0, rate = 20000.0;
  const auto loop = flexarm::dfs_delay_loop(model, k);
  const auto ca = flexarm::analyze_crossings(loop);
  const double tau1 = ca.stable_intervals.at(0).upper;
  flexarm::SimulationOptions opt;
  opt.rate_hz = rate;
  opt.duration_s = 2.0;
  const int before = static_cast<int>(std::floor(0.9 * tau1 * rate));
  const int after = static_cast<int>(std::ceil(1.1 * tau1 * rate));
  const auto s1 =
      flexarm::simulate(model, flexarm::DelayedFeedbackController(k, before), paper_x0(), opt);
  const auto s2 =
      flexarm::simulate(model, flexarm::DelayedFeedbackController(k, after), paper_x0(), opt);
  const Eigen::Index last = s1.time.size() - 2;
  EXPECT_LT(moving_norm(s1.states, last), 1e-2 * moving_norm(s1.states, 2000));
  EXPECT_GT(moving_norm(s2.states, last), 1e2 * moving_norm(s2.states, 2000));
}

TEST(SampledDelayLoop, TheRadiusAloneIsTheAnalysisRadius) {
  // run()'s pre-run check computes only the radius: the same number as the whole analysis,
  // bit for bit, on stable and unstable loops, with and without a computation delay
  const auto model = paper_model();
  for (const double k : {55.0, 300.0, -20.0}) {
    const auto loop = flexarm::dfs_delay_loop(model, k);
    for (const int d : {1, 5, 12}) {
      for (const int c : {0, 2}) {
        const auto full = flexarm::analyze_sampled_loop(loop, d, {1000.0, 20, c});
        EXPECT_EQ(flexarm::sampled_spectral_radius(loop, d, 1000.0, c), full.spectral_radius)
            << "k = " << k << ", d = " << d << ", c = " << c;
      }
    }
  }
  const auto loop = flexarm::dfs_delay_loop(model, 300.0);
  EXPECT_GT(flexarm::sampled_spectral_radius(loop, 5, 1000.0), 1.0);
  EXPECT_LT(flexarm::sampled_spectral_radius(flexarm::dfs_delay_loop(model, 55.0), 5, 1000.0),
            1.0);
}

TEST(SampledDelayLoop, BadInputIsRefused) {
  using flexarm::InvalidArgument;
  const auto loop = flexarm::dfs_delay_loop(paper_model(), 55.0);
  EXPECT_THROW(flexarm::analyze_sampled_loop(loop, 0), InvalidArgument);
  EXPECT_THROW(flexarm::analyze_sampled_loop(loop, 5, {0.0, 0}), InvalidArgument);
  EXPECT_THROW(flexarm::analyze_sampled_loop(loop, 5, {1000.0, -1}), InvalidArgument);
  EXPECT_THROW(flexarm::zoh_discretize(loop.A, loop.b, 0.0), InvalidArgument);
  const auto zoh = flexarm::zoh_discretize(loop.A, loop.b, 1e-3);
  EXPECT_THROW(flexarm::lifted_loop_matrix(loop, zoh, 0), InvalidArgument);
  EXPECT_THROW(flexarm::lifted_loop_matrix(loop, zoh, 5, -1), InvalidArgument);
  EXPECT_THROW(flexarm::analyze_sampled_loop(loop, 5, {1000.0, 0, -1}), InvalidArgument);
  EXPECT_THROW(flexarm::sampled_spectral_radius(loop, 0, 1000.0), InvalidArgument);
  EXPECT_THROW(flexarm::sampled_spectral_radius(loop, 5, 0.0), InvalidArgument);
  EXPECT_THROW(flexarm::sampled_spectral_radius(loop, 5, 1000.0, -1), InvalidArgument);
}

}  // namespace
