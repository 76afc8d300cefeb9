#include "flexarm/sim/batch.hpp"

#include <algorithm>
#include <atomic>
#include <exception>
#include <limits>
#include <thread>

#include "flexarm/core/error.hpp"

namespace flexarm {

std::vector<BatchStatus> simulate_batch(const std::vector<BatchItem>& items,
                                        const SimulationOptions& options,
                                        const BatchOutputs& out, int threads) {
  const Eigen::Index samples = detail::sample_count(options);
  if (out.outputs == nullptr || out.control == nullptr) {
    throw InvalidArgument("simulate_batch needs output and control storage");
  }
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (items[i].model == nullptr) {
      throw InvalidArgument("batch item " + std::to_string(i) + " has no model");
    }
    if (out.states != nullptr && items[i].model->n_states() != items[0].model->n_states()) {
      throw InvalidArgument("batch states need models of one size: item 0 has " +
                            std::to_string(items[0].model->n_states()) + " states, item " +
                            std::to_string(i) + " has " +
                            std::to_string(items[i].model->n_states()));
    }
  }
  detail::require(threads >= 0, "threads", "an integer >= 0 (0: all cores)", threads);
  const int nx = items.empty() ? 0 : items[0].model->n_states();
  std::vector<BatchStatus> errors(items.size());

  std::atomic<std::size_t> next{0};
  auto worker = [&]() {
    std::vector<double> scratch;
    for (std::size_t i = next++; i < items.size(); i = next++) {
      const BatchItem& item = items[i];
      const auto offset = static_cast<Eigen::Index>(i) * samples;
      double* states = out.states != nullptr ? out.states + offset * nx : nullptr;
      detail::TrajectoryView view{states, out.control + offset, out.outputs + offset * kNumOutputs};
      try {
        if (states == nullptr) {
          scratch.resize(static_cast<std::size_t>(samples * item.model->n_states()));
          view.states = states = scratch.data();
        }
        detail::simulate_into(*item.model, item.controller, item.x0, options, view);
      } catch (const std::exception& e) {
        using Kind = BatchStatus::Kind;
        errors[i].kind = dynamic_cast<const InvalidArgument*>(&e) != nullptr   ? Kind::InvalidArgument
                         : dynamic_cast<const NumericalError*>(&e) != nullptr ? Kind::NumericalError
                                                                             : Kind::OtherError;
        errors[i].message = e.what();
        constexpr double nan = std::numeric_limits<double>::quiet_NaN();
        std::fill(view.control, view.control + samples, nan);
        std::fill(view.outputs, view.outputs + samples * kNumOutputs, nan);
        if (out.states != nullptr) std::fill(states, states + samples * nx, nan);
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
  return errors;
}

}  // namespace flexarm
