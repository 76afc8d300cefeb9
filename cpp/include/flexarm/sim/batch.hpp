#pragma once
/// @file
/// Many closed-loop runs in one call, on all cores: parameter sweeps and the report's charts.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "flexarm/sim/simulate.hpp"

namespace flexarm {

/// One run of a batch. The model is borrowed: it must outlive simulate_batch().
struct BatchItem {
  const AmmModel* model = nullptr;
  Controller controller = OpenLoop{};
  Eigen::VectorXd x0;
};

/// Where a batch writes, row-major and stacked over the items (B items, S samples each):
/// outputs B x S x kNumOutputs, control B x S, states B x S x n_states or null (allowed only
/// when every model has the same n_states).
struct BatchOutputs {
  double* outputs = nullptr;
  double* control = nullptr;
  double* states = nullptr;
};

/// How one item of a batch ended.
struct BatchStatus {
  enum class Kind { Ok, InvalidArgument, NumericalError, OtherError };
  Kind kind = Kind::Ok;
  std::string message;  ///< empty when Ok
  bool ok() const noexcept { return kind == Kind::Ok; }
};

/// Runs every item with the same options, on `threads` threads (0: all cores). An item that
/// fails (bad input, divergence) does not stop the others: its rows are NaN and its status
/// says which error it raised and why.
/// @throws InvalidArgument for bad options, a null model or pointer, or states requested for
/// models of different sizes; nothing is written then.
std::vector<BatchStatus> simulate_batch(const std::vector<BatchItem>& items,
                                        const SimulationOptions& options,
                                        const BatchOutputs& out, int threads = 0);

}  // namespace flexarm
