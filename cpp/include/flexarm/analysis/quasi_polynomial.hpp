#pragma once
/// @file
/// A linear plant closed by one single-input single-output loop with one delay, and its
/// characteristic quasi-polynomial Delta(s, tau) = P(s) + Q(s) e^{-s tau} (paper Eq. (10)-(11);
/// docs/delay-stability.md, Eq. (D1)-(D4)).

#include <Eigen/Core>
#include <complex>

namespace flexarm {

class AmmModel;

/// x'(t) = A x(t) + b u(t),  u(t) = -f^T x(t) - h^T x(t - tau)        (docs, Eq. (D1))
///
/// With A_P = A - b f^T (the loop without its delayed part):
///   P(s) = det(sI - A_P),  Q(s) = h^T adj(sI - A_P) b,  Delta = P + Q e^{-s tau}  (Eq. (D2))
/// and Delta = P (1 + G e^{-s tau}) with G(s) = h^T (sI - A_P)^{-1} b (Eq. (D3)).
/// The paper's DFS law u = -k (theta(t) - theta(t - tau)) is f = k e_theta, h = -k e_theta.
/// All vectors have n = A.rows() entries. Build one with the functions below, which check it.
struct DelayLoop {
  Eigen::MatrixXd A;  ///< n x n plant matrix
  Eigen::VectorXd b;  ///< plant input vector
  Eigen::VectorXd f;  ///< instantaneous feedback row (may be zero)
  Eigen::VectorXd h;  ///< delayed feedback row (non-zero)

  int size() const noexcept { return static_cast<int>(A.rows()); }
  /// A_P = A - b f^T.
  Eigen::MatrixXd undelayed_matrix() const { return A - b * f.transpose(); }
  /// A_P - b h^T: the loop at tau = 0, whose eigenvalues are the roots of P + Q.
  Eigen::MatrixXd zero_delay_matrix() const { return A - b * (f + h).transpose(); }
};

/// The output-feedback law u = -(kp y(t) + kd y'(t)) - g y(t - tau) with y = c^T x, where
/// y' = c^T A x is the derivative of the measured output (the hub velocity for y = theta).
struct DelayedOutputFeedback {
  double kp = 0.0;  ///< proportional gain on y(t)
  double kd = 0.0;  ///< derivative gain on y'(t) (needs c^T b = 0)
  double g = 0.0;   ///< gain on the delayed output y(t - tau), non-zero
};

/// Checks sizes and finiteness of a loop and that h != 0.
/// @throws InvalidArgument naming the bad field.
void validate(const DelayLoop& loop);

/// The loop of plant (A, b, c) under `law`: f = kp c + kd A^T c, h = g c.
/// @throws InvalidArgument for mismatched sizes, non-finite entries or gains, g = 0 (no
/// delayed loop), c = 0, or kd != 0 with c^T b != 0 (y' would depend on u).
DelayLoop delay_loop(const Eigen::Ref<const Eigen::MatrixXd>& A,
                     const Eigen::Ref<const Eigen::VectorXd>& b,
                     const Eigen::Ref<const Eigen::VectorXd>& c, const DelayedOutputFeedback& law);

/// The paper's DFS loop on the model: u = -k (theta(t) - theta(t - tau)) (paper Sec. 4.1,
/// the law of DelayedFeedbackController), i.e. kp = k, kd = 0, g = -k on y = theta.
/// @throws InvalidArgument if k is 0 or not finite.
DelayLoop dfs_delay_loop(const AmmModel& model, double k);

/// A loop whose quasi-polynomial is P(s) + Q(s) e^{-s tau} for the given real coefficients,
/// highest power first: a scaled controllable-canonical realisation of 1/P and Q/P
/// (docs, Eq. (D5)). Leading zeros of Q are dropped.
/// @throws InvalidArgument if P has degree < 1 or a zero leading coefficient, Q is zero
/// (no delayed loop), deg Q >= deg P (a neutral, not a retarded, equation) or a coefficient
/// is not finite.
DelayLoop delay_loop_from_coefficients(const Eigen::Ref<const Eigen::VectorXd>& P,
                                       const Eigen::Ref<const Eigen::VectorXd>& Q);

/// Coefficients of P (monic, n + 1 entries) and Q (n entries), highest power first.
struct QuasiPolynomial {
  Eigen::VectorXd P;
  Eigen::VectorXd Q;
  double radius = 1.0;  ///< rho, rad/s, of the interpolation circle |s| = rho (Eq. (D4))
};

/// The coefficients of P and Q of a loop, by interpolation on the circle |s| = rho with the
/// FFT nodes s_m = rho e^{2 pi i m / (n + 1)}: P(s_m) from an LU factorisation of
/// s_m I - A_P, Q(s_m) = P(s_m) G(s_m) from the same factorisation, then an inverse DFT
/// (docs, Eq. (D4)). rho is the geometric mean of the non-zero |eigenvalues| of A_P, so the
/// scaled coefficients p_j rho^j are balanced; each scaled coefficient is then accurate to
/// a few eps times the largest one (measured in tests for up to 10 modes, 22 states).
/// @throws InvalidArgument for an invalid loop.
QuasiPolynomial characteristic_coefficients(const DelayLoop& loop);

/// The characteristic function at one point.
struct CharacteristicValue {
  std::complex<double> delta_over_p;  ///< Delta(s, tau) / P(s) = 1 + G(s) e^{-s tau}
  std::complex<double> g;             ///< G(s) = Q(s) / P(s)
  /// |Delta| / (|P| + |Q e^{-s tau}|) = |1 + G e^{-s tau}| / (1 + |G e^{-s tau}|), in [0, 1]:
  /// the relative residual the analysis reports (1 where s is an eigenvalue of A_P).
  double relative_residual = 1.0;
};

/// Evaluates Eq. (D3) at s through an LU factorisation of sI - A_P (no polynomial
/// coefficients involved). @throws InvalidArgument for an invalid loop, tau < 0 or a
/// non-finite s.
CharacteristicValue characteristic_value(const DelayLoop& loop, std::complex<double> s, double tau);

}  // namespace flexarm
