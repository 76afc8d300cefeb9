// Proof that the loop allocates nothing: every controller step, the plant steps (runtime and
// design side) and the C interface's steps run with a counting allocator armed, and a million
// closed-loop steps are timed one by one (printed, not asserted: no timed assertions in tests).
//
// Three independent witnesses, each shown to fire on a deliberate allocation:
//  1. the global operator new / new[] (all forms) replaced by counting ones;
//  2. on glibc, malloc / calloc / realloc replaced by counting forwarders to __libc_*, which
//     sees every heap allocation, including Eigen's (Eigen allocates with std::malloc);
//  3. EIGEN_RUNTIME_NO_MALLOC with malloc disallowed, and eigen_assert made to count here even
//     in Release builds (for the Eigen code instantiated in this file).

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace {
std::atomic<bool> g_armed{false};
std::atomic<long> g_new_calls{0}, g_malloc_calls{0}, g_eigen_failures{0};
}  // namespace

// Witness 3: Eigen's malloc check goes through eigen_assert, which NDEBUG would remove.
inline void count_eigen_failure() { g_eigen_failures.fetch_add(1, std::memory_order_relaxed); }
#define EIGEN_RUNTIME_NO_MALLOC
#define eigen_assert(x)              \
  do {                               \
    if (!(x)) count_eigen_failure(); \
  } while (false)

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

#include "flexarm/control/controller.hpp"
#include "flexarm/flexarm_c.h"
#include "flexarm/model/nonlinear_model.hpp"
#include "flexarm/runtime/delayed_feedback.hpp"
#include "flexarm/runtime/input_shaper.hpp"
#include "flexarm/runtime/pd.hpp"
#include "flexarm/runtime/plant_step.hpp"
#include "flexarm/runtime/reference_profile.hpp"
#include "flexarm/runtime/state_feedback.hpp"
#include "flexarm/shaping/input_shaper.hpp"
#include "flexarm/sim/rk4.hpp"
#include "flexarm/sim/step_map.hpp"
#include "paper_scenario.hpp"

// ---- Witness 1: counting operator new --------------------------------------------------------
namespace {
void* counted_new(std::size_t size) {
  if (g_armed.load(std::memory_order_relaxed)) g_new_calls.fetch_add(1);
  void* p = std::malloc(size == 0 ? 1 : size);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* counted_new(std::size_t size, std::align_val_t align) {
  if (g_armed.load(std::memory_order_relaxed)) g_new_calls.fetch_add(1);
  const auto a = static_cast<std::size_t>(align);
  void* p = std::aligned_alloc(a, (std::max<std::size_t>(size, 1) + a - 1) / a * a);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
}  // namespace

void* operator new(std::size_t size) { return counted_new(size); }
void* operator new[](std::size_t size) { return counted_new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return counted_new(size);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept {
  return operator new(size, tag);
}
void* operator new(std::size_t size, std::align_val_t align) { return counted_new(size, align); }
void* operator new[](std::size_t size, std::align_val_t align) { return counted_new(size, align); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

// ---- Witness 2: counting malloc (glibc lets a program replace malloc, calloc, realloc, free) --
#if defined(__GLIBC__)
#define FLEXARM_COUNTS_MALLOC 1
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t size) {
  if (g_armed.load(std::memory_order_relaxed)) g_malloc_calls.fetch_add(1);
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) {
  if (g_armed.load(std::memory_order_relaxed)) g_malloc_calls.fetch_add(1);
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t size) {
  if (g_armed.load(std::memory_order_relaxed)) g_malloc_calls.fetch_add(1);
  return __libc_realloc(p, size);
}
void free(void* p) { __libc_free(p); }
}
#else
#define FLEXARM_COUNTS_MALLOC 0
#endif

namespace {

namespace rt = flexarm::runtime;

struct Counts {
  long new_calls, malloc_calls, eigen_failures;
  long total() const { return new_calls + malloc_calls + eigen_failures; }
};

// Runs body() with the allocators armed and Eigen's malloc disallowed; returns what fired.
template <class Body>
Counts count_allocations(Body&& body) {
  g_new_calls = 0;
  g_malloc_calls = 0;
  g_eigen_failures = 0;
  Eigen::internal::set_is_malloc_allowed(false);
  g_armed = true;
  body();
  g_armed = false;
  Eigen::internal::set_is_malloc_allowed(true);
  return {g_new_calls.load(), g_malloc_calls.load(), g_eigen_failures.load()};
}

// Keeps the optimiser from dropping a result.
volatile double g_sink = 0.0;
// The pointers escape through it: a compiler may remove a new/delete or malloc/free pair
// whose pointer does not escape (clang does, at -O1).
void* volatile g_escape = nullptr;

TEST(RuntimeAllocation, TheWitnessesFireOnADeliberateAllocation) {
  const Counts by_new = count_allocations([] {
    int* p = new int(3);
    g_escape = p;
    g_sink = *p;
    delete p;
  });
  EXPECT_GE(by_new.new_calls, 1);
  const Counts by_vector = count_allocations([] {
    std::vector<double> v(3, 1.0);
    g_sink = v[1];
  });
  EXPECT_GE(by_vector.new_calls, 1);
  const Counts by_eigen = count_allocations([] {
    Eigen::VectorXd v = Eigen::VectorXd::Ones(6);
    g_sink = v(2);
  });
  EXPECT_GE(by_eigen.eigen_failures, 1);
  if (FLEXARM_COUNTS_MALLOC) {
    EXPECT_GE(by_eigen.malloc_calls, 1);
  }
  const Counts by_malloc = count_allocations([] {
    void* p = std::malloc(16);
    g_escape = p;
    g_sink = p != nullptr ? 1.0 : 0.0;
    std::free(p);
  });
  if (FLEXARM_COUNTS_MALLOC) {
    EXPECT_GE(by_malloc.malloc_calls, 1);
  }
  std::printf("malloc witness: %s\n", FLEXARM_COUNTS_MALLOC ? "on (glibc)" : "off");
}

TEST(RuntimeAllocation, EveryStepAllocatesNothing) {
  using namespace flexarm::test;
  const flexarm::AmmModel model = paper_model();
  const flexarm::StateSpace& ss = model.state_space();
  const Eigen::VectorXd K = paper_lqr_gain(model);
  const Eigen::VectorXd b = ss.B.col(0);

  // Construction may allocate (the Dynamic forms); only the loop is counted.
  rt::Pd pd(kPdKp, kPdKd);
  rt::DelayedFeedback<16> dfs(kDfsK, kDfsDelaySamples);
  rt::DelayedFeedback<rt::Dynamic> dfs_dynamic(kDfsK, kDfsDelaySamples);
  rt::StateFeedback<6> lqr(K);
  rt::StateFeedback<rt::Dynamic> lqr_dynamic(K);
  auto plant = flexarm::make_plant_step<6>(ss.A, b, 1e-3);
  auto plant_dynamic = flexarm::make_plant_step<rt::Dynamic>(ss.A, b, 1e-3);
  flexarm::PdController pd_design(kPdKp, kPdKd);
  flexarm::DelayedFeedbackController dfs_design(kDfsK, kDfsDelaySamples);
  flexarm::StateFeedbackController lqr_design(K);
  flexarm::Rk4Stepper rk4(ss.A, b);
  flexarm_pd* c_pd = nullptr;
  flexarm_dfs* c_dfs = nullptr;
  flexarm_state_feedback* c_lqr = nullptr;
  flexarm_plant* c_plant = nullptr;
  ASSERT_EQ(flexarm_pd_create(kPdKp, kPdKd, &c_pd), FLEXARM_OK);
  ASSERT_EQ(flexarm_dfs_create(kDfsK, kDfsDelaySamples, &c_dfs), FLEXARM_OK);
  ASSERT_EQ(flexarm_state_feedback_create(K.data(), 6, &c_lqr), FLEXARM_OK);
  ASSERT_EQ(flexarm_plant_create_rk4(ss.A.data(), b.data(), 6, 1e-3, 1, &c_plant), FLEXARM_OK);

  Eigen::Matrix<double, 6, 1> x = paper_x0();
  Eigen::VectorXd xd = paper_x0(), xr = paper_x0();
  Eigen::Matrix<double, 6, 1> xc = paper_x0();
  const int v = model.hub_velocity_index();
  const Counts counts = count_allocations([&] {
    dfs.reset(x(0));
    dfs_dynamic.reset(x(0));
    dfs_design.reset(x(0));
    flexarm_dfs_reset(c_dfs, x(0));
    pd.reset();
    lqr.reset();
    double sum = 0.0;
    for (int k = 0; k < 2000; ++k) {
      sum += pd.step(x(0), x(v)) + dfs_dynamic.step(x(0)) + lqr_dynamic.step(xd);
      sum += pd_design.step(x(0), x(v)) + dfs_design.step(x(0)) + lqr_design.step(xd);
      sum += flexarm_pd_step(c_pd, x(0), x(v)) + flexarm_dfs_step(c_dfs, x(0)) +
             flexarm_state_feedback_step(c_lqr, xc.data());
      const double u = dfs.step(x(0)) + 0.1 * lqr.step(x);
      plant.step(x, u);
      plant.step(x.data(), 0.0);
      plant_dynamic.step(xd, u);
      rk4.step(xr, u, 1e-3);
      flexarm_plant_step(c_plant, xc.data(), u);
    }
    g_sink = sum;
  });
  EXPECT_EQ(counts.new_calls, 0);
  EXPECT_EQ(counts.malloc_calls, 0);
  EXPECT_EQ(counts.eigen_failures, 0);
  EXPECT_TRUE(x.allFinite() && xd.allFinite() && xr.allFinite() && xc.allFinite());
  flexarm_pd_destroy(c_pd);
  flexarm_dfs_destroy(c_dfs);
  flexarm_state_feedback_destroy(c_lqr);
  flexarm_plant_destroy(c_plant);
}

// A million closed-loop steps (plant + DFS + LQR at 1 kHz, 1000 s of arm time) with each step
// timed: no allocation, the state stays finite, and the distribution of step times is printed.
// A disturbance torque keeps the state away from subnormal numbers, which are slow on most
// FPUs (docs/embedded.md, Sec. 6).
TEST(RuntimeAllocation, AMillionStepsWithoutAllocation) {
  using namespace flexarm::test;
  const flexarm::AmmModel model = paper_model();
  const flexarm::StateSpace& ss = model.state_space();
  auto plant = flexarm::make_plant_step<6>(ss.A, ss.B.col(0), 1e-3);
  rt::DelayedFeedback<16> dfs(kDfsK, kDfsDelaySamples);
  rt::StateFeedback<6> lqr(paper_lqr_gain(model));
  constexpr int kSteps = 1000000;
  constexpr double kTwoPi = 6.283185307179586;
  std::vector<std::int32_t> ns(kSteps);  // allocated before the counted run
  Eigen::Matrix<double, 6, 1> x = paper_x0();
  double max_abs = 0.0;

  const Counts counts = count_allocations([&] {
    using clock = std::chrono::steady_clock;
    dfs.reset(x(0));
    for (int k = 0; k < kSteps; ++k) {
      const auto t0 = clock::now();
      const double u = dfs.step(x(0)) + lqr.step(x);
      const double disturbance = 1e-3 * std::sin(kTwoPi * 5.0 * 1e-3 * (k % 1000));
      plant.step(x, u + disturbance);
      const auto t1 = clock::now();
      ns[static_cast<std::size_t>(k)] = static_cast<std::int32_t>(
          std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count());
      max_abs = std::max(max_abs, std::abs(x(0)));
    }
  });
  EXPECT_EQ(counts.total(), 0);
  EXPECT_TRUE(x.allFinite());
  EXPECT_GT(max_abs, 1e-8);  // the disturbance kept the loop busy
  EXPECT_LT(max_abs, 1.0);

  std::sort(ns.begin(), ns.end());
  auto at = [&](double q) { return ns[static_cast<std::size_t>(q * (kSteps - 1))]; };
  std::printf(
      "1e6 closed-loop steps (PlantStep<6> + DFS + LQR), ns per step incl. ~2 clock "
      "reads: min %d, median %d, p99 %d, p99.99 %d, max %d\n",
      ns.front(), at(0.5), at(0.99), at(0.9999), ns.back());
  RecordProperty("median_ns", at(0.5));
  RecordProperty("p99_ns", at(0.99));
  RecordProperty("max_ns", ns.back());
}

}  // namespace

// The nonlinear model's right-hand side (docs/theory.md, Eq. (6.8)) and its prescribed-hub form
// run on fixed-size kernels: every size 1..10 modes, with gravity, allocates nothing.
TEST(RuntimeAllocation, NonlinearRightHandSideAllocatesNothing) {
  for (int n = 1; n <= flexarm::NonlinearModel::kMaxModes; ++n) {
    flexarm::AmmOptions options;
    options.n_modes = n;
    flexarm::NonlinearOptions nonlinear;
    nonlinear.gravity = 9.81;
    const flexarm::NonlinearModel model(flexarm::BeamParameters{}, options, nonlinear);
    Eigen::VectorXd x = Eigen::VectorXd::Constant(model.n_states(), 1e-3), x_dot(model.n_states());
    Eigen::VectorXd xb = Eigen::VectorXd::Constant(2 * n, 1e-3), xb_dot(2 * n);
    x(model.n_coordinates()) = 5.0;
    const Counts counts = count_allocations([&] {
      bool ok = true;
      for (int k = 0; k < 100; ++k) {
        ok = model.rhs(x, 0.1, x_dot) && ok;
        model.rhs_prescribed_hub(xb, 0.2, 5.0, 1.0, xb_dot);
      }
      g_sink = ok ? x_dot.sum() + xb_dot.sum() : 0.0;
    });
    EXPECT_EQ(counts.total(), 0) << n << " modes";
    EXPECT_TRUE(x_dot.allFinite() && xb_dot.allFinite());
  }
}

// The shaping blocks (runtime/input_shaper.hpp, runtime/reference_profile.hpp, the C shaper).
TEST(RuntimeAllocation, ShapingBlocksAllocateNothing) {
  const flexarm::DigitalShaper d =
      flexarm::digitize(flexarm::design_shaper(flexarm::ShaperKind::Zvdd, 13.3, 0.02), 1e-3);
  rt::InputShaper<256> shaper(d.weights);
  rt::InputShaper<rt::Dynamic> shaper_dynamic(d.weights);
  flexarm_shaper* c_shaper = nullptr;
  ASSERT_EQ(
      flexarm_shaper_create(d.weights.data(), static_cast<size_t>(d.weights.size()), &c_shaper),
      FLEXARM_OK);
  rt::ProfileSpec spec;
  spec.kind = rt::ProfileKind::SCurve;
  spec.angle = 1.0;
  spec.max_rate = 2.0;
  spec.max_acceleration = 10.0;
  spec.max_jerk = 200.0;
  const rt::ReferenceProfile profile(spec);
  const Counts counts = count_allocations([&] {
    shaper.reset(0.0);
    shaper_dynamic.reset(0.0);
    flexarm_shaper_reset(c_shaper, 0.0);
    double sum = 0.0;
    for (int k = 0; k < 2000; ++k) {
      const double r = profile.evaluate(1e-3 * k).angle;
      sum += shaper.step(r) + shaper_dynamic.step(r) + flexarm_shaper_step(c_shaper, r);
    }
    g_sink = sum;
  });
  EXPECT_EQ(counts.total(), 0);
  flexarm_shaper_destroy(c_shaper);
}

// The LQG law (runtime/lqg.hpp), fixed size and Dynamic, in the loop's variant too.
TEST(RuntimeAllocation, LqgStepAllocatesNothing) {
  using namespace flexarm::test;
  const flexarm::AmmModel model = paper_model();
  const auto map =
      flexarm::rk4_step_map(model.state_space().A, model.state_space().B.col(0), 1e-3, 1);
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(2, 6);
  C(0, 0) = 1.0;
  C(1, 2) = 1e-3;
  const Eigen::MatrixXd L = 0.01 * C.transpose();
  const Eigen::VectorXd K = paper_lqr_gain(model), D = Eigen::VectorXd::Zero(2);
  Eigen::VectorXi sensors(2);
  sensors << 0, 3;
  const auto form = rt::KalmanForm::Current;
  rt::Lqg<6, 2> fixed(map.P, map.G, C, L, form, K, D, sensors, 0, 3);
  flexarm::Controller law{flexarm::LqgController(map.P, map.G, C, L, form, K, D, sensors, 0, 3)};
  flexarm::Measurement y;
  const Counts counts = count_allocations([&] {
    fixed.reset(y);
    double sum = 0.0;
    for (int k = 0; k < 2000; ++k) {
      y.y[0] = 1e-3 * (k % 7);
      y.y[3] = -1e-6 * (k % 5);
      sum += fixed.step(y, {});
      sum += std::visit([&](auto& c) { return c.step(y, flexarm::Reference{}); }, law);
    }
    g_sink = sum;
  });
  EXPECT_EQ(counts.total(), 0);
  EXPECT_TRUE(std::isfinite(g_sink));
}
