#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <string>

#include "bindings.hpp"
#include "flexarm/control/riccati.hpp"

namespace py = pybind11;

namespace flexarm::python {

void bind_riccati(py::module_& m) {
  py::class_<CareResult>(m, "CareResult", R"doc(
Stabilising solution of the continuous algebraic Riccati equation and its diagnostics.

Attributes
----------
X : ndarray, shape (n, n)
    Symmetric solution of A^T X + X A - (X B + N) R^-1 (B^T X + N^T) + Q = 0.
K : ndarray, shape (m, n)
    Optimal gain R^-1 (B^T X + N^T); the control law is u = -K x.
closed_loop_eigenvalues : ndarray of complex, shape (n,)
    eig(A - B K), all with Re < 0, by ascending modulus.
residual : float
    Relative residual ||res||_F / (||A^T X||_F + ||X A||_F + ||(X B + N) K||_F + ||Q||_F).
schur_residual : float
    The same for the Schur solution, before Newton refinement.
u11_condition : float
    1-norm condition number of U11 in X = U21 U11^-1.
scaling : float
    The power of 2 rho by which X was scaled (1 if not).
refinement_steps : int
    Newton (Kleinman) steps kept.
schur_swaps : int
    Adjacent swaps done by the Schur reordering.
)doc")
      .def_readonly("X", &CareResult::X)
      .def_readonly("K", &CareResult::K)
      .def_readonly("closed_loop_eigenvalues", &CareResult::closed_loop_eigenvalues)
      .def_readonly("residual", &CareResult::residual)
      .def_readonly("schur_residual", &CareResult::schur_residual)
      .def_readonly("u11_condition", &CareResult::u11_condition)
      .def_readonly("scaling", &CareResult::scaling)
      .def_readonly("refinement_steps", &CareResult::refinement_steps)
      .def_readonly("schur_swaps", &CareResult::schur_swaps)
      .def("__repr__", [](const CareResult& r) {
        return "CareResult(n=" + std::to_string(r.X.rows()) + ", m=" +
               std::to_string(r.K.rows()) + ", residual=" + detail::format_number(r.residual) +
               ", u11_condition=" + detail::format_number(r.u11_condition) +
               ", refinement_steps=" + std::to_string(r.refinement_steps) + ")";
      });

  m.def(
      "solve_care",
      [](const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
         const Eigen::Ref<const Eigen::MatrixXd>& Q, const Eigen::Ref<const Eigen::MatrixXd>& R,
         const std::optional<Eigen::MatrixXd>& N, bool balance, bool scale,
         int max_refinement_steps, double max_residual, double axis_tolerance,
         double rank_tolerance) {
        CareOptions options;
        options.balance = balance;
        options.scale = scale;
        options.max_refinement_steps = max_refinement_steps;
        options.max_residual = max_residual;
        options.axis_tolerance = axis_tolerance;
        options.rank_tolerance = rank_tolerance;
        return solve_care(A, B, Q, R, N, options);
      },
      py::arg("A"), py::arg("B"), py::arg("Q"), py::arg("R"), py::arg("N") = py::none(),
      py::arg("balance") = CareOptions{}.balance, py::arg("scale") = CareOptions{}.scale,
      py::arg("max_refinement_steps") = CareOptions{}.max_refinement_steps,
      py::arg("max_residual") = CareOptions{}.max_residual,
      py::arg("axis_tolerance") = CareOptions{}.axis_tolerance,
      py::arg("rank_tolerance") = CareOptions{}.rank_tolerance,
      R"doc(
Stabilising solution of the CARE by Laub's Hamiltonian Schur method (docs/lqr.md).

Parameters
----------
A : ndarray, shape (n, n)
B : ndarray, shape (n, m)
Q : ndarray, shape (n, n)
    Symmetric positive semidefinite state weight.
R : ndarray, shape (m, m)
    Symmetric positive definite input weight.
N : ndarray, shape (n, m), optional
    Cross weight of the cost x^T Q x + 2 x^T N u + u^T R u; [Q N; N^T R] must be >= 0.
balance, scale : bool
    Symplectic balancing and norm scaling of the Hamiltonian.
max_refinement_steps : int
    Newton steps to try (each kept only if it lowers the residual).
max_residual : float
    Largest relative residual returned rather than raised as NoStabilizingSolutionError.
axis_tolerance, rank_tolerance : float
    Relative tolerances of the imaginary-axis and PBH rank tests.

Returns
-------
CareResult

Raises
------
InvalidParameterError
    Sizes, non-finite entries, Q or R not symmetric or not (semi)definite.
NotStabilizableError, NotDetectableError
    The PBH tests fail; the message names the eigenvalue.
NoStabilizingSolutionError
    Hamiltonian eigenvalues on the imaginary axis, a singular U11, a gain that does not
    stabilise, or a residual above max_residual.
)doc");

  m.def("care_residual", &care_residual, py::arg("A"), py::arg("B"), py::arg("Q"), py::arg("R"),
        py::arg("N"), py::arg("X"),
        R"doc(
Relative CARE residual of a symmetric X (the formula of CareResult.residual).

Parameters
----------
A, B, Q, R : ndarray
    As for solve_care.
N : ndarray or None
X : ndarray, shape (n, n)

Returns
-------
float
)doc");

  py::class_<DareResult>(m, "DareResult", R"doc(
Stabilising solution of the discrete algebraic Riccati equation and its diagnostics.

Attributes
----------
X : ndarray, shape (n, n)
    Symmetric solution of A^T X A - E^T X E - (A^T X B + S) (R + B^T X B)^-1 (B^T X A + S^T)
    + Q = 0.
K : ndarray, shape (m, n)
    Optimal gain (R + B^T X B)^-1 (B^T X A + S^T); the control law is u_k = -K x_k.
closed_loop_eigenvalues : ndarray of complex, shape (n,)
    Eigenvalues of the pencil (A - B K, E), all with modulus < 1, by ascending modulus.
residual : float
    Relative residual ||res||_F / (||A^T X A||_F + ||E^T X E||_F + ||(A^T X B + S) K||_F
    + ||Q||_F).
schur_residual : float
    The same for the Schur solution, before Newton refinement.
u11_condition : float
    1-norm condition number of U11 in X = U21 U11^-1.
cayley_condition : float
    1-norm condition number of L + M, inverted by the Cayley transform of the pencil (0 where
    method is "pencil").
scaling : float
    The power of 2 rho by which X was scaled (1 if not).
refinement_steps : int
    Newton (Hewer) steps kept.
schur_swaps : int
    Adjacent swaps done by the Schur (or QZ) reordering.
method : str
    The path that gave X: "cayley" (the fast path) or "pencil" (ordered QZ on the extended
    pencil).
)doc")
      .def_readonly("X", &DareResult::X)
      .def_readonly("K", &DareResult::K)
      .def_readonly("closed_loop_eigenvalues", &DareResult::closed_loop_eigenvalues)
      .def_readonly("residual", &DareResult::residual)
      .def_readonly("schur_residual", &DareResult::schur_residual)
      .def_readonly("u11_condition", &DareResult::u11_condition)
      .def_readonly("cayley_condition", &DareResult::cayley_condition)
      .def_readonly("scaling", &DareResult::scaling)
      .def_readonly("refinement_steps", &DareResult::refinement_steps)
      .def_readonly("schur_swaps", &DareResult::schur_swaps)
      .def_readonly("method", &DareResult::method)
      .def("__repr__", [](const DareResult& r) {
        return "DareResult(n=" + std::to_string(r.X.rows()) + ", m=" +
               std::to_string(r.K.rows()) + ", method=" + r.method +
               ", residual=" + detail::format_number(r.residual) +
               ", u11_condition=" + detail::format_number(r.u11_condition) +
               ", refinement_steps=" + std::to_string(r.refinement_steps) + ")";
      });

  m.def(
      "solve_dare",
      [](const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
         const Eigen::Ref<const Eigen::MatrixXd>& Q, const Eigen::Ref<const Eigen::MatrixXd>& R,
         const std::optional<Eigen::MatrixXd>& S, const std::optional<Eigen::MatrixXd>& E,
         bool balance, bool scale, int max_refinement_steps, double max_residual,
         double circle_tolerance, double rank_tolerance, const std::string& method) {
        DareOptions options;
        if (method == "auto") {
          options.method = DareMethod::kAuto;
        } else if (method == "cayley") {
          options.method = DareMethod::kCayley;
        } else if (method == "pencil") {
          options.method = DareMethod::kPencil;
        } else {
          throw InvalidArgument("method must be 'auto', 'cayley' or 'pencil', got '" + method +
                                "'");
        }
        options.balance = balance;
        options.scale = scale;
        options.max_refinement_steps = max_refinement_steps;
        options.max_residual = max_residual;
        options.circle_tolerance = circle_tolerance;
        options.rank_tolerance = rank_tolerance;
        return solve_dare(A, B, Q, R, S, E, options);
      },
      py::arg("A"), py::arg("B"), py::arg("Q"), py::arg("R"), py::arg("S") = py::none(),
      py::arg("E") = py::none(), py::arg("balance") = DareOptions{}.balance,
      py::arg("scale") = DareOptions{}.scale,
      py::arg("max_refinement_steps") = DareOptions{}.max_refinement_steps,
      py::arg("max_residual") = DareOptions{}.max_residual,
      py::arg("circle_tolerance") = DareOptions{}.circle_tolerance,
      py::arg("rank_tolerance") = DareOptions{}.rank_tolerance, py::arg("method") = "auto",
      R"doc(
Stabilising solution of the DARE by the ordered Schur method on the Cayley-transformed
symplectic pencil where R is well conditioned, else by ordered QZ on the extended pencil
(docs/lqr.md, Sec. 10).

Parameters
----------
A : ndarray, shape (n, n)
B : ndarray, shape (n, m)
Q : ndarray, shape (n, n)
    Symmetric state weight (indefinite allowed).
R : ndarray, shape (m, m)
    Symmetric positive semidefinite input weight; singular allowed (R + B^T X B must be
    invertible).
S : ndarray, shape (n, m), optional
    Cross weight of the cost sum x^T Q x + 2 x^T S u + u^T R u.
E : ndarray, shape (n, n), optional
    Nonsingular descriptor matrix of E x_{k+1} = A x_k + B u_k.
balance, scale : bool
    Symplectic balancing and norm scaling.
max_refinement_steps : int
    Newton steps to try (each kept only if it lowers the residual).
max_residual : float
    Largest relative residual returned rather than raised as NoStabilizingSolutionError.
circle_tolerance, rank_tolerance : float
    Relative tolerances of the unit-circle and PBH rank tests.
method : {"auto", "cayley", "pencil"}
    "auto": the Cayley path where R is positive definite with cond(R) <= 1e8, the extended
    pencil otherwise, where the Cayley path fails, or where its residual stays above 1e-12;
    "cayley" or "pencil": that path only.

Returns
-------
DareResult

Raises
------
InvalidParameterError
    Sizes, non-finite entries, Q or R not symmetric, R with a negative eigenvalue, E singular,
    an unknown method, or method "cayley" with R not positive definite.
NotStabilizableError, NotDetectableError
    The PBH tests fail; the message names the eigenvalue.
NoStabilizingSolutionError
    Pencil eigenvalues on the unit circle, a singular pencil, R + B^T X B singular, a singular
    U11, a gain that does not stabilise, or a residual above max_residual.
)doc");

  m.def("dare_residual", &dare_residual, py::arg("A"), py::arg("B"), py::arg("Q"), py::arg("R"),
        py::arg("S"), py::arg("E"), py::arg("X"),
        R"doc(
Relative DARE residual of a symmetric X (the formula of DareResult.residual).

Parameters
----------
A, B, Q, R : ndarray
    As for solve_dare.
S, E : ndarray or None
X : ndarray, shape (n, n)

Returns
-------
float
)doc");
}

}  // namespace flexarm::python
