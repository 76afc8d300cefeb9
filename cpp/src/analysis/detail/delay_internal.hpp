#pragma once
// Private pieces of the crossing analysis and the collocation shared by the analysis sources.

#include <complex>
#include <vector>

#include "flexarm/analysis/delay_stability.hpp"
#include "flexarm/analysis/sampled_delay_loop.hpp"
#include "prepared_loop.hpp"

namespace flexarm::detail {

struct RawCrossing {
  double omega = 0.0;
  double beta = 0.0;
  int direction = 0;
  std::complex<double> z;  // G'(jw) / G(jw)
};

// Crossing frequencies by decreasing w (Eq. (D6)-(D8)).
std::vector<RawCrossing> crossing_frequencies(const PreparedLoop& p, double axis_tolerance);

// Re ds/dtau at (j w, tau) (Eq. (D8)).
double root_speed(const RawCrossing& c, double tau);

// Eq. (D11): M = ceil(1.5 w_max tau) + 20, in [20, 400].
int auto_nodes(double omega_max, double tau);

RootsResult rightmost(const PreparedLoop& p, double tau, int nodes, const RootOptions& o);

// rightmost() with the nodes raised until Eq. (D11) holds for the largest |s| returned.
RootsResult rightmost_adaptive(const PreparedLoop& p, double tau, int nodes, const RootOptions& o);

CrossingAnalysis crossings(const PreparedLoop& p, const QuasiPolynomial& coeffs,
                           const CrossingOptions& options);

// Spectral radius of the lifted sampled loop (Eq. (D14)) with the persistent z = 1 deflated
// (null: the null space of A_P - b h^T in the loop's coordinates); its eigenvalues by
// decreasing modulus if `eigenvalues` is given.
double sampled_radius(const DelayLoop& loop, const ZohDiscretization& zoh,
                      const Eigen::MatrixXd& null, int d, Eigen::VectorXcd* eigenvalues, int c = 0);

}  // namespace flexarm::detail
