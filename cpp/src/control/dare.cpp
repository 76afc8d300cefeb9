// The discrete algebraic Riccati equation (docs/lqr.md, Sec. 10): the ordered complex Schur
// method on the Cayley transform of the symplectic pencil where R is well conditioned (the fast
// path), the ordered QZ method on the extended (2n + m) pencil otherwise (singular or badly
// conditioned R, or a fast path that failed), then Newton (Hewer) refinement.
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <string>

#include "../linalg/linalg.hpp"
#include "detail/riccati_checks.hpp"
#include "flexarm/control/riccati.hpp"

namespace flexarm {

namespace {

using Eigen::Index;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;
using linalg::Complex;
using linalg::kEps;
using linalg::MatrixRef;
using linalg::norm1;
using namespace riccati_detail;  // NOLINT: the solver's own private helpers

/// The pieces of the residual Eq. (12) for a symmetric X.
struct Residual {
  MatrixXd K;       // m x n
  MatrixXd matrix;  // n x n, symmetric
  double relative = 0.0;
  double gain_rcond = 1.0;  // reciprocal condition estimate of R + B^T X B
};

/// Residual of A^T X A - E^T X E - F (R + B^T X B)^-1 F^T + Q, F = A^T X B + S (E = I, S = 0
/// where null). K = (R + B^T X B)^-1 F^T; R + B^T X B need not be definite (indefinite Q).
Residual evaluate_residual(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q,
                           const MatrixXd& R, const MatrixXd* S, const MatrixXd* E,
                           const MatrixXd& X) {
  const MatrixXd XA = X * A, XB = X * B;
  MatrixXd F = A.transpose() * XB;  // n x m
  if (S) F += *S;
  const MatrixXd RB = R + B.transpose() * XB;
  Residual out;
  const Eigen::PartialPivLU<MatrixXd> rb_lu(0.5 * (RB + RB.transpose()));
  out.K = rb_lu.solve(F.transpose());
  out.gain_rcond = rb_lu.rcond();
  const MatrixXd AtXA = A.transpose() * XA;
  const MatrixXd EtXE = E ? MatrixXd(E->transpose() * X * *E) : X;
  const MatrixXd quadratic = F * out.K;
  out.matrix = AtXA - EtXE - quadratic + Q;
  out.matrix = 0.5 * (out.matrix + out.matrix.transpose()).eval();
  const double scale = AtXA.norm() + EtXE.norm() + quadratic.norm() + Q.norm();
  out.relative = scale > 0.0 ? out.matrix.norm() / scale : 0.0;
  if (!std::isfinite(out.relative)) out.relative = std::numeric_limits<double>::infinity();
  return out;
}

void check_options(const DareOptions& options) {
  detail::require(options.max_refinement_steps >= 0, "max_refinement_steps", ">= 0",
                  options.max_refinement_steps);
  detail::require(options.circle_tolerance >= 0.0 && options.circle_tolerance < 1.0,
                  "circle_tolerance", "in [0, 1)", options.circle_tolerance);
  detail::require(options.rank_tolerance >= 0.0 && options.rank_tolerance < 1.0, "rank_tolerance",
                  "in [0, 1)", options.rank_tolerance);
  detail::require(options.max_residual > 0.0, "max_residual", "> 0", options.max_residual);
}


// The fast path (the Cayley transform of the pencil with G = B R^-1 B^T) is used where R is
// positive definite with lambda_min(R) >= lambda_max(R) / kFastPathCondition: forming R^-1 then
// loses at most about 8 of the 16 digits, which the Newton refinement recovers. A singular or
// worse conditioned R goes to the extended pencil, which never inverts R; so does any problem
// on which the fast path fails (docs/lqr.md, Sec. 10).
constexpr double kFastPathCondition = 1e8;
// A fast-path residual above this (well above the ~100 eps floor of well-posed problems, e.g.
// a badly scaled A whose Newton steps stall) also asks the pencil; the smaller residual wins.
constexpr double kRetryResidual = 1e-12;

/// A solution Y of the standard equation (E removed) before refinement, and how it was found.
struct Candidate {
  MatrixXd Y;
  double u11_condition = 0.0;
  double cayley_condition = 0.0;
  double scaling = 1.0;
  int swaps = 0;
  const char* method = "cayley";
};

/// X = U21 U11^-1 from the first n Schur vectors (a solve with U11^T), with U11's condition.
MatrixXd basis_solution(const MatrixXcd& U, Index n, double& u11_condition) {
  const MatrixXcd U11 = U.topLeftCorner(n, n);
  const Eigen::PartialPivLU<MatrixXcd> lu(U11.transpose());
  const double cond = U11.cwiseAbs().colwise().sum().maxCoeff() *
                      lu.inverse().cwiseAbs().colwise().sum().maxCoeff();
  u11_condition = std::isfinite(cond) ? cond : std::numeric_limits<double>::infinity();
  if (!(u11_condition < 1.0 / (static_cast<double>(n) * kEps))) {
    throw NoStabilizingSolution("U11 is singular to working precision (condition estimate " +
                                detail::format_number(u11_condition) +
                                "): X = U21 U11^-1 is not defined; the problem is too close to "
                                "an unstabilizable or undetectable one");
  }
  return lu.solve(U.bottomLeftCorner(n, n).transpose()).transpose().real();
}

/// The fast path (Eq. (11)): the Cayley transform of the balanced, scaled symplectic pencil.
Candidate cayley_solution(const MatrixXd& Ae, const MatrixXd& Be, const MatrixXd& Q,
                          const Eigen::LLT<MatrixXd>& r_llt, const MatrixXd* S,
                          const DareOptions& options) {
  const Index n = Ae.rows();
  Candidate out;
  // Without the cross term: At = A - B R^-1 S^T, Qt = Q - S R^-1 S^T, G = B R^-1 B^T.
  const MatrixXd W = r_llt.matrixL().solve(Be.transpose());  // L^-1 B^T, m x n
  const MatrixXd G = W.transpose() * W;
  MatrixXd At = Ae;
  MatrixXd Qt = Q;
  if (S) {
    const MatrixXd V = r_llt.matrixL().solve(S->transpose());
    At -= Be * r_llt.solve(S->transpose());
    Qt = Q - V.transpose() * V;
    Qt = 0.5 * (Qt + Qt.transpose()).eval();
  }

  // --- the symplectic pencil (L, M), balanced and scaled (Eq. (11)) ---
  VectorXd dx = VectorXd::Ones(n);  // state scaling x = D x~, X~ = D X D
  if (options.balance) {
    MatrixXd H(2 * n, 2 * n);
    H << At, G, Qt, At.transpose();
    const VectorXd d = linalg::balancing_scaling(H);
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
  out.scaling = rho;
  // L = [A 0; -Q I], M = [I G; 0 A^T]; the Cayley transform W = (L + s M)^-1 (L - s M),
  // s = +-1, maps the pencil eigenvalue lambda to mu = (lambda - s) / (lambda + s): |lambda| < 1
  // to Re mu < 0, and lambda = 0 and infinity (a singular A) to -1 and 1. L + s M is singular
  // only if the pencil has the eigenvalue -s, on the unit circle; s is the sign with the better
  // conditioned L + s M. Its condition grows with the spread of the weights (cheap control); the
  // Newton refinement below recovers the accuracy, and the residual check judges the result.
  const MatrixXd I = MatrixXd::Identity(n, n);
  MatrixXd L(2 * n, 2 * n), M(2 * n, 2 * n);
  L << Ab, MatrixXd::Zero(n, n), -Qb, I;
  M << I, Gb, MatrixXd::Zero(n, n), Ab.transpose();
  double sign = 1.0;
  Eigen::PartialPivLU<MatrixXd> sum_lu;
  out.cayley_condition = std::numeric_limits<double>::infinity();
  for (double s : {1.0, -1.0}) {
    const MatrixXd sum = L + s * M;
    Eigen::PartialPivLU<MatrixXd> lu_s(sum);
    const double c = norm1(sum) * norm1(lu_s.inverse());
    if (std::isfinite(c) && c < out.cayley_condition) {
      out.cayley_condition = c;
      sign = s;
      sum_lu = std::move(lu_s);
    }
  }
  if (!(out.cayley_condition < 1e3 / kEps)) {
    throw NoStabilizingSolution(
        "the symplectic pencil has the eigenvalues 1 and -1 on the unit circle, or is singular "
        "(L + M and L - M have condition estimates >= " +
        detail::format_number(out.cayley_condition) +
        "), so the DARE has no stabilising solution");
  }
  const MatrixXd cayley = sum_lu.solve(L - sign * M);
  auto pencil_eigenvalue = [sign](Complex mu) { return sign * (1.0 + mu) / (1.0 - mu); };

  MatrixXcd T, U;
  try {
    linalg::complex_schur(cayley, T, U, "the Cayley-transformed symplectic pencil");
  } catch (const NumericalError& e) {
    throw NoStabilizingSolution(e.what());
  }
  const double w_norm = norm1(cayley);
  for (Index k = 0; k < 2 * n; ++k) {
    if (std::abs(T(k, k).real()) <= options.circle_tolerance * w_norm) {
      throw NoStabilizingSolution(
          "the symplectic pencil has the eigenvalue " + format_complex(pencil_eigenvalue(T(k, k))) +
          " on the unit circle (to circle_tolerance), so the DARE has no stabilising solution; "
          "(A, B) and (Q, A) passed the PBH tests only to rank_tolerance: the problem is too "
          "close to one without a solution (raise Q's weight on lightly damped modes, or "
          "actuate them more strongly)");
    }
  }
  const int stable =
      linalg::reorder_schur(T, U, linalg::Region::kOpenLeftHalfPlane, out.swaps);
  if (stable != n) {
    throw NoStabilizingSolution("the symplectic pencil has " + std::to_string(stable) +
                                " eigenvalues with |lambda| < 1 where n = " + std::to_string(n) +
                                " are needed: its eigenvalues are not reciprocal pairs to "
                                "working precision");
  }
  const MatrixXd Yb = basis_solution(U, n, out.u11_condition);
  out.Y = rho * (dx.cwiseInverse().asDiagonal() * Yb * dx.cwiseInverse().asDiagonal());
  out.Y = 0.5 * (out.Y + out.Y.transpose()).eval();
  return out;
}

/// The extended pencil (Eq. (13)-(14)): H - lambda J of order 2n + m, balanced, compressed to
/// order 2n by the orthogonal complement of its last block column [B; -S; R], then the ordered
/// QZ method. R is never inverted.
Candidate pencil_solution(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q,
                          const MatrixXd& R, const MatrixXd* S, const DareOptions& options) {
  const Index n = A.rows(), m = B.cols(), size = 2 * n + m;
  Candidate out;
  out.method = "pencil";
  MatrixXd H = MatrixXd::Zero(size, size), J = MatrixXd::Zero(size, size);
  H.topLeftCorner(n, n) = A;
  H.topRightCorner(n, m) = B;
  H.block(n, 0, n, n) = -Q;
  H.block(n, n, n, n).setIdentity();
  if (S) {
    H.block(n, 2 * n, n, m) = -*S;
    H.block(2 * n, 0, m, n) = S->transpose();
  }
  H.bottomRightCorner(m, m) = R;
  J.topLeftCorner(n, n).setIdentity();
  J.block(n, n, n, n) = A.transpose();
  J.block(2 * n, n, m, n) = -B.transpose();
  // Balancing of |H| + |J| (powers of 2), with the symplectic compromise of Eq. (5) on the
  // states: D_l H D_r with D_l = diag(D^-1, D, D_u^-1), D_r = diag(D, D^-1, D_u) is the pencil
  // of the problem in x = D x~, u = D_u u~, whose solution is X~ = D X D.
  VectorXd dx = VectorXd::Ones(n), du = VectorXd::Ones(m);
  if (options.balance) {
    const VectorXd d = linalg::balancing_scaling(H.cwiseAbs() + J.cwiseAbs());
    for (Index i = 0; i < n; ++i) {
      dx(i) = std::exp2(std::round(0.5 * (std::log2(d(i)) - std::log2(d(n + i)))));
    }
    du = d.tail(m);
  }
  VectorXd dl(size), dr(size);
  dl << dx.cwiseInverse(), dx, du.cwiseInverse();
  dr << dx, dx.cwiseInverse(), du;
  H = dl.asDiagonal() * H * dr.asDiagonal();
  J = dl.asDiagonal() * J * dr.asDiagonal();

  // Compression: with [Z1 Z2] orthogonal and range(Z1) = range([B; -S; R]), Z2^T H [v; u] does
  // not depend on u, so (Z2^T H_:,1:2n, Z2^T J_:,1:2n) keeps the deflating subspace [I; X].
  const Eigen::ColPivHouseholderQR<MatrixXd> qr(H.rightCols(m));
  const auto r_diagonal = qr.matrixQR().diagonal().cwiseAbs();
  const double r_largest = r_diagonal.maxCoeff(), r_smallest = r_diagonal.minCoeff();
  if (!(r_smallest > static_cast<double>(size) * kEps * r_largest)) {
    throw NoStabilizingSolution(
        "R + B^T X B is singular for every X: an input direction u with B u = 0, S u = 0 and "
        "R u = 0 (to working precision) has neither an effect nor a cost, so the gain is not "
        "unique; remove that input, or give it a weight in R");
  }
  const MatrixXd Z = qr.householderQ();
  const MatrixXd Z2 = Z.rightCols(2 * n);
  const MatrixXd H2 = Z2.transpose() * H.leftCols(2 * n);
  const MatrixXd J2 = Z2.transpose() * J.leftCols(2 * n);

  MatrixXcd Sc, Tc, V;
  try {
    linalg::complex_qz(H2, J2, Sc, Tc, V, "the extended symplectic pencil");
  } catch (const NumericalError& e) {
    throw NoStabilizingSolution(e.what());
  }
  const double h_norm = H2.norm(), j_norm = J2.norm();
  const double singular = 10.0 * static_cast<double>(size) * kEps;
  for (Index k = 0; k < 2 * n; ++k) {
    if (std::abs(Sc(k, k)) <= singular * h_norm && std::abs(Tc(k, k)) <= singular * j_norm) {
      throw NoStabilizingSolution(
          "the extended symplectic pencil is singular (det(H - lambda J) vanishes for every "
          "lambda to working precision), so the DARE has no unique stabilising solution: the "
          "data are degenerate (a cost that vanishes on some state and input direction, so "
          "that no gain is better than another); give those directions a weight in Q or R");
    }
  }
  for (Index k = 0; k < 2 * n; ++k) {
    const double a = std::abs(Sc(k, k)), b = std::abs(Tc(k, k));
    if (std::abs(a - b) <= options.circle_tolerance * std::max(a, b)) {
      throw NoStabilizingSolution(
          "the extended symplectic pencil has the eigenvalue " +
          format_complex(Sc(k, k) / Tc(k, k)) +
          " on the unit circle (||lambda| - 1| <= circle_tolerance " + detail::format_number(options.circle_tolerance) +
          "), so the DARE has no stabilising solution: a mode on the unit circle is not seen by "
          "the cost or not reached by B (raise Q's weight on lightly damped modes, or actuate "
          "them more strongly)");
    }
  }
  int stable = 0;
  try {
    stable = linalg::reorder_qz(Sc, Tc, V, out.swaps);
  } catch (const NumericalError& e) {
    throw NoStabilizingSolution(e.what());
  }
  if (stable != n) {
    throw NoStabilizingSolution("the extended symplectic pencil has " + std::to_string(stable) +
                                " eigenvalues with |lambda| < 1 where n = " + std::to_string(n) +
                                " are needed: its eigenvalues are not reciprocal pairs to "
                                "working precision");
  }
  const MatrixXd Yb = basis_solution(V, n, out.u11_condition);
  out.Y = dx.cwiseInverse().asDiagonal() * Yb * dx.cwiseInverse().asDiagonal();
  out.Y = 0.5 * (out.Y + out.Y.transpose()).eval();
  return out;
}

/// Refinement, the gain, the closed loop and the checks shared by both paths; back to the
/// descriptor X if E is given.
DareResult finish(Candidate candidate, const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q,
                  const MatrixXd& R, const MatrixXd* S, const MatrixXd* E, const MatrixXd& Ae,
                  const MatrixXd& Be, const Eigen::PartialPivLU<MatrixXd>& e_lu,
                  const DareOptions& options) {
  DareResult result;
  result.u11_condition = candidate.u11_condition;
  result.cayley_condition = candidate.cayley_condition;
  result.scaling = candidate.scaling;
  result.schur_swaps = candidate.swaps;
  result.method = candidate.method;
  MatrixXd Y = std::move(candidate.Y);
  const Index m = B.cols();

  // --- Newton (Hewer) refinement on the standard equation in Y ---
  // Each step solves the Stein equation Acl^T D Acl - D + res = 0, Acl = A - B K, and is kept
  // only if it lowers the residual; the steps stop below 100 eps (the rounding level of the
  // residual itself), when a step gains less than a factor 10, or after max_refinement_steps.
  Residual res = evaluate_residual(Ae, Be, Q, R, S, nullptr, Y);
  result.schur_residual = res.relative;
  const MatrixXd schur_Y = Y;
  const Residual schur_res = res;
  for (int attempt = 0; attempt < options.max_refinement_steps && res.relative > 100 * kEps;
       ++attempt) {
    MatrixXd Y_new;
    Residual res_new;
    try {
      Y_new = Y + linalg::solve_stein(Ae - Be * res.K, res.matrix);
      res_new = evaluate_residual(Ae, Be, Q, R, S, nullptr, Y_new);
    } catch (const NumericalError&) {
      break;
    }
    if (!(res_new.relative < res.relative)) break;
    const bool slow = res_new.relative > 0.1 * res.relative;
    Y = std::move(Y_new);
    res = std::move(res_new);
    ++result.refinement_steps;
    if (slow) break;
  }
  // R + B^T X B must be invertible for K to exist (R itself need not be).
  if (!(res.gain_rcond > 10.0 * static_cast<double>(m) * kEps)) {
    throw NoStabilizingSolution(
        "R + B^T X B is singular at the computed X (reciprocal condition estimate " +
        detail::format_number(res.gain_rcond) +
        "), so the gain K = (R + B^T X B)^-1 (B^T X A + S^T) is not defined: an input direction "
        "that R does not weight is not reached through B by the cost either; give it a weight "
        "in R or remove it");
  }

  auto closed_loop = [&](const MatrixXd& K) {
    return linalg::balanced_eigenvalues(Ae - Be * K, "the closed loop A - B K");
  };
  VectorXcd eigenvalues = closed_loop(res.K);
  auto is_stable = [](const VectorXcd& e) { return e.cwiseAbs().maxCoeff() < 1.0; };
  if (!is_stable(eigenvalues) && result.refinement_steps > 0) {
    Y = schur_Y;  // a refinement that left the stabilising solution is not kept
    res = schur_res;
    result.refinement_steps = 0;
    eigenvalues = closed_loop(res.K);
  }
  if (!is_stable(eigenvalues)) {
    throw NoStabilizingSolution(
        "the computed gain does not stabilise A - B K (largest "
        "|lambda| = " +
        detail::format_number(eigenvalues.cwiseAbs().maxCoeff()) +
        "); the problem is too ill-conditioned for this solver");
  }

  // --- back to X of the descriptor equation, and its residual there ---
  MatrixXd X = Y;
  if (E) {
    const MatrixXd E_inverse = e_lu.inverse();
    auto from_standard = [&](const MatrixXd& Z) {  // E^-T Z E^-1
      const MatrixXd out = E_inverse.transpose() * Z * E_inverse;
      return MatrixXd(0.5 * (out + out.transpose()));
    };
    X = from_standard(Y);
    res = evaluate_residual(A, B, Q, R, S, E, X);
    result.schur_residual = evaluate_residual(A, B, Q, R, S, E, from_standard(schur_Y)).relative;
  }
  if (!(res.relative <= options.max_residual)) {
    throw NoStabilizingSolution(
        "the solution's relative residual " + detail::format_number(res.relative) +
        " exceeds max_residual " + detail::format_number(options.max_residual) +
        " (condition of U11: " + detail::format_number(result.u11_condition) +
        (result.method == "cayley"
             ? ", of L + M: " + detail::format_number(result.cayley_condition)
             : std::string(", extended pencil")) +
        "): the problem is too ill-conditioned for a trustworthy X; rescale the weights or "
        "raise max_residual");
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

}  // namespace

double dare_residual(const MatrixRef& A, const MatrixRef& B, const MatrixRef& Q, const MatrixRef& R,
                     const std::optional<MatrixXd>& S, const std::optional<MatrixXd>& E,
                     const MatrixRef& X) {
  check_sizes(A, B, Q, R, S, "S");
  if (E) require_shape("E", *E, A.rows(), A.rows(), "n x n, as A");
  require_shape("X", X, A.rows(), A.rows(), "n x n, as A");
  return evaluate_residual(A, B, Q, R, S ? &*S : nullptr, E ? &*E : nullptr,
                           0.5 * (X + X.transpose()))
      .relative;
}

DareResult solve_dare(const MatrixRef& A_in, const MatrixRef& B_in, const MatrixRef& Q_in,
                      const MatrixRef& R_in, const std::optional<MatrixXd>& S_in,
                      const std::optional<MatrixXd>& E_in, const DareOptions& options) {
  // --- input checks (docs/lqr.md, Sec. 4) ---
  check_sizes(A_in, B_in, Q_in, R_in, S_in, "S");
  const Index n = A_in.rows();
  const Index m = B_in.cols();
  if (E_in) require_shape("E", *E_in, n, n, "n x n, as A");
  require_finite("A", A_in);
  require_finite("B", B_in);
  require_finite("Q", Q_in);
  require_finite("R", R_in);
  if (S_in) require_finite("S", *S_in);
  if (E_in) require_finite("E", *E_in);
  check_options(options);

  const MatrixXd A = A_in;
  const MatrixXd B = B_in;
  const MatrixXd Q = symmetrized("Q", Q_in);
  const MatrixXd R = symmetrized("R", R_in);
  const MatrixXd* S = S_in ? &*S_in : nullptr;
  const MatrixXd* E = E_in ? &*E_in : nullptr;
  // R >= 0: singular allowed (the extended pencil needs only R + B^T X B invertible).
  const Eigen::SelfAdjointEigenSolver<MatrixXd> r_eig(R, Eigen::EigenvaluesOnly);
  const double r_min = r_eig.eigenvalues()(0), r_max = r_eig.eigenvalues()(m - 1);
  const double r_size = std::max(std::abs(r_min), std::abs(r_max));
  if (r_min < -10.0 * static_cast<double>(m) * kEps * r_size) {
    throw InvalidArgument(
        "R must be symmetric positive semidefinite, got smallest eigenvalue " +
        detail::format_number(r_min) + " (largest " + detail::format_number(r_max) +
        "); a singular R is allowed (R + B^T X B must be invertible), a negative weight is not");
  }
  Eigen::LLT<MatrixXd> r_llt;
  bool fast = r_min > r_max / kFastPathCondition;
  if (fast) {
    r_llt.compute(R);
    fast = r_llt.info() == Eigen::Success;
  }

  // The descriptor form reduces to the standard one in Y = E^T X E with (E^-1 A, E^-1 B).
  MatrixXd Ae = A, Be = B;
  Eigen::PartialPivLU<MatrixXd> e_lu;
  if (E) {
    e_lu.compute(*E);
    const double rcond = e_lu.rcond();
    if (!(rcond > static_cast<double>(n) * kEps)) {
      throw InvalidArgument("E must be nonsingular, got reciprocal condition number " +
                            detail::format_number(rcond) +
                            "; a singular E (a descriptor system with algebraic parts) is not "
                            "supported");
    }
    Ae = e_lu.solve(A);
    Be = e_lu.solve(B);
  }
  const BalancedSpectrum a_spectrum(Ae, Time::kDiscrete);
  check_stabilizable(a_spectrum, Be, options.rank_tolerance);
  if (!S) {
    check_detectable_on_boundary(a_spectrum, Q, "A", "Q", options.rank_tolerance);
  } else if (fast) {
    // With the cross term the test is on (Q - S R^-1 S^T, A - B R^-1 S^T), which needs R^-1;
    // with a singular R the pencil's unit-circle test below covers it.
    const MatrixXd V = r_llt.matrixL().solve(S->transpose());
    MatrixXd Qt = Q - V.transpose() * V;
    Qt = 0.5 * (Qt + Qt.transpose()).eval();
    check_detectable_on_boundary(BalancedSpectrum(Ae - Be * r_llt.solve(S->transpose()),
                                                  Time::kDiscrete),
                                 Qt, "A - B R^-1 S^T", "Q - S R^-1 S^T", options.rank_tolerance);
  }

  auto by_cayley = [&] {
    return finish(cayley_solution(Ae, Be, Q, r_llt, S, options), A, B, Q, R, S, E, Ae, Be, e_lu,
                  options);
  };
  // Balancing of the extended pencil is a heuristic that can hurt (DAREX Example 2.5 at
  // tau = 1e-8: a U11 of condition 1e22 balanced, an X accurate to 1e-16 without): where the
  // balanced pencil is refused, the unbalanced one is tried before the refusal stands.
  auto by_pencil = [&]() -> DareResult {
    std::optional<NoStabilizingSolution> balanced_error;
    try {
      return finish(pencil_solution(Ae, Be, Q, R, S, options), A, B, Q, R, S, E, Ae, Be, e_lu,
                    options);
    } catch (const NoStabilizingSolution& e) {
      if (!options.balance) throw;
      balanced_error.emplace(e);
    }
    DareOptions plain = options;
    plain.balance = false;
    try {
      return finish(pencil_solution(Ae, Be, Q, R, S, plain), A, B, Q, R, S, E, Ae, Be, e_lu,
                    options);
    } catch (const NoStabilizingSolution&) {
      throw *balanced_error;
    }
  };
  switch (options.method) {
    case DareMethod::kCayley:
      if (!fast) {
        throw InvalidArgument(
            "method cayley needs R positive definite with cond(R) <= " +
            detail::format_number(kFastPathCondition) + ", got eigenvalues from " +
            detail::format_number(r_min) + " to " + detail::format_number(r_max) +
            "; use method auto or pencil for a singular or badly conditioned R");
      }
      return by_cayley();
    case DareMethod::kPencil:
      return by_pencil();
    case DareMethod::kAuto:
      break;
  }
  if (!fast) return by_pencil();
  std::optional<DareResult> cayley;
  try {
    cayley = by_cayley();
    if (cayley->residual <= kRetryResidual) return std::move(*cayley);
  } catch (const NoStabilizingSolution&) {
    // The extended pencil has the last word: it does not suffer from cond(L + s M).
    return by_pencil();
  }
  try {
    DareResult pencil = by_pencil();
    return pencil.residual < cayley->residual ? std::move(pencil) : std::move(*cayley);
  } catch (const NoStabilizingSolution&) {
    return std::move(*cayley);
  }
}

}  // namespace flexarm
