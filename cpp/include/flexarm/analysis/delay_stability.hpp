#pragma once
/// @file
/// Stability of a single-delay loop as a function of the delay (paper Sec. 4.1, Eq. (12)-(15)):
/// crossing frequencies, critical delays and crossing directions, the delay intervals of
/// stability, and the rightmost characteristic roots by a Chebyshev collocation of the
/// infinitesimal generator refined by Newton (docs/delay-stability.md, Sec. 2-4).

#include <Eigen/Core>
#include <complex>
#include <limits>
#include <vector>

#include "flexarm/analysis/quasi_polynomial.hpp"

namespace flexarm {

/// One crossing frequency: a positive root of |P(j w)|^2 - |Q(j w)|^2 (paper Eq. (13)).
struct Crossing {
  double omega = 0.0;  ///< w, rad/s
  /// beta in [0, 2 pi) with e^{-j beta} = -P(j w) / Q(j w) (paper Eq. (14)), rad.
  double beta = 0.0;
  /// +1 if the pair of roots at +-j w moves into the right half-plane as tau increases
  /// (Re ds/dtau > 0), -1 if it moves back, 0 if it only touches the axis (docs, Eq. (D8)).
  /// The same at every tau_k of this w.
  int direction = 0;
  /// tau_k = (beta + 2 k pi) / w, k = 0, 1, ... up to the analysis horizon (paper Eq. (15)),
  /// s. Always holds at least tau_0.
  std::vector<double> delays;
  /// Re ds/dtau at each of `delays`, 1/s^2.
  std::vector<double> root_speeds;
};

/// How the root at s = 0 behaves (docs, Sec. 2.3). When P(0) + Q(0) = 0, s = 0 is a root
/// for every tau (the free hub under DFS: the plant integrates and DFS has no proportional
/// action at DC); it is reported here and left out of every count of unstable roots.
struct ZeroRoot {
  int persistent = 0;                  ///< roots at s = 0 for every tau > 0 (0 or 1)
  int multiplicity_at_zero_delay = 0;  ///< algebraic multiplicity of s = 0 in P + Q
  /// ds/dtau at tau = 0+ of the second root that leaves s = 0 when the multiplicity at
  /// tau = 0 is 2 (real; < 0: it moves into the left half-plane), 1/s^2. 0 otherwise.
  double departure_speed = 0.0;
  /// tau* > 0 at which a real root passes through s = 0 (multiplicity 1 at tau = 0), s;
  /// infinity if none.
  double crossing_delay = std::numeric_limits<double>::infinity();
  int crossing_direction = 0;  ///< +1 into the right half-plane at tau*, -1 out
};

/// A critical delay in increasing order, with the count of unstable roots just after it.
struct DelayEvent {
  double tau = 0.0;        ///< s
  double omega = 0.0;      ///< rad/s (0 for the real crossing through s = 0)
  int direction = 0;       ///< +1 / -1 / 0 as in Crossing
  int unstable_after = 0;  ///< roots with Re s > 0 for tau just above `tau`
};

/// An open delay interval (lower, upper) in which every root other than the persistent
/// s = 0 has Re s < 0; upper = infinity if it never ends.
struct DelayInterval {
  double lower = 0.0;  ///< s
  double upper = 0.0;  ///< s
};

struct CrossingAnalysis {
  std::vector<Crossing> crossings;  ///< by decreasing w
  ZeroRoot zero_root;
  int unstable_at_zero_delay = 0;  ///< roots of P + Q with Re s > 0 (tau = 0)
  int unstable_just_after_zero =
      0;                           ///< the same for tau -> 0+ (roots on the axis at tau = 0 moved)
  std::vector<DelayEvent> events;  ///< every critical delay up to `horizon`, sorted
  std::vector<DelayInterval> stable_intervals;
  /// Delays were followed up to here; beyond it the count of unstable roots exceeds twice
  /// the number of crossing frequencies and can never return to zero (docs, Sec. 2.4), s.
  double horizon = 0.0;
};

/// Tolerances of the crossing analysis (docs, Sec. 2.5).
struct CrossingOptions {
  /// Report delays at least up to this value (s); 0: only up to where stability is decided.
  double tau_max = 0.0;
  /// A Hamiltonian eigenvalue lambda is a candidate crossing when
  /// |Re lambda| <= axis_tolerance * |lambda|; it is then polished by Newton.
  double axis_tolerance = 1e-6;
};

/// The crossing analysis of paper Sec. 4.1, done in state space: the crossing frequencies are
/// the imaginary eigenvalues of the Hamiltonian matrix H = [A_P, b b^T; -h h^T, -A_P^T]
/// (docs, Eq. (D6); its eigenvalues are the roots of P(s)P(-s) - Q(s)Q(-s), Eq. (13) at
/// s = j w), each polished by Newton on log|G(j w)| = 0; beta from Eq. (14); directions from
/// the sign of Im(G'/G) (Eq. (D8)); the start count from the eigenvalues of A_P - b h^T.
/// @throws InvalidArgument for an invalid loop or option.
/// @throws NumericalError if the zero root is degenerate (multiplicity > 2 at tau = 0, or P and
/// Q both vanish at 0), or the count of unstable roots becomes negative (a missed crossing).
CrossingAnalysis analyze_crossings(const DelayLoop& loop, const CrossingOptions& options = {});

/// One characteristic root.
struct CharacteristicRoot {
  std::complex<double> s;         ///< after Newton, 1/s
  std::complex<double> spectral;  ///< the collocation estimate Newton started from, 1/s
  double residual = 1.0;          ///< relative residual |Delta| / (|P| + |Q e^{-s tau}|) at s
  int iterations = 0;
  /// residual <= RootOptions::residual_tolerance. A root that did not converge keeps its
  /// collocation estimate in `s`; it is reported only if it lies right of every converged
  /// root (it may then decide stability), otherwise dropped as an unresolved eigenvalue of the
  /// discretisation.
  bool converged = false;
};

struct RootOptions {
  int count = 6;  ///< roots returned (upper half-plane representatives, Im s >= 0)
  /// Chebyshev nodes M; 0: automatic, M = ceil(1.5 w tau) + 20 in [20, 400] with w the
  /// largest crossing frequency, raised until w covers every |s| returned (docs, Eq. (D11)).
  int nodes = 0;
  double residual_tolerance = 1e-10;  ///< stated residual a Newton-refined root must reach
  int max_iterations = 40;
};

struct RootsResult {
  double tau = 0.0;  ///< s
  int nodes = 0;     ///< M used
  /// Rightmost roots other than the persistent s = 0, by decreasing real part, Im s >= 0
  /// (conjugates implied).
  std::vector<CharacteristicRoot> roots;
  int persistent_zero_roots = 0;   ///< removed by deflation before the eigenvalue solve
  double spectral_abscissa = 0.0;  ///< max Re over all roots but the persistent one, 1/s
};

/// The rightmost characteristic roots at tau (docs, Sec. 3): the infinitesimal generator of
/// x' = A_P x - b h^T x(t - tau) discretised by Chebyshev collocation on M + 1 nodes of
/// [-tau, 0] (Breda, Maset & Vermiglio 2005), reduced exactly to n + M unknowns because the
/// delayed term has rank one (Eq. (D10)); the persistent zero root deflated with its known
/// eigenvector; the rightmost eigenvalues refined by Newton on Delta(s, tau) (Eq. (D12)).
/// tau = 0 is allowed (the roots of P + Q).
/// @throws InvalidArgument for an invalid loop, tau < 0 or not finite, a bad option.
/// @throws NumericalError if the eigenvalue iteration fails.
RootsResult rightmost_roots(const DelayLoop& loop, double tau, const RootOptions& options = {});

/// Newton on Delta(s, tau) = det(sI - A_P + b h^T e^{-s tau}) from s0:
/// s <- s - 1 / tr(M(s)^{-1} M'(s)) (Eq. (D12)), until the step is below 1e-15 |s| or
/// the residual stops decreasing. @throws InvalidArgument for an invalid loop or tau < 0.
CharacteristicRoot newton_root(const DelayLoop& loop, std::complex<double> s0, double tau,
                               const RootOptions& options = {});

/// Everything about one loop: the crossing analysis and the rightmost roots at tau.
struct DelayStabilityResult {
  QuasiPolynomial coefficients;
  CrossingAnalysis crossings;
  RootsResult roots;
  /// tau lies inside a stable interval (strictly), from the crossing analysis.
  bool stable = false;
  /// spectral_abscissa < -1e-9 rho (rho: the loop's frequency scale), from the collocation +
  /// Newton roots: the second, independent verdict; `stable == stable_by_roots` unless tau is
  /// within rounding of a critical delay. At tau = 0 under DFS both are false: s = 0 is then a
  /// double root (u = 0, the free hub drifts).
  bool stable_by_roots = false;
};

/// analyze_crossings + rightmost_roots at tau + characteristic_coefficients.
/// @throws as those do.
DelayStabilityResult analyze_delay_stability(const DelayLoop& loop, double tau,
                                             const CrossingOptions& crossing_options = {},
                                             const RootOptions& root_options = {});

}  // namespace flexarm
