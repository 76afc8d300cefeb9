"""flexarm.dare on the DAREX benchmark collection (docs/lqr.md, Sec. 10).

The problems are those of J. Abels and P. Benner, "DAREX - A collection of benchmark examples
for discrete-time algebraic Riccati equations (version 2.0)", SLICOT Working Note 1999-16
(the collection of SLICOT's BB02AD), an extension of P. Benner, A. J. Laub and V. Mehrmann,
"A collection of benchmark examples for the numerical solution of algebraic Riccati equations
II: discrete-time case", TU Chemnitz-Zwickau, SPC 95_23 (1995). Each is written out below from
its published definition, with the example's number in the 1999 collection and its default
parameters (and, for some parametrised ones, an extreme value). Example 1.13 (a 26-state power
plant given only as a data file of 20 x 20 and 20 x 6 matrices) is left out.

The equation is A^T X A - X - (A^T X B + S)(R + B^T X B)^-1 (B^T X A + S^T) + Q = 0 with
Q = C^T Q0 C; several examples have a singular R (1.1: R = 0), which is what the extended
pencil is for. Every solution is checked against its own residual written out here, for a
stabilising closed loop, and against the closed-form X where the paper gives one and SciPy's
solve_discrete_are where SciPy solves the problem, within a bound that follows the problem's
conditioning: both solutions are within ||Omega^-1|| ||Res|| of the true one to first order,
Omega(Z) = Ac^T Z Ac - Z (||Omega^-1|| from SciPy's Stein solver). Every problem of the
collection has a stabilising solution, so every one must be solved; the problems without one
(below the collection) must be refused with NoStabilizingSolutionError and the reason.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import pytest
from scipy import linalg

import flexarm

EPS = np.finfo(float).eps


@dataclass(frozen=True)
class Problem:
    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    S: np.ndarray | None = None
    X: np.ndarray | None = None  # the closed-form solution, where the paper gives one


def matrix(rows: int, cols: int, entries: dict[tuple[int, int], float]) -> np.ndarray:
    """A rows x cols matrix from its nonzero entries, 1-based (i, j) as in the paper."""
    out = np.zeros((rows, cols))
    for (i, j), value in entries.items():
        out[i - 1, j - 1] = value
    return out


def symmetric(n: int, lower: dict[tuple[int, int], float]) -> np.ndarray:
    """A symmetric n x n matrix from its entries on and below the diagonal, 1-based."""
    out = matrix(n, n, lower)
    return out + np.tril(out, -1).T


def ex_1_1() -> Problem:
    """Van Dooren 1981, Ex. II: R = 0 (singular), X = I."""
    A = np.array([[2.0, -1.0], [1.0, 0.0]])
    C = np.array([[0.0, 1.0]])
    return Problem(A, np.array([[1.0], [0.0]]), C.T @ C, np.zeros((1, 1)), X=np.eye(2))


def ex_1_2() -> Problem:
    """Ionescu and Weiss 1992: R singular, an indefinite Q and a cross term S."""
    A = np.array([[0.0, 1.0], [0.0, -1.0]])
    B = np.array([[1.0, 0.0], [2.0, 1.0]])
    Q = np.array([[-4.0, -4.0], [-4.0, 7.0]]) / 11.0
    R = np.array([[9.0, 3.0], [3.0, 1.0]])
    S = np.array([[3.0, 1.0], [-1.0, 7.0]])
    return Problem(A, B, Q, R, S=S)


def ex_1_3() -> Problem:
    """Jonckheere 1981: (A, B) controllable, no solution X <= 0; the stabilising X is known."""
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    X = np.array([[1.0, 2.0], [2.0, 2.0 + np.sqrt(5.0)]])
    return Problem(A, np.array([[0.0], [1.0]]), np.array([[1.0, 2.0], [2.0, 4.0]]), np.eye(1), X=X)


def ex_1_4() -> Problem:
    """Sun 1998: R singular, Q indefinite; X = diag(1e5, 1e3, -9.9).

    The collection lists X = diag(1e5, 1e3, 0), which does not solve the equation with
    Q33 = -10: A's third column is 0.01 e2 and F = A^T X B has a zero third row, so the (3, 3)
    entry of the DARE reads 1e-4 X22 - X33 + Q33 = 0, X33 = 0.1 - 10 (the other entries are as
    listed: X11 = Q11, and X22 = 1e-2 X11 + Q22 - (1e-1 X11)^2 / X11)."""
    A = matrix(3, 3, {(1, 2): 0.1, (2, 3): 0.01})
    B = matrix(3, 2, {(1, 1): 1.0, (3, 2): 1.0})
    Q = np.diag([1e5, 1e3, -10.0])
    return Problem(A, B, Q, np.diag([0.0, 1.0]), X=np.diag([1e5, 1e3, -9.9]))


def ex_1_5() -> Problem:
    """Ackerson and Fu 1970: satellite control."""
    A = np.array(
        [
            [0.998, 0.067, 0.0, 0.0],
            [-0.067, 0.998, 0.0, 0.0],
            [0.0, 0.0, 0.998, 0.153],
            [0.0, 0.0, -0.153, 0.998],
        ]
    )
    B = np.array([[0.0033, 0.02], [0.1, -0.0007], [0.04, 0.0073], [-0.0028, 0.1]])
    Q = symmetric(
        4,
        {(1, 1): 1.87, (4, 1): -0.244, (2, 2): 0.744, (3, 2): 0.205, (3, 3): 0.589, (4, 4): 1.048},
    )
    return Problem(A, B, Q, np.eye(2))


def ex_1_6() -> Problem:
    """Litkouhi 1983: a system with slow and fast modes."""
    A = np.array(
        [
            [0.98475, -0.079903, 0.0009054, -0.0010765],
            [0.041588, 0.99899, -0.035855, 0.012684],
            [-0.54662, 0.044916, -0.32991, 0.19318],
            [2.6624, -0.10045, -0.92455, -0.26325],
        ]
    )
    B = np.array(
        [[0.0037112, 0.0007361], [-0.087051, 9.3411e-6], [-1.19844, -4.1378e-4],
         [-3.1927, 9.2535e-4]]
    )  # fmt: skip
    return Problem(A, B, 0.01 * np.eye(4), np.eye(2))


def ex_1_7() -> Problem:
    """Lu and Lin 1993, Ex. 4.3."""
    A = np.array(
        [
            [-0.6, -2.2, -3.6, -5.400018],
            [1.0, 0.6, 0.8, 3.399982],
            [0.0, 1.0, 1.8, 3.799982],
            [0.0, 0.0, 0.0, -0.999982],
        ]
    )
    B = np.array(
        [[1.0, -1.0, -1.0, -1.0], [0.0, 1.0, -1.0, -1.0], [0.0, 0.0, 1.0, -1.0],
         [0.0, 0.0, 0.0, 1.0]]
    )  # fmt: skip
    C = np.array([[1.0, 1.0, 2.0, 4.0], [0.0, 1.0, 1.0, 2.0], [0.0, 0.0, 1.0, 1.0],
                  [0.0, 0.0, 0.0, 1.0]])  # fmt: skip
    Q0 = symmetric(4, {(1, 1): 2.0, (2, 1): -1.0, (2, 2): 2.0, (3, 2): -1.0, (3, 3): 2.0})
    return Problem(A, B, C.T @ Q0 @ C, np.eye(4))


def ex_1_8() -> Problem:
    """Gajic and Shen 1993, Sec. 2.7.4: a chemical plant."""
    A = np.array(
        [
            [0.95407, 0.019643, 0.003597, 0.000673, 0.00019],
            [0.40849, 0.41317, 0.16084, 0.044679, 0.011971],
            [0.12217, 0.26326, 0.36149, 0.1593, 0.12383],
            [0.041118, 0.12858, 0.27209, 0.21442, 0.40976],
            [0.001305, 0.005808, 0.01875, 0.036162, 0.9428],
        ]
    )
    B = np.array(
        [[0.000434, -0.000122], [0.026606, -0.010453], [0.03753, -0.0551], [0.036076, -0.066],
         [0.004617, -0.009148]]
    )  # fmt: skip
    return Problem(A, B, np.eye(5), np.eye(2))


def ex_1_9() -> Problem:
    """Davison and Wang 1974: a cross term S."""
    A = matrix(6, 6, {(1, 2): 1.0, (2, 3): 1.0, (4, 5): 1.0, (5, 6): 1.0})
    B = matrix(6, 2, {(3, 1): 1.0, (6, 2): 1.0})
    C = matrix(2, 6, {(1, 1): 1.0, (1, 2): 1.0, (2, 4): 1.0, (2, 5): -1.0})
    S = matrix(6, 2, {(1, 1): 1.0, (2, 1): 1.0, (4, 1): 1.0, (5, 1): -1.0})
    return Problem(A, B, C.T @ C, np.diag([3.0, 1.0]), S=S)


def ex_1_10() -> Problem:
    """Patnaik et al. 1980: a tubular ammonia reactor."""
    A = np.array(
        [
            [0.8701, 0.135, 0.01159, 0.0005014, -0.03722, 0.0003484, 0.0, 0.004242, 0.007249],
            [0.07655, 0.8974, 0.01272, 0.0005504, -0.04016, 0.0003743, 0.0, 0.00453, 0.007499],
            [-0.1272, 0.3575, 0.817, 0.001455, -0.1028, 0.000987, 0.0, 0.01185, 0.01872],
            [-0.3635, 0.6339, 0.07491, 0.7966, -0.2735, 0.002653, 0.0, 0.03172, 0.04882],
            [-0.96, 1.6459, -0.1289, -0.005597, 0.07142, 0.007108, 0.0, 0.08452, 0.1259],
            [-0.6644, 0.11296, -0.08889, -0.003854, 0.08447, 0.0136, 0.0, 0.1443, 0.1016],
            [-0.4102, 0.693, -0.05471, -0.002371, 0.06649, 0.01249, 0.0001063, 0.09997, 0.06967],
            [-0.1799, 0.3017, -0.02393, -0.001035, 0.06059, 0.02216, 0.0, 0.2139, 0.03554],
            [-0.3451, 0.5804, -0.04596, -0.001989, 0.1056, 0.01986, 0.0, 0.2191, 0.2152],
        ]
    )
    B = np.array(
        [
            [0.000476, -0.00005701, -0.008368],
            [0.0000879, -0.0004773, -0.000273],
            [0.0001482, -0.001312, 0.0008876],
            [0.0003892, -0.003513, 0.00248],
            [0.001034, -0.009275, 0.00668],
            [0.0007203, -0.006159, 0.003834],
            [0.0004454, -0.003683, 0.002029],
            [0.0001971, -0.001554, 0.0006937],
            [0.0003773, -0.003028, 0.001469],
        ]
    )
    C = matrix(2, 9, {(1, 1): 1.0, (2, 5): 1.0})
    return Problem(A, B, C.T @ (50.0 * np.eye(2)) @ C, np.eye(3))


def paper_machine_weights(C: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Q = C^T Q0 C, R of Sima 1996 (Examples 1.11 and 1.12)."""
    return C.T @ np.diag([0.5, 5.0, 0.5, 5.0]) @ C, np.diag([400.0, 700.0])


def ex_1_11() -> Problem:
    """Sima 1996, Sec. 1.2.2: a paper machine model with error integrators."""
    A = matrix(
        11,
        11,
        {(2, 1): 1.0, (3, 2): 1.0, (4, 3): 1.0, (5, 4): 1.0, (6, 5): 0.222, (6, 6): 0.778,
         (7, 5): 0.4, (7, 7): 0.6, (8, 8): 1.372, (8, 9): -0.47, (9, 8): 1.0, (10, 6): -15.0,
         (10, 10): 1.0, (11, 7): -7.0, (11, 8): 5.357, (11, 9): 3.943, (11, 11): 1.0},
    )  # fmt: skip
    B = matrix(11, 2, {(1, 1): 1.0, (8, 2): 0.098})
    C = matrix(
        4, 11,
        {(1, 6): 15.0, (2, 7): 7.0, (2, 8): -5.357, (2, 9): -3.943, (3, 10): 1.0, (4, 11): 1.0},
    )  # fmt: skip
    return Problem(A, B, *paper_machine_weights(C))


def ex_1_12() -> Problem:
    """Sima 1996, Ex. 2.6: a paper machine model with disturbances."""
    entries = {(i, i + 1): 1.0 for i in range(1, 11)}
    entries.update(
        {(6, 7): 0.0, (8, 9): 0.0, (12, 12): 1.0, (13, 13): 1.0, (12, 1): -3.318,
         (13, 1): -1.5484, (6, 6): 0.7788, (8, 7): -0.4724, (13, 7): 0.3981, (8, 8): 1.3746,
         (13, 8): 0.5113, (13, 9): 5.7865, (11, 11): 0.8071}
    )  # fmt: skip
    A = matrix(13, 13, entries)
    B = matrix(13, 2, {(6, 1): 1.0, (8, 2): 1.0})
    C = matrix(
        4, 13,
        {(1, 1): 3.318, (2, 1): 1.5484, (2, 7): -0.3981, (2, 8): -0.5113, (2, 9): -5.7865,
         (3, 12): 1.0, (4, 13): 1.0},
    )  # fmt: skip
    return Problem(A, B, *paper_machine_weights(C))


def ex_2_1(r: float = 1e6) -> Problem:
    """Laub 1979, Ex. 2: uncontrollable-unobservable data; X = (1 + sqrt(1 + 4 r)) / 2 Q."""
    A = np.array([[4.0, 3.0], [-4.5, -3.5]])
    Q = np.array([[9.0, 6.0], [6.0, 4.0]])
    X = 0.5 * (1.0 + np.sqrt(1.0 + 4.0 * r)) * Q
    return Problem(A, np.array([[1.0], [-1.0]]), Q, np.array([[r]]), X=X)


def ex_2_2(eps: float = 1e6) -> Problem:
    """Laub 1979, Ex. 3: R = diag(1 / (3 eps), 3 eps), ill-conditioned as eps grows."""
    A = np.diag([0.9512, 0.9048])
    B = np.array([[4.877, 4.877], [-1.1895, 3.569]])
    R = np.diag([1.0 / (3.0 * eps), 3.0 * eps])
    return Problem(A, B, np.diag([0.005, 0.02]), R)


def ex_2_3(eps: float = 1e6) -> Problem:
    """Increasingly badly scaled as eps grows; X = diag(1, 1 + eps^2)."""
    A = np.array([[0.0, eps], [0.0, 0.0]])
    return Problem(A, np.array([[0.0], [1.0]]), np.eye(2), np.eye(1), X=np.diag([1.0, 1 + eps**2]))


def ex_2_4(eps: float = 1e6) -> Problem:
    """Petkov et al. 1989: badly scaled as eps grows; V = I - (2/3) 1 1^T, A = V diag(0, 1, 3) V,
    Q = R = eps I, X = eps V diag(1, (1 + sqrt 5) / 2, (9 + sqrt 85) / 2) V."""
    V = np.eye(3) - 2.0 / 3.0 * np.ones((3, 3))
    A = V @ np.diag([0.0, 1.0, 3.0]) @ V
    X = eps * V @ np.diag([1.0, (1 + np.sqrt(5.0)) / 2, (9 + np.sqrt(85.0)) / 2]) @ V
    return Problem(A, np.eye(3), eps * np.eye(3), eps * np.eye(3), X=X)


def ex_2_5(tau: float = 1e8, d: float = 1.0, k: float = 1.0, r: float = 0.25) -> Problem:
    """Pappas et al. 1980: process control of a paper machine; X = diag(x11, 1, 1, 1)."""
    t = d / tau
    beta, alpha = k * t, 1.0 - t
    A = np.diag([1.0, 1.0, 1.0], -1)
    A[0, 0] = alpha
    B = matrix(4, 1, {(1, 1): beta})
    c = r * (alpha + 1) * (alpha - 1) + beta**2
    X = np.eye(4)
    X[0, 0] = (c + np.sqrt(c * c + 4 * beta**2 * r)) / (2 * beta**2)
    return Problem(A, B, matrix(4, 4, {(4, 4): 1.0}), np.array([[r]]), X=X)


def ex_4_1(n: int = 100, r: float = 1.0) -> Problem:
    """Pappas et al. 1980, Ex. 3: a shift of order n; X = diag(1, 2, ..., n)."""
    A = np.diag(np.ones(n - 1), 1)
    B = matrix(n, 1, {(n, 1): 1.0})
    return Problem(A, B, np.eye(n), np.array([[r]]), X=np.diag(np.arange(1.0, n + 1)))


PROBLEMS = {
    "1.1": ex_1_1,
    "1.2": ex_1_2,
    "1.3": ex_1_3,
    "1.4": ex_1_4,
    "1.5": ex_1_5,
    "1.6": ex_1_6,
    "1.7": ex_1_7,
    "1.8": ex_1_8,
    "1.9": ex_1_9,
    "1.10": ex_1_10,
    "1.11": ex_1_11,
    "1.12": ex_1_12,
    "2.1": ex_2_1,
    "2.2": ex_2_2,
    "2.3": ex_2_3,
    "2.4": ex_2_4,
    "2.5": ex_2_5,
    "4.1": ex_4_1,
    # extreme parameters
    "2.1 r=1e-8": lambda: ex_2_1(r=1e-8),
    "2.2 eps=1e8 (cond R 9e16)": lambda: ex_2_2(eps=1e8),
    "2.3 eps=1e8": lambda: ex_2_3(eps=1e8),
    "2.4 eps=1e-6": lambda: ex_2_4(eps=1e-6),
    "2.5 tau=1e-8": lambda: ex_2_5(tau=1e-8),
}


def residual_matrix(p: Problem, X: np.ndarray) -> tuple[np.ndarray, float]:
    """The DARE residual matrix of X and the size of its terms (written out independently)."""
    S = 0.0 if p.S is None else p.S
    F = p.A.T @ X @ p.B + S
    FK = F @ np.linalg.solve(p.R + p.B.T @ X @ p.B, F.T)
    AXA = p.A.T @ X @ p.A
    res = AXA - X - FK + p.Q
    scale = sum(np.linalg.norm(M) for M in (AXA, X, FK, p.Q))
    return res, float(scale)


def stein_inverse_norm(Ac: np.ndarray) -> float:
    """||Omega^-1||_F, Omega(Z) = Ac^T Z Ac - Z, estimated on two right-hand sides."""
    M = np.random.default_rng(0).standard_normal(Ac.shape)
    with warnings.catch_warnings():  # an ill-conditioned Stein operator is a large norm
        warnings.simplefilter("ignore", linalg.LinAlgWarning)
        return max(
            np.linalg.norm(linalg.solve_discrete_lyapunov(Ac.T, W)) / np.linalg.norm(W)
            for W in (np.eye(len(Ac)), M + M.T)
        )


def scipy_solution(p: Problem) -> np.ndarray | None:
    """SciPy's X, or None where SciPy raises (or returns something that is not finite)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", linalg.LinAlgWarning)
            X = linalg.solve_discrete_are(p.A, p.B, p.Q, p.R, s=p.S)
    except (np.linalg.LinAlgError, ValueError):
        return None
    return X if np.all(np.isfinite(X)) else None


@pytest.mark.parametrize("name", list(PROBLEMS))
def test_darex_problem_is_solved(name):
    p = PROBLEMS[name]()
    result = flexarm.dare(p.A, p.B, p.Q, p.R, p.S)
    X = np.array(result.X)
    np.testing.assert_array_equal(X, X.T)
    res, scale = residual_matrix(p, X)
    relative = np.linalg.norm(res) / scale
    assert relative < 1e-12, relative
    assert result.residual < 1e-12
    Ac = p.A - p.B @ result.K
    radius = np.abs(np.linalg.eigvals(Ac)).max()
    assert radius < 1.0, radius
    # Each reference, where there is one, within the conditioning: ||X - X_ref|| <=
    # 10 ||Omega^-1|| (||Res(X)|| + ||Res(X_ref)|| + 10 eps scale).
    kappa = stein_inverse_norm(Ac)
    floor = 10 * EPS * scale
    # SciPy where there is no closed form, and on the small problems (its QZ on the 201 x 201
    # pencil of Example 4.1 alone would take half a second)
    use_scipy = p.X is None or len(p.A) <= 20
    references = {"closed form": p.X, "SciPy": scipy_solution(p) if use_scipy else None}
    for label, reference in references.items():
        if reference is None:
            continue
        reference_res, _ = residual_matrix(p, reference)
        bound = 10 * kappa * (np.linalg.norm(res) + np.linalg.norm(reference_res) + floor)
        difference = np.linalg.norm(X - reference)
        assert difference <= bound, (label, difference, bound)


def test_singular_and_badly_conditioned_r_take_the_extended_pencil():
    """R = 0, a singular R and cond(R) = 9e16 go to the pencil; a well-conditioned R keeps the
    fast path (docs/lqr.md, Sec. 10)."""
    for name in ("1.1", "1.2", "1.4", "2.2 eps=1e8 (cond R 9e16)"):
        p = PROBLEMS[name]()
        assert flexarm.dare(p.A, p.B, p.Q, p.R, p.S).method == "pencil", name
    for name in ("1.3", "1.5", "2.1", "4.1"):
        p = PROBLEMS[name]()
        result = flexarm.dare(p.A, p.B, p.Q, p.R, p.S)
        assert result.method == "cayley", name
        assert result.cayley_condition > 0


def test_a_singular_r_that_leaves_r_plus_btxb_singular_is_refused():
    """An input with neither an effect (B u = 0) nor a cost (R u = 0, S u = 0): R + B^T X B is
    singular for every X, the problem is ill-posed."""
    A, Q = np.diag([0.5, 2.0]), np.eye(2)
    B = np.array([[1.0, 0.0], [1.0, 0.0]])
    with pytest.raises(flexarm.NoStabilizingSolutionError, match=r"R \+ B\^T X B is singular"):
        flexarm.dare(A, B, Q, np.diag([1.0, 0.0]))


def test_no_stabilising_solution_is_refused_with_a_reason_also_with_a_singular_r():
    """Unit-circle eigenvalues of the pencil: a rotation that the cost does not see, with R = 0
    (and a zero cross term, so that only the pencil's test can see it), and the scalar
    a = b = 1, q = -1, r = 1, whose x^2 + x + 1 = 0 has no real root. With r = 0 the same
    scalar is solvable: x = -1, K = 1, a - b K = 0. A cost of zero is a singular pencil."""
    A = linalg.block_diag([[np.cos(0.3), -np.sin(0.3)], [np.sin(0.3), np.cos(0.3)]], 0.5)
    B, Q = np.array([[0.0], [1.0], [1.0]]), np.diag([0.0, 0.0, 1.0])
    with pytest.raises(flexarm.NoStabilizingSolutionError, match="unit circle"):
        flexarm.dare(A, B, Q, 0.0, S=np.zeros((3, 1)))
    with pytest.raises(flexarm.NotDetectableError, match="unit circle"):
        flexarm.dare(A, B, Q, 0.0)
    with pytest.raises(flexarm.NoStabilizingSolutionError, match="pencil is singular"):
        flexarm.dare(A, B, np.zeros((3, 3)), 0.0, S=np.zeros((3, 1)))
    with pytest.raises(flexarm.NoStabilizingSolutionError, match="unit circle"):
        flexarm.dare(1.0, 1.0, -1.0, 1.0)
    result = flexarm.dare(1.0, 1.0, -1.0, 0.0)
    np.testing.assert_allclose(result.X, [[-1.0]], rtol=1e-14)
    np.testing.assert_allclose(result.K, [[1.0]], rtol=1e-14)
