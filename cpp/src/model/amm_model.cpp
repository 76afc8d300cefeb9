#include "flexarm/model/amm_model.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <string>

#include "flexarm/core/error.hpp"
#include "flexarm/core/limits.hpp"

namespace flexarm {

namespace {

// The model's size limit (docs/limits.md), checked before the modes are built.
const AmmOptions& checked(const AmmOptions& options) {
  limits::check_count("n_modes", options.n_modes, 1, limits::kMaxModes,
                      "each mode adds two states; mode 50 of the paper's beam is 22 kHz");
  return options;
}

void check_ratio(const char* name, double zeta) {
  detail::require(std::isfinite(zeta) && zeta >= 0.0 && zeta < 1.0, name,
                  "a damping ratio in [0, 1)", zeta);
}

}  // namespace

AmmModel::AmmModel(const BeamParameters& beam, const AmmOptions& options)
    : beam_((validate(beam), beam)),
      options_(checked(options)),
      modes_(options.n_modes, beam.length, beam.mass_per_length(), options.normalization) {
  const int n = modes_.size();
  const double L = beam.length;
  const double rho_a = beam.mass_per_length();
  const Eigen::VectorXd tip = modes_.tip_values();
  const Eigen::VectorXd slope = modes_.tip_slopes();
  const Eigen::VectorXd gram = modes_.integral_of_square();
  const Eigen::VectorXd moment = modes_.first_moment();

  // docs/theory.md, Eq. (3.3): kinetic energy of hub, beam and payload.
  mass_.setZero(n + 1, n + 1);
  mass_(0, 0) = beam.hub_inertia + beam.beam_inertia() + beam.payload_mass * L * L +
                beam.payload_inertia;
  mass_.block(0, 1, 1, n) =
      (rho_a * moment + beam.payload_mass * L * tip + beam.payload_inertia * slope).transpose();
  mass_.block(1, 0, n, 1) = mass_.block(0, 1, 1, n).transpose();
  mass_.block(1, 1, n, n) = (rho_a * gram).asDiagonal();
  mass_.block(1, 1, n, n) += beam.payload_mass * tip * tip.transpose() +
                             beam.payload_inertia * slope * slope.transpose();

  // Eq. (3.4): EI * integral phi_i'' phi_j'' = EI beta_i^4 * integral phi_i^2 (orthogonal).
  stiffness_.setZero(n + 1, n + 1);
  for (int i = 0; i < n; ++i) {
    stiffness_(i + 1, i + 1) = beam.flexural_rigidity() * std::pow(modes_.beta(i), 4) * gram(i);
  }

  // Undamped frequencies: K v = w^2 M v; the first eigenvalue is the rigid-body mode. The
  // mass-normalised modes V (V^T M V = I) build modal damping (Eq. (3.7)).
  const Damping& d = options.damping;
  const bool modal = d.kind == Damping::Kind::Modal;
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(
      stiffness_, mass_, modal ? Eigen::ComputeEigenvectors : Eigen::EigenvaluesOnly);
  if (eig.info() != Eigen::Success) {
    throw NumericalError("the generalised eigenproblem K v = w^2 M v did not converge");
  }
  omega_ = eig.eigenvalues().tail(n).cwiseMax(0.0).cwiseSqrt();

  // Eq. (3.6): Rayleigh coefficients; Eq. (3.7): modal damping.
  switch (d.kind) {
    case Damping::Kind::Rayleigh:
      detail::require_non_negative("damping.alpha", d.alpha);
      detail::require_non_negative("damping.beta", d.beta);
      alpha_ = d.alpha;
      beta_ = d.beta;
      break;
    case Damping::Kind::StiffnessRatio:
      check_ratio("damping.zeta1", d.zeta1);
      alpha_ = 0.0;
      beta_ = 2.0 * d.zeta1 / omega_(0);
      break;
    case Damping::Kind::ModalRatios: {
      check_ratio("damping.zeta1", d.zeta1);
      check_ratio("damping.zeta2", d.zeta2);
      if (n < 2) {
        throw InvalidArgument(
            "damping from two modal ratios needs n_modes >= 2, got 1; use the stiffness "
            "ratio or Rayleigh coefficients");
      }
      const double w1 = omega_(0), w2 = omega_(1);
      alpha_ = 2.0 * w1 * w2 * (d.zeta1 * w2 - d.zeta2 * w1) / (w2 * w2 - w1 * w1);
      beta_ = 2.0 * (d.zeta2 * w2 - d.zeta1 * w1) / (w2 * w2 - w1 * w1);
      if (alpha_ < 0.0 || beta_ < 0.0) {
        throw InvalidArgument(
            "damping ratios zeta1 = " + detail::format_number(d.zeta1) + ", zeta2 = " +
            detail::format_number(d.zeta2) + " need a negative Rayleigh coefficient (alpha = " +
            detail::format_number(alpha_) + ", beta = " + detail::format_number(beta_) +
            "); choose zeta2 between zeta1 * w1 / w2 and zeta1 * w2 / w1");
      }
      break;
    }
    case Damping::Kind::Modal: {
      if (d.ratios.size() != 1 && d.ratios.size() != n) {
        throw InvalidArgument("damping.ratios must have one damping ratio per flexible mode (" +
                              std::to_string(n) + ") or a single one for every mode, got " +
                              std::to_string(d.ratios.size()));
      }
      for (Eigen::Index i = 0; i < d.ratios.size(); ++i) check_ratio("damping.ratios", d.ratios(i));
      zeta_ = d.ratios.size() == 1 ? Eigen::VectorXd::Constant(n, d.ratios(0)) : d.ratios;
      break;
    }
  }
  if (modal) {
    // D = M V_f diag(2 zeta_i w_i) V_f^T M: V^T D V = diag(0, 2 zeta_i w_i), the rigid mode
    // (the first column, w = 0) undamped.
    const Eigen::MatrixXd MV = mass_ * eig.eigenvectors().rightCols(n);
    damping_ = MV * (2.0 * zeta_.array() * omega_.array()).matrix().asDiagonal() * MV.transpose();
    damping_ = 0.5 * (damping_ + damping_.transpose());
  } else {
    damping_ = alpha_ * mass_ + beta_ * stiffness_;
    zeta_ = alpha_ / (2.0 * omega_.array()) + beta_ * omega_.array() / 2.0;
  }

  // Paper Eq. (7).
  const int nc = n + 1;
  const Eigen::LLT<Eigen::MatrixXd> llt(mass_);
  if (llt.info() != Eigen::Success) {
    throw NumericalError("the mass matrix is not positive definite");
  }
  ss_.A.setZero(2 * nc, 2 * nc);
  ss_.A.topRightCorner(nc, nc).setIdentity();
  ss_.A.bottomLeftCorner(nc, nc) = -llt.solve(stiffness_);
  ss_.A.bottomRightCorner(nc, nc) = -llt.solve(damping_);
  ss_.B.setZero(2 * nc, 1);
  ss_.B.bottomRows(nc) = llt.solve(Eigen::VectorXd::Unit(nc, 0));
  ss_.C.setZero(kNumOutputs, 2 * nc);
  ss_.C(static_cast<int>(Output::HubAngle), 0) = 1.0;
  ss_.C(static_cast<int>(Output::HubVelocity), nc) = 1.0;
  ss_.C.block(static_cast<int>(Output::TipDeflection), 1, 1, n) = tip.transpose();
  ss_.C(static_cast<int>(Output::TipDisplacement), 0) = L;
  ss_.C.block(static_cast<int>(Output::TipDisplacement), 1, 1, n) = tip.transpose();
  ss_.D.setZero(kNumOutputs, 1);
}

}  // namespace flexarm
