// A firmware-style 1 kHz control loop for the flexible arm on flexarm's runtime part.
//
// Start-up (design, flexarm::core, may allocate and throw): build the arm's model, turn it into
// a fixed-size plant step (the "hardware" of this hardware-in-the-loop run), design the LQR
// gain. The loop (flexarm::runtime only: fixed-size types, noexcept steps, no heap): read the
// sensors, step the controller, write the torque, wait for the next tick; for DFS, PD and LQR.
//
// Prints the controller step time (min / median / max over the run) and the settled state,
// and checks the run against flexarm::simulate() (the loop the Python package runs): exit
// status 1 if any state or torque differs by more than 1e-12.
//
//   embedded_controller [--realtime] [--csv FILE]
//     --realtime  pace the loop at 1 kHz wall-clock time (default: as fast as possible)
//     --csv FILE  write "controller,k,t,u,x_1..x_6" rows for every tick

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <flexarm/flexarm.hpp>
#include <flexarm/runtime/runtime.hpp>
#include <flexarm/sim/step_map.hpp>
#include <thread>

namespace {

namespace rt = flexarm::runtime;

// ---- Firmware configuration (the paper's scenario, python/flexarm/scenarios/paper.toml) -----
constexpr int kModes = 2;
constexpr int kStates = 2 * (kModes + 1);  // [theta, q1, q2, theta', q1', q2']
constexpr int kHubVelocity = kModes + 1;   // index of theta'
constexpr double kRateHz = 1000.0;
constexpr int kTicks = 2000;  // 2 s
constexpr double kPdKp = 1.2, kPdKd = 0.8;
constexpr double kDfsK = 55.0;
constexpr int kDfsDelay = 5;      // tau = 5 ms at 1 kHz
constexpr int kDfsCapacity = 32;  // the delay line's storage, samples
constexpr double kLqrQPositions = 10.0, kLqrR = 1.0;

using State = Eigen::Matrix<double, kStates, 1>;

State initial_state() {
  State x0;
  x0 << 0.0, 0.0, 1e-3, 0.0, 1e-5, 0.0;
  return x0;
}

// ---- The "hardware": sensors and actuator backed by the plant step (hardware in the loop) ---
struct Sensors {
  double theta;      // hub encoder, rad
  double theta_dot;  // hub tachometer, rad/s
  State state;       // full measured state (the LQR is observer-free)
};

class SimulatedArm {
 public:
  SimulatedArm(const rt::PlantStep<kStates>& plant, const State& x0) noexcept
      : plant_(plant), x_(x0) {}
  void read_sensors(Sensors& s) const noexcept {
    s.theta = x_(0);
    s.theta_dot = x_(kHubVelocity);
    s.state = x_;
  }
  void write_torque(double u) noexcept { u_ = u; }
  // One control period passes: the plant integrates with the written torque held.
  void advance() noexcept { plant_.step(x_, u_); }
  const State& state() const noexcept { return x_; }

 private:
  rt::PlantStep<kStates> plant_;
  State x_;
  double u_ = 0.0;
};

// ---- The controllers as the loop sees them ---------------------------------------------------
struct Dfs {
  rt::DelayedFeedback<kDfsCapacity> law{kDfsK, kDfsDelay};
  void reset(const Sensors& s) noexcept { law.reset(s.theta); }  // at rest before t = 0
  double step(const Sensors& s) noexcept { return law.step(s.theta); }
};
struct Pd {
  rt::Pd law{kPdKp, kPdKd};
  void reset(const Sensors&) noexcept {}
  double step(const Sensors& s) noexcept { return law.step(s.theta, s.theta_dot); }
};
struct Lqr {
  rt::StateFeedback<kStates> law;
  void reset(const Sensors&) noexcept {}
  double step(const Sensors& s) noexcept { return law.step(s.state); }
};

// Static storage: nothing in the loop touches the heap.
struct Log {
  std::array<State, kTicks + 1> x;
  std::array<double, kTicks + 1> u;
  std::array<std::int64_t, kTicks + 1> step_ns;
  long missed_deadlines = 0;
};

template <class Controller>
void control_loop(Controller& controller, SimulatedArm& arm, Log& log, bool realtime) noexcept {
  using clock = std::chrono::steady_clock;
  const auto period = std::chrono::nanoseconds(static_cast<long>(1e9 / kRateHz));
  Sensors s{};
  arm.read_sensors(s);
  controller.reset(s);
  auto next_tick = clock::now() + period;
  for (int k = 0;; ++k) {
    arm.read_sensors(s);
    const auto t0 = clock::now();
    const double u = controller.step(s);
    const auto t1 = clock::now();
    arm.write_torque(u);
    log.x[static_cast<std::size_t>(k)] = s.state;
    log.u[static_cast<std::size_t>(k)] = u;
    log.step_ns[static_cast<std::size_t>(k)] =
        std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count();
    if (k == kTicks) break;
    arm.advance();
    if (realtime) {
      if (clock::now() > next_tick) ++log.missed_deadlines;
      std::this_thread::sleep_until(next_tick);
      next_tick += period;
    }
  }
}

// Largest difference from flexarm::simulate(), relative to 1 + the column's largest magnitude.
double difference_from_simulate(const flexarm::AmmModel& model, const flexarm::Controller& c,
                                const Log& log) {
  flexarm::SimulationOptions options;
  options.rate_hz = kRateHz;
  options.duration_s = kTicks / kRateHz;
  options.substeps = 1;
  const flexarm::SimulationResult ref = flexarm::simulate(model, c, initial_state(), options);
  const double u_scale = 1.0 + ref.control.cwiseAbs().maxCoeff();
  const Eigen::RowVectorXd x_scale =
      Eigen::RowVectorXd::Ones(kStates) + ref.states.cwiseAbs().colwise().maxCoeff();
  double worst = 0.0;
  for (int k = 0; k <= kTicks; ++k) {
    const auto i = static_cast<std::size_t>(k);
    worst = std::max(worst, std::abs(log.u[i] - ref.control(k)) / u_scale);
    worst = std::max(
        worst, ((log.x[i].transpose() - ref.states.row(k)).cwiseAbs().array() / x_scale.array())
                   .maxCoeff());
  }
  return worst;
}

void report(const char* name, Log& log, double difference) {
  std::array<std::int64_t, kTicks + 1> sorted = log.step_ns;
  std::sort(sorted.begin(), sorted.end());
  const State& x = log.x.back();
  std::printf("%-4s controller step ns: min %lld  median %lld  max %lld", name,
              static_cast<long long>(sorted.front()), static_cast<long long>(sorted[kTicks / 2]),
              static_cast<long long>(sorted.back()));
  if (log.missed_deadlines > 0) std::printf("  (missed deadlines: %ld)", log.missed_deadlines);
  std::printf(
      "\n     state at t = %.3f s: theta %.6e rad, q1 %.6e m, q2 %.6e m, theta' %.6e "
      "rad/s, q1' %.6e m/s, q2' %.6e m/s\n",
      kTicks / kRateHz, x(0), x(1), x(2), x(3), x(4), x(5));
  std::printf("     largest scaled difference from flexarm::simulate: %.3g\n", difference);
}

void write_csv(std::FILE* f, const char* name, const Log& log) {
  for (int k = 0; k <= kTicks; ++k) {
    const auto i = static_cast<std::size_t>(k);
    std::fprintf(f, "%s,%d,%.17g,%.17g", name, k, k / kRateHz, log.u[i]);
    for (int j = 0; j < kStates; ++j) std::fprintf(f, ",%.17g", log.x[i](j));
    std::fprintf(f, "\n");
  }
}

Log g_logs[3];  // static storage, ~ 3 x 160 kB

}  // namespace

int main(int argc, char** argv) {
  bool realtime = false;
  const char* csv_path = nullptr;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--realtime") == 0) {
      realtime = true;
    } else if (std::strcmp(argv[i], "--csv") == 0 && i + 1 < argc) {
      csv_path = argv[++i];
    } else {
      std::fprintf(stderr, "usage: %s [--realtime] [--csv FILE]\n", argv[0]);
      return 2;
    }
  }

  // ---- Start-up: design (flexarm::core) ------------------------------------------------------
  flexarm::AmmOptions options;  // 2 unit-tip modes, zeta1 = 0.01 stiffness-proportional damping
  options.n_modes = kModes;
  const flexarm::AmmModel model(flexarm::BeamParameters{}, options);  // the paper's arm
  const flexarm::StateSpace& ss = model.state_space();
  const rt::PlantStep<kStates> plant =
      flexarm::make_plant_step<kStates>(ss.A, ss.B.col(0), 1.0 / kRateHz, 1);
  Eigen::Matrix<double, kStates, kStates> Q = Eigen::Matrix<double, kStates, kStates>::Zero();
  Q.topLeftCorner<kStates / 2, kStates / 2>().diagonal().setConstant(kLqrQPositions);
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, kLqrR);
  const Eigen::VectorXd K = flexarm::solve_care(ss.A, ss.B, Q, R).K.row(0).transpose();

  std::printf("flexarm %s embedded controller: %d states, %.0f Hz, %d ticks%s\n",
              FLEXARM_VERSION_STRING, kStates, kRateHz, kTicks,
              realtime ? ", real-time pacing" : "");
  std::printf("     LQR gain K = [%.6g %.6g %.6g %.6g %.6g %.6g]\n", K(0), K(1), K(2), K(3), K(4),
              K(5));

  // ---- The loop (flexarm::runtime) -----------------------------------------------------------
  Dfs dfs;
  Pd pd;
  Lqr lqr{rt::StateFeedback<kStates>(K)};
  const char* names[3] = {"dfs", "pd", "lqr"};
  {
    SimulatedArm arm(plant, initial_state());
    control_loop(dfs, arm, g_logs[0], realtime);
  }
  {
    SimulatedArm arm(plant, initial_state());
    control_loop(pd, arm, g_logs[1], realtime);
  }
  {
    SimulatedArm arm(plant, initial_state());
    control_loop(lqr, arm, g_logs[2], realtime);
  }

  // ---- Report and self-check (design side again) ---------------------------------------------
  const flexarm::Controller references[3] = {
      flexarm::DelayedFeedbackController(kDfsK, kDfsDelay),
      flexarm::PdController(kPdKp, kPdKd),
      flexarm::StateFeedbackController(K),
  };
  int status = 0;
  for (int i = 0; i < 3; ++i) {
    const double d = difference_from_simulate(model, references[i], g_logs[i]);
    report(names[i], g_logs[i], d);
    if (!(d <= 1e-12)) {
      std::fprintf(stderr, "%s: the loop differs from flexarm::simulate by %.3g > 1e-12\n",
                   names[i], d);
      status = 1;
    }
  }
  if (csv_path != nullptr) {
    std::FILE* f = std::fopen(csv_path, "w");
    if (f == nullptr) {
      std::fprintf(stderr, "cannot write %s\n", csv_path);
      return 2;
    }
    std::fprintf(f, "controller,k,t,u,theta,q1,q2,theta_dot,q1_dot,q2_dot\n");
    for (int i = 0; i < 3; ++i) write_csv(f, names[i], g_logs[i]);
    std::fclose(f);
  }
  return status;
}
