#pragma once
/// @file
/// Private to the analysis sources (sampled_boundary.cpp, stability_chart.cpp): the sampled
/// loop's frequency response on a grid shared by the delays of a chart.

#include <Eigen/Core>
#include <complex>
#include <utility>
#include <vector>

#include "flexarm/analysis/sampled_boundary.hpp"
#include "flexarm/analysis/sampled_delay_loop.hpp"

namespace flexarm {

namespace detail {

/// The frequency response of (zI - Phi)^-1 Gamma seen through f1 and h1 on a grid of
/// z = e^{jw} fine enough for every delay up to d_max (the expensive part, shared by the
/// delays of a chart), and the crossing search on it.
class SampledResponse {
 public:
  SampledResponse(const Eigen::Ref<const Eigen::MatrixXd>& A,
                  const Eigen::Ref<const Eigen::VectorXd>& b,
                  const Eigen::Ref<const Eigen::VectorXd>& f1,
                  const Eigen::Ref<const Eigen::VectorXd>& h1, const ZohDiscretization& zoh,
                  int d_max);
  SampledGainBoundary boundary(int d, double k_lo, double k_hi) const;

 private:
  /// (f1, h1)^T (e^{jw} I - Phi)^-1 Gamma by one complex solve.
  std::pair<std::complex<double>, std::complex<double>> response(double w) const;
  /// G_d(e^{jw}) from the two responses.
  static std::complex<double> loop_gain(std::pair<std::complex<double>, std::complex<double>> r,
                                        double w, int d);
  Eigen::MatrixXd A_;
  Eigen::MatrixXcd Phi_;
  Eigen::VectorXd b_, f1_, h1_;
  Eigen::VectorXcd Gamma_;
  const ZohDiscretization* zoh_;
  std::vector<double> w_;
  std::vector<std::pair<std::complex<double>, std::complex<double>>> r_;  ///< on w_
};

}  // namespace detail

}  // namespace flexarm
