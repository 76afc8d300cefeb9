#include "flexarm/sim/batch.hpp"

#include <algorithm>
#include <atomic>
#include <exception>
#include <limits>
#include <optional>
#include <thread>
#include <utility>

#include "flexarm/core/error.hpp"
#include "loop_internal.hpp"

namespace flexarm {

namespace {

int item_states(const BatchItem& item) {
  return item.plant != nullptr ? plant_states(*item.plant) : item.model->n_states();
}

/// (inputs, sensor groups) of the item's plant: (1, 1) for an AMM model.
std::pair<int, int> item_shape(const BatchItem& item) {
  if (item.plant == nullptr) return {1, 1};
  return {plant_inputs(*item.plant), plant_read_out(*item.plant).groups()};
}

}  // namespace

std::vector<BatchStatus> simulate_batch(const std::vector<BatchItem>& items,
                                        const SimulationOptions& options, const BatchOutputs& out,
                                        int threads) {
  const Eigen::Index samples = sample_count(options);
  if (out.outputs == nullptr || out.control == nullptr) {
    throw InvalidArgument("simulate_batch needs output and control storage");
  }
  for (std::size_t i = 0; i < items.size(); ++i) {
    if ((items[i].model == nullptr) == (items[i].plant == nullptr)) {
      throw InvalidArgument(
          "batch item " + std::to_string(i) +
          (items[i].model == nullptr ? " has no model or plant" : " has both a model and a plant"));
    }
    if (item_shape(items[i]) != item_shape(items[0])) {
      throw InvalidArgument("batch items need plants of one shape: item 0 has " +
                            std::to_string(item_shape(items[0]).first) + " inputs and " +
                            std::to_string(item_shape(items[0]).second) + " sensor groups, item " +
                            std::to_string(i) + " has " +
                            std::to_string(item_shape(items[i]).first) + " and " +
                            std::to_string(item_shape(items[i]).second));
    }
    if (out.states != nullptr && item_states(items[i]) != item_states(items[0])) {
      throw InvalidArgument("batch states need models of one size: item 0 has " +
                            std::to_string(item_states(items[0])) + " states, item " +
                            std::to_string(i) + " has " + std::to_string(item_states(items[i])));
    }
  }
  detail::require(threads >= 0, "threads", "an integer >= 0 (0: all cores)", threads);
  const int nx = items.empty() ? 0 : item_states(items[0]);
  const std::pair<int, int> shape =
      items.empty() ? std::pair<int, int>{1, 1} : item_shape(items[0]);
  const int m = shape.first, groups = shape.second;  // named: the worker lambda captures them
  const Eigen::Index n_out = kNumOutputs * groups, channels = runtime::kNumSensors * groups;
  std::vector<BatchStatus> statuses(items.size());

  std::atomic<std::size_t> next{0};
  auto worker = [&]() {
    std::vector<double> scratch;
    std::optional<Plant> owned;  // the plant of the last model seen: sweeps share one model
    const AmmModel* owned_from = nullptr;
    for (std::size_t i = next++; i < items.size(); i = next++) {
      const BatchItem& item = items[i];
      const auto offset = static_cast<Eigen::Index>(i) * samples;
      double* states = out.states != nullptr ? out.states + offset * nx : nullptr;
      double* measurements =
          out.measurements != nullptr ? out.measurements + offset * channels : nullptr;
      detail::TrajectoryView view{states, out.control + offset * m, out.outputs + offset * n_out,
                                  measurements};
      const int n = item_states(item);
      using Kind = BatchStatus::Kind;
      Eigen::Index keep = 0;  // samples kept; the rest become NaN
      try {
        if (states == nullptr) {
          scratch.resize(static_cast<std::size_t>(samples * n));
          view.states = states = scratch.data();
        }
        if (item.plant == nullptr && item.model != owned_from) {
          owned_from = nullptr;
          owned.emplace(make_plant(*item.model));
          owned_from = item.model;
        }
        const RunEnd end = detail::run_into(item.plant != nullptr ? *item.plant : *owned,
                                            item.controller, item.x0, options, item.signals, view);
        statuses[i].message = end.message;
        switch (end.kind) {
          case RunEnd::Kind::Completed:
            keep = samples;
            break;
          case RunEnd::Kind::Divergent:
            statuses[i].kind = Kind::Divergent;
            keep = end.valid_samples;
            break;
          case RunEnd::Kind::NonFinite:
            statuses[i].kind = Kind::NumericalError;
            break;
        }
      } catch (const std::exception& e) {
        statuses[i].kind =
            dynamic_cast<const InvalidArgument*>(&e) != nullptr  ? Kind::InvalidArgument
            : dynamic_cast<const NumericalError*>(&e) != nullptr ? Kind::NumericalError
                                                                 : Kind::OtherError;
        statuses[i].message = e.what();
      }
      statuses[i].valid_samples = keep;
      if (keep < samples) {
        constexpr double nan = std::numeric_limits<double>::quiet_NaN();
        std::fill(view.control + keep * m, view.control + samples * m, nan);
        std::fill(view.outputs + keep * n_out, view.outputs + samples * n_out, nan);
        if (out.states != nullptr) std::fill(states + keep * nx, states + samples * nx, nan);
        if (measurements != nullptr) {
          std::fill(measurements + keep * channels, measurements + samples * channels, nan);
        }
      }
    }
  };
  const unsigned hardware = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t count = std::min<std::size_t>(
      items.size(), threads > 0 ? static_cast<std::size_t>(threads) : hardware);
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < count; ++t) pool.emplace_back(worker);
  worker();
  for (auto& thread : pool) thread.join();
  return statuses;
}

}  // namespace flexarm
