#pragma once
// Private to the nonlinear model (cpp/src/model): the fixed-size kernels of its right-hand
// side, one per number of modes 1..NonlinearModel::kMaxModes. Their definitions are in
// nonlinear_kernels_impl.hpp, instantiated in nonlinear_kernels_*.cpp by ranges of n, so that
// the sizes compile in parallel (each size is a fully unrolled fixed-size Eigen kernel; all ten
// in one unit were the slowest compile of the build). Not installed.

namespace flexarm::detail {

/// Everything the kernels read, as raw column-major arrays of the model's matrices.
struct NonlinearKernelData {
  const double* H;    // n x n, Eq. (6.5)
  const double* Kqq;  // n x n
  const double* D;    // (n+1) x (n+1)
  const double* P;    // n x n, M_qq^-1
  const double* m0;   // n
  const double* r;    // n, M_qq^-1 m0
  const double* Ks;   // n x n, Eq. (6.9)
  const double* s;    // n
  const double* tip;  // n, phi(L): the tip force's generalised force [L, phi(L)] (Eq. (7.1))
  double schur0, S0, g, L;
};

/// The kernels for N modes (2 (N + 1) states); nonlinear_model.cpp reads them through a table
/// indexed by n - 1.
template <int N>
struct NonlinearKernels {
  /// x' of Eq. (6.8) at xs with hub torque u and tip force w; false (and x' NaN) where the
  /// hub's Schur complement is not positive.
  static bool rhs(const NonlinearKernelData& d, const double* xs, double u, double w,
                  double* xd) noexcept;
  /// The beam's states' derivative with the hub's motion prescribed (Eq. (6.10)).
  static void prescribed(const NonlinearKernelData& d, const double* xb, double theta,
                         double theta_dot, double theta_ddot, double* xbd) noexcept;
};

}  // namespace flexarm::detail
