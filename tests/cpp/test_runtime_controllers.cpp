// The runtime controllers and delay line (flexarm/runtime/{error,delay_line,pd,
// delayed_feedback,state_feedback}.hpp): hand-computed steps, bad input refused at
// construction with a code and a message, and the design-side classes built on them.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <string>

#include "flexarm/control/controller.hpp"
#include "flexarm/control/delay_line.hpp"
#include "flexarm/core/error.hpp"
#include "flexarm/runtime/delay_line.hpp"
#include "flexarm/runtime/delayed_feedback.hpp"
#include "flexarm/runtime/error.hpp"
#include "flexarm/runtime/pd.hpp"
#include "flexarm/runtime/state_feedback.hpp"

namespace {

namespace rt = flexarm::runtime;

// The tests of what a bad constructor argument does need the exceptions build (the default);
// the handler build is tested by test_runtime_noexceptions.
#define SKIP_WITHOUT_EXCEPTIONS()                \
  if (!rt::exceptions_enabled())                 \
  GTEST_SKIP() << "flexarm::runtime built with " \
                  "FLEXARM_RUNTIME_EXCEPTIONS=OFF"

template <class Line>
void expect_three_sample_delay(Line& line) {
  line.reset(-1.0);
  EXPECT_EQ(line.push(1.0), -1.0);
  EXPECT_EQ(line.push(2.0), -1.0);
  EXPECT_EQ(line.push(3.0), -1.0);
  EXPECT_EQ(line.push(4.0), 1.0);
  EXPECT_EQ(line.push(5.0), 2.0);
  line.reset(7.0);
  EXPECT_EQ(line.push(0.0), 7.0);
  EXPECT_EQ(line.push(0.0), 7.0);
  EXPECT_EQ(line.push(0.0), 7.0);
  EXPECT_EQ(line.push(0.0), 0.0);
}

TEST(RuntimeDelayLine, FixedCapacityReturnsTheSamplePushedDStepsAgo) {
  rt::DelayLine<8> line(3);
  EXPECT_TRUE(line.valid());
  EXPECT_EQ(line.delay(), 3);
  EXPECT_EQ(line.capacity(), 8);
  expect_three_sample_delay(line);
  static_assert(sizeof(rt::DelayLine<8>) >= 8 * sizeof(double), "storage inside the object");
}

TEST(RuntimeDelayLine, DynamicReturnsTheSamplePushedDStepsAgo) {
  rt::DelayLine<rt::Dynamic> line(3);
  EXPECT_EQ(line.capacity(), 3);
  expect_three_sample_delay(line);
}

TEST(RuntimeDelayLine, FullCapacityAndOneSample) {
  rt::DelayLine<4> full(4);
  full.reset(0.0);
  for (int k = 1; k <= 4; ++k) EXPECT_EQ(full.push(k), 0.0);
  for (int k = 5; k <= 12; ++k) EXPECT_EQ(full.push(k), k - 4);
  rt::DelayLine<4> one(1);
  one.reset(9.0);
  EXPECT_EQ(one.push(1.0), 9.0);
  EXPECT_EQ(one.push(2.0), 1.0);
}

TEST(RuntimeDelayLine, CheckNamesTheDelayAndTheCapacity) {
  EXPECT_TRUE(rt::DelayLine<4>::check(4).ok());
  const rt::Status longer = rt::DelayLine<4>::check(5);
  EXPECT_EQ(longer.code, rt::Error::OutOfRange);
  EXPECT_STREQ(longer.message,
               "delay (samples) must be an integer in [1, 4] (the delay line's capacity), got "
               "5; shorten the delay or use a delay line of larger capacity");
  EXPECT_EQ(rt::DelayLine<4>::check(0).code, rt::Error::OutOfRange);
  EXPECT_EQ(rt::DelayLine<rt::Dynamic>::check(-2).code, rt::Error::OutOfRange);
  EXPECT_STREQ(rt::DelayLine<rt::Dynamic>::check(0).message,
               "delay (samples) must be an integer in [1, 1000000] (the limit of a delay line "
               "of dynamic capacity: 8 MB; docs/limits.md), got 0");
  EXPECT_TRUE(rt::DelayLine<rt::Dynamic>::check(100000).ok());
  // limits::kMaxDelayLine, checked before the line is allocated (INT_MAX: 16 GiB)
  EXPECT_TRUE(rt::DelayLine<rt::Dynamic>::check(1000000).ok());
  EXPECT_EQ(rt::DelayLine<rt::Dynamic>::check(1000001).code, rt::Error::OutOfRange);
  EXPECT_EQ(rt::DelayLine<rt::Dynamic>::check(2147483647).code, rt::Error::OutOfRange);
}

TEST(RuntimeDelayLine, BadDelayThrowsInTheExceptionsBuild) {
  SKIP_WITHOUT_EXCEPTIONS();
  EXPECT_THROW(rt::DelayLine<4>(5), flexarm::InvalidArgument);
  EXPECT_THROW(rt::DelayLine<4>(0), flexarm::InvalidArgument);
  EXPECT_THROW(rt::DelayLine<rt::Dynamic>(0), flexarm::InvalidArgument);
}

TEST(RuntimePd, HandComputedStep) {
  const rt::Pd pd(1.2, 0.8);
  EXPECT_TRUE(pd.valid());
  EXPECT_DOUBLE_EQ(pd.step(0.01, -0.5), -(1.2 * 0.01 + 0.8 * -0.5));
  EXPECT_EQ(rt::Pd::check(NAN, 0.8).code, rt::Error::NotFinite);
  EXPECT_STREQ(rt::Pd::check(1.2, INFINITY).message, "pd.kd must be finite, got inf");
}

TEST(RuntimeDelayedFeedback, HandComputedSequence) {
  rt::DelayedFeedback<16> dfs(55.0, 2);
  EXPECT_EQ(dfs.capacity(), 16);
  EXPECT_EQ(dfs.delay_samples(), 2);
  dfs.reset(0.1);  // pre-history theta = 0.1 for t < 0
  EXPECT_DOUBLE_EQ(dfs.step(0.1), 0.0);
  EXPECT_DOUBLE_EQ(dfs.step(0.3), -55.0 * (0.3 - 0.1));
  EXPECT_DOUBLE_EQ(dfs.step(0.2), -55.0 * (0.2 - 0.1));
  EXPECT_DOUBLE_EQ(dfs.step(0.0), -55.0 * (0.0 - 0.3));
}

TEST(RuntimeDelayedFeedback, RefusesBadInputWithACode) {
  EXPECT_EQ((rt::DelayedFeedback<16>::check(0.0, 5).code), rt::Error::OutOfRange);
  EXPECT_EQ((rt::DelayedFeedback<16>::check(NAN, 5).code), rt::Error::NotFinite);
  EXPECT_STREQ((rt::DelayedFeedback<16>::check(0.0, 5).message),
               "dfs.k must be finite and non-zero, got 0");
  EXPECT_EQ((rt::DelayedFeedback<16>::check(55.0, 17).code), rt::Error::OutOfRange);
  EXPECT_EQ((rt::DelayedFeedback<rt::Dynamic>::check(55.0, 0).code), rt::Error::OutOfRange);
  EXPECT_TRUE((rt::DelayedFeedback<16>::check(-55.0, 16).ok()));
}

TEST(RuntimeDelayedFeedback, BadInputThrowsInTheExceptionsBuild) {
  SKIP_WITHOUT_EXCEPTIONS();
  EXPECT_THROW(rt::DelayedFeedback<4>(55.0, 5), flexarm::InvalidArgument);
  EXPECT_THROW(rt::DelayedFeedback<4>(INFINITY, 2), flexarm::InvalidArgument);
  try {
    rt::DelayedFeedback<4> too_long(55.0, 6);
    FAIL() << "no exception";
  } catch (const flexarm::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("capacity"), std::string::npos) << e.what();
  }
}

TEST(RuntimeStateFeedback, HandComputedStep) {
  const std::array<double, 3> k{1.0, -2.0, 0.5};
  const rt::StateFeedback<3> sf(k.data(), 3);
  Eigen::Vector3d x(0.2, 0.1, -1.0);
  const double expected = -(1.0 * 0.2 - 2.0 * 0.1 + 0.5 * -1.0);
  EXPECT_DOUBLE_EQ(sf.step(x), expected);
  EXPECT_DOUBLE_EQ(sf.step(x.data()), expected);
  const rt::StateFeedback<rt::Dynamic> dynamic(Eigen::Vector3d(1.0, -2.0, 0.5));
  EXPECT_EQ(dynamic.size(), 3);
  EXPECT_DOUBLE_EQ(dynamic.step(x), expected);
  EXPECT_DOUBLE_EQ(dynamic.step(Eigen::VectorXd(x)), expected);
}

TEST(RuntimeStateFeedback, RefusesAGainOfTheWrongSizeOrNotFinite) {
  const std::array<double, 3> k{1.0, -2.0, NAN};
  EXPECT_EQ(rt::StateFeedback<6>::check(k.data(), 3).code, rt::Error::SizeMismatch);
  EXPECT_STREQ(rt::StateFeedback<6>::check(k.data(), 3).message,
               "state feedback gain K must have n_states = 6 entries (the controller's size), "
               "got 3");
  EXPECT_EQ(rt::StateFeedback<3>::check(k.data(), 3).code, rt::Error::NotFinite);
  EXPECT_STREQ(rt::StateFeedback<3>::check(k.data(), 3).message,
               "state feedback gain K[2] must be finite, got nan");
  EXPECT_TRUE(rt::StateFeedback<2>::check(k.data(), 2).ok());
  EXPECT_EQ(rt::StateFeedback<3>::check(nullptr, 3).code, rt::Error::NullPointer);
  EXPECT_EQ(rt::StateFeedback<rt::Dynamic>::check(k.data(), 0).code, rt::Error::SizeMismatch);
}

TEST(RuntimeStateFeedback, BadInputThrowsInTheExceptionsBuild) {
  SKIP_WITHOUT_EXCEPTIONS();
  EXPECT_THROW(rt::StateFeedback<6>(Eigen::VectorXd::Ones(5)), flexarm::InvalidArgument);
  EXPECT_THROW(rt::StateFeedback<2>(Eigen::Vector2d(1.0, INFINITY)), flexarm::InvalidArgument);
}

TEST(RuntimeError, NamesAndMode) {
  EXPECT_STREQ(rt::error_name(rt::Error::None), "ok");
  EXPECT_STREQ(rt::error_name(rt::Error::SizeMismatch), "size mismatch");
  EXPECT_STREQ(rt::error_name(static_cast<rt::Error>(99)), "unknown error");
  const rt::Status s = rt::make_status(rt::Error::NotFinite, "%s=%d", "x", 3);
  EXPECT_FALSE(s.ok());
  EXPECT_STREQ(s.message, "x=3");
  const std::string long_text(400, 'a');  // truncated to the fixed buffer, terminated
  const rt::Status t = rt::make_status(rt::Error::NotFinite, "%s", long_text.c_str());
  EXPECT_EQ(std::string(t.message).size(), rt::Status::kMessageSize - 1);
}

// The design-side classes are built on the runtime laws and still throw whatever the
// runtime's mode; their steps are the runtime's.
TEST(DesignControllersOnRuntime, SameStepsAndAlwaysThrow) {
  flexarm::DelayedFeedbackController design(55.0, 5);
  rt::DelayedFeedback<8> runtime(55.0, 5);
  design.reset(0.2);
  runtime.reset(0.2);
  for (int k = 0; k < 40; ++k) {
    const double y = 0.2 * std::cos(0.37 * k) + 1e-3 * k;
    EXPECT_EQ(design.step(y), runtime.step(y)) << "k = " << k;
  }
  EXPECT_THROW(flexarm::DelayedFeedbackController(0.0, 5), flexarm::InvalidArgument);
  EXPECT_THROW(flexarm::DelayedFeedbackController(55.0, 0), flexarm::InvalidArgument);
  EXPECT_THROW(flexarm::PdController(NAN, 0.8), flexarm::InvalidArgument);
  EXPECT_THROW(flexarm::StateFeedbackController{Eigen::VectorXd()}, flexarm::InvalidArgument);
  try {
    flexarm::DelayedFeedbackController bad(0.0, 5);
    FAIL() << "no exception";
  } catch (const flexarm::InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "dfs.k must be finite and non-zero, got 0");
  }
}

}  // namespace
