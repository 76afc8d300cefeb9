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
      // the exact gain boundary's verdict is the radius's (away from |z| = 1)
      if (std::abs(chart.spectral_radius(i, j) - 1.0) > 1e-9) {
        EXPECT_EQ(chart.sampled_stable(i, j) == 1, chart.spectral_radius(i, j) < 1.0)
            << gains(i) << " " << delays(j);
      }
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

TEST(StabilityChart, SampledOnlyChartHasTheFullChartsSampledVerdicts) {
  const flexarm::AmmModel model(flexarm::BeamParameters{}, flexarm::AmmOptions{});
  const auto& ss = model.state_space();
  const Eigen::VectorXd c = Eigen::VectorXd::Unit(6, 0);
  const Eigen::VectorXd gains = Eigen::VectorXd::LinSpaced(7, 10.0, 200.0);
  const Eigen::VectorXd delays = Eigen::VectorXd::LinSpaced(6, 0.001, 0.012);
  flexarm::ChartOptions only;
  only.continuous = false;
  const auto sampled = flexarm::stability_chart(ss.A, ss.B.col(0), c, -c, gains, delays, only);
  EXPECT_EQ(sampled.spectral_abscissa.size(), 0);
  EXPECT_EQ(sampled.spectral_radius.size(), 0);
  ASSERT_EQ(sampled.sampled_boundaries.size(), 6u);
  const auto full = flexarm::stability_chart(ss.A, ss.B.col(0), c, -c, gains, delays);
  EXPECT_EQ(sampled.sampled_stable, full.sampled_stable);
  EXPECT_GT(sampled.sampled_stable.sum(), 0);
  flexarm::ChartOptions neither = only;
  neither.sampled = false;
  EXPECT_THROW(flexarm::stability_chart(ss.A, ss.B.col(0), c, -c, gains, delays, neither),
               flexarm::InvalidArgument);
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
