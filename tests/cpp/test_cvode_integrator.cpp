#include "flexarm/sim/cvode_integrator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>
#include <vector>

#include "flexarm/core/error.hpp"
#include "flexarm/model/amm_model.hpp"
#include "flexarm/sim/integrator.hpp"
#include "flexarm/sim/simulate.hpp"

namespace {

using flexarm::CvodeMethod;
using flexarm::CvodeOptions;
using flexarm::CvodeStepper;

#define SKIP_WITHOUT_CVODE() \
  if (!flexarm::has_cvode()) GTEST_SKIP() << "flexarm was built without SUNDIALS CVODE"

CvodeOptions tight(CvodeMethod method = CvodeMethod::Bdf) {
  CvodeOptions o;
  o.method = method;
  o.rtol = 1e-11;
  o.atol = 1e-15;
  return o;
}

Eigen::VectorXd paper_x0() {
  Eigen::VectorXd x0(6);
  x0 << 0, 0, 1e-3, 0, 1e-5, 0;
  return x0;
}

// Exact zero-order-hold step x+ = Phi x + Gamma u from the matrix exponential of
// [[A, b], [0, 0]] T (independent of both integrators).
struct ZohMap {
  Eigen::MatrixXd Phi;
  Eigen::VectorXd Gamma;
  ZohMap(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, double T) {
    const auto n = A.rows();
    Eigen::MatrixXd aug = Eigen::MatrixXd::Zero(n + 1, n + 1);
    aug.topLeftCorner(n, n) = A;
    aug.topRightCorner(n, 1) = b;
    const Eigen::MatrixXd e = (aug * T).exp();
    Phi = e.topLeftCorner(n, n);
    Gamma = e.topRightCorner(n, 1);
  }
};

TEST(Integrator, ParsesNames) {
  EXPECT_EQ(flexarm::parse_integrator("rk4"), flexarm::Integrator::Rk4);
  EXPECT_EQ(flexarm::parse_integrator("cvode"), flexarm::Integrator::Cvode);
  EXPECT_EQ(flexarm::parse_cvode_method("bdf"), CvodeMethod::Bdf);
  EXPECT_EQ(flexarm::parse_cvode_method("adams"), CvodeMethod::Adams);
  EXPECT_STREQ(flexarm::to_string(flexarm::Integrator::Cvode), "cvode");
  EXPECT_STREQ(flexarm::to_string(CvodeMethod::Adams), "adams");
  EXPECT_THROW(flexarm::parse_integrator("euler"), flexarm::InvalidArgument);
  EXPECT_THROW(flexarm::parse_cvode_method("rk45"), flexarm::InvalidArgument);
}

TEST(CvodeStepper, WithoutSundialsSaysHowToBuildIt) {
  if (flexarm::has_cvode()) GTEST_SKIP() << "flexarm was built with SUNDIALS CVODE";
  const flexarm::AmmModel m(flexarm::BeamParameters{}, flexarm::AmmOptions{});
  flexarm::SimulationOptions o;
  o.integrator = flexarm::Integrator::Cvode;
  try {
    flexarm::simulate(m, flexarm::OpenLoop{}, paper_x0(), o);
    FAIL() << "CVODE ran in a build without it";
  } catch (const flexarm::InvalidArgument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("libsundials-dev"), std::string::npos) << msg;
    EXPECT_NE(msg.find("FLEXARM_WITH_CVODE"), std::string::npos) << msg;
  }
}

TEST(CvodeStepper, ScalarDecayWithHeldInputIsExact) {
  SKIP_WITHOUT_CVODE();
  // x' = -a x + b u: x(h) = e^{-a h} x0 + (1 - e^{-a h}) b u / a
  const double a = 50.0, b = 2.0, u = 0.7, h = 0.01;
  for (CvodeMethod method : {CvodeMethod::Bdf, CvodeMethod::Adams}) {
    CvodeStepper cvode(Eigen::MatrixXd::Constant(1, 1, -a), Eigen::VectorXd::Constant(1, b),
                       tight(method));
    Eigen::VectorXd x = Eigen::VectorXd::Constant(1, 1.0);
    double exact = 1.0;
    for (int k = 0; k < 20; ++k) {
      cvode.advance(x, u, h);
      exact = std::exp(-a * h) * exact + (1 - std::exp(-a * h)) * b * u / a;
      EXPECT_NEAR(x(0), exact, 1e-9);
    }
    EXPECT_GT(cvode.total_steps(), 20);
  }
}

TEST(CvodeStepper, PaperModelMatchesTheMatrixExponential) {
  SKIP_WITHOUT_CVODE();
  const flexarm::AmmModel m(flexarm::BeamParameters{}, flexarm::AmmOptions{});
  const Eigen::MatrixXd& A = m.state_space().A;
  const Eigen::VectorXd b = m.state_space().B.col(0);
  const double T = 1e-3;
  const ZohMap zoh(A, b, T);
  for (CvodeMethod method : {CvodeMethod::Bdf, CvodeMethod::Adams}) {
    CvodeStepper cvode(A, b, tight(method));
    Eigen::VectorXd x = paper_x0(), ref = paper_x0();
    double worst = 0.0, peak = 0.0;
    for (int k = 0; k < 200; ++k) {
      const double u = 0.01 * std::sin(0.05 * k);  // a held input that changes every period
      cvode.advance(x, u, T);
      ref = zoh.Phi * ref + zoh.Gamma * u;
      worst = std::max(worst, (x - ref).cwiseAbs().maxCoeff());
      peak = std::max(peak, ref.cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, 1e-8 * peak) << flexarm::to_string(method);
  }
}

// The sampled-data loop on the exact ZOH map, with the controllers written out here.
Eigen::MatrixXd zoh_loop(const flexarm::AmmModel& m, const std::string& kind,
                         const Eigen::VectorXd& gain, int steps, double T) {
  const ZohMap zoh(m.state_space().A, m.state_space().B.col(0), T);
  const int nx = m.n_states(), w = m.hub_velocity_index();
  Eigen::MatrixXd out(steps + 1, nx);
  Eigen::VectorXd x = paper_x0();
  std::vector<double> theta_history;
  for (int k = 0; k <= steps; ++k) {
    out.row(k) = x.transpose();
    theta_history.push_back(x(0));
    double u = 0.0;
    if (kind == "pd") u = -(1.2 * x(0) + 0.8 * x(w));
    if (kind == "dfs") u = -55.0 * (x(0) - theta_history[k >= 5 ? k - 5 : 0]);
    if (kind == "sf") u = -gain.dot(x);
    x = zoh.Phi * x + zoh.Gamma * u;
  }
  return out;
}

TEST(CvodeStepper, EveryPaperControllerAgreesWithTheExactDiscretisationAndRk4ItsOrder) {
  SKIP_WITHOUT_CVODE();
  const flexarm::AmmModel m(flexarm::BeamParameters{}, flexarm::AmmOptions{});
  Eigen::VectorXd paper_lqr(6);  // the paper's printed gain, block order
  paper_lqr << 3.1623, 2.1991, 8.1477, 0.4476, 0.5333, 5.1509;
  const double rate = 1000.0, duration = 0.5;
  const int steps = 500;
  const double T = 1.0 / rate;
  const double w_max = m.natural_frequencies().maxCoeff();
  struct Case {
    std::string kind;
    flexarm::Controller controller;
  };
  const std::vector<Case> cases = {{"open", flexarm::OpenLoop{}},
                                   {"pd", flexarm::PdController(1.2, 0.8)},
                                   {"dfs", flexarm::DelayedFeedbackController(55.0, 5)},
                                   {"sf", flexarm::StateFeedbackController(paper_lqr)}};
  for (const Case& c : cases) {
    const Eigen::MatrixXd exact = zoh_loop(m, c.kind, paper_lqr, steps, T);
    const double peak = exact.cwiseAbs().maxCoeff();
    flexarm::SimulationOptions o{rate, duration, 1};
    o.integrator = flexarm::Integrator::Cvode;
    o.cvode = tight();
    const auto cv = flexarm::simulate(m, c.controller, paper_x0(), o);
    const double cvode_err = (cv.states - exact).cwiseAbs().maxCoeff();
    EXPECT_LT(cvode_err, 1e-8 * peak) << c.kind;

    double rk4_err[2];
    for (int s = 0; s < 2; ++s) {
      const auto rk = flexarm::simulate(m, c.controller, paper_x0(), {rate, duration, 1 << s});
      rk4_err[s] = (rk.states - cv.states).cwiseAbs().maxCoeff();
    }
    // RK4's phase error per step is (w h)^5 / 120 for a mode w: over N steps at most
    // N (w_max h)^5 / 120 of the peak; and halving h divides it by 2^4.
    const double predicted = steps * std::pow(w_max * T, 5) / 120.0 * peak;
    EXPECT_LT(rk4_err[0], predicted) << c.kind;
    EXPECT_GT(rk4_err[0], 1e-3 * predicted) << c.kind;  // and RK4 is not exact
    EXPECT_NEAR(rk4_err[0] / rk4_err[1], 16.0, 3.0) << c.kind;
  }
}

TEST(CvodeStepper, HasNoStabilityLimitWhereRk4IsRefused) {
  SKIP_WITHOUT_CVODE();
  const flexarm::AmmModel m(flexarm::BeamParameters{}, flexarm::AmmOptions{10});
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(m.n_states());
  x0(2) = 1e-3;
  flexarm::SimulationOptions o{1000.0, 0.05, 1};
  EXPECT_THROW(flexarm::simulate(m, flexarm::OpenLoop{}, x0, o), flexarm::InvalidArgument);
  o.integrator = flexarm::Integrator::Cvode;
  const auto r = flexarm::simulate(m, flexarm::OpenLoop{}, x0, o);
  const ZohMap zoh(m.state_space().A, m.state_space().B.col(0), 1e-3);
  Eigen::VectorXd ref = x0;
  double worst = 0.0, peak = 0.0;
  for (Eigen::Index k = 0; k < r.time.size(); ++k) {
    worst = std::max(worst, (r.states.row(k).transpose() - ref).cwiseAbs().maxCoeff());
    peak = std::max(peak, ref.cwiseAbs().maxCoeff());
    ref = zoh.Phi * ref;
  }
  EXPECT_LT(worst, 1e-6 * peak);  // default tolerances, rtol = 1e-8
}

TEST(CvodeStepper, FailuresBecomeNumericalErrors) {
  SKIP_WITHOUT_CVODE();
  const flexarm::AmmModel m(flexarm::BeamParameters{}, flexarm::AmmOptions{});
  CvodeOptions o = tight();
  o.max_steps = 2;  // far too few for one period at this tolerance
  CvodeStepper cvode(m.state_space().A, m.state_space().B.col(0), o);
  Eigen::VectorXd x = paper_x0();
  try {
    cvode.advance(x, 0.0, 1e-3);
    FAIL() << "CVODE returned with 2 steps allowed";
  } catch (const flexarm::NumericalError& e) {
    EXPECT_NE(std::string(e.what()).find("CV_TOO_MUCH_WORK"), std::string::npos) << e.what();
  }
}

TEST(CvodeStepper, RejectsBadInput) {
  SKIP_WITHOUT_CVODE();
  const Eigen::MatrixXd A = -Eigen::MatrixXd::Identity(2, 2);
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(2);
  EXPECT_THROW(CvodeStepper(A, Eigen::VectorXd::Ones(3), {}), flexarm::InvalidArgument);
  for (double bad : {0.0, -1e-6, 1.0, double(NAN)}) {
    CvodeOptions o;
    o.rtol = bad;
    EXPECT_THROW(CvodeStepper(A, b, o), flexarm::InvalidArgument) << bad;
  }
  for (double bad : {0.0, -1.0, double(INFINITY)}) {
    CvodeOptions o;
    o.atol = bad;
    EXPECT_THROW(CvodeStepper(A, b, o), flexarm::InvalidArgument) << bad;
  }
  CvodeOptions o;
  o.max_steps = 0;
  EXPECT_THROW(CvodeStepper(A, b, o), flexarm::InvalidArgument);
  CvodeStepper ok(A, b, {});
  Eigen::VectorXd x = Eigen::VectorXd::Ones(3);
  EXPECT_THROW(ok.advance(x, 0.0, 1e-3), flexarm::InvalidArgument);
  Eigen::VectorXd y = Eigen::VectorXd::Ones(2);
  EXPECT_THROW(ok.advance(y, 0.0, 0.0), flexarm::InvalidArgument);
}

}  // namespace
