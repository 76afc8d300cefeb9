#include "flexarm/control/riccati.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <string>
#include <vector>

namespace flexarm {

namespace {

using Eigen::Index;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;
using Complex = std::complex<double>;
using MatrixRef = Eigen::Ref<const MatrixXd>;

constexpr double kEps = std::numeric_limits<double>::epsilon();

/// sqrt(a^2 + b^2 + c^2), with std::hypot's care for over- and underflow only where needed.
inline double norm3(double a, double b, double c = 0.0) {
  const double r = std::sqrt(a * a + b * b + c * c);
  if (r > 1e-150 && r < 1e150) return r;
  return std::hypot(std::hypot(a, b), c);
}
// Relative asymmetry of Q and R accepted as rounding (then removed).
constexpr double kSymmetryTolerance = 1e-10;

std::string format_complex(Complex z) {
  std::string s = detail::format_number(z.real());
  if (z.imag() != 0.0) {
    s += (z.imag() < 0.0 ? " - " : " + ") + detail::format_number(std::abs(z.imag())) + "j";
  }
  return s;
}

std::string format_shape(Index rows, Index cols) {
  return std::to_string(rows) + " x " + std::to_string(cols);
}

double norm1(const MatrixXd& M) {
  return M.size() == 0 ? 0.0 : M.cwiseAbs().colwise().sum().maxCoeff();
}

void require_shape(const char* name, const MatrixRef& M, Index rows, Index cols,
                   const char* reason) {
  if (M.rows() != rows || M.cols() != cols) {
    throw InvalidArgument(std::string(name) + " must be " + format_shape(rows, cols) + " (" +
                          reason + "), got " + format_shape(M.rows(), M.cols()));
  }
}

void require_finite(const char* name, const MatrixRef& M) {
  for (Index j = 0; j < M.cols(); ++j) {
    for (Index i = 0; i < M.rows(); ++i) {
      if (!std::isfinite(M(i, j))) {
        throw InvalidArgument(std::string(name) + "[" + std::to_string(i) + ", " +
                              std::to_string(j) + "] must be finite, got " +
                              detail::format_number(M(i, j)));
      }
    }
  }
}

MatrixXd symmetrized(const char* name, const MatrixRef& M) {
  const double asymmetry = (M - M.transpose()).norm();
  if (asymmetry > kSymmetryTolerance * M.norm()) {
    throw InvalidArgument(std::string(name) + " must be symmetric, got ||" + name + " - " + name +
                          "^T||_F / ||" + name + "||_F = " +
                          detail::format_number(asymmetry / M.norm()) + "; pass (" + name +
                          " + " + name + "^T) / 2 if the asymmetry is intended to vanish");
  }
  return 0.5 * (M + M.transpose());
}

void check_sizes(const MatrixRef& A, const MatrixRef& B, const MatrixRef& Q, const MatrixRef& R,
                 const std::optional<MatrixXd>& N) {
  if (A.rows() == 0 || A.rows() != A.cols()) {
    throw InvalidArgument("A must be square and non-empty (n x n), got " +
                          format_shape(A.rows(), A.cols()));
  }
  const Index n = A.rows();
  if (B.rows() != n || B.cols() == 0) {
    throw InvalidArgument("B must have n = " + std::to_string(n) +
                          " rows (as A) and at least one column, got " +
                          format_shape(B.rows(), B.cols()));
  }
  const Index m = B.cols();
  require_shape("Q", Q, n, n, "n x n, as A");
  require_shape("R", R, m, m, "m x m, m = columns of B");
  if (N) require_shape("N", *N, n, m, "n x m, as B");
}

/// The pieces of the residual Eq. (7) for a symmetric X.
struct Residual {
  MatrixXd K;       // m x n
  MatrixXd matrix;  // n x n, symmetric
  double relative = 0.0;
};

Residual evaluate_residual(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q,
                           const Eigen::LLT<MatrixXd>& r_llt, const MatrixXd* N,
                           const MatrixXd& X) {
  MatrixXd F = X * B;  // n x m
  if (N) F += *N;
  Residual out;
  out.K = r_llt.solve(F.transpose());
  const MatrixXd AtX = A.transpose() * X;
  const MatrixXd quadratic = F * out.K;
  out.matrix = AtX + AtX.transpose() - quadratic + Q;
  out.matrix = 0.5 * (out.matrix + out.matrix.transpose()).eval();
  const double scale = 2.0 * AtX.norm() + quadratic.norm() + Q.norm();
  out.relative = scale > 0.0 ? out.matrix.norm() / scale : 0.0;
  return out;
}

/// Smallest singular value of M for the PBH rank test, or a lower bound on it above
/// `threshold`. Cheap where sigma_min is far above the threshold (a Cholesky factorisation, else
/// the eigenvalues of the Gram matrix, whose rounding error ~eps sigma_max^2 is then
/// negligible); near or below it, a Jacobi SVD gives sigma_min accurately.
template <class Matrix>
double smallest_singular_value(const Matrix& M, double threshold) {
  Matrix gram = M.rows() <= M.cols() ? Matrix(M * M.adjoint()) : Matrix(M.adjoint() * M);
  // Cheapest first: a Cholesky factorisation of gram - tau^2 I exists iff sigma_min > tau, so
  // its success proves the rank test passed (tau is then returned as a lower bound).
  const double trace = gram.diagonal().real().sum();
  const double tau = std::max(threshold, 1e-6 * std::sqrt(std::max(trace, 0.0)));
  gram.diagonal().array() -= tau * tau;
  if (tau > 0.0 && Eigen::LLT<Matrix>(gram).info() == Eigen::Success) return tau;
  gram.diagonal().array() += tau * tau;
  const Eigen::SelfAdjointEigenSolver<Matrix> eig(gram, Eigen::EigenvaluesOnly);
  if (eig.info() == Eigen::Success) {
    const double sigma = std::sqrt(std::max(eig.eigenvalues()(0), 0.0));
    const double sigma_max = std::sqrt(std::max(eig.eigenvalues()(gram.rows() - 1), 0.0));
    if (sigma > std::max(threshold, 1e-6 * sigma_max)) return sigma;
  }
  const Eigen::JacobiSVD<Matrix> svd(M);
  return svd.singularValues()(svd.singularValues().size() - 1);
}

/// sigma_min of [top; bottom] stacked (vertical) or side by side, in real arithmetic when
/// lambda is real (the rigid-body and other real modes) and complex otherwise.
double pbh_sigma(const MatrixXd& balanced, Complex lambda, const MatrixXcd& other, bool stacked,
                 double threshold) {
  const Index n = balanced.rows();
  if (lambda.imag() == 0.0) {
    const MatrixXd shifted = balanced - lambda.real() * MatrixXd::Identity(n, n);
    const MatrixXd o = other.real();
    MatrixXd M(stacked ? n + o.rows() : n, stacked ? n : n + o.cols());
    if (stacked) M << shifted, o; else M << shifted, o;
    return smallest_singular_value(M, threshold);
  }
  const MatrixXcd shifted = balanced.cast<Complex>() - lambda * MatrixXcd::Identity(n, n);
  MatrixXcd M(stacked ? n + other.rows() : n, stacked ? n : n + other.cols());
  if (stacked) M << shifted, other; else M << shifted, other;
  return smallest_singular_value(M, threshold);
}

/// Scales the columns of W to 2-norm `target` (zero columns stay zero).
MatrixXcd normalized_columns(const MatrixXd& W, double target) {
  MatrixXcd out = W.cast<Complex>();
  for (Index j = 0; j < W.cols(); ++j) {
    const double c = W.col(j).norm();
    if (c > 0.0) out.col(j) *= target / c;
  }
  return out;
}

/// A balanced D^-1 M D, its eigenvalues and its 1-norm, for the PBH tests.
struct BalancedSpectrum {
  VectorXd d;
  MatrixXd balanced;
  VectorXcd eigenvalues;
  double scale = 1.0;   // ||D^-1 M D||_1, or 1 for M = 0
  double margin = 0.0;  // |Re lambda| within which a mode counts as on the imaginary axis

  explicit BalancedSpectrum(const MatrixXd& M) : d(detail::balancing_scaling(M)) {
    balanced = d.cwiseInverse().asDiagonal() * M * d.asDiagonal();
    const double norm = norm1(balanced);
    scale = norm > 0.0 ? norm : 1.0;
    margin = std::sqrt(kEps) * scale;
    eigenvalues = detail::eigenvalues(balanced, "A");
  }

  /// Indices of the eigenvalues with Im >= 0 that pass `select`, one per cluster closer than
  /// the margin (a rank test at one of them covers the cluster; conjugates test alike).
  template <class Select>
  std::vector<Index> representatives(Select select) const {
    std::vector<Index> out;
    for (Index k = 0; k < eigenvalues.size(); ++k) {
      const Complex lambda = eigenvalues(k);
      if (lambda.imag() < 0.0 || !select(lambda)) continue;
      bool seen = false;
      for (Index j : out) seen = seen || std::abs(eigenvalues(j) - lambda) <= margin;
      if (!seen) out.push_back(k);
    }
    return out;
  }
};

/// PBH test of (A, B) on every eigenvalue with Re >= -margin (docs/lqr.md, Sec. 4).
void check_stabilizable(const BalancedSpectrum& a, const MatrixXd& B,
                        const CareOptions& options) {
  const MatrixXcd Bb = normalized_columns(a.d.cwiseInverse().asDiagonal() * B, a.scale);
  const double margin = a.margin;
  for (Index k : a.representatives([margin](Complex z) { return z.real() >= -margin; })) {
    const Complex lambda = a.eigenvalues(k);
    const double sigma =
        pbh_sigma(a.balanced, lambda, Bb, false, 10.0 * options.rank_tolerance * a.scale) /
        a.scale;
    if (sigma <= options.rank_tolerance) {
      throw NotStabilizable(
          "(A, B) is not stabilizable: the eigenvalue " + format_complex(lambda) +
          " of A (Re >= 0, or within " + detail::format_number(margin) +
          " of it) is uncontrollable (PBH test: smallest singular value of the normalised "
          "[A - lambda I, B] is " + detail::format_number(sigma) + " <= rank_tolerance " +
          detail::format_number(options.rank_tolerance) +
          "); actuate that mode through B, or leave it out of the model");
    }
  }
}

/// PBH test of (Qt, At) on every eigenvalue on the imaginary axis (docs/lqr.md, Sec. 4).
void check_detectable_on_axis(const BalancedSpectrum& a, const MatrixXd& Qt, bool with_n,
                              const CareOptions& options) {
  const MatrixXd Qb = a.d.asDiagonal() * Qt * a.d.asDiagonal();
  const double q_norm = Qb.norm();
  const double margin = a.margin;
  for (Index k :
       a.representatives([margin](Complex z) { return std::abs(z.real()) <= margin; })) {
    const Complex lambda = a.eigenvalues(k);
    double sigma = 0.0;
    if (q_norm > 0.0) {
      const MatrixXcd Qn = (Qb * (a.scale / q_norm)).cast<Complex>();
      sigma = pbh_sigma(a.balanced, lambda, Qn, true, 10.0 * options.rank_tolerance * a.scale) /
              a.scale;
    }
    if (sigma <= options.rank_tolerance) {
      const std::string am = with_n ? "A - B R^-1 N^T" : "A";
      const std::string qm = with_n ? "Q - N R^-1 N^T" : "Q";
      throw NotDetectable(
          "(" + qm + ", " + am + ") has an undetectable mode on the imaginary axis: the "
          "eigenvalue " + format_complex(lambda) + " of " + am +
          " is not seen by the cost (PBH test: smallest singular value of the normalised [" +
          am + " - lambda I; " + qm + "] is " + detail::format_number(sigma) +
          "), so no stabilising solution exists; put weight on that mode in Q");
    }
  }
}

/// Real Schur form A = Z T Z^T: Eigen's Hessenberg reduction and the Francis double-shift QR
/// iteration of detail::hessenberg_qr; where that does not converge (its shifts can cycle on
/// nearly defective matrices, as LAPACK's can), Eigen's RealSchur, whose shift strategy differs.
/// @return false if neither converges.
bool real_schur(const MatrixXd& A, MatrixXd& T, MatrixXd* Z) {
  T = A;
  detail::hessenberg_reduce(T, Z);
  if (detail::hessenberg_qr(T, Z)) return true;
  const Eigen::RealSchur<MatrixXd> schur(A, Z != nullptr);
  if (schur.info() != Eigen::Success) return false;
  T = schur.matrixT();
  if (Z) *Z = schur.matrixU();
  return true;
}

/// Complex Schur form A = U T U^H of a real matrix: the real Schur form, then one complex
/// Givens rotation per 2 x 2 block (detail::real_to_complex_schur).
void complex_schur(const MatrixXd& A, MatrixXcd& T, MatrixXcd& U, const char* what) {
  MatrixXd H, Z;
  if (!real_schur(A, H, &Z)) {
    throw NoStabilizingSolution(std::string("the Schur (QR) iteration on ") + what +
                                " did not converge");
  }
  T = H.cast<Complex>();
  U = Z.cast<Complex>();
  detail::real_to_complex_schur(T, U);
}

}  // namespace

namespace detail {

VectorXd balancing_scaling(const MatrixRef& input) {
  const Index n = input.rows();
  MatrixXd M = input.cwiseAbs();
  VectorXd d = VectorXd::Ones(n);
  constexpr double kRadix = 2.0;
  constexpr double kMaxFactor = 0x1p+300;  // keeps the scaling far from over/underflow
  bool converged = false;
  for (int sweep = 0; sweep < 100 && !converged; ++sweep) {
    converged = true;
    for (Index i = 0; i < n; ++i) {
      double c = M.col(i).sum() - M(i, i);
      const double r = M.row(i).sum() - M(i, i);
      if (c == 0.0 || r == 0.0) continue;
      const double s = c + r;
      double f = 1.0;
      while (c < r / kRadix && d(i) * f < kMaxFactor) {
        f *= kRadix;
        c *= kRadix * kRadix;
      }
      while (c >= r * kRadix && d(i) * f > 1.0 / kMaxFactor) {
        f /= kRadix;
        c /= kRadix * kRadix;
      }
      if ((c + r) / f < 0.95 * s) {
        converged = false;
        d(i) *= f;
        M.row(i) /= f;
        M.col(i) *= f;
      }
    }
  }
  return d;
}

void hessenberg_reduce(MatrixXd& a, MatrixXd* q) {
  // LAPACK dgehd2 with the reflectors accumulated into q (dorghr), column-oriented loops.
  const Index n = a.rows();
  if (q) q->setIdentity(n, n);
  VectorXd v(n), w(n);
  for (Index k = 0; k + 2 < n; ++k) {
    const Index m = n - k - 1;  // the reflector acts on rows/columns k+1 .. n-1
    double xnorm2 = 0.0;
    for (Index r = k + 2; r < n; ++r) xnorm2 += a(r, k) * a(r, k);
    if (xnorm2 == 0.0) continue;
    const double alpha = a(k + 1, k);
    const double beta = -std::copysign(norm3(alpha, std::sqrt(xnorm2)), alpha);
    const double tau = (beta - alpha) / beta;
    const double scale = 1.0 / (alpha - beta);
    v(0) = 1.0;
    for (Index r = 1; r < m; ++r) v(r) = a(k + 1 + r, k) * scale;
    a(k + 1, k) = beta;
    for (Index r = k + 2; r < n; ++r) a(r, k) = 0.0;
    // From the left on columns k+1 .. n-1: A <- (I - tau v v^T) A.
    for (Index j = k + 1; j < n; ++j) {
      double dot = 0.0;
      for (Index r = 0; r < m; ++r) dot += v(r) * a(k + 1 + r, j);
      dot *= tau;
      for (Index r = 0; r < m; ++r) a(k + 1 + r, j) -= dot * v(r);
    }
    // From the right on all rows: A <- A (I - tau v v^T); the same for q.
    auto right = [&](MatrixXd& x) {
      w.head(n).setZero();
      for (Index c = 0; c < m; ++c) w += v(c) * x.col(k + 1 + c);
      w *= tau;
      for (Index c = 0; c < m; ++c) x.col(k + 1 + c) -= v(c) * w;
    };
    right(a);
    if (q) right(*q);
  }
}

bool hessenberg_qr(MatrixXd& h, MatrixXd* z) {
  // LAPACK dlahqr (wantt = true), 0-based; the 2 x 2 blocks are left unstandardised (no dlanv2)
  // since real_to_complex_schur triangularises them.
  const Index n = h.rows();
  if (n <= 1) return true;
  for (Index j = 0; j + 3 < n; ++j) {
    h(j + 2, j) = 0.0;
    h(j + 3, j) = 0.0;
  }
  if (n >= 3) h(n - 1, n - 3) = 0.0;
  const double ulp = kEps;
  const double smlnum = std::numeric_limits<double>::min() * (static_cast<double>(n) / ulp);
  const long itmax = 30 * std::max<long>(10, static_cast<long>(n));
  long kdefl = 0;
  Index i = n - 1;
  while (i >= 0) {
    Index l = 0;
    bool split = false;
    for (long its = 0; its <= itmax; ++its) {
      // A single small subdiagonal (Ahues and Tisseur's conservative deflation criterion).
      Index k = i;
      for (; k > l; --k) {
        const double sub = std::abs(h(k, k - 1));
        if (sub <= smlnum) break;
        double tst = std::abs(h(k - 1, k - 1)) + std::abs(h(k, k));
        if (tst == 0.0) {
          if (k - 2 >= 0) tst += std::abs(h(k - 1, k - 2));
          if (k + 1 <= n - 1) tst += std::abs(h(k + 1, k));
        }
        if (sub <= ulp * tst) {
          const double ab = std::max(sub, std::abs(h(k - 1, k)));
          const double ba = std::min(sub, std::abs(h(k - 1, k)));
          const double diff = std::abs(h(k - 1, k - 1) - h(k, k));
          const double aa = std::max(std::abs(h(k, k)), diff);
          const double bb = std::min(std::abs(h(k, k)), diff);
          const double s = aa + ab;
          if (ba * (ab / s) <= std::max(smlnum, ulp * (bb * (aa / s)))) break;
        }
      }
      l = k;
      if (l > 0) h(l, l - 1) = 0.0;
      if (l >= i - 1) {
        split = true;
        break;
      }
      ++kdefl;
      // Shifts: Francis' double shift, or an exceptional one every 10 iterations.
      double h11, h12, h21, h22;
      if (kdefl % 20 == 0) {
        const double s = std::abs(h(i, i - 1)) + std::abs(h(i - 1, i - 2));
        h11 = 0.75 * s + h(i, i);
        h12 = -0.4375 * s;
        h21 = s;
        h22 = h11;
      } else if (kdefl % 10 == 0) {
        const double s = std::abs(h(l + 1, l)) + std::abs(h(l + 2, l + 1));
        h11 = 0.75 * s + h(l, l);
        h12 = -0.4375 * s;
        h21 = s;
        h22 = h11;
      } else {
        h11 = h(i - 1, i - 1);
        h21 = h(i, i - 1);
        h12 = h(i - 1, i);
        h22 = h(i, i);
      }
      double rt1r = 0.0, rt1i = 0.0, rt2r = 0.0, rt2i = 0.0;
      const double s = std::abs(h11) + std::abs(h12) + std::abs(h21) + std::abs(h22);
      if (s != 0.0) {
        h11 /= s;
        h21 /= s;
        h12 /= s;
        h22 /= s;
        const double tr = 0.5 * (h11 + h22);
        const double det = (h11 - tr) * (h22 - tr) - h12 * h21;
        const double rtdisc = std::sqrt(std::abs(det));
        if (det >= 0.0) {  // a complex conjugate pair
          rt1r = tr * s;
          rt2r = rt1r;
          rt1i = rtdisc * s;
          rt2i = -rt1i;
        } else {  // real shifts: use the one closer to h22 twice
          rt1r = tr + rtdisc;
          rt2r = tr - rtdisc;
          rt1r = std::abs(rt1r - h22) <= std::abs(rt2r - h22) ? rt1r * s : rt2r * s;
          rt2r = rt1r;
        }
      }
      // Two consecutive small subdiagonals: where to start the double-shift sweep.
      double v[3] = {0.0, 0.0, 0.0};
      Index m = i - 2;
      for (; m >= l; --m) {
        const double h21s0 = h(m + 1, m);
        const double sm = std::abs(h(m, m) - rt2r) + std::abs(rt2i) + std::abs(h21s0);
        const double h21s = h21s0 / sm;
        v[0] = h21s * h(m, m + 1) + (h(m, m) - rt1r) * ((h(m, m) - rt2r) / sm) -
               rt1i * (rt2i / sm);
        v[1] = h21s * (h(m, m) + h(m + 1, m + 1) - rt1r - rt2r);
        v[2] = h21s * h(m + 2, m + 1);
        const double sv = std::abs(v[0]) + std::abs(v[1]) + std::abs(v[2]);
        v[0] /= sv;
        v[1] /= sv;
        v[2] /= sv;
        if (m == l) break;
        const double h00 = std::abs(h(m, m - 1)) * (std::abs(v[1]) + std::abs(v[2]));
        const double h01 =
            std::abs(v[0]) * (std::abs(h(m - 1, m - 1)) + std::abs(h(m, m)) +
                              std::abs(h(m + 1, m + 1)));
        if (h00 <= ulp * h01) break;
      }
      // The double-shift QR sweep, chasing the bulge with 3-element reflectors.
      for (Index kk = m; kk <= i - 1; ++kk) {
        const Index nr = std::min<Index>(3, i - kk + 1);
        if (kk > m) {
          for (Index r = 0; r < nr; ++r) v[r] = h(kk + r, kk - 1);
        }
        double t1 = 0.0;  // dlarfg(nr, v[0], v[1..])
        const double xnorm = nr == 3 ? norm3(v[1], v[2]) : std::abs(v[1]);
        if (xnorm != 0.0) {
          const double beta = -std::copysign(norm3(v[0], xnorm), v[0]);
          t1 = (beta - v[0]) / beta;
          const double scale = 1.0 / (v[0] - beta);
          v[1] *= scale;
          v[2] *= scale;
          v[0] = beta;
        }
        if (kk > m) {
          h(kk, kk - 1) = v[0];
          h(kk + 1, kk - 1) = 0.0;
          if (kk < i - 1) h(kk + 2, kk - 1) = 0.0;
        } else if (m > l) {
          h(kk, kk - 1) *= (1.0 - t1);
        }
        const double v2 = v[1], t2 = t1 * v2;
        if (nr == 3) {
          const double v3 = v[2], t3 = t1 * v3;
          for (Index j = kk; j < n; ++j) {
            const double sum = h(kk, j) + v2 * h(kk + 1, j) + v3 * h(kk + 2, j);
            h(kk, j) -= sum * t1;
            h(kk + 1, j) -= sum * t2;
            h(kk + 2, j) -= sum * t3;
          }
          const Index last = std::min(kk + 3, i);
          for (Index j = 0; j <= last; ++j) {
            const double sum = h(j, kk) + v2 * h(j, kk + 1) + v3 * h(j, kk + 2);
            h(j, kk) -= sum * t1;
            h(j, kk + 1) -= sum * t2;
            h(j, kk + 2) -= sum * t3;
          }
          if (z) {
            for (Index j = 0; j < n; ++j) {
              double* zc = z->data();
              const Index ld = z->rows();
              const double sum = zc[j + kk * ld] + v2 * zc[j + (kk + 1) * ld] +
                                 v3 * zc[j + (kk + 2) * ld];
              zc[j + kk * ld] -= sum * t1;
              zc[j + (kk + 1) * ld] -= sum * t2;
              zc[j + (kk + 2) * ld] -= sum * t3;
            }
          }
        } else {
          for (Index j = kk; j < n; ++j) {
            const double sum = h(kk, j) + v2 * h(kk + 1, j);
            h(kk, j) -= sum * t1;
            h(kk + 1, j) -= sum * t2;
          }
          for (Index j = 0; j <= i; ++j) {
            const double sum = h(j, kk) + v2 * h(j, kk + 1);
            h(j, kk) -= sum * t1;
            h(j, kk + 1) -= sum * t2;
          }
          if (z) {
            for (Index j = 0; j < n; ++j) {
              const double sum = (*z)(j, kk) + v2 * (*z)(j, kk + 1);
              (*z)(j, kk) -= sum * t1;
              (*z)(j, kk + 1) -= sum * t2;
            }
          }
        }
      }
    }
    if (!split) return false;
    // Rows/columns l..i (one eigenvalue, or a 2 x 2 block) have converged.
    kdefl = 0;
    i = l - 1;
  }
  return true;
}

VectorXcd eigenvalues(const MatrixRef& A, const char* what) {
  const Index n = A.rows();
  MatrixXd H;
  if (!real_schur(A, H, nullptr)) {
    throw NumericalError(std::string("the QR iteration for the eigenvalues of ") + what +
                         " did not converge");
  }
  VectorXcd out(n);
  for (Index k = 0; k < n; ++k) {
    if (k + 1 < n && H(k + 1, k) != 0.0) {  // a 2 x 2 block
      const double mid = 0.5 * (H(k, k) + H(k + 1, k + 1));
      const double p = 0.5 * (H(k, k) - H(k + 1, k + 1));
      const double disc = p * p + H(k, k + 1) * H(k + 1, k);
      const double root = std::sqrt(std::abs(disc));
      if (disc >= 0.0) {
        out(k) = mid + root;
        out(k + 1) = mid - root;
      } else {
        out(k) = Complex(mid, root);
        out(k + 1) = Complex(mid, -root);
      }
      ++k;
    } else {
      out(k) = H(k, k);
    }
  }
  return out;
}

void real_to_complex_schur(MatrixXcd& T, MatrixXcd& U) {
  const Index n = T.rows();
  for (Index m = n - 1; m >= 1; --m) {
    const double sub = T(m, m - 1).real();
    if (sub == 0.0) continue;
    // 2 x 2 block [a b; sub d] rows/columns (m-1, m): v = [lambda - d; sub] is an eigenvector
    // of lambda = (a + d) / 2 + sqrt(p^2 + b sub), p = (a - d) / 2; G = [conj(c) s; -s c],
    // c = mu / r, s = sub / r, maps it onto e_1, so G T G^H has a zero at (m, m-1).
    const Complex p = 0.5 * (T(m - 1, m - 1) - T(m, m));
    Complex root = std::sqrt(p * p + T(m - 1, m) * sub);
    if (std::real(root) * std::real(p) < 0.0) root = -root;  // no cancellation in mu
    const Complex mu = p + root;
    const double r = norm3(mu.real(), mu.imag(), sub);
    const Complex c = mu / r;
    const double s = sub / r;
    for (Index col = m - 1; col < n; ++col) {  // rows m-1, m from the left by G
      const Complex x = T(m - 1, col), y = T(m, col);
      T(m - 1, col) = std::conj(c) * x + s * y;
      T(m, col) = -s * x + c * y;
    }
    for (Index row = 0; row <= m; ++row) {  // columns m-1, m from the right by G^H
      const Complex x = T(row, m - 1), y = T(row, m);
      T(row, m - 1) = c * x + s * y;
      T(row, m) = -s * x + std::conj(c) * y;
    }
    for (Index row = 0; row < n; ++row) {
      const Complex x = U(row, m - 1), y = U(row, m);
      U(row, m - 1) = c * x + s * y;
      U(row, m) = -s * x + std::conj(c) * y;
    }
    T(m, m - 1) = 0.0;
  }
}

int reorder_schur_stable_first(MatrixXcd& T, MatrixXcd& U, int& swap_count) {
  const Index n = T.rows();
  const long max_swaps = static_cast<long>(n) * n / 4 + n;
  long swaps = 0;
  Index stable = 0;
  for (Index k = 0; k < n; ++k) {
    if (!(T(k, k).real() < 0.0)) continue;
    // Bubble T(k, k) up to position `stable` by adjacent swaps (j - 1, j).
    for (Index j = k; j > stable; --j) {
      if (++swaps > max_swaps) {
        throw NoStabilizingSolution("the Schur reordering exceeded its bound of " +
                                    std::to_string(max_swaps) + " swaps (n = " +
                                    std::to_string(n) + "); this is a defect, please report it");
      }
      const Index i = j - 1;
      const Complex t11 = T(i, i);
      const Complex t22 = T(j, j);
      // Givens rotation G = [c s; -conj(s) c] with G [t12; t22 - t11] = [r; 0]: G maps the
      // eigenvector of t22 onto e_1, so G T G^H swaps the two diagonal entries (ztrexc).
      const Complex f = T(i, j);
      const Complex g = t22 - t11;
      // |f|^2 and |g|^2 without hypot: T is scaled (balanced Hamiltonian), far from overflow.
      const double f2 = std::norm(f), g2 = std::norm(g);
      double c = 1.0;
      Complex s = 0.0;
      if (f2 == 0.0) {
        c = 0.0;
        s = std::conj(g) / std::sqrt(g2);
      } else if (g2 != 0.0) {
        const double af = std::sqrt(f2);
        const double norm = std::sqrt(f2 + g2);
        c = af / norm;
        s = (f / af) * (std::conj(g) / norm);
      }
      // The rotations in real arithmetic on the interleaved (re, im) storage.
      const double sr = s.real(), si = s.imag();
      double* t = reinterpret_cast<double*>(T.data());
      double* u = reinterpret_cast<double*>(U.data());
      const Index ld = 2 * T.rows();
      for (Index col = j + 1; col < n; ++col) {  // rows i, j from the left by G
        double* pi = t + 2 * i + col * ld;
        double* pj = t + 2 * j + col * ld;
        const double xr = pi[0], xi = pi[1], yr = pj[0], yi = pj[1];
        pi[0] = c * xr + sr * yr - si * yi;
        pi[1] = c * xi + sr * yi + si * yr;
        pj[0] = c * yr - sr * xr - si * xi;
        pj[1] = c * yi - sr * xi + si * xr;
      }
      auto rotate_columns = [c, sr, si](double* ci, double* cj, Index rows) {
        for (Index row = 0; row < rows; ++row) {  // columns i, j from the right by G^H
          const double xr = ci[2 * row], xi = ci[2 * row + 1];
          const double yr = cj[2 * row], yi = cj[2 * row + 1];
          ci[2 * row] = c * xr + sr * yr + si * yi;
          ci[2 * row + 1] = c * xi + sr * yi - si * yr;
          cj[2 * row] = c * yr - sr * xr + si * xi;
          cj[2 * row + 1] = c * yi - sr * xi - si * xr;
        }
      };
      rotate_columns(t + i * ld, t + j * ld, i);
      rotate_columns(u + i * 2 * U.rows(), u + j * 2 * U.rows(), U.rows());
      T(i, i) = t22;
      T(j, j) = t11;
      T(j, i) = 0.0;
    }
    ++stable;
  }
  swap_count += static_cast<int>(swaps);
  return static_cast<int>(stable);
}

MatrixXcd solve_triangular_lyapunov(const MatrixXcd& T, const MatrixXcd& F, bool conjugate) {
  const Index n = T.rows();
  // Column j of op(T) Y + Y T = F, op(T) = T^H or T^T (lower triangular), by forward
  // substitution: (op(T) + t_jj I) y_j = f_j - sum_{k<j} t_kj y_k.
  auto op = [conjugate](Complex z) { return conjugate ? std::conj(z) : z; };
  MatrixXcd Y(n, n);
  const double tiny = kEps * (T.cwiseAbs().colwise().sum().maxCoeff() + 1e-300);
  for (Index j = 0; j < n; ++j) {
    VectorXcd rhs = F.col(j);
    for (Index k = 0; k < j; ++k) rhs -= T(k, j) * Y.col(k);
    for (Index i = 0; i < n; ++i) {
      Complex sum = rhs(i);
      for (Index l = 0; l < i; ++l) sum -= op(T(l, i)) * Y(l, j);
      const Complex denominator = op(T(i, i)) + T(j, j);
      if (std::abs(denominator) <= tiny) {
        throw NumericalError("Lyapunov solve: the matrix has eigenvalues lambda_i + lambda_j = 0");
      }
      Y(i, j) = sum / denominator;
    }
  }
  return Y;
}

MatrixXd solve_lyapunov(const MatrixRef& A, const MatrixRef& C) {
  // A = U T U^H, X = U Y U^H: T^H Y + Y T = -U^H C U (Bartels-Stewart, docs/lqr.md Eq. (8)).
  MatrixXcd T, U;
  complex_schur(A, T, U, "the Lyapunov equation's matrix");
  const MatrixXcd Y = solve_triangular_lyapunov(T, -(U.adjoint() * C.cast<Complex>() * U), true);
  const MatrixXd X = (U * Y * U.adjoint()).real();
  return 0.5 * (X + X.transpose());
}

}  // namespace detail

double care_residual(const MatrixRef& A, const MatrixRef& B, const MatrixRef& Q,
                     const MatrixRef& R, const std::optional<MatrixXd>& N, const MatrixRef& X) {
  check_sizes(A, B, Q, R, N);
  require_shape("X", X, A.rows(), A.rows(), "n x n, as A");
  const Eigen::LLT<MatrixXd> llt(0.5 * (R + R.transpose()));
  if (llt.info() != Eigen::Success) throw InvalidArgument("R must be positive definite");
  return evaluate_residual(A, B, Q, llt, N ? &*N : nullptr, 0.5 * (X + X.transpose())).relative;
}

CareResult solve_care(const MatrixRef& A_in, const MatrixRef& B_in, const MatrixRef& Q_in,
                      const MatrixRef& R_in, const std::optional<MatrixXd>& N_in,
                      const CareOptions& options) {
  // --- input checks (docs/lqr.md, Sec. 4) ---
  check_sizes(A_in, B_in, Q_in, R_in, N_in);
  require_finite("A", A_in);
  require_finite("B", B_in);
  require_finite("Q", Q_in);
  require_finite("R", R_in);
  if (N_in) require_finite("N", *N_in);
  detail::require(options.max_refinement_steps >= 0, "max_refinement_steps", ">= 0",
                  options.max_refinement_steps);
  detail::require(options.axis_tolerance >= 0.0 && options.axis_tolerance < 1.0,
                  "axis_tolerance", "in [0, 1)", options.axis_tolerance);
  detail::require(options.rank_tolerance >= 0.0 && options.rank_tolerance < 1.0,
                  "rank_tolerance", "in [0, 1)", options.rank_tolerance);
  detail::require(options.max_residual > 0.0, "max_residual", "> 0", options.max_residual);

  const Index n = A_in.rows();
  const Index m = B_in.cols();
  const MatrixXd A = A_in;
  const MatrixXd B = B_in;
  const MatrixXd Q = symmetrized("Q", Q_in);
  const MatrixXd R = symmetrized("R", R_in);
  const MatrixXd* N = N_in ? &*N_in : nullptr;

  const Eigen::SelfAdjointEigenSolver<MatrixXd> r_eig(R, Eigen::EigenvaluesOnly);
  const double r_min = r_eig.eigenvalues()(0);
  const double r_max = r_eig.eigenvalues()(m - 1);
  const Eigen::LLT<MatrixXd> r_llt(R);
  if (!(r_min > 10.0 * static_cast<double>(m) * kEps * r_max) ||
      r_llt.info() != Eigen::Success) {
    throw InvalidArgument("R must be symmetric positive definite, got smallest eigenvalue " +
                          detail::format_number(r_min) + " (largest " +
                          detail::format_number(r_max) +
                          "); give every input a positive cost weight");
  }
  const double psd_tolerance = 100.0 * static_cast<double>(n) * kEps;
  const Eigen::SelfAdjointEigenSolver<MatrixXd> q_eig(Q, Eigen::EigenvaluesOnly);
  const double q_scale = q_eig.eigenvalues().cwiseAbs().maxCoeff();
  if (q_eig.eigenvalues()(0) < -psd_tolerance * q_scale) {
    throw InvalidArgument("Q must be symmetric positive semidefinite, got smallest eigenvalue " +
                          detail::format_number(q_eig.eigenvalues()(0)) +
                          "; make every state weight >= 0 (e.g. Q = C^T C)");
  }

  // Without the cross term: At = A - B R^-1 N^T, Qt = Q - N R^-1 N^T, G = B R^-1 B^T (Eq. (2)).
  const MatrixXd W = r_llt.matrixL().solve(B.transpose());  // L^-1 B^T, m x n
  const MatrixXd G = W.transpose() * W;
  MatrixXd At = A;
  MatrixXd Qt = Q;
  if (N) {
    const MatrixXd V = r_llt.matrixL().solve(N->transpose());  // L^-1 N^T
    At -= B * r_llt.solve(N->transpose());
    const MatrixXd NRN = V.transpose() * V;
    Qt = Q - NRN;
    Qt = 0.5 * (Qt + Qt.transpose()).eval();
    const Eigen::SelfAdjointEigenSolver<MatrixXd> qt_eig(Qt, Eigen::EigenvaluesOnly);
    const double scale = q_scale + NRN.operatorNorm();
    if (qt_eig.eigenvalues()(0) < -psd_tolerance * scale) {
      throw InvalidArgument(
          "[Q N; N^T R] must be positive semidefinite, got Q - N R^-1 N^T with smallest "
          "eigenvalue " + detail::format_number(qt_eig.eigenvalues()(0)) +
          "; reduce the cross weight N or raise Q");
    }
  }
  const BalancedSpectrum a_spectrum(A);
  check_stabilizable(a_spectrum, B, options);
  if (N) {
    check_detectable_on_axis(BalancedSpectrum(At), Qt, true, options);
  } else {
    check_detectable_on_axis(a_spectrum, Qt, false, options);
  }

  // --- the Hamiltonian, balanced and scaled (Eq. (3), (5), (6)) ---
  CareResult result;
  VectorXd dx = VectorXd::Ones(n);  // symplectic balancing T = diag(D, D^-1), D = diag(dx)
  if (options.balance) {
    MatrixXd H(2 * n, 2 * n);
    H << At, -G, -Qt, -At.transpose();
    const VectorXd d = detail::balancing_scaling(H);
    for (Index i = 0; i < n; ++i) {
      dx(i) = std::exp2(std::round(0.5 * (std::log2(d(i)) - std::log2(d(n + i)))));
    }
  }
  const MatrixXd Ab = dx.cwiseInverse().asDiagonal() * At * dx.asDiagonal();
  MatrixXd Gb = dx.cwiseInverse().asDiagonal() * G * dx.cwiseInverse().asDiagonal();
  MatrixXd Qb = dx.asDiagonal() * Qt * dx.asDiagonal();
  const double g_norm = norm1(Gb);
  const double q_norm = norm1(Qb);
  double rho = 1.0;
  if (options.scale && g_norm > 0.0 && q_norm > 0.0) {
    rho = std::exp2(std::round(0.5 * std::log2(q_norm / g_norm)));
    Gb *= rho;
    Qb /= rho;
  }
  result.scaling = rho;
  MatrixXd H(2 * n, 2 * n);
  H << Ab, -Gb, -Qb, -Ab.transpose();

  MatrixXcd T, U;
  complex_schur(H, T, U, "the Hamiltonian");
  const double h_norm = norm1(H);
  for (Index k = 0; k < 2 * n; ++k) {
    if (std::abs(T(k, k).real()) <= options.axis_tolerance * h_norm) {
      throw NoStabilizingSolution(
          "the Hamiltonian has the eigenvalue " + format_complex(T(k, k)) +
          " on the imaginary axis (|Re| <= axis_tolerance * ||H||_1 = " +
          detail::format_number(options.axis_tolerance * h_norm) +
          "), so the CARE has no stabilising solution; (A, B) and (Q, A) passed the PBH tests "
          "only to rank_tolerance: the problem is too close to one without a solution (raise Q's "
          "weight on lightly damped modes, or actuate them more strongly)");
    }
  }
  const int stable = detail::reorder_schur_stable_first(T, U, result.schur_swaps);
  if (stable != n) {
    throw NoStabilizingSolution("the Hamiltonian has " + std::to_string(stable) +
                                " eigenvalues with Re < 0 where n = " + std::to_string(n) +
                                " are needed: its eigenvalues are not symmetric about the "
                                "imaginary axis to working precision");
  }

  // --- X = U21 U11^-1 by a solve with U11^T (Eq. (4)) ---
  // The 1-norm condition number of U11 comes from its inverse, which the chord steps of the
  // refinement use too (X itself is computed by the solve).
  const MatrixXcd U11 = U.topLeftCorner(n, n);
  const Eigen::PartialPivLU<MatrixXcd> lu(U11.transpose());
  const MatrixXcd U11_inverse = lu.inverse().transpose();
  const double cond = U11.cwiseAbs().colwise().sum().maxCoeff() *
                      U11_inverse.cwiseAbs().colwise().sum().maxCoeff();
  result.u11_condition = std::isfinite(cond) ? cond : std::numeric_limits<double>::infinity();
  if (!(result.u11_condition < 1.0 / (static_cast<double>(n) * kEps))) {
    throw NoStabilizingSolution("U11 is singular to working precision (condition estimate " +
                                detail::format_number(result.u11_condition) +
                                "): X = U21 U11^-1 is not defined; the problem is too close to "
                                "an unstabilizable or undetectable one");
  }
  const MatrixXd Y = lu.solve(U.bottomLeftCorner(n, n).transpose()).transpose().real();
  MatrixXd X = rho * (dx.cwiseInverse().asDiagonal() * Y * dx.cwiseInverse().asDiagonal());
  X = 0.5 * (X + X.transpose()).eval();

  // --- diagnostics and Newton (Kleinman) refinement (Eq. (7), (8)) ---
  Residual res = evaluate_residual(A, B, Q, r_llt, N, X);
  result.schur_residual = res.relative;
  const MatrixXd schur_X = X;
  const Residual schur_res = res;
  // Refinement (Eq. (8)-(9)). Steps first solve their Lyapunov equation on the Schur basis at
  // hand, A - B K_schur = W T11 W^-1 with W = D U11: exact Newton for the first step, a chord
  // (simplified Newton) step after it, each O(n^3) with small constants. Where a chord step
  // fails or gains less than a factor 10, the steps switch to exact Newton (Kleinman) with a
  // fresh Schur form of A - B K. They stop when a step does not lower the residual, when an
  // exact step gains less than a factor 10, or after max_refinement_steps attempts.
  const MatrixXcd T11 = T.topLeftCorner(n, n);
  auto chord_correction = [&](const MatrixXd& residual_matrix) {
    const MatrixXcd F =
        -(U11.transpose() * (dx.asDiagonal() * residual_matrix * dx.asDiagonal()) * U11);
    const MatrixXcd Z = detail::solve_triangular_lyapunov(T11, F, false);
    const MatrixXd D = (U11_inverse.transpose() * Z * U11_inverse).real();
    const MatrixXd delta = dx.cwiseInverse().asDiagonal() * D * dx.cwiseInverse().asDiagonal();
    return MatrixXd(0.5 * (delta + delta.transpose()));
  };
  bool exact = false;
  int attempts = 0;
  // 100 eps is the rounding level of the residual's own evaluation: no step is tried below it.
  // Below 1000 eps a chord step that fails or gains little ends the refinement (an exact step
  // costs about a fifth of the whole solve and would gain little there).
  while (attempts < options.max_refinement_steps && res.relative > 100 * kEps) {
    ++attempts;
    Residual res_new;
    bool improved = false;
    MatrixXd X_new;
    try {
      X_new = X + (exact ? detail::solve_lyapunov(A - B * res.K, res.matrix)
                         : chord_correction(res.matrix));
      res_new = evaluate_residual(A, B, Q, r_llt, N, X_new);
      improved = res_new.relative < res.relative;
    } catch (const NumericalError&) {
      improved = false;
    }
    const bool worth_exact = !exact && res.relative > 1e3 * kEps;
    if (!improved) {
      if (!worth_exact) break;
      exact = true;
      continue;
    }
    const bool slow = res_new.relative > 0.1 * res.relative;
    X = std::move(X_new);
    res = std::move(res_new);
    ++result.refinement_steps;
    if (slow) {
      if (exact || res.relative <= 1e3 * kEps) break;
      exact = true;
    }
  }

  auto closed_loop = [&](const MatrixXd& K) {
    const MatrixXd Acl = A - B * K;
    // Balanced first: the eigenvalues are more accurate, and the stability margin below is
    // relative to a norm that state scaling does not inflate.
    const VectorXd d = detail::balancing_scaling(Acl);
    const MatrixXd balanced = d.cwiseInverse().asDiagonal() * Acl * d.asDiagonal();
    return std::pair<VectorXcd, double>(detail::eigenvalues(balanced, "A - B K"),
                                        norm1(balanced));
  };
  auto [eigenvalues, acl_norm] = closed_loop(res.K);
  auto is_stable = [&](const VectorXcd& e, double scale) {
    return e.real().maxCoeff() < -options.axis_tolerance * scale;
  };
  if (!is_stable(eigenvalues, acl_norm) && result.refinement_steps > 0) {
    X = schur_X;  // a refinement that left the stabilising solution is not kept
    res = schur_res;
    result.refinement_steps = 0;
    std::tie(eigenvalues, acl_norm) = closed_loop(res.K);
  }
  if (!is_stable(eigenvalues, acl_norm)) {
    throw NoStabilizingSolution("the computed gain does not stabilise A - B K (eigenvalue with "
                                "largest real part: Re = " +
                                detail::format_number(eigenvalues.real().maxCoeff()) +
                                "); the problem is too ill-conditioned for this solver");
  }
  if (!(res.relative <= options.max_residual)) {
    throw NoStabilizingSolution(
        "the solution's relative residual " + detail::format_number(res.relative) +
        " exceeds max_residual " + detail::format_number(options.max_residual) +
        " (condition of U11: " + detail::format_number(result.u11_condition) +
        "): the problem is too ill-conditioned for a trustworthy X; rescale the weights "
        "(a tiny R beside a cross term N is the usual cause) or raise max_residual");
  }
  std::sort(eigenvalues.begin(), eigenvalues.end(), [](Complex a, Complex b) {
    const double ma = std::abs(a), mb = std::abs(b);
    return ma != mb ? ma < mb : a.imag() < b.imag();
  });

  result.X = std::move(X);
  result.K = std::move(res.K);
  result.residual = res.relative;
  result.closed_loop_eigenvalues = std::move(eigenvalues);
  return result;
}

}  // namespace flexarm
