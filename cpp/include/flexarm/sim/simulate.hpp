#pragma once
/// @file
/// The sampled-data closed loop the paper simulates (Sec. 5): at each control instant t_k the
/// controller reads the state, its output u_k is held over [t_k, t_k+1), and the plant is
/// advanced by fixed-step RK4 (docs/theory.md, Sec. 5).

#include <Eigen/Core>
#include <string>
#include <variant>

#include "flexarm/control/delayed_feedback.hpp"
#include "flexarm/control/pd_controller.hpp"
#include "flexarm/control/state_feedback.hpp"
#include "flexarm/model/amm_model.hpp"
#include "flexarm/sim/integrator.hpp"

namespace flexarm {

/// No feedback: u = 0.
struct OpenLoop {
  void reset() noexcept {}
};

/// The controllers the loop can run. DFS feeds back the hub angle theta.
using Controller =
    std::variant<OpenLoop, PdController, DelayedFeedbackController, StateFeedbackController>;

/// Name of the controller's kind: "open", "pd", "dfs" or "state_feedback".
const char* controller_name(const Controller& controller) noexcept;

struct SimulationOptions {
  double rate_hz = 1000.0;  ///< control (sampling) rate, Hz
  double duration_s = 2.0;  ///< simulated time, s; duration * rate is rounded to whole samples
  int substeps = 1;         ///< RK4 plant steps per control period, >= 1
  /// Plant integrator: RK4 (refused beyond its stability limit, see rk4_stability.hpp) or
  /// CVODE (needs FLEXARM_HAS_CVODE; re-initialised at every control instant, so the held
  /// control is integrated exactly; docs/fidelity.md, Sec. 3).
  Integrator integrator = Integrator::Rk4;
  CvodeOptions cvode{};     ///< used when integrator == Integrator::Cvode
};

using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// One sample per control instant t_k = k / rate, k = 0..N.
struct SimulationResult {
  Eigen::VectorXd time;   ///< s, N + 1
  RowMatrixXd states;     ///< (N + 1) x n_states, the model's state ordering
  Eigen::VectorXd control;  ///< N m, N + 1; u_k is held over [t_k, t_k+1) (u_N is not applied)
  RowMatrixXd outputs;    ///< (N + 1) x kNumOutputs, in the order of Output
};

/// Runs the loop from x0. The controller is copied and reset (DFS pre-history y = theta(0)).
/// @throws InvalidArgument for a bad option or an x0 of the wrong size or not finite; for RK4
/// with a step beyond its stability limit on the plant's fastest mode (the message says which
/// substeps or rate would be stable); for CVODE when flexarm was built without it.
/// @throws NumericalError if the state becomes non-finite, naming the time and controller, or
/// if CVODE fails.
SimulationResult simulate(const AmmModel& model, const Controller& controller,
                          const Eigen::Ref<const Eigen::VectorXd>& x0,
                          const SimulationOptions& options);

namespace detail {

/// Row-major destination of one run: states (samples x n_states), control (samples),
/// outputs (samples x kNumOutputs).
struct TrajectoryView {
  double* states;
  double* control;
  double* outputs;
};

/// N + 1 samples of a run with these options. @throws InvalidArgument for bad options.
Eigen::Index sample_count(const SimulationOptions& options);

/// simulate() into caller-owned storage (used by simulate() and simulate_batch()); the same
/// checks and errors.
void simulate_into(const AmmModel& model, const Controller& controller,
                   const Eigen::Ref<const Eigen::VectorXd>& x0, const SimulationOptions& options,
                   const TrajectoryView& out);

}  // namespace detail

}  // namespace flexarm
