#include "flexarm/sim/batch.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "flexarm/core/error.hpp"

namespace {

using flexarm::AmmModel;

TEST(SimulateBatch, EachItemEqualsItsOwnSimulateCall) {
  const AmmModel two(flexarm::BeamParameters{}, flexarm::AmmOptions{2});
  const AmmModel three(flexarm::BeamParameters{}, flexarm::AmmOptions{3});
  std::vector<flexarm::BatchItem> items;
  for (int i = 0; i < 7; ++i) {
    const AmmModel& m = (i % 2) ? three : two;
    Eigen::VectorXd x0 = Eigen::VectorXd::Zero(m.n_states());
    x0(1) = 1e-3 * (i + 1);
    flexarm::Controller c = flexarm::DelayedFeedbackController(10.0 + 5 * i, 1 + i % 4);
    if (i == 3) c = flexarm::PdController(1.2, 0.8);
    items.push_back({&m, c, x0});
  }
  const flexarm::SimulationOptions options{1000.0, 0.5, 1};
  const Eigen::Index samples = 501;
  std::vector<double> outputs(items.size() * samples * flexarm::kNumOutputs), control(items.size() * samples);
  for (int threads : {1, 2, 3}) {
    const auto errors = flexarm::simulate_batch(items, options, {outputs.data(), control.data(), nullptr}, threads);
    for (std::size_t i = 0; i < items.size(); ++i) {
      EXPECT_TRUE(errors[i].ok()) << errors[i].message;
      const auto r = flexarm::simulate(*items[i].model, items[i].controller, items[i].x0, options);
      for (Eigen::Index k = 0; k < samples; ++k) {
        EXPECT_EQ(control[i * samples + k], r.control(k));
        for (int j = 0; j < flexarm::kNumOutputs; ++j) {
          EXPECT_EQ(outputs[(i * samples + k) * flexarm::kNumOutputs + j], r.outputs(k, j));
        }
      }
    }
  }
}

TEST(SimulateBatch, AFailingItemDoesNotStopTheOthers) {
  const AmmModel m(flexarm::BeamParameters{}, flexarm::AmmOptions{2});
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(6);
  x0(2) = 1e-3;
  std::vector<flexarm::BatchItem> items = {
      {&m, flexarm::PdController(1.2, 0.8), x0},
      {&m, flexarm::PdController(1.2, 0.8), Eigen::VectorXd::Zero(4)},   // wrong size
      {&m, flexarm::PdController(-1e4, 0.0), x0},                         // diverges
      {&m, flexarm::OpenLoop{}, x0}};
  const flexarm::SimulationOptions options{1000.0, 5.0, 1};
  const Eigen::Index samples = 5001;
  std::vector<double> outputs(items.size() * samples * 4), control(items.size() * samples),
      states(items.size() * samples * 6);
  const auto errors =
      flexarm::simulate_batch(items, options, {outputs.data(), control.data(), states.data()});
  using Kind = flexarm::BatchStatus::Kind;
  EXPECT_TRUE(errors[0].ok());
  EXPECT_EQ(errors[1].kind, Kind::InvalidArgument);
  EXPECT_NE(errors[1].message.find("x0 must have n_states = 6"), std::string::npos);
  EXPECT_EQ(errors[2].kind, Kind::NumericalError);
  EXPECT_NE(errors[2].message.find("non-finite"), std::string::npos);
  EXPECT_TRUE(errors[3].ok() && errors[3].message.empty());
  EXPECT_TRUE(std::isnan(control[1 * samples]) && std::isnan(states[2 * samples * 6 + 5]));
  EXPECT_TRUE(std::isfinite(outputs[3 * samples * 4 + 7]));
}

TEST(SimulateBatch, RejectsBadSetUp) {
  const AmmModel two(flexarm::BeamParameters{}, flexarm::AmmOptions{2});
  const AmmModel three(flexarm::BeamParameters{}, flexarm::AmmOptions{3});
  std::vector<double> buffer(2 * 3 * 8 * 4);
  const std::vector<flexarm::BatchItem> mixed = {{&two, flexarm::OpenLoop{}, Eigen::VectorXd::Zero(6)},
                                                 {&three, flexarm::OpenLoop{}, Eigen::VectorXd::Zero(8)}};
  const flexarm::SimulationOptions options{1000.0, 0.002, 1};
  EXPECT_THROW(flexarm::simulate_batch(mixed, options, {buffer.data(), buffer.data(), buffer.data()}),
               flexarm::InvalidArgument);
  EXPECT_THROW(flexarm::simulate_batch({{nullptr, flexarm::OpenLoop{}, {}}}, options,
                                       {buffer.data(), buffer.data(), nullptr}),
               flexarm::InvalidArgument);
  EXPECT_THROW(flexarm::simulate_batch(mixed, {-1.0, 1.0, 1}, {buffer.data(), buffer.data(), nullptr}),
               flexarm::InvalidArgument);
}

}  // namespace
