// The runtime Kalman filter's step (runtime/kalman.hpp): step(y) + advance(u) of a 6-state,
// 2-output filter on the paper's arm sampled at 1 kHz, fixed size and Dynamic, and the whole
// LQG law around it (runtime/lqg.hpp: sensors, filter, gain), beside a baseline written with
// Dynamic Eigen temporaries (what a direct implementation allocates per step). Median and 99th
// percentile per step over timed batches; run by bench/bench_lqr.py and `make bench`. The
// issue's aim: under 50 ns per filter step for 6 states.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "flexarm/control/riccati.hpp"
#include "flexarm/model/amm_model.hpp"
#include "flexarm/runtime/kalman.hpp"
#include "flexarm/runtime/lqg.hpp"
#include "flexarm/sim/step_map.hpp"

namespace {

namespace rt = flexarm::runtime;
using clock_type = std::chrono::steady_clock;

struct Stats {
  double median, p99;
};

template <class Body>
Stats time_per_step(Body&& body, int batch, int samples) {
  std::vector<double> ns(static_cast<std::size_t>(samples));
  int i = 0;
  for (auto& sample : ns) {
    const auto t0 = clock_type::now();
    for (int k = 0; k < batch; ++k) body(i++);
    const auto t1 = clock_type::now();
    sample = std::chrono::duration<double, std::nano>(t1 - t0).count() / batch;
  }
  std::sort(ns.begin(), ns.end());
  return {ns[ns.size() / 2],
          ns[static_cast<std::size_t>(0.99 * static_cast<double>(ns.size() - 1))]};
}

volatile double g_sink = 0.0;

}  // namespace

int main(int argc, char** argv) {
  int samples = 2000, batch = 1000;
  for (int a = 1; a + 1 < argc; a += 2) {
    if (std::strcmp(argv[a], "--samples") == 0) samples = std::atoi(argv[a + 1]);
    if (std::strcmp(argv[a], "--batch") == 0) batch = std::atoi(argv[a + 1]);
  }
  const flexarm::AmmModel model(flexarm::BeamParameters{}, flexarm::AmmOptions{});
  const auto& ss = model.state_space();
  const Eigen::VectorXd b = ss.B.col(0);
  const auto map = flexarm::rk4_step_map(ss.A, b, 1e-3, 1);
  const Eigen::MatrixXd A = map.P;
  const Eigen::MatrixXd B = map.G;
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(2, 6);
  C(0, 0) = 1.0;
  C(1, 1) = 1.0;
  const auto dual =
      flexarm::solve_dare(A.transpose(), C.transpose(), 1e-6 * Eigen::MatrixXd::Identity(6, 6),
                          1e-6 * Eigen::MatrixXd::Identity(2, 2));
  const Eigen::MatrixXd L = dual.K.transpose();

  rt::KalmanFilter<6, 2> fixed(A, B, C, L, rt::KalmanForm::Predictor);
  rt::KalmanFilter<rt::Dynamic, rt::Dynamic, rt::Dynamic> dynamic(A, B, C, L,
                                                                  rt::KalmanForm::Predictor);
  Eigen::VectorXd x_base = Eigen::VectorXd::Zero(6);
  auto y_of = [](int i) { return Eigen::Vector2d(1e-3 * (i % 17), -1e-3 * (i % 5)); };

  const Stats s_fixed = time_per_step(
      [&](int i) {
        g_sink = fixed.step(y_of(i))(0);
        fixed.advance(0.1);
      },
      batch, samples);
  const Stats s_dynamic = time_per_step(
      [&](int i) {
        const Eigen::Vector2d y = y_of(i);
        g_sink = dynamic.step(y)(0);
        dynamic.advance(0.1);
      },
      batch, samples);
  const Stats s_base = time_per_step(
      [&](int i) {
        const Eigen::VectorXd y = y_of(i);
        x_base = A * x_base + B * 0.1 + L * (y - C * x_base);  // temporaries allocate
        g_sink = x_base(0);
      },
      batch, samples);
  // The LQG law on the same filter: hub encoder and root strain, the paper's LQR gain shape.
  const Eigen::VectorXd K = Eigen::VectorXd::LinSpaced(6, 3.0, 0.5);
  const Eigen::VectorXd D = Eigen::VectorXd::Zero(2);
  Eigen::VectorXi sensors(2);
  sensors << static_cast<int>(rt::Sensor::HubAngle), static_cast<int>(rt::Sensor::RootStrain);
  const auto current = rt::KalmanForm::Current;
  rt::Lqg<6, 2> lqg_fixed(A, B, C, L, current, K, D, sensors, 0, 3);
  rt::Lqg<rt::Dynamic, rt::Dynamic> lqg_dynamic(A, B, C, L, current, K, D, sensors, 0, 3);
  auto measure = [](int i) {
    rt::Measurement m;
    m.y[static_cast<int>(rt::Sensor::HubAngle)] = 1e-3 * (i % 17);
    m.y[static_cast<int>(rt::Sensor::RootStrain)] = -1e-3 * (i % 5);
    return m;
  };
  const Stats s_lqg_fixed = time_per_step(
      [&](int i) { g_sink = lqg_fixed.step(measure(i), rt::Reference{}); }, batch, samples);
  const Stats s_lqg_dynamic = time_per_step(
      [&](int i) { g_sink = lqg_dynamic.step(measure(i), rt::Reference{}); }, batch, samples);

  std::printf(
      "bench_kalman: steady-state Kalman filter, 6 states, 2 outputs, step(y) + "
      "advance(u), ns per step (median, p99; batches of %d, %d samples)\n",
      batch, samples);
  std::printf("  %-44s %8.1f %8.1f\n", "baseline: Dynamic Eigen expression", s_base.median,
              s_base.p99);
  std::printf("  %-44s %8.1f %8.1f  %6.2fx\n", "runtime::KalmanFilter<Dynamic>", s_dynamic.median,
              s_dynamic.p99, s_base.median / s_dynamic.median);
  std::printf("  %-44s %8.1f %8.1f  %6.2fx\n", "runtime::KalmanFilter<6, 2>", s_fixed.median,
              s_fixed.p99, s_base.median / s_fixed.median);
  std::printf("  %-44s %8.1f %8.1f  %6.2fx\n", "runtime::Lqg<Dynamic> (filter + gain)",
              s_lqg_dynamic.median, s_lqg_dynamic.p99, s_base.median / s_lqg_dynamic.median);
  std::printf("  %-44s %8.1f %8.1f  %6.2fx\n", "runtime::Lqg<6, 2> (filter + gain)",
              s_lqg_fixed.median, s_lqg_fixed.p99, s_base.median / s_lqg_fixed.median);
  std::printf("  aim (< 50 ns for 6 states, fixed size): %s\n",
              s_fixed.median < 50.0 ? "met" : "NOT met");
  return 0;
}
