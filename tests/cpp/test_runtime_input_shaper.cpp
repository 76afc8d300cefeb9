// The runtime input shaper (flexarm/runtime/input_shaper.hpp) against the direct convolution
// y_k = sum_j w_j r_{k-j} computed here, its reset, the C interface, and bad input.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <random>
#include <string>
#include <vector>

#include "flexarm/core/error.hpp"
#include "flexarm/flexarm_c.h"
#include "flexarm/runtime/input_shaper.hpp"
#include "flexarm/shaping/input_shaper.hpp"
#include "portable_random.hpp"

namespace {

namespace rt = flexarm::runtime;

// Direct convolution with the history r_k = r0 for k < 0.
std::vector<double> convolve(const Eigen::VectorXd& w, const std::vector<double>& r, double r0) {
  std::vector<double> y(r.size(), 0.0);
  for (std::size_t k = 0; k < r.size(); ++k) {
    for (Eigen::Index j = 0; j < w.size(); ++j) {
      const long i = static_cast<long>(k) - static_cast<long>(j);
      y[k] += w(j) * (i >= 0 ? r[static_cast<std::size_t>(i)] : r0);
    }
  }
  return y;
}

template <class Shaper>
void expect_convolution(Shaper& shaper, const Eigen::VectorXd& w) {
  std::mt19937 rng(14);
  const flexarm::test::PortableNormal noise;
  std::vector<double> r(600);
  for (double& v : r) v = noise(rng);
  for (const double r0 : {0.0, -0.7}) {
    shaper.reset(r0);
    const std::vector<double> expected = convolve(w, r, r0);
    for (std::size_t k = 0; k < r.size(); ++k) {
      ASSERT_NEAR(shaper.step(r[k]), expected[k], 1e-14) << "sample " << k;
    }
  }
}

TEST(RuntimeInputShaper, EqualsTheDirectConvolution) {
  const flexarm::DigitalShaper d =
      flexarm::digitize(flexarm::design_shaper(flexarm::ShaperKind::Zvd, 13.3, 0.02), 1e-3);
  ASSERT_LE(d.weights.size(), 128);
  rt::InputShaper<128> fixed(d.weights);
  rt::InputShaper<rt::Dynamic> dynamic(d.weights);
  EXPECT_EQ(fixed.length(), d.weights.size());
  EXPECT_EQ(fixed.taps(), (d.weights.array() != 0.0).count());
  EXPECT_LE(fixed.taps(), 6);  // two samples per impulse
  expect_convolution(fixed, d.weights);
  expect_convolution(dynamic, d.weights);
  static_assert(sizeof(rt::InputShaper<128>) >= 128 * 2 * sizeof(double), "storage in the object");
}

TEST(RuntimeInputShaper, AShapedStepReachesTheTargetAfterTheShaperDuration) {
  const Eigen::Vector3d w(0.25, 0.5, 0.25);
  rt::InputShaper<3> shaper(w);
  shaper.reset(0.0);
  EXPECT_DOUBLE_EQ(shaper.step(1.0), 0.25);
  EXPECT_DOUBLE_EQ(shaper.step(1.0), 0.75);
  EXPECT_DOUBLE_EQ(shaper.step(1.0), 1.0);
  EXPECT_DOUBLE_EQ(shaper.step(1.0), 1.0);
  shaper.reset(2.0);  // held at 2 before the first step
  EXPECT_DOUBLE_EQ(shaper.step(2.0), 2.0);
}

TEST(RuntimeInputShaper, RefusesBadInput) {
  if (!rt::exceptions_enabled()) GTEST_SKIP() << "built with FLEXARM_RUNTIME_EXCEPTIONS=OFF";
  const double half[] = {0.5, 0.4};
  const double bad[] = {0.5, std::nan("")};
  const double ok[] = {0.5, 0.5, 0.0, 0.0};
  EXPECT_EQ(rt::InputShaper<4>::check(nullptr, 2).code, rt::Error::NullPointer);
  EXPECT_EQ(rt::InputShaper<4>::check(ok, 0).code, rt::Error::OutOfRange);
  EXPECT_EQ(rt::InputShaper<3>::check(ok, 4).code, rt::Error::OutOfRange);
  EXPECT_EQ(rt::InputShaper<4>::check(bad, 2).code, rt::Error::NotFinite);
  const rt::Status sum = rt::InputShaper<4>::check(half, 2);
  EXPECT_EQ(sum.code, rt::Error::OutOfRange);
  EXPECT_NE(std::string(sum.message).find("sum to 1"), std::string::npos) << sum.message;
  EXPECT_TRUE(rt::InputShaper<4>::check(ok, 4).ok());
  EXPECT_THROW(rt::InputShaper<4>(half, 2), flexarm::InvalidArgument);
  EXPECT_THROW(rt::InputShaper<rt::Dynamic>(bad, 2), flexarm::InvalidArgument);
}

TEST(RuntimeInputShaper, CInterfaceDesignsAndRunsTheShaper) {
  double weights[256];
  size_t n = 0;
  ASSERT_EQ(flexarm_shaper_design("zv", 13.3, 0.02, 0.05, 1e-3, weights, 256, &n), FLEXARM_OK);
  const flexarm::DigitalShaper d =
      flexarm::digitize(flexarm::design_shaper(flexarm::ShaperKind::Zv, 13.3, 0.02), 1e-3);
  ASSERT_EQ(n, static_cast<size_t>(d.weights.size()));
  for (size_t j = 0; j < n; ++j) EXPECT_EQ(weights[j], d.weights(static_cast<Eigen::Index>(j)));
  flexarm_shaper* shaper = nullptr;
  ASSERT_EQ(flexarm_shaper_create(weights, n, &shaper), FLEXARM_OK);
  rt::InputShaper<rt::Dynamic> reference(d.weights);
  flexarm_shaper_reset(shaper, 0.1);
  reference.reset(0.1);
  for (int k = 0; k < 100; ++k) {
    const double r = k < 10 ? 0.1 : 1.0;
    EXPECT_EQ(flexarm_shaper_step(shaper, r), reference.step(r));
  }
  flexarm_shaper_destroy(shaper);

  size_t needed = 0;
  EXPECT_EQ(flexarm_shaper_design("zvd", 13.3, 0.02, 0.05, 1e-3, weights, 4, &needed),
            FLEXARM_ERROR_SIZE_MISMATCH);
  EXPECT_GT(needed, 4u);
  EXPECT_EQ(flexarm_shaper_design("zz", 13.3, 0.02, 0.05, 1e-3, weights, 256, &n),
            FLEXARM_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(flexarm_last_error_message()).find("zvd"), std::string::npos);
  EXPECT_EQ(flexarm_shaper_design("zv", -1.0, 0.02, 0.05, 1e-3, weights, 256, &n),
            FLEXARM_ERROR_INVALID_ARGUMENT);
  // 1e-9 Hz would span 5e11 samples (4 TB of weights): refused before it is allocated
  EXPECT_EQ(flexarm_shaper_design("zv", 1e-9, 0.02, 0.05, 1e-3, weights, 256, &n),
            FLEXARM_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(flexarm_last_error_message()).find("the limit is 1000000 samples"),
            std::string::npos);
  const double half[] = {0.5, 0.4};
  flexarm_shaper* none = nullptr;
  EXPECT_EQ(flexarm_shaper_create(half, 2, &none), FLEXARM_ERROR_OUT_OF_RANGE);
  EXPECT_EQ(none, nullptr);
  EXPECT_EQ(flexarm_shaper_create(nullptr, 2, &none), FLEXARM_ERROR_NULL_POINTER);
  EXPECT_EQ(flexarm_shaper_step(nullptr, 1.0), 0.0);
  flexarm_shaper_destroy(nullptr);
}

}  // namespace
