#pragma once
/// @file
/// The loop that actually runs: sampled at rate fs with a zero-order hold and a delay of d
/// whole samples, exactly as simulate() runs it (u_k from x(t_k), held over [t_k, t_k+1)),
/// discretised exactly (docs/delay-stability.md, Sec. 5).

#include <Eigen/Core>
#include <vector>

#include "flexarm/analysis/quasi_polynomial.hpp"

namespace flexarm {

/// x_{k+1} = Phi x_k + Gamma u_k over one period T with u held (Eq. (D13)).
struct ZohDiscretization {
  Eigen::MatrixXd Phi;    ///< e^{A T}, n x n
  Eigen::VectorXd Gamma;  ///< int_0^T e^{A r} dr b, n
  double period = 0.0;    ///< T, s
};

/// Phi and Gamma from one matrix exponential of the augmented matrix [A b; 0 0] T.
/// @throws InvalidArgument if the sizes disagree, an entry is not finite or T is not > 0.
ZohDiscretization zoh_discretize(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                 const Eigen::Ref<const Eigen::VectorXd>& b, double period);

/// The lifted closed-loop matrix L (n + d + c square) of z_k = [x_k; w_{k-1}; ...; w_{k-d};
/// v_{k-1}; ...; v_{k-c}] with w_j = h^T x_j, the command v_k = -f^T x_k - w_{k-d} and the
/// applied torque u_k = v_{k-c} (c = 0: u_k = v_k): z_{k+1} = L z_k (Eq. (D14), (D15)). For
/// DFS, w_j = -k theta_j and v_k = -k (theta_k - theta_{k-d}), the law of
/// DelayedFeedbackController; c is the loop's computation delay (Actuator::delay_samples).
/// @throws InvalidArgument for an invalid loop, a size mismatch, d < 1 or c < 0.
Eigen::MatrixXd lifted_loop_matrix(const DelayLoop& loop, const ZohDiscretization& zoh, int d,
                                   int c = 0);

struct SampledOptions {
  double rate_hz = 1000.0;  ///< fs, Hz
  /// Largest d scanned for the largest stable delay; 0: until the first unstable d after the
  /// first stable run, at most max(d + 1, 4 fs tau_1 + 10) and 1000 (tau_1: the first
  /// destabilising critical delay of the continuous loop).
  int max_delay_samples = 0;
  /// c, whole periods between measurement and actuation (Eq. (D15)); 0: none, as the paper.
  int computation_delay_samples = 0;
};

struct SampledLoopResult {
  double rate_hz = 0.0;
  int delay_samples = 0;  ///< d analysed
  int computation_delay_samples = 0;  ///< c analysed
  /// Eigenvalues of L without the persistent eigenvalue z = 1 (deflated), by decreasing |z|.
  Eigen::VectorXcd eigenvalues;
  double spectral_radius = 0.0;   ///< max |z| over `eigenvalues`
  int persistent_unit_roots = 0;  ///< z = 1 for every d: the sampled image of s = 0
  bool stable = false;            ///< spectral_radius < 1
  /// Spectral radius for d = 1, 2, ..., as far as the scan went.
  std::vector<double> radius_by_delay;
  /// The end of the first run of stable d starting at d = 1 (0 if d = 1 is unstable).
  int max_stable_delay_samples = 0;
  /// True if the scan stopped at its limit while still stable: max_stable_delay_samples is
  /// then only a lower bound.
  bool max_stable_is_lower_bound = false;
};

/// The sampled loop at d samples (its eigenvalues and spectral radius) and the scan for the
/// largest stable d (docs, Sec. 5).
/// @throws InvalidArgument for an invalid loop, d < 1 or a bad option.
/// @throws NumericalError if an eigenvalue iteration fails.
SampledLoopResult analyze_sampled_loop(const DelayLoop& loop, int delay_samples,
                                       const SampledOptions& options = {});

/// Spectral radius of L without the persistent z = 1 (the number the scan and the charts use).
double sampled_spectral_radius(const DelayLoop& loop, const ZohDiscretization& zoh, int d,
                               int c = 0);

/// The spectral radius of the loop sampled at `rate_hz` with d samples of delay and c of
/// computation delay: analyze_sampled_loop(loop, d, {rate_hz, 0, c}).spectral_radius, the same
/// number from the same arithmetic, without the sorted eigenvalues and the scan over d (six
/// times the work for the paper's loop). The pre-run check of flexarm.simulation.run needs only
/// this.
/// @throws InvalidArgument for an invalid loop, d < 1, c < 0 or a rate that is not > 0.
/// @throws NumericalError if the eigenvalue iteration fails.
double sampled_spectral_radius(const DelayLoop& loop, int delay_samples, double rate_hz,
                               int computation_delay_samples = 0);

}  // namespace flexarm
