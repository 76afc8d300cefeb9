#pragma once
// Private: the definitions of the nonlinear model's kernels (nonlinear_kernels.hpp), included
// only by the units that instantiate them (nonlinear_kernels_*.cpp).

#include <Eigen/Core>
#include <cmath>
#include <limits>

#include "nonlinear_kernels.hpp"

namespace flexarm::detail {

using KernelData = NonlinearKernelData;

/// The generalised forces of Eq. (6.8) except the hub torque, and the Schur complement.
template <int N>
struct Forces {
  using Vec = Eigen::Matrix<double, N, 1>;
  double f0;     // hub row, without u
  Vec fq;        // beam rows
  double schur;  // J(q) - m0^T M_qq^-1 m0
};

template <int N>
Forces<N> forces(const KernelData& d, const double* xs) {
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;
  using Dmat = Eigen::Matrix<double, N + 1, N + 1>;
  const double theta = xs[0];
  const Eigen::Map<const Vec> q(xs + 1);
  const double theta_dot = xs[N + 1];
  const Eigen::Map<const Vec> q_dot(xs + N + 2);
  const Eigen::Map<const Mat> H(d.H), Kqq(d.Kqq);
  const Eigen::Map<const Dmat> D(d.D);

  const Vec Hq = H * q;
  Forces<N> out;
  out.schur = d.schur0 + q.dot(Hq);
  // Eq. (6.8): Coriolis on the hub, centrifugal on the beam, elastic and damping forces.
  out.f0 = -2.0 * theta_dot * Hq.dot(q_dot) - D(0, 0) * theta_dot -
           D.template block<1, N>(0, 1).transpose().dot(q_dot);
  out.fq = theta_dot * theta_dot * Hq - Kqq * q - D.template block<N, 1>(1, 0) * theta_dot -
           D.template block<N, N>(1, 1) * q_dot;
  if (d.g != 0.0) {  // Eq. (6.9)
    const Eigen::Map<const Mat> Ks(d.Ks);
    const Eigen::Map<const Vec> s(d.s);
    const double c = std::cos(theta), sn = std::sin(theta);
    const Vec Ksq = Ks * q;
    out.f0 -= d.g * (c * (d.S0 - 0.5 * q.dot(Ksq)) - sn * s.dot(q));
    out.fq += d.g * (sn * Ksq - c * s);
  }
  return out;
}

template <int N>
bool NonlinearKernels<N>::rhs(const KernelData& d, const double* xs, double u, double w,
                              double* xd) noexcept {
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;
  Forces<N> f = forces<N>(d, xs);
  if (w != 0.0) {  // the tip force, to first order in the deflection as in the linear model
    f.f0 += d.L * w;
    f.fq += w * Eigen::Map<const Vec>(d.tip);
  }
  Eigen::Map<Vec> q_dot_out(xd + 1), q_ddot(xd + N + 2);
  if (!(f.schur > 0.0)) {
    for (int i = 0; i < 2 * (N + 1); ++i) xd[i] = std::numeric_limits<double>::quiet_NaN();
    return false;
  }
  const Eigen::Map<const Mat> P(d.P);
  const Eigen::Map<const Vec> r(d.r);
  // Block elimination of M(q) Q'' = F with the constant M_qq^-1 (Eq. (6.8)).
  const double theta_ddot = (f.f0 + u - r.dot(f.fq)) / f.schur;
  xd[0] = xs[N + 1];
  q_dot_out = Eigen::Map<const Vec>(xs + N + 2);
  xd[N + 1] = theta_ddot;
  q_ddot = P * f.fq - r * theta_ddot;
  return true;
}

template <int N>
void NonlinearKernels<N>::prescribed(const KernelData& d, const double* xb, double theta,
                                     double theta_dot, double theta_ddot, double* xbd) noexcept {
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;
  // The beam rows of Eq. (6.8) with theta, theta', theta'' given (Eq. (6.10)).
  Eigen::Matrix<double, 2 * (N + 1), 1> xs;
  xs(0) = theta;
  xs.template segment<N>(1) = Eigen::Map<const Vec>(xb);
  xs(N + 1) = theta_dot;
  xs.template segment<N>(N + 2) = Eigen::Map<const Vec>(xb + N);
  const Forces<N> f = forces<N>(d, xs.data());
  const Eigen::Map<const Mat> P(d.P);
  const Eigen::Map<const Vec> m0(d.m0);
  Eigen::Map<Vec> q_dot_out(xbd), q_ddot(xbd + N);
  q_dot_out = Eigen::Map<const Vec>(xb + N);
  q_ddot = P * (f.fq - m0 * theta_ddot);
}

}  // namespace flexarm::detail
