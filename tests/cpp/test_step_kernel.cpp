// The fast path's step (cpp/src/sim/step_kernel.hpp), portable and AVX2, against its
// arithmetic written out plainly here, bit for bit, and simulate() with and without the
// AVX2 kernel; the fast path against the full path; the memo of the step map.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "flexarm/core/error.hpp"
#include "flexarm/sim/simulate.hpp"
#include "sim/loop_internal.hpp"
#include "sim/step_kernel.hpp"

namespace {

using flexarm::AmmModel;

bool same_bits(const double* a, const double* b, Eigen::Index n) {
  return std::memcmp(a, b, sizeof(double) * static_cast<std::size_t>(n)) == 0;
}

// Entries of both signs, some exact zeros (the sign of a zero sum must come out as the
// written-out arithmetic gives it).
double draw(std::mt19937_64& rng) {
  const auto r = rng();
  if (r % 5 == 0) return (r & 8) ? 0.0 : -0.0;
  return static_cast<double>(static_cast<std::int64_t>(r >> 11) - (std::int64_t{1} << 52)) /
         static_cast<double>(std::int64_t{1} << 52);
}

// Entry i of sum_j M(i, j) v(j) over the columns lo..hi-1 (M column-major with `rows` rows),
// summed pairwise with the first half taking the odd column, as the fast path's arithmetic
// is defined (step_kernel.hpp).
double pairwise(const double* M, int rows, int i, const double* v, int lo, int hi) {
  if (hi - lo == 1) return M[lo * rows + i] * v[lo];
  const int mid = lo + (hi - lo + 1) / 2;
  return pairwise(M, rows, i, v, lo, mid) + pairwise(M, rows, i, v, mid, hi);
}

// A kernel's step from v and its stores, as the vector v+ (N + 2 entries) and the bound
// checks on it.
template <class Kernel, int N>
void expect_kernel_step(const Kernel& kernel, const double* v, double u, const double* expected,
                        const std::string& what) {
  auto state = Kernel::load(v);
  kernel.advance(state, u);
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  double got[N + 2], y[4] = {nan, nan, nan, nan};
  std::fill(got, got + N + 2, nan);
  Kernel::store_state(state, got);
  Kernel::store_carried(state, y);
  // store_state writes the N states only, store_carried outputs 2 and 3 only
  EXPECT_TRUE(std::isnan(got[N]) && std::isnan(got[N + 1])) << what;
  EXPECT_TRUE(std::isnan(y[0]) && std::isnan(y[1])) << what;
  got[N] = y[2];
  got[N + 1] = y[3];
  EXPECT_TRUE(same_bits(got, expected, N + 2)) << what;
  double x_max = 0.0;
  for (int i = 0; i < N; ++i) x_max = std::max(x_max, std::abs(expected[i]));
  for (double bound : {0.5, 1.0, 2.0}) {
    EXPECT_EQ(Kernel::within(state, bound), x_max <= bound) << what;  // the states only
  }
}

template <int N>
void expect_step_is_written_out(std::mt19937_64& rng) {
  constexpr int R = N + 2;
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::Matrix<double, N, N> P;
    Eigen::Matrix<double, N, 1> G;
    Eigen::Matrix<double, 4, N> C;
    double v[R];
    for (int i = 0; i < P.size(); ++i) P.data()[i] = draw(rng);
    for (int i = 0; i < N; ++i) G(i) = draw(rng);
    for (int i = 0; i < C.size(); ++i) C.data()[i] = draw(rng);
    for (double& e : v) e = draw(rng);
    v[N] = v[N + 1] = 1e300;  // carried outputs: never read by the step or the bound
    if (trial < 2) {          // every product a signed zero; with trial 1, -0 everywhere
      std::fill(v, v + N, 0.0);
      if (trial == 1) P = -P.cwiseAbs(), G = -G.cwiseAbs(), C = -C.cwiseAbs();
    }
    const double u = trial == 0 ? -0.0 : trial == 1 ? 0.0 : draw(rng);
    const flexarm::detail::StepMatrices<N> m(P, G, C);
    double expected[R];
    for (int i = 0; i < R; ++i) expected[i] = pairwise(m.M.data(), R, i, v, 0, N) + m.H(i) * u;
    const std::string what = "N = " + std::to_string(N) + ", trial " + std::to_string(trial);
    expect_kernel_step<flexarm::detail::PortableStepKernel<N>, N>(
        flexarm::detail::PortableStepKernel<N>(m), v, u, expected, "portable, " + what);
#if FLEXARM_HAS_AVX2_KERNEL
    if (flexarm::detail::avx2_kernel_available()) {
      expect_kernel_step<flexarm::detail::Avx2StepKernel<N>, N>(
          flexarm::detail::Avx2StepKernel<N>(m), v, u, expected, "AVX2, " + what);
    }
#endif
  }
  double carried_nan[R];  // a NaN among the carried outputs is not a state: within() holds
  std::fill(carried_nan, carried_nan + R, 1.0);
  carried_nan[N] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(flexarm::detail::PortableStepKernel<N>::within(
      flexarm::detail::PortableStepKernel<N>::load(carried_nan), 10.0));
#if FLEXARM_HAS_AVX2_KERNEL
  if (flexarm::detail::avx2_kernel_available()) {
    EXPECT_TRUE(flexarm::detail::Avx2StepKernel<N>::within(
        flexarm::detail::Avx2StepKernel<N>::load(carried_nan), 10.0));
  }
#endif
  double bad[R];
  std::fill(bad, bad + R, 1.0);
  bad[N - 1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(flexarm::detail::PortableStepKernel<N>::within(
      flexarm::detail::PortableStepKernel<N>::load(bad), 10.0));
#if FLEXARM_HAS_AVX2_KERNEL
  if (flexarm::detail::avx2_kernel_available()) {
    EXPECT_FALSE(flexarm::detail::Avx2StepKernel<N>::within(
        flexarm::detail::Avx2StepKernel<N>::load(bad), 10.0));
  }
#endif
}

TEST(StepKernel, IsThePairwiseArithmeticBitForBit) {
  std::mt19937_64 rng(17);
  expect_step_is_written_out<4>(rng);
  expect_step_is_written_out<6>(rng);
  expect_step_is_written_out<8>(rng);
  expect_step_is_written_out<10>(rng);
  expect_step_is_written_out<12>(rng);
  expect_step_is_written_out<14>(rng);
  expect_step_is_written_out<16>(rng);
  expect_step_is_written_out<18>(rng);
  expect_step_is_written_out<20>(rng);
  expect_step_is_written_out<22>(rng);
}

// Every kind of law on the fast path, at 1 to 10 modes.
std::vector<flexarm::Controller> laws(int nx) {
  return {flexarm::OpenLoop{},
          flexarm::PdController(1.2, 0.8),
          flexarm::DelayedFeedbackController(55.0, 5),
          flexarm::DelayedFeedbackController(-20.0, 1),
          flexarm::StateFeedbackController(Eigen::VectorXd::LinSpaced(nx, 0.1, 1.0)),
          flexarm::PdSaturatedController(3.0, 0.5, 0.01),
          flexarm::SumController(
              {flexarm::PdController(1.2, 0.8), flexarm::DelayedFeedbackController(55.0, 5)})};
}

TEST(StepKernel, SimulateGivesTheSameBitsWithAndWithoutIt) {
  if (!flexarm::detail::avx2_kernel_available()) GTEST_SKIP() << "no AVX2 kernel here";
  for (int n_modes = 1; n_modes <= 10; ++n_modes) {
    const AmmModel m(flexarm::BeamParameters{}, flexarm::AmmOptions{n_modes});
    const int nx = m.n_states();
    Eigen::VectorXd x0 = Eigen::VectorXd::Zero(nx);
    x0(1) = 1e-3;
    x0(nx / 2 + 1) = -2e-5;
    const int substeps = n_modes <= 2 ? 1 : 4;
    for (const auto& law : laws(nx)) {
      for (const Eigen::VectorXd& start : {x0, Eigen::VectorXd::Zero(nx).eval()}) {
        const flexarm::SimulationOptions options{1000.0, 0.3, substeps};
        flexarm::detail::allow_avx2_kernel(false);
        const auto eigen = flexarm::simulate(m, law, start, options);
        flexarm::detail::allow_avx2_kernel(true);
        const auto avx2 = flexarm::simulate(m, law, start, options);
        const std::string what =
            std::string(flexarm::controller_name(law)) + ", n_modes = " + std::to_string(n_modes);
        EXPECT_TRUE(same_bits(avx2.states.data(), eigen.states.data(), eigen.states.size()))
            << what;
        EXPECT_TRUE(same_bits(avx2.outputs.data(), eigen.outputs.data(), eigen.outputs.size()))
            << what;
        EXPECT_TRUE(same_bits(avx2.control.data(), eigen.control.data(), eigen.control.size()))
            << what;
      }
    }
  }
}

TEST(StepKernel, DivergenceIsFoundAtTheSameSampleWithAndWithoutIt) {
  if (!flexarm::detail::avx2_kernel_available()) GTEST_SKIP() << "no AVX2 kernel here";
  const AmmModel m(flexarm::BeamParameters{}, flexarm::AmmOptions{2});
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(6);
  x0(2) = 1e-3;
  for (double factor : {0.0, 1e6}) {
    flexarm::SimulationOptions options{1000.0, 5.0, 1};
    options.divergence_factor = factor;
    std::string messages[2];
    for (int on = 0; on < 2; ++on) {
      flexarm::detail::allow_avx2_kernel(on == 1);
      try {
        flexarm::simulate(m, flexarm::PdController(-2.2e4, 0.0), x0, options);
      } catch (const flexarm::NumericalError& e) {
        messages[on] = e.what();
      }
    }
    flexarm::detail::allow_avx2_kernel(true);
    EXPECT_FALSE(messages[0].empty());
    EXPECT_EQ(messages[0], messages[1]);
  }
}

// The same states and controls bit for bit; for state feedback only to rounding where one
// run has it in its fixed-size runtime form (u = -K x unrolled, `fixed_size_law`) and the other
// in its dynamic form: the two sum K x in another order.
void expect_same_run(const flexarm::SimulationResult& a, const flexarm::SimulationResult& b,
                     const flexarm::Controller& law, bool fixed_size_law, const std::string& what) {
  if (fixed_size_law && std::holds_alternative<flexarm::StateFeedbackController>(law)) {
    EXPECT_LT((a.states - b.states).cwiseAbs().maxCoeff(), 1e-12 * a.states.cwiseAbs().maxCoeff())
        << what;
    return;
  }
  EXPECT_TRUE(same_bits(a.states.data(), b.states.data(), a.states.size())) << what;
  EXPECT_TRUE(same_bits(a.control.data(), b.control.data(), a.control.size())) << what;
}

TEST(StepKernel, FastPathIsTheFullPathBitForBit) {
  // Fitting the sensors explicitly sends the same loop down the full path (dynamic sizes,
  // the measurement model, step_any_size): the same step arithmetic, so the same states and
  // controls; the tip outputs the fast path carries in its step agree with the full path's
  // C x to rounding. 12 modes is past the kernels' sizes (run_any_size on both).
  for (int n_modes : {2, 5, 10, 12}) {
    const AmmModel m(flexarm::BeamParameters{}, flexarm::AmmOptions{n_modes});
    const int nx = m.n_states();
    Eigen::VectorXd x0 = Eigen::VectorXd::Zero(nx);
    x0(1) = 1e-3;
    flexarm::Signals full;
    full.sensors = flexarm::runtime::sensor_bit(flexarm::Sensor::HubAngle) |
                   flexarm::runtime::sensor_bit(flexarm::Sensor::HubRate);
    const flexarm::SimulationOptions options{1000.0, 0.5, n_modes <= 2 ? 1 : 8};
    for (const auto& law : laws(nx)) {
      const auto fast = flexarm::simulate(m, law, x0, options);
      const auto slow = flexarm::simulate(m, law, x0, options, full);
      const std::string what =
          std::string(flexarm::controller_name(law)) + ", n_modes = " + std::to_string(n_modes);
      expect_same_run(fast, slow, law, n_modes <= 10, what);
      EXPECT_LT((fast.outputs - slow.outputs).cwiseAbs().maxCoeff(),
                1e-12 * fast.outputs.cwiseAbs().maxCoeff())
          << what;
    }
  }
}

TEST(StepKernel, AReadOutWhoseHubRowsAreNotStatesRunsOffTheKernelWithItsBits) {
  // The hub-angle output read in degrees: not a state, so no kernel; run_any_size steps the
  // same arithmetic, so the states are the kernel's, and the outputs are C x.
  const AmmModel m(flexarm::BeamParameters{}, flexarm::AmmOptions{2});
  const flexarm::Plant amm{flexarm::make_plant(m)};
  flexarm::LinearPlant degrees = flexarm::make_plant(m);
  degrees.read_out.outputs.row(0) *= 180.0 / 3.14159265358979323846;
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(6);
  x0(1) = 1e-3;
  const flexarm::SimulationOptions options{1000.0, 0.5, 1};
  for (const auto& law : laws(6)) {
    const auto kernel = flexarm::simulate(amm, law, x0, options);
    const auto off = flexarm::simulate(flexarm::Plant{degrees}, law, x0, options);
    const std::string what = flexarm::controller_name(law);
    expect_same_run(off, kernel, law, true, what);
    const Eigen::MatrixXd y = off.states * degrees.read_out.outputs.transpose();
    EXPECT_LT((off.outputs - y).cwiseAbs().maxCoeff(), 1e-15 * y.cwiseAbs().maxCoeff()) << what;
  }
}

TEST(StepKernel, TheStepMapMemoDoesNotChangeAResult) {
  // A run after runs of other plants and rates gives the bits of the same run on a fresh
  // thread (whose memo is empty); a plant RK4 cannot step is refused after a stable one.
  const AmmModel a(flexarm::BeamParameters{}, flexarm::AmmOptions{2});
  flexarm::BeamParameters stiffer;
  stiffer.youngs_modulus *= 1.5;
  const AmmModel b(stiffer, flexarm::AmmOptions{2});
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(6);
  x0(1) = 1e-3;
  const flexarm::DelayedFeedbackController dfs(55.0, 5);
  const flexarm::SimulationOptions options{1000.0, 0.5, 1};
  flexarm::SimulationResult fresh;
  std::thread([&] { fresh = flexarm::simulate(a, dfs, x0, options); }).join();
  flexarm::simulate(b, dfs, x0, options);
  flexarm::simulate(a, dfs, x0, {2000.0, 0.5, 1});
  flexarm::simulate(a, dfs, x0, {1000.0, 0.5, 2});
  const auto again = flexarm::simulate(a, dfs, x0, options);
  EXPECT_TRUE(same_bits(again.states.data(), fresh.states.data(), fresh.states.size()));
  const auto b_again = flexarm::simulate(b, dfs, x0, options);
  EXPECT_FALSE(same_bits(b_again.states.data(), fresh.states.data(), fresh.states.size()));
  const AmmModel ten(flexarm::BeamParameters{}, flexarm::AmmOptions{10});
  Eigen::VectorXd x10 = Eigen::VectorXd::Zero(ten.n_states());
  flexarm::simulate(ten, dfs, x10, {1000.0, 0.1, 2});  // stable with 2 substeps
  EXPECT_THROW(flexarm::simulate(ten, dfs, x10, {1000.0, 0.1, 1}), flexarm::InvalidArgument);
}

}  // namespace
