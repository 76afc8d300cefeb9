#include "flexarm/model/exact_beam.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <functional>
#include <string>

#include "flexarm/core/error.hpp"
#include "flexarm/model/amm_model.hpp"
#include "flexarm/model/mode_shapes.hpp"

namespace {

using flexarm::ExactBeamRatios;

// Plain bisection of a textbook frequency function on [a, b] (independent of the code's basis
// and of Brent's method).
double bisect(const std::function<double(double)>& f, double a, double b) {
  double fa = f(a);
  for (int i = 0; i < 200; ++i) {
    const double m = 0.5 * (a + b);
    const double fm = f(m);
    if ((fm > 0) == (fa > 0)) {
      a = m;
      fa = fm;
    } else {
      b = m;
    }
  }
  return 0.5 * (a + b);
}

// The first n roots of f on a grid of step 0.01 from 0.05, by bisection.
Eigen::VectorXd textbook_roots(const std::function<double(double)>& f, int n) {
  Eigen::VectorXd r(n);
  int found = 0;
  for (double b = 0.05; found < n; b += 0.01) {
    if ((f(b) > 0) != (f(b + 0.01) > 0)) r(found++) = bisect(f, b, b + 0.01);
  }
  return r;
}

// Finite-element reference: cubic Hermite elements on the dimensionless beam (L = EI = rho A =
// 1) with the hub inertia on the root rotation (root deflection fixed, rotation free) and the
// payload on the tip node. Eigenvalues omega^2 = b^4; the first is the rigid-body rotation.
// Consistent mass: every FE frequency is an upper bound (Rayleigh-Ritz).
Eigen::VectorXd fe_eigenvalues(const ExactBeamRatios& r, int n, int elements) {
  const int dofs = 2 * (elements + 1);
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(dofs, dofs), M = K;
  const double l = 1.0 / elements;
  Eigen::Matrix4d ke, me;
  ke << 12, 6 * l, -12, 6 * l, 6 * l, 4 * l * l, -6 * l, 2 * l * l, -12, -6 * l, 12, -6 * l,
      6 * l, 2 * l * l, -6 * l, 4 * l * l;
  ke /= l * l * l;
  me << 156, 22 * l, 54, -13 * l, 22 * l, 4 * l * l, 13 * l, -3 * l * l, 54, 13 * l, 156,
      -22 * l, -13 * l, -3 * l * l, -22 * l, 4 * l * l;
  me *= l / 420.0;
  for (int e = 0; e < elements; ++e) {
    K.block<4, 4>(2 * e, 2 * e) += ke;
    M.block<4, 4>(2 * e, 2 * e) += me;
  }
  M(1, 1) += r.hub;
  M(dofs - 2, dofs - 2) += r.payload_mass;
  M(dofs - 1, dofs - 1) += r.payload_inertia;
  // drop the root deflection (dof 0)
  const Eigen::MatrixXd Kr = K.bottomRightCorner(dofs - 1, dofs - 1);
  const Eigen::MatrixXd Mr = M.bottomRightCorner(dofs - 1, dofs - 1);
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(Kr, Mr, Eigen::EigenvaluesOnly);
  // skip the rigid-body eigenvalue ~0; b = omega^(1/2) = (omega^2)^(1/4)
  return eig.eigenvalues().segment(1, n).cwiseMax(0.0).array().sqrt().sqrt().matrix();
}

TEST(ExactBeam, ClampedFreeLimitForLargeHubInertia) {
  // hub -> infinity: the clamped-free constants, and the independent clamped_free_eigenvalue()
  const Eigen::VectorXd b = flexarm::exact_eigenvalues({1e12, 0, 0}, 20);
  EXPECT_NEAR(b(0), 1.87510407, 1e-8);
  EXPECT_NEAR(b(1), 4.69409113, 1e-8);
  EXPECT_NEAR(b(2), 7.85475744, 1e-8);
  for (int i = 0; i < 20; ++i) {
    EXPECT_NEAR(b(i), flexarm::clamped_free_eigenvalue(i + 1), 1e-9 * b(i)) << "mode " << i + 1;
  }
}

TEST(ExactBeam, PinnedFreeLimitForZeroHubInertia) {
  // hub = 0: roots of tan b = tanh b, i.e. sin b cosh b - cos b sinh b = 0
  const Eigen::VectorXd b = flexarm::exact_eigenvalues({0, 0, 0}, 8);
  EXPECT_NEAR(b(0), 3.92660231, 1e-8);
  EXPECT_NEAR(b(1), 7.06858275, 1e-8);
  EXPECT_NEAR(b(2), 10.21017612, 1e-8);
  const Eigen::VectorXd ref = textbook_roots(
      [](double x) { return std::sin(x) - std::cos(x) * std::tanh(x); }, 8);
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(b(i), ref(i), 1e-12 * ref(i)) << "mode " << i + 1;
}

TEST(ExactBeam, ClampedWithTipMassMatchesTheTextbookEquation) {
  // Blevins: 1 + cos b cosh b + mu b (cos b sinh b - sin b cosh b) = 0 for a cantilever with a
  // tip point mass mu = m_p / (rho A L); divided by cosh b so that it stays bounded.
  for (double mu : {0.1, 1.0, 10.0}) {
    const Eigen::VectorXd b = flexarm::exact_eigenvalues({1e12, mu, 0}, 4);
    const Eigen::VectorXd ref = textbook_roots(
        [mu](double x) {
          return 1.0 / std::cosh(x) + std::cos(x) +
                 mu * x * (std::cos(x) * std::tanh(x) - std::sin(x));
        },
        4);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(b(i), ref(i), 1e-8 * ref(i)) << "mu " << mu;
  }
}

TEST(ExactBeam, AgreesWithAFiniteElementModelAtEveryHubAndPayloadRatio) {
  for (double hub : {0.0, 0.004876, 0.1, 1.0, 100.0}) {
    for (double mu : {0.0, 1.0, 10.0}) {
      for (double jp : {0.0, 0.05}) {
        const ExactBeamRatios r{hub, mu, jp};
        const Eigen::VectorXd exact = flexarm::exact_eigenvalues(r, 4);
        const Eigen::VectorXd fe = fe_eigenvalues(r, 4, 60);
        for (int i = 0; i < 4; ++i) {
          // FE converges from above, at O(h^4) in b^4 = omega^2
          // (to the ~1e-9 rounding of the FE eigensolver: K and M are ill-conditioned)
          EXPECT_GE(fe(i), exact(i) * (1.0 - 1e-8))
              << "hub " << hub << " mu " << mu << " jp " << jp << " mode " << i + 1;
          EXPECT_NEAR(fe(i), exact(i), 2e-6 * exact(i))
              << "hub " << hub << " mu " << mu << " jp " << jp << " mode " << i + 1;
        }
      }
    }
  }
}

TEST(ExactBeam, FindsCloselySpacedRootsOfHeavyPayloads) {
  // Payload ratios 100 with a large rotary inertia: the first roots are only ~0.25-0.3 apart
  // and the first lies near 0.3; every one is found and matches the FE model.
  for (const ExactBeamRatios& r : {ExactBeamRatios{10, 100, 10}, ExactBeamRatios{1e3, 100, 100}}) {
    const Eigen::VectorXd exact = flexarm::exact_eigenvalues(r, 4);
    const Eigen::VectorXd fe = fe_eigenvalues(r, 4, 60);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(fe(i), exact(i), 2e-6 * exact(i)) << "mode " << i + 1;
  }
}

TEST(ExactBeam, HubInertiaAndPayloadLowerEveryFrequency) {
  const Eigen::VectorXd pinned = flexarm::exact_eigenvalues({0, 0, 0}, 6);
  const Eigen::VectorXd clamped = flexarm::exact_eigenvalues({1e15, 0, 0}, 6);
  Eigen::VectorXd previous = pinned;
  for (double hub : {1e-4, 1e-3, 1e-2, 0.1, 1.0, 10.0, 1e3, 1e6}) {
    const Eigen::VectorXd b = flexarm::exact_eigenvalues({hub, 0, 0}, 6);
    for (int i = 0; i < 6; ++i) {
      EXPECT_LT(b(i), previous(i)) << "hub " << hub;
      EXPECT_GT(b(i), clamped(i)) << "hub " << hub;
    }
    previous = b;
    for (double mu : {0.01, 1.0, 10.0}) {
      const Eigen::VectorXd loaded = flexarm::exact_eigenvalues({hub, mu, 0.0}, 6);
      const Eigen::VectorXd rotary = flexarm::exact_eigenvalues({hub, mu, 0.1 * mu}, 6);
      for (int i = 0; i < 6; ++i) {
        EXPECT_LT(loaded(i), b(i)) << "hub " << hub << " mu " << mu;
        EXPECT_LT(rotary(i), loaded(i)) << "hub " << hub << " mu " << mu;
      }
    }
  }
}

TEST(ExactBeam, DeterminantIsBoundedAndVanishesAtTheRoots) {
  for (const ExactBeamRatios& r : {ExactBeamRatios{0, 0, 0}, ExactBeamRatios{1e9, 10, 1e3}}) {
    for (double b = 0.01; b < 500.0; b *= 1.1) {
      const double d = flexarm::frequency_determinant(b, r);
      ASSERT_TRUE(std::isfinite(d));
      EXPECT_LT(std::abs(d), 16.0);  // four rows, every entry bounded by 1 (Hadamard: <= 16)
    }
    const Eigen::VectorXd roots = flexarm::exact_eigenvalues(r, 5);
    for (int i = 0; i < 5; ++i) {
      EXPECT_LT(std::abs(flexarm::frequency_determinant(roots(i), r)), 1e-13);
    }
  }
  // A very high mode: the determinant stays finite and the root near its asymptote
  const Eigen::VectorXd many = flexarm::exact_eigenvalues({0, 0, 0}, 200);
  EXPECT_NEAR(many(199), (200 + 0.25) * 3.14159265358979323846, 1e-9);
}

TEST(ExactBeam, NaturalFrequenciesOfThePaperBeam) {
  const flexarm::BeamParameters beam;
  const ExactBeamRatios r = flexarm::exact_beam_ratios(beam);
  EXPECT_NEAR(r.hub, beam.hub_inertia / (beam.mass_per_length() * std::pow(beam.length, 3)),
              1e-15);
  const Eigen::VectorXd w = flexarm::exact_natural_frequencies(beam, 3);
  const Eigen::VectorXd b = flexarm::exact_eigenvalues(r, 3);
  const double c = std::sqrt(beam.flexural_rigidity() / beam.mass_per_length());
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(w(i), b(i) * b(i) / (beam.length * beam.length) * c, 1e-12 * w(i));
  }
}

// AMM (Rayleigh-Ritz on nested subspaces) converges to the exact frequencies from above and
// monotonically in the number of modes.
void expect_amm_converges_from_above(const flexarm::BeamParameters& beam, double tolerance) {
  const int n_max = 10;
  const Eigen::VectorXd exact = flexarm::exact_natural_frequencies(beam, n_max);
  Eigen::VectorXd previous;
  for (int n = 1; n <= n_max; ++n) {
    const flexarm::AmmModel amm(beam, {n, flexarm::ModeNormalization::UnitTip,
                                       flexarm::Damping::rayleigh(0, 0)});
    const Eigen::VectorXd w = amm.natural_frequencies();
    for (int i = 0; i < n; ++i) {
      EXPECT_GE(w(i), exact(i) * (1.0 - 1e-10)) << "n " << n << " mode " << i + 1;
      if (n > 1 && i < n - 1) {
        EXPECT_LE(w(i), previous(i) * (1.0 + 1e-12)) << "n " << n << " mode " << i + 1;
      }
    }
    previous = w;
  }
  // with 10 modes, the first three are close to the exact values
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(previous(i), exact(i), tolerance * exact(i));
}

TEST(ExactBeam, AmmConvergesFromAboveWithoutPayload) {
  expect_amm_converges_from_above(flexarm::BeamParameters{}, 1e-4);
}

TEST(ExactBeam, AmmConvergesFromAboveWithPayload) {
  flexarm::BeamParameters beam;
  beam.payload_mass = beam.beam_mass();  // payload ratio 1
  beam.payload_inertia = 1e-4;
  // the clamped-free modes miss the payload's shear and moment at the tip (natural boundary
  // conditions): slower convergence
  expect_amm_converges_from_above(beam, 1e-2);
  beam.payload_mass = 10.0 * beam.beam_mass();  // payload ratio 10
  expect_amm_converges_from_above(beam, 1e-2);
}

TEST(ExactBeam, RejectsBadInput) {
  for (double bad : {-1.0, double(NAN), double(INFINITY)}) {
    EXPECT_THROW(flexarm::exact_eigenvalues({bad, 0, 0}, 3), flexarm::InvalidArgument);
    EXPECT_THROW(flexarm::exact_eigenvalues({0, bad, 0}, 3), flexarm::InvalidArgument);
    EXPECT_THROW(flexarm::exact_eigenvalues({0, 0, bad}, 3), flexarm::InvalidArgument);
    flexarm::BeamParameters beam;
    beam.payload_mass = bad;
    EXPECT_THROW(flexarm::exact_natural_frequencies(beam, 3), flexarm::InvalidArgument);
    beam = {};
    beam.hub_inertia = bad;
    EXPECT_THROW(flexarm::exact_natural_frequencies(beam, 3), flexarm::InvalidArgument);
    EXPECT_THROW(flexarm::frequency_determinant(bad, {}), flexarm::InvalidArgument);
  }
  EXPECT_THROW(flexarm::exact_eigenvalues({}, 0), flexarm::InvalidArgument);
  EXPECT_THROW(flexarm::exact_eigenvalues({}, -2), flexarm::InvalidArgument);
  EXPECT_THROW(flexarm::exact_natural_frequencies(flexarm::BeamParameters{}, 0),
               flexarm::InvalidArgument);
  try {
    flexarm::exact_eigenvalues({-0.5, 0, 0}, 3);
    FAIL();
  } catch (const flexarm::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("hub inertia ratio"), std::string::npos) << e.what();
  }
}

}  // namespace
