#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "flexarm/core/error.hpp"
#include "flexarm/sim/batch_metrics.hpp"
#include "paper_scenario.hpp"

namespace {

using flexarm::MetricOptions;
using flexarm::RunMetrics;

RunMetrics metrics_of(const std::vector<double>& w, const std::vector<double>& u, double rate,
                      double residual_from = 0.0, MetricOptions options = {}) {
  return flexarm::run_metrics(w.data(), 1, u.data(), static_cast<Eigen::Index>(w.size()), rate,
                              residual_from, options);
}

TEST(RunMetrics, APulseThatEndsHasItsClosedFormMetrics) {
  // w = 2 for k < 10, then 0 (100 samples at 100 Hz): the final 5 samples give w_inf = 0, the
  // last sample outside 2 % of the peak deviation 2 is k = 9, t = 0.09 s.
  std::vector<double> w(100, 0.0), u(100, 0.0);
  for (int k = 0; k < 10; ++k) w[k] = 2.0;
  u[40] = -3.0;
  const RunMetrics m = metrics_of(w, u, 100.0, 0.05);
  EXPECT_TRUE(m.stable);
  EXPECT_DOUBLE_EQ(m.settling_time_s, 0.09);
  EXPECT_DOUBLE_EQ(m.tip_peak, 2.0);
  EXPECT_DOUBLE_EQ(m.tip_rms, std::sqrt(10 * 4.0 / 100));
  EXPECT_DOUBLE_EQ(m.torque_peak, 3.0);
  EXPECT_DOUBLE_EQ(m.residual, 2.0);  // sample 5 (t = 0.05 s) is still in the pulse
  EXPECT_DOUBLE_EQ(metrics_of(w, u, 100.0, 0.1).residual, 0.0);    // from k = 10 on
  EXPECT_TRUE(std::isnan(metrics_of(w, u, 100.0, 1.0).residual));  // after the last sample
}

TEST(RunMetrics, AGrowingSignalIsNeitherStableNorSettled) {
  std::vector<double> w(200), u(200, 0.0);
  for (int k = 0; k < 200; ++k) w[k] = std::exp(0.02 * k) * std::sin(0.7 * k);
  const RunMetrics m = metrics_of(w, u, 1000.0);
  EXPECT_FALSE(m.stable);
  EXPECT_TRUE(std::isnan(m.settling_time_s));
}

TEST(RunMetrics, AConstantSignalHasSettledAtOnce) {
  std::vector<double> w(50, 0.25), u(50, 1.0);
  const RunMetrics m = metrics_of(w, u, 10.0);
  EXPECT_TRUE(m.stable);
  EXPECT_EQ(m.settling_time_s, 0.0);
  EXPECT_EQ(m.residual, 0.25);  // max |w|: a static deflection counts
  EXPECT_DOUBLE_EQ(m.tip_rms, 0.25);
}

TEST(SimulateBatchMetrics, EqualsTheMetricsOfEachRunsOwnSimulateCall) {
  const flexarm::AmmModel model = flexarm::test::paper_model();
  const auto options = flexarm::test::paper_options();
  std::vector<flexarm::BatchItem> items;
  for (int i = 0; i < 21; ++i) {  // more than one group of runs per thread
    flexarm::Controller c = flexarm::DelayedFeedbackController(10.0 + 4 * i, 1 + i % 6);
    if (i == 3) c = flexarm::PdController(1.2, 0.8);
    if (i == 5) c = flexarm::PdController(-1e4, 0.0);  // diverges
    items.push_back({&model, c, flexarm::test::paper_x0()});
  }
  Eigen::VectorXd from = Eigen::VectorXd::LinSpaced(21, 0.0, 1.0);
  auto opts = options;
  opts.divergence_factor = flexarm::kDivergenceFactor;
  for (int threads : {1, 2, 3}) {
    std::vector<flexarm::BatchStatus> statuses;
    const auto metrics =
        flexarm::simulate_batch_metrics(items, from, opts, MetricOptions{}, statuses, threads);
    ASSERT_EQ(metrics.size(), items.size());
    for (std::size_t i = 0; i < items.size(); ++i) {
      if (i == 5) {
        EXPECT_EQ(statuses[i].kind, flexarm::BatchStatus::Kind::Divergent);
      }
      if (statuses[i].kind == flexarm::BatchStatus::Kind::Divergent) {  // also some DFS gains
        EXPECT_THROW(flexarm::simulate(model, items[i].controller, items[i].x0, opts),
                     flexarm::NumericalError);
        EXPECT_FALSE(metrics[i].stable);
        EXPECT_TRUE(std::isnan(metrics[i].tip_peak));
        continue;
      }
      ASSERT_TRUE(statuses[i].ok()) << statuses[i].message;
      const auto r = flexarm::simulate(model, items[i].controller, items[i].x0, options);
      const RunMetrics e = flexarm::run_metrics(
          r.outputs.data() + static_cast<int>(flexarm::Output::TipDeflection), flexarm::kNumOutputs,
          r.control.data(), r.control.size(), options.rate_hz, from(static_cast<Eigen::Index>(i)),
          MetricOptions{});
      EXPECT_EQ(metrics[i].stable, e.stable);
      EXPECT_EQ(metrics[i].tip_peak, e.tip_peak);
      EXPECT_EQ(metrics[i].tip_rms, e.tip_rms);
      EXPECT_EQ(metrics[i].torque_peak, e.torque_peak);
      EXPECT_EQ(metrics[i].residual, e.residual);
      if (!std::isnan(e.settling_time_s)) {
        EXPECT_EQ(metrics[i].settling_time_s, e.settling_time_s);
      }
    }
  }
}

TEST(SimulateBatchMetrics, RefusesBadInput) {
  const flexarm::AmmModel model = flexarm::test::paper_model();
  std::vector<flexarm::BatchItem> items = {
      {&model, flexarm::OpenLoop{}, flexarm::test::paper_x0()}};
  const auto options = flexarm::test::paper_options();
  std::vector<flexarm::BatchStatus> statuses;
  const Eigen::VectorXd one = Eigen::VectorXd::Zero(1), two = Eigen::VectorXd::Zero(2);
  EXPECT_THROW(flexarm::simulate_batch_metrics(items, two, options, {}, statuses),
               flexarm::InvalidArgument);
  EXPECT_THROW(flexarm::simulate_batch_metrics(items, -one.array() - 1.0, options, {}, statuses),
               flexarm::InvalidArgument);
  EXPECT_THROW(flexarm::simulate_batch_metrics(items, one, options, {1.0, 0.05}, statuses),
               flexarm::InvalidArgument);
  EXPECT_THROW(flexarm::simulate_batch_metrics(items, one, options, {0.02, 0.6}, statuses),
               flexarm::InvalidArgument);
  items[0].model = nullptr;
  EXPECT_THROW(flexarm::simulate_batch_metrics(items, one, options, {}, statuses),
               flexarm::InvalidArgument);
}

}  // namespace
