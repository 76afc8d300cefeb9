#include "flexarm/model/nonlinear_model.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "flexarm/core/constants.hpp"
#include "flexarm/core/error.hpp"
#include "nonlinear_kernels.hpp"

namespace flexarm {

namespace {


/// Gauss-Legendre nodes and weights on [-1, 1] by Newton's method on P_n (the classical
/// recurrence), accurate to rounding for the n used here.
void gauss_legendre(int n, std::vector<double>& nodes, std::vector<double>& weights) {
  nodes.assign(n, 0.0);
  weights.assign(n, 0.0);
  for (int i = 0; i < (n + 1) / 2; ++i) {
    double z = std::cos(kPi * (i + 0.75) / (n + 0.5));
    double dp = 1.0;
    for (int iter = 0; iter < 100; ++iter) {
      double p0 = 1.0, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (z * p1 - p0) / (z * z - 1.0);
      const double step = p1 / dp;
      z -= step;
      if (std::abs(step) < 1e-16) break;
    }
    nodes[i] = -z;
    nodes[n - 1 - i] = z;
    weights[i] = weights[n - 1 - i] = 2.0 / ((1.0 - z * z) * dp * dp);
  }
}

/// int_0^L weight(x) phi_i'(x) phi_j'(x) dx by composite Gauss-Legendre (20 points on each of
/// 32 panels: exact to rounding for the up to 10 half-waves of phi_10').
template <class Weight>
Eigen::MatrixXd slope_products(const ClampedFreeModes& modes, Weight weight) {
  constexpr int kPoints = 20, kPanels = 32;
  std::vector<double> nodes, weights;
  gauss_legendre(kPoints, nodes, weights);
  const int n = modes.size();
  const double L = modes.length();
  const double h = L / kPanels;
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd slope(n);
  for (int p = 0; p < kPanels; ++p) {
    for (int k = 0; k < kPoints; ++k) {
      const double x = (p + 0.5 + 0.5 * nodes[k]) * h;
      for (int i = 0; i < n; ++i) slope(i) = modes.evaluate(i, x, 1);
      out.noalias() += (0.5 * h * weights[k] * weight(x)) * slope * slope.transpose();
    }
  }
  return 0.5 * (out + out.transpose());
}

}  // namespace

namespace {

using KernelData = detail::NonlinearKernelData;

using RhsKernel = bool (*)(const KernelData&, const double*, double, double, double*) noexcept;
using PrescribedKernel = void (*)(const KernelData&, const double*, double, double, double,
                                  double*) noexcept;

template <int... Ns>
struct KernelTable {
  static constexpr RhsKernel rhs[] = {&detail::NonlinearKernels<Ns>::rhs...};
  static constexpr PrescribedKernel prescribed[] = {&detail::NonlinearKernels<Ns>::prescribed...};
};
using Kernels = KernelTable<1, 2, 3, 4, 5, 6, 7, 8, 9, 10>;
static_assert(sizeof(Kernels::rhs) / sizeof(RhsKernel) == NonlinearModel::kMaxModes,
              "one kernel for each n = 1..kMaxModes");

}  // namespace

NonlinearModel::NonlinearModel(const BeamParameters& beam, const AmmOptions& options,
                               const NonlinearOptions& nonlinear)
    : NonlinearModel(AmmModel(beam, options), nonlinear) {}

NonlinearModel::NonlinearModel(const AmmModel& linear, const NonlinearOptions& nonlinear)
    : linear_(linear), options_(nonlinear) {
  detail::require(linear.n_modes() >= 1 && linear.n_modes() <= kMaxModes, "n_modes",
                  "an integer in 1..10 for the nonlinear model (its fixed-size kernel)",
                  linear.n_modes());
  detail::require_non_negative("gravity", nonlinear.gravity);
  build();
}

void NonlinearModel::build() {
  const BeamParameters& beam = linear_.beam();
  const ClampedFreeModes& modes = linear_.modes();
  const int n = n_modes();
  const double L = beam.length;
  const double rho_a = beam.mass_per_length();
  const double mp = beam.payload_mass;
  const Eigen::VectorXd tip = modes.tip_values();
  tip_values_ = tip;

  // Eq. (6.3): the lateral deflection moves mass away from the axis.
  lateral_inertia_ = (rho_a * modes.integral_of_square()).asDiagonal();
  lateral_inertia_ += mp * tip * tip.transpose();
  // Eq. (6.4): the foreshortening moves it back, weighted by the centrifugal axial force.
  geometric_stiffness_ =
      slope_products(modes, [&](double x) { return 0.5 * rho_a * (L * L - x * x) + mp * L; });
  hub_inertia_change_ = lateral_inertia_;
  if (options_.geometric_stiffening) hub_inertia_change_ -= geometric_stiffness_;
  // Eq. (6.9): the axial weight, and int phi_i = -phi_i'''(0) / beta_i^4 (integrate
  // phi'''' = beta^4 phi with phi'''(L) = 0).
  gravity_stiffness_ = slope_products(modes, [&](double x) { return rho_a * (L - x) + mp; });
  static_moments_.resize(n);
  for (int i = 0; i < n; ++i) {
    static_moments_(i) =
        -rho_a * modes.evaluate(i, 0.0, 3) / std::pow(modes.beta(i), 4) + mp * tip(i);
  }
  static_moment0_ = 0.5 * rho_a * L * L + mp * L;

  stiffness_qq_ = linear_.stiffness().bottomRightCorner(n, n);
  const Eigen::MatrixXd& M = linear_.mass();
  const Eigen::MatrixXd mqq = M.bottomRightCorner(n, n);
  const Eigen::LLT<Eigen::MatrixXd> llt(mqq);
  if (llt.info() != Eigen::Success) {
    throw NumericalError("the modal mass matrix M_qq is not positive definite");
  }
  mqq_inverse_ = llt.solve(Eigen::MatrixXd::Identity(n, n));
  mqq_inverse_ = 0.5 * (mqq_inverse_ + mqq_inverse_.transpose()).eval();
  coupling_ = M.block(1, 0, n, 1);
  coupling_solved_ = mqq_inverse_ * coupling_;
  schur0_ = M(0, 0) - coupling_.dot(coupling_solved_);
  if (!(schur0_ > 0.0)) {
    throw NumericalError("the mass matrix of the linear model is not positive definite");
  }
}

KernelData NonlinearModel::kernel_data() const noexcept {
  return KernelData{hub_inertia_change_.data(),
                    stiffness_qq_.data(),
                    linear_.damping().data(),
                    mqq_inverse_.data(),
                    coupling_.data(),
                    coupling_solved_.data(),
                    gravity_stiffness_.data(),
                    static_moments_.data(),
                    tip_values_.data(),
                    schur0_,
                    static_moment0_,
                    options_.gravity,
                    linear_.beam().length};
}

bool NonlinearModel::rhs(const Eigen::Ref<const Eigen::VectorXd>& x, double u,
                         Eigen::Ref<Eigen::VectorXd> x_dot, double tip_force) const noexcept {
  return rhs(x.data(), u, tip_force, x_dot.data());
}

bool NonlinearModel::rhs(const double* x, double u, double tip_force,
                         double* x_dot) const noexcept {
  return Kernels::rhs[n_modes() - 1](kernel_data(), x, u, tip_force, x_dot);
}

void NonlinearModel::rhs_prescribed_hub(const Eigen::Ref<const Eigen::VectorXd>& xb,
                                        double hub_angle, double hub_rate, double hub_acceleration,
                                        Eigen::Ref<Eigen::VectorXd> xb_dot) const noexcept {
  Kernels::prescribed[n_modes() - 1](kernel_data(), xb.data(), hub_angle, hub_rate,
                                     hub_acceleration, xb_dot.data());
}

namespace {

void require_state(const Eigen::Ref<const Eigen::VectorXd>& x, int n_states, bool finite) {
  if (x.size() != n_states) {
    throw InvalidArgument("state x must have n_states = " + std::to_string(n_states) +
                          " entries [theta, q, theta', q'], got " + std::to_string(x.size()));
  }
  if (finite && !x.allFinite()) {
    throw InvalidArgument("state x must be finite");
  }
}

[[noreturn]] void throw_not_positive_definite(double schur) {
  throw NumericalError(
      "the mass matrix M(q) is not positive definite at this state (hub Schur complement " +
      detail::format_number(schur) +
      " kg m^2): the deflection is far outside the range of the second-order model "
      "(docs/theory.md, Sec. 6.5)");
}

}  // namespace

Eigen::MatrixXd NonlinearModel::mass_matrix(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  require_state(x, n_states(), false);
  const Eigen::VectorXd q = x.segment(1, n_modes());
  Eigen::MatrixXd M = linear_.mass();
  M(0, 0) += q.dot(hub_inertia_change_ * q);
  return M;
}

Eigen::VectorXd NonlinearModel::derivative(const Eigen::Ref<const Eigen::VectorXd>& x,
                                           double u) const {
  require_state(x, n_states(), true);
  detail::require(std::isfinite(u), "u", "a finite torque (N m)", u);
  Eigen::VectorXd x_dot(n_states());
  if (!rhs(x, u, x_dot)) {
    const Eigen::VectorXd q = x.segment(1, n_modes());
    throw_not_positive_definite(schur0_ + q.dot(hub_inertia_change_ * q));
  }
  return x_dot;
}

double NonlinearModel::energy(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  require_state(x, n_states(), false);
  const int n = n_modes();
  const double theta = x(0);
  const Eigen::VectorXd q = x.segment(1, n);
  const Eigen::VectorXd Q_dot = x.tail(n + 1);
  // Eq. (6.11).
  double e = 0.5 * Q_dot.dot(mass_matrix(x) * Q_dot) + 0.5 * q.dot(stiffness_qq_ * q);
  if (options_.gravity != 0.0) {
    e += options_.gravity *
         (std::sin(theta) * (static_moment0_ - 0.5 * q.dot(gravity_stiffness_ * q)) +
          std::cos(theta) * static_moments_.dot(q));
  }
  return e;
}

double NonlinearModel::angular_momentum(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  require_state(x, n_states(), false);
  const Eigen::VectorXd Q_dot = x.tail(n_coordinates());
  return mass_matrix(x).row(0).dot(Q_dot);  // Eq. (6.12)
}

StateSpace NonlinearModel::linearize(const Eigen::Ref<const Eigen::VectorXd>& x_eq,
                                     double u_eq) const {
  const Eigen::VectorXd a_full = derivative(x_eq, u_eq);  // checks x_eq, u_eq and M(q) > 0
  const int n = n_modes(), nc = n + 1;
  const double g = options_.gravity;
  const double theta = x_eq(0), theta_dot = x_eq(nc);
  const Eigen::VectorXd q = x_eq.segment(1, n), q_dot = x_eq.tail(n);
  const Eigen::MatrixXd& H = hub_inertia_change_;
  const Eigen::MatrixXd& Ks = gravity_stiffness_;
  const Eigen::MatrixXd& D = linear_.damping();
  const Eigen::VectorXd Hq = H * q, Hqd = H * q_dot, Ksq = Ks * q;
  const double c = std::cos(theta), sn = std::sin(theta);
  const double theta_ddot = a_full(nc);

  // Eq. (6.13): the partial derivatives of F in Eq. (6.8).
  Eigen::MatrixXd dF_dQ = Eigen::MatrixXd::Zero(nc, nc), dF_dQd = -D;
  dF_dQ(0, 0) = g * (sn * (static_moment0_ - 0.5 * q.dot(Ksq)) + c * static_moments_.dot(q));
  dF_dQ.block(1, 0, n, 1) = g * (c * Ksq + sn * static_moments_);
  dF_dQ.block(0, 1, 1, n) =
      (-2.0 * theta_dot * Hqd + g * (c * Ksq + sn * static_moments_)).transpose();
  dF_dQ.block(1, 1, n, n) = theta_dot * theta_dot * H - stiffness_qq_ + g * sn * Ks;
  dF_dQd(0, 0) -= 2.0 * q.dot(Hqd);
  dF_dQd.block(1, 0, n, 1) += 2.0 * theta_dot * Hq;
  dF_dQd.block(0, 1, 1, n) -= 2.0 * theta_dot * Hq.transpose();
  // d(M(q) Q'')/dq: only J(q) depends on q, dJ/dq = 2 H q.
  dF_dQ.block(0, 1, 1, n) -= 2.0 * theta_ddot * Hq.transpose();

  const Eigen::LLT<Eigen::MatrixXd> llt(mass_matrix(x_eq));
  StateSpace ss;
  ss.A.setZero(2 * nc, 2 * nc);
  ss.A.topRightCorner(nc, nc).setIdentity();
  ss.A.bottomLeftCorner(nc, nc) = llt.solve(dF_dQ);
  ss.A.bottomRightCorner(nc, nc) = llt.solve(dF_dQd);
  ss.B.setZero(2 * nc, 1);
  ss.B.bottomRows(nc) = llt.solve(Eigen::VectorXd::Unit(nc, 0));
  ss.C = linear_.state_space().C;
  ss.D = linear_.state_space().D;
  return ss;
}

Eigen::VectorXd NonlinearModel::spin_frequencies(double omega) const {
  detail::require(std::isfinite(omega), "spin rate omega", "a finite rate (rad/s)", omega);
  const int n = n_modes();
  // Eq. (6.14): K - omega^2 H = K + omega^2 (K_G - G) for the complete model.
  const Eigen::MatrixXd k_spin = stiffness_qq_ - omega * omega * hub_inertia_change_;
  const Eigen::MatrixXd mqq = linear_.mass().bottomRightCorner(n, n);
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(k_spin, mqq,
                                                                Eigen::EigenvaluesOnly);
  if (eig.info() != Eigen::Success) {
    throw NumericalError("the spinning-beam eigenproblem did not converge");
  }
  const Eigen::VectorXd w2 = eig.eigenvalues();
  if (w2(0) < 0.0) {
    throw NumericalError(
        "the beam spun at omega = " + detail::format_number(omega) +
        " rad/s has no small vibration: the stiffness K - omega^2 H has a negative "
        "eigenvalue (" +
        detail::format_number(w2(0)) + "), the beam diverges" +
        (options_.geometric_stiffening
             ? std::string()
             : std::string("; without geometric stiffening it does once omega passes its "
                           "first frequency, which the complete model never does")));
  }
  return w2.cwiseSqrt();
}

}  // namespace flexarm
