#include <gtest/gtest.h>

#include <cmath>

#include "flexarm/analysis/delay_stability.hpp"
#include "flexarm/analysis/sampled_delay_loop.hpp"
#include "flexarm/analysis/stability_chart.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/model/amm_model.hpp"

namespace {

TEST(StabilityChart, AgreesWithTheCrossingAnalysisAndTheSampledLoopPointByPoint) {
  const flexarm::AmmModel model(flexarm::BeamParameters{}, flexarm::AmmOptions{});
  const auto& ss = model.state_space();
  const Eigen::VectorXd c = Eigen::VectorXd::Unit(6, 0);
  Eigen::VectorXd gains(3), delays(5);
  gains << 20.0, 55.0, 120.0;
  delays << 0.002, 0.005, 0.008, 0.012, 0.02;
  const auto chart =
      flexarm::stability_chart(ss.A, ss.B.col(0), c, -c, gains, delays, {1000.0, true, 0});
  ASSERT_EQ(chart.spectral_abscissa.rows(), 3);
  ASSERT_EQ(chart.spectral_abscissa.cols(), 5);
  ASSERT_EQ(chart.spectral_radius.cols(), 5);
  for (int i = 0; i < 3; ++i) {
    const auto loop = flexarm::dfs_delay_loop(model, gains(i));
    const auto ca = flexarm::analyze_crossings(loop, {0.02});
    for (int j = 0; j < 5; ++j) {
      bool stable = false;
      for (const auto& iv : ca.stable_intervals)
        stable |= delays(j) > iv.lower && delays(j) < iv.upper;
      EXPECT_EQ(chart.spectral_abscissa(i, j) < 0.0, stable) << gains(i) << " " << delays(j);
      const int d = chart.delay_samples(j);
      EXPECT_EQ(d, static_cast<int>(std::lround(delays(j) * 1000.0)));
      EXPECT_NEAR(chart.spectral_radius(i, j),
                  flexarm::analyze_sampled_loop(loop, d, {1000.0, d}).spectral_radius, 1e-12);
    }
    int curve_points = 0;
    for (const auto& p : chart.critical) {
      if (p.gain != gains(i)) continue;
      ++curve_points;
      EXPECT_LE(p.tau, 0.02);
      bool found = false;
      for (const auto& cr : ca.crossings)
        for (double t : cr.delays) found |= std::abs(t - p.tau) <= 1e-12 && cr.omega == p.omega;
      EXPECT_TRUE(found) << p.tau;
    }
    EXPECT_GT(curve_points, 0);
  }
}

TEST(StabilityChart, BadGridsAreRefused) {
  const flexarm::AmmModel model(flexarm::BeamParameters{}, flexarm::AmmOptions{});
  const auto& ss = model.state_space();
  const Eigen::VectorXd c = Eigen::VectorXd::Unit(6, 0);
  const Eigen::VectorXd one = Eigen::VectorXd::Constant(1, 55.0), none(0);
  const Eigen::VectorXd tau = Eigen::VectorXd::Constant(1, 0.005);
  using flexarm::InvalidArgument;
  EXPECT_THROW(flexarm::stability_chart(ss.A, ss.B.col(0), c, -c, none, tau), InvalidArgument);
  EXPECT_THROW(flexarm::stability_chart(ss.A, ss.B.col(0), c, -c, one, none), InvalidArgument);
  EXPECT_THROW(flexarm::stability_chart(ss.A, ss.B.col(0), c, -c, Eigen::VectorXd::Zero(1), tau),
               InvalidArgument);
  EXPECT_THROW(
      flexarm::stability_chart(ss.A, ss.B.col(0), c, -c, one, Eigen::VectorXd::Constant(1, -1e-3)),
      InvalidArgument);
}

}  // namespace
