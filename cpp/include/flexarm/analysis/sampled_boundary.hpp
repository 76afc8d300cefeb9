#pragma once
/// @file
/// The sampled loop's stability boundary in the gain, exactly, at a fixed delay of d samples
/// (docs/delay-stability.md, Sec. 5): the discrete counterpart of the crossing analysis.
///
/// For the family u_k = -k (f1^T x_k + h1^T x_{k-d}) on x_{k+1} = Phi x_k + Gamma u_k the
/// roots z of the lifted loop (sampled_delay_loop.hpp) other than the eigenvalues of Phi are
/// those of 1 + k G_d(z), G_d(z) = (f1 + z^-d h1)^T (zI - Phi)^-1 Gamma. A root is on the unit
/// circle, z = e^{jw}, exactly when G_d(e^{jw}) is real and k = -1/G_d(e^{jw}): the crossing
/// gains are found from the sign changes of Im G_d(e^{jw}) on [0, pi], and
/// between two consecutive crossing gains the number of roots outside the circle does not
/// change, so one spectral radius per interval classifies every gain in it.

#include <Eigen/Core>
#include <vector>

#include "flexarm/analysis/sampled_delay_loop.hpp"

namespace flexarm {

/// The sampled loop's crossings and stable gain intervals at one delay.
struct SampledGainBoundary {
  int delay_samples = 0;  ///< d
  /// Gains k (sorted) at which a root is on the unit circle, with 0 (where the loop is open)
  /// always among them; the roots pass z = e^{+-j omega}.
  std::vector<double> crossing_gains;
  std::vector<double> crossing_omegas;  ///< omega, rad/sample in [0, pi], one per gain
  /// Interval i runs from edges[i] to edges[i + 1] (the crossing gains inside [k_lo, k_hi],
  /// with k_lo and k_hi at the ends); stable[i] from its spectral radius at its middle.
  std::vector<double> edges;
  std::vector<bool> stable;
  std::vector<double> radius;  ///< the spectral radius at each interval's middle

  /// Whether the loop is stable at gain k in [k_lo, k_hi] (on a crossing: the interval above).
  bool stable_at(double k) const;
};

/// The boundary for gains in [k_lo, k_hi] (k_lo < k_hi, finite; both signs allowed).
/// @param A, b the plant (n x n, n); @param f1, h1 the family's rows (n); @param zoh its
/// exact discretisation (zoh_discretize(A, b, T)); @param d the delay in samples, >= 1.
/// @throws InvalidArgument for sizes that disagree, non-finite input, d < 1, a bad range or
/// h1 = 0.
SampledGainBoundary sampled_gain_boundary(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                          const Eigen::Ref<const Eigen::VectorXd>& b,
                                          const Eigen::Ref<const Eigen::VectorXd>& f1,
                                          const Eigen::Ref<const Eigen::VectorXd>& h1,
                                          const ZohDiscretization& zoh, int d, double k_lo,
                                          double k_hi);

}  // namespace flexarm
