// The runtime Kalman filter (runtime/kalman.hpp): both forms against the filter equations
// written out here, the C interface against the template, bad input, and no allocation in
// step() and advance() (operator new counted, and Eigen's EIGEN_RUNTIME_NO_MALLOC check).

#include <atomic>
#include <cstdlib>
#include <new>

namespace {
std::atomic<bool> g_armed{false};
std::atomic<long> g_allocations{0};
}  // namespace

inline void count_eigen_allocation() { g_allocations.fetch_add(1); }
#define EIGEN_RUNTIME_NO_MALLOC
#define eigen_assert(x)                 \
  do {                                  \
    if (!(x)) count_eigen_allocation(); \
  } while (false)

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>
#include <random>

#include "flexarm/control/riccati.hpp"
#include "flexarm/flexarm_c.h"
#include "flexarm/runtime/kalman.hpp"
#include "paper_scenario.hpp"
#include "portable_random.hpp"

// The replacements pair malloc with free, which GCC's -Wmismatched-new-delete cannot see
// through at the inlined call sites.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void* operator new(std::size_t size) {
  if (g_armed.load()) g_allocations.fetch_add(1);
  void* p = std::malloc(size == 0 ? 1 : size);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace {

namespace rt = flexarm::runtime;
using Eigen::MatrixXd;
using Eigen::VectorXd;

template <class Body>
long allocations_in(Body&& body) {
  g_allocations = 0;
  Eigen::internal::set_is_malloc_allowed(false);
  g_armed = true;
  body();
  g_armed = false;
  Eigen::internal::set_is_malloc_allowed(true);
  return g_allocations.load();
}

// The paper's arm sampled at 1 kHz (the RK4 step map), hub encoder and root-strain-like second
// output, and its steady-state predictor gain L and current gain M from the dual DARE.
struct Design {
  MatrixXd A, B, C, L, M;
};

Design paper_design() {
  const flexarm::AmmModel model = flexarm::test::paper_model();
  const auto& ss = model.state_space();
  Design d;
  const int n = static_cast<int>(ss.A.rows());
  // exp(A T) to rounding by a 12-term Taylor series of A T / 16, squared 4 times.
  const MatrixXd AT = ss.A * (1e-3 / 16.0);
  MatrixXd term = MatrixXd::Identity(n, n), phi = MatrixXd::Identity(n, n);
  for (int k = 1; k <= 12; ++k) {
    term = term * AT / k;
    phi += term;
  }
  for (int k = 0; k < 4; ++k) phi = phi * phi;
  d.A = phi;
  d.B = 1e-3 * ss.B;  // a first-order input map is enough for a filter test
  d.C = MatrixXd::Zero(2, n);
  d.C(0, 0) = 1.0;
  d.C(1, 1) = 1.0;
  const MatrixXd Qn = 1e-6 * MatrixXd::Identity(n, n);
  MatrixXd Rn(2, 2);
  Rn << 1e-6, 0, 0, 4e-6;
  const auto dual = flexarm::solve_dare(d.A.transpose(), d.C.transpose(), Qn, Rn);
  const MatrixXd& P = dual.X;
  d.L = dual.K.transpose();
  d.M = P * d.C.transpose() * (d.C * P * d.C.transpose() + Rn).inverse();
  return d;
}

TEST(KalmanFilter, BothFormsFollowTheFilterEquations) {
  const Design d = paper_design();
  std::mt19937 gen(3);
  const flexarm::test::PortableNormal noise;
  for (rt::KalmanForm form : {rt::KalmanForm::Predictor, rt::KalmanForm::Current}) {
    const bool current = form == rt::KalmanForm::Current;
    rt::KalmanFilter<6, 2> fixed(d.A, d.B, d.C, current ? d.M : d.L, form);
    rt::KalmanFilter<rt::Dynamic, rt::Dynamic, rt::Dynamic> dynamic(d.A, d.B, d.C,
                                                                    current ? d.M : d.L, form);
    ASSERT_TRUE(fixed.valid());
    VectorXd x = VectorXd::Zero(6), reference = VectorXd::Zero(6);
    x(2) = 0.01;
    for (int k = 0; k < 300; ++k) {
      const VectorXd y = d.C * x + 1e-3 * VectorXd::NullaryExpr(2, [&] { return noise(gen); });
      const double u = 0.1 * std::sin(0.01 * k);
      // The filter equations, written out.
      VectorXd used = reference;
      if (current) {
        used = reference + d.M * (y - d.C * reference);
        reference = d.A * used + d.B * u;
      } else {
        reference = d.A * reference + d.B * u + d.L * (y - d.C * reference);
      }
      const VectorXd got = fixed.step(y);
      EXPECT_LT((got - used).norm(), 1e-13 * (1.0 + used.norm())) << k;
      EXPECT_LT((dynamic.step(y) - used).norm(), 1e-13 * (1.0 + used.norm())) << k;
      fixed.advance(u);
      dynamic.advance(u);
      EXPECT_LT((fixed.estimate() - reference).norm(), 1e-13 * (1.0 + reference.norm()));
      x = d.A * x + d.B * u;
    }
  }
  // Without noise the error obeys e+ = (A - L C) e, stable: it decays from its initial value.
  rt::KalmanFilter<6, 2> filter(d.A, d.B, d.C, d.L, rt::KalmanForm::Predictor);
  VectorXd x = VectorXd::Zero(6);
  x(2) = 0.01;
  const double initial = x.norm();
  for (int k = 0; k < 3000; ++k) {
    filter.step(d.C * x);
    filter.advance(0.0);
    x = d.A * x;
  }
  EXPECT_LT((filter.estimate() - x).norm(), 0.1 * initial);
}

TEST(KalmanFilter, CInterfaceRunsTheSameFilter) {
  const Design d = paper_design();
  rt::KalmanFilter<6, 2> reference(d.A, d.B, d.C, d.M, rt::KalmanForm::Current);
  flexarm_kalman* c = nullptr;
  ASSERT_EQ(flexarm_kalman_create(d.A.data(), d.B.data(), d.C.data(), d.M.data(), 6, 2, 1, 1, &c),
            FLEXARM_OK);
  VectorXd x0 = VectorXd::Zero(6);
  x0(0) = 0.2;
  flexarm_kalman_reset(c, x0.data());
  reference.reset(x0);
  double x_hat[6];
  for (int k = 0; k < 50; ++k) {
    const double y[2] = {std::cos(0.1 * k), 0.01 * k};
    const double u = 0.05 * k;
    flexarm_kalman_step(c, y, x_hat);
    const VectorXd expected = reference.step(Eigen::Map<const Eigen::Vector2d>(y));
    EXPECT_EQ((Eigen::Map<const VectorXd>(x_hat, 6) - expected).cwiseAbs().maxCoeff(), 0.0);
    flexarm_kalman_advance(c, &u);
    reference.advance(u);
  }
  flexarm_kalman_destroy(c);
  // Bad input: a status and a message, no handle.
  flexarm_kalman* bad = nullptr;
  EXPECT_EQ(flexarm_kalman_create(d.A.data(), d.B.data(), d.C.data(), nullptr, 6, 2, 1, 0, &bad),
            FLEXARM_ERROR_NULL_POINTER);
  EXPECT_EQ(flexarm_kalman_create(d.A.data(), d.B.data(), d.C.data(), d.L.data(), 0, 2, 1, 0, &bad),
            FLEXARM_ERROR_SIZE_MISMATCH);
  EXPECT_EQ(flexarm_kalman_create(d.A.data(), d.B.data(), d.C.data(), d.L.data(), 6, 2, 1, 7, &bad),
            FLEXARM_ERROR_OUT_OF_RANGE);
  EXPECT_EQ(bad, nullptr);
}

TEST(KalmanFilter, CheckNamesTheProblem) {
  const Design d = paper_design();
  using Filter = rt::KalmanFilter<6, 2>;
  EXPECT_TRUE(Filter::check(d.A, d.B, d.C, d.L, rt::KalmanForm::Predictor).ok());
  EXPECT_EQ(Filter::check(d.A, d.B, d.C, d.L.leftCols(1), rt::KalmanForm::Predictor).code,
            rt::Error::SizeMismatch);
  using Five = rt::KalmanFilter<5, 2>;
  EXPECT_EQ(Five::check(d.A, d.B, d.C, d.L, rt::KalmanForm::Predictor).code,
            rt::Error::SizeMismatch);
  MatrixXd nan = d.A;
  nan(1, 1) = NAN;
  EXPECT_EQ(Filter::check(nan, d.B, d.C, d.L, rt::KalmanForm::Predictor).code,
            rt::Error::NotFinite);
  EXPECT_THROW(Filter(d.A, d.B, d.C, d.L.leftCols(1), rt::KalmanForm::Predictor),
               flexarm::InvalidArgument);
}

TEST(KalmanFilter, StepAndAdvanceAllocateNothing) {
  const Design d = paper_design();
  rt::KalmanFilter<6, 2> fixed(d.A, d.B, d.C, d.L, rt::KalmanForm::Predictor);
  rt::KalmanFilter<rt::Dynamic, rt::Dynamic, rt::Dynamic> dynamic(d.A, d.B, d.C, d.M,
                                                                  rt::KalmanForm::Current);
  flexarm_kalman* c = nullptr;
  ASSERT_EQ(flexarm_kalman_create(d.A.data(), d.B.data(), d.C.data(), d.L.data(), 6, 2, 1, 0, &c),
            FLEXARM_OK);
  Eigen::Vector2d y(0.1, 0.0);
  double x_hat[6];
  double sum = 0.0;
  const long count = allocations_in([&] {
    for (int k = 0; k < 1000; ++k) {
      y(1) = 1e-3 * k;
      sum += fixed.step(y)(0) + dynamic.step(y.data())(0);
      fixed.advance(0.5);
      dynamic.advance(0.5);
      flexarm_kalman_step(c, y.data(), x_hat);
      const double u = 0.5;
      flexarm_kalman_advance(c, &u);
      sum += x_hat[0];
    }
  });
  flexarm_kalman_destroy(c);
  EXPECT_EQ(count, 0);
  EXPECT_TRUE(std::isfinite(sum));
  // The witness fires on a deliberate allocation.
  EXPECT_GT(allocations_in([] {
              int* volatile p = new int(3);
              delete p;
            }),
            0);
  EXPECT_GT(allocations_in([] {
              const VectorXd v = VectorXd::Ones(8);
              (void)v;
            }),
            0);
}

}  // namespace
