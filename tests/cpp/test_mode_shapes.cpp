#include "flexarm/model/mode_shapes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "flexarm/core/error.hpp"
#include "gauss_legendre.hpp"

namespace {

using flexarm::ClampedFreeModes;
using flexarm::ModeNormalization;

TEST(ClampedFreeEigenvalue, MatchesTabulatedRoots) {
  // Blevins, Formulas for Natural Frequency and Mode Shape, Table 8-1 (clamped-free).
  const std::vector<double> tabulated = {1.87510407, 4.69409113, 7.85475744, 10.99554073,
                                         14.13716839};
  for (std::size_t i = 0; i < tabulated.size(); ++i) {
    EXPECT_NEAR(flexarm::clamped_free_eigenvalue(static_cast<int>(i) + 1), tabulated[i], 5e-9);
  }
}

TEST(ClampedFreeEigenvalue, SatisfiesTheFrequencyEquationAndApproachesAsymptote) {
  for (int i = 1; i <= 40; ++i) {
    const double b = flexarm::clamped_free_eigenvalue(i);
    EXPECT_NEAR(std::cos(b) + 1.0 / std::cosh(b), 0.0, 4e-16 * b) << "i = " << i;  // a few ulp of b
    if (i >= 6) {
      EXPECT_NEAR(b, (2 * i - 1) * M_PI / 2, 1e-6);
    }
  }
  EXPECT_THROW(flexarm::clamped_free_eigenvalue(0), flexarm::InvalidArgument);
}

TEST(ClampedFreeModes, BoundaryConditions) {
  const ClampedFreeModes modes(12, 0.9, 0.165, ModeNormalization::Classical);
  for (int i = 0; i < modes.size(); ++i) {
    const double b3 = std::pow(modes.beta(i), 3);
    EXPECT_NEAR(modes.evaluate(i, 0.0, 0), 0.0, 1e-12);
    EXPECT_NEAR(modes.evaluate(i, 0.0, 1) / modes.beta(i), 0.0, 1e-12);
    EXPECT_NEAR(modes.evaluate(i, 0.9, 2) / (b3 / modes.beta(i)), 0.0, 1e-9) << i;
    EXPECT_NEAR(modes.evaluate(i, 0.9, 3) / b3, 0.0, 1e-9) << i;
    EXPECT_NEAR(std::abs(modes.evaluate(i, 0.9, 0)), 2.0, 1e-9);  // classical tip value
  }
}

TEST(ClampedFreeModes, StableFormMatchesTextbookFormWhereThatIsAccurate) {
  const ClampedFreeModes modes(3, 1.0, 1.0, ModeNormalization::Classical);
  for (int i = 0; i < 3; ++i) {
    const double b = modes.beta(i);
    const double sigma = (std::cosh(b) + std::cos(b)) / (std::sinh(b) + std::sin(b));
    for (double x : {0.1, 0.37, 0.8, 1.0}) {
      const double z = b * x;
      const double textbook = std::cosh(z) - std::cos(z) - sigma * (std::sinh(z) - std::sin(z));
      EXPECT_NEAR(modes.evaluate(i, x), textbook, 1e-10);
    }
  }
}

TEST(ClampedFreeModes, OrthogonalAndClosedFormIntegralsMatchQuadrature) {
  const double L = 0.9;
  for (auto norm : {ModeNormalization::Classical, ModeNormalization::UnitTip,
                    ModeNormalization::Mass}) {
    const ClampedFreeModes modes(20, L, 0.165, norm);
    const auto gram = modes.integral_of_square();
    const auto moment = modes.first_moment();
    for (int i = 0; i < modes.size(); ++i) {
      const double xi = flexarm_test::integrate(
          [&](double x) { return x * modes.evaluate(i, x); }, 0.0, L);
      EXPECT_NEAR(xi, moment(i), 1e-10 * std::abs(moment(0))) << i;
      for (int j = 0; j <= i; ++j) {
        const double mij = flexarm_test::integrate(
            [&](double x) { return modes.evaluate(i, x) * modes.evaluate(j, x); }, 0.0, L);
        const double expected = (i == j) ? gram(i) : 0.0;
        EXPECT_NEAR(mij, expected, 1e-9 * gram(0)) << i << "," << j;
      }
    }
  }
}

TEST(ClampedFreeModes, NormalizationsScaleAsDocumented) {
  const ClampedFreeModes tip(10, 0.9, 0.165, ModeNormalization::UnitTip);
  const ClampedFreeModes mass(10, 0.9, 0.165, ModeNormalization::Mass);
  for (int i = 0; i < 10; ++i) {
    EXPECT_NEAR(tip.evaluate(i, 0.9), 1.0, 1e-12);
    EXPECT_NEAR(0.165 * mass.integral_of_square()(i), 1.0, 1e-12);
  }
}

TEST(ClampedFreeModes, HighModesStayFinite) {
  const ClampedFreeModes modes(200, 0.9, 0.165, ModeNormalization::UnitTip);
  for (int i = 0; i < modes.size(); ++i) {
    for (double x : {0.0, 0.45, 0.9}) EXPECT_TRUE(std::isfinite(modes.evaluate(i, x, 3)));
  }
}

TEST(ClampedFreeModes, RejectsBadArguments) {
  EXPECT_THROW(ClampedFreeModes(0, 0.9, 0.165, ModeNormalization::UnitTip),
               flexarm::InvalidArgument);
  EXPECT_THROW(ClampedFreeModes(2, -1.0, 0.165, ModeNormalization::UnitTip),
               flexarm::InvalidArgument);
  EXPECT_THROW(ClampedFreeModes(2, 0.9, NAN, ModeNormalization::UnitTip),
               flexarm::InvalidArgument);
  EXPECT_THROW(flexarm::parse_mode_normalization("tip"), flexarm::InvalidArgument);
  const ClampedFreeModes modes(2, 0.9, 0.165, ModeNormalization::UnitTip);
  EXPECT_THROW(modes.evaluate(0, 0.1, 4), flexarm::InvalidArgument);
}

}  // namespace
