#pragma once
/// @file
/// The plant the sampled-data loop drives, in one of two kinds:
///   LinearPlant   x' = A x + b u + e w            (stepped by the precomputed RK4 step map:
///                                                  the fast path; or by CVODE)
///   GeneralPlant  x' = f(t, x, u, w)             (stepped by stage-by-stage RK4 with
///                                                  substeps, or by CVODE)
/// with u the hub torque (N m) and w the tip force (N), both held over a control period.
/// Both carry the same linear read-outs: the recorded outputs (rows in the order of Output)
/// and the sensors (runtime/measurement.hpp), y = Cx x + Cd x' (the tip accelerometer reads x').
///
/// Where plants come from: make_plant(const AmmModel&), a LinearPlant, and
/// make_plant(const NonlinearModel&), a GeneralPlant, below.

#include <Eigen/Core>
#include <functional>
#include <variant>

#include "flexarm/model/amm_model.hpp"
#include "flexarm/model/nonlinear_model.hpp"
#include "flexarm/runtime/measurement.hpp"

namespace flexarm {

using runtime::kNumSensors;

/// Linear read-outs of a plant's state x and state derivative x'.
struct ReadOut {
  Eigen::MatrixXd outputs;       ///< kNumOutputs x n: recorded outputs, rows as Output
  Eigen::MatrixXd sensors;       ///< kNumSensors x n: y from x, rows as runtime::Sensor
  Eigen::MatrixXd sensor_rates;  ///< kNumSensors x n: y from x' (tip acceleration row)
  int hub_angle = 0;             ///< index of theta in x
  int hub_rate = 1;              ///< index of theta' in x
};

/// x' = A x + b u + e w.
struct LinearPlant {
  Eigen::MatrixXd A;  ///< n x n, 1/s and 1/s^2 blocks
  Eigen::VectorXd b;  ///< n, per N m of hub torque
  Eigen::VectorXd e;  ///< n, per N of tip force (docs/theory.md, Eq. (7.1))
  ReadOut read_out;
  int n_states() const noexcept { return static_cast<int>(A.rows()); }
};

/// x' = f(t, x, u, w). f writes n doubles to dxdt; it must not throw and should not allocate
/// (it runs 4 times per RK4 step).
struct GeneralPlant {
  using Rhs = std::function<void(double t, const double* x, double u, double w, double* dxdt)>;
  int n = 0;  ///< number of states
  Rhs rhs;
  ReadOut read_out;
  int n_states() const noexcept { return n; }
};

using Plant = std::variant<LinearPlant, GeneralPlant>;

/// The AMM model as a linear plant: A and b of paper Eq. (7), the tip-force column
/// e = [0; M^-1 [L, phi_1(L)..phi_n(L)]] (docs/theory.md, Eq. (7.1)), the model's outputs C
/// and the sensors of docs/theory.md, Eq. (7.1)-(7.3).
LinearPlant make_plant(const AmmModel& model);

/// The same AMM model given by its right-hand side f = A x + b u + e w: the general path,
/// for tests and as the pattern of a general plant.
GeneralPlant make_general_plant(const AmmModel& model);

/// The nonlinear model (docs/theory.md, Sec. 6) as a general plant: f(t, x, u, w) is
/// NonlinearModel::rhs() (tip force w included), on a copy of the model that the plant shares
/// with its copies; the read-outs are the linear model's (the outputs and sensors of the
/// deflected beam are linear in the modal coordinates, Eq. (7.1)-(7.3)). Where M(q) is not
/// positive definite f returns NaN, which the loop reports as a non-finite state.
GeneralPlant make_plant(const NonlinearModel& model);

/// Whether the hub-angle and hub-rate sensors read the states hub_angle and hub_rate alone
/// (rows that are unit vectors there, no x' part), as in every AMM plant: the condition of
/// the fast paths, which read them straight from the state. A plant in another state basis
/// (a state-space plant, e.g. an identified model) runs on the full path.
bool hub_sensors_are_states(const ReadOut& read_out) noexcept;

/// Number of states of either kind.
int plant_states(const Plant& plant) noexcept;
/// Its read-outs.
const ReadOut& plant_read_out(const Plant& plant) noexcept;

/// @throws InvalidArgument unless the plant's sizes agree (A square, b, e of n entries, read-
/// outs of n columns, an RHS given, indices inside the state) and its matrices are finite.
void validate(const Plant& plant);

}  // namespace flexarm
