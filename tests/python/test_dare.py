"""flexarm.dare and flexarm.dlqr against SciPy and python-control (docs/lqr.md, Sec. 10)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from helpers import assert_same_set
from scipy import linalg

import flexarm
from flexarm import _core
from flexarm.config import load_scenario
from flexarm.controllers.lqr import weights as scenario_weights

EPS = np.finfo(float).eps


def residual(A, B, Q, R, S, E, X) -> float:
    """The relative DARE residual, written out independently of the C++ one."""
    F = A.T @ X @ B + (0.0 if S is None else S)
    FK = F @ np.linalg.solve(R + B.T @ X @ B, F.T)
    AXA = A.T @ X @ A
    EXE = X if E is None else E.T @ X @ E
    res = AXA - EXE - FK + Q
    scale = np.linalg.norm(AXA) + np.linalg.norm(EXE) + np.linalg.norm(FK) + np.linalg.norm(Q)
    return float(np.linalg.norm(res) / scale)


def dare_condition(A, B, Q, R, X) -> float:
    """A condition estimate of the DARE in the style of Byers' for the CARE: ||Omega^-1||
    (||Q|| + ||A||^2 ||X|| + ||A||^2 ||G|| ||X||^2) / ||X||, Omega(Z) = Ac^T Z Ac - Z, with
    ||Omega^-1|| from SciPy's Stein solver on two right-hand sides."""
    K = np.linalg.solve(R + B.T @ X @ B, B.T @ X @ A)
    Ac = A - B @ K
    G = B @ np.linalg.solve(R, B.T)
    M = np.random.default_rng(0).standard_normal(A.shape)
    with warnings.catch_warnings():  # an ill-conditioned Stein operator is a large kappa
        warnings.simplefilter("ignore", linalg.LinAlgWarning)
        inv = max(
            np.linalg.norm(linalg.solve_discrete_lyapunov(Ac.T, W)) / np.linalg.norm(W)
            for W in (np.eye(len(A)), M + M.T)
        )
    nx, na = np.linalg.norm(X), np.linalg.norm(A)
    return float(inv * (np.linalg.norm(Q) + na**2 * nx + na**2 * np.linalg.norm(G) * nx**2) / nx)


def compare_with_scipy(A, B, Q, R, S=None, E=None, method="auto") -> float:
    """Solve with both; assert agreement within the conditioning; return flexarm's residual."""
    if E is None:
        x_scipy = linalg.solve_discrete_are(A, B, Q, R, s=S)
    else:
        # SciPy's own e= path refuses most of these random descriptor problems ("eigenvalues too
        # close to the unit circle", though the closed loop is far from it): its reference is
        # the equivalent standard problem in E^T X E with (E^-1 A, E^-1 B).
        Ei = np.linalg.inv(E)
        x_scipy = Ei.T @ linalg.solve_discrete_are(Ei @ A, Ei @ B, Q, R, s=S) @ Ei
    result = flexarm.dare(A, B, Q, R, S, E, method=method)
    if method != "auto":
        assert result.method == method
    r_flexarm = residual(A, B, Q, R, S, E, result.X)
    r_scipy = residual(A, B, Q, R, S, E, x_scipy)
    assert r_flexarm <= 10 * r_scipy or r_flexarm < 1e-13, (r_flexarm, r_scipy)
    if E is None and S is None:
        kappa = dare_condition(A, B, Q, R, result.X)
        difference = np.linalg.norm(result.X - x_scipy) / np.linalg.norm(x_scipy)
        assert difference <= 10 * kappa * (r_flexarm + r_scipy + 10 * EPS), (difference, kappa)
    else:
        np.testing.assert_allclose(result.X, x_scipy, rtol=1e-8, atol=1e-8 * abs(x_scipy).max())
    closed = A - B @ result.K
    eig = np.linalg.eigvals(closed if E is None else np.linalg.solve(E, closed))
    assert np.abs(eig).max() < 1
    assert_same_set(result.closed_loop_eigenvalues, eig, rtol=1e-7, atol=1e-12)
    assert r_flexarm / 10 - 1e-14 <= result.residual <= 10 * r_flexarm + 1e-14
    return r_flexarm


def random_system(rng, n, m):
    A = rng.standard_normal((n, n))
    A *= 1.2 / np.abs(np.linalg.eigvals(A)).max()  # some modes unstable, none extreme
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((n, n))
    Rf = rng.standard_normal((m, m))
    return A, B, C.T @ C, Rf @ Rf.T + m * np.eye(m)


def test_random_systems_of_order_1_to_40_agree_with_scipy():
    rng = np.random.default_rng(515)
    for n in range(1, 41):
        compare_with_scipy(*random_system(rng, n, 1 + n // 8))


def test_cross_term_and_descriptor_agree_with_scipy():
    rng = np.random.default_rng(516)
    for n in (1, 3, 8, 20):
        A, B, Q, R = random_system(rng, n, 2)
        S = 0.3 * rng.standard_normal((n, 2))
        Q = Q + S @ np.linalg.solve(R, S.T)  # [Q S; S^T R] >= 0
        E = np.eye(n) + 0.2 * rng.standard_normal((n, n))
        compare_with_scipy(A, B, Q, R, S=S)
        compare_with_scipy(A, B, Q, R, E=E)
        compare_with_scipy(A, B, Q, R, S=S, E=E)


def test_the_extended_pencil_alone_agrees_with_scipy():
    """The QZ path on problems the fast path also solves: random orders 1-20, with S and E."""
    rng = np.random.default_rng(521)
    for n in (1, 2, 5, 9, 20):
        A, B, Q, R = random_system(rng, n, 1 + n // 4)
        compare_with_scipy(A, B, Q, R, method="pencil")
        S = 0.3 * rng.standard_normal(B.shape)
        E = np.eye(n) + 0.2 * rng.standard_normal((n, n))
        compare_with_scipy(A, B, Q + S @ np.linalg.solve(R, S.T), R, S=S, E=E, method="pencil")


def test_widely_scaled_systems_agree_with_scipy():
    rng = np.random.default_rng(517)
    for n, decades in ((4, 6), (8, 8), (15, 10)):
        A, B, Q, R = random_system(rng, n, 2)
        t = np.logspace(-decades / 2, decades / 2, n)
        compare_with_scipy(A * t[None, :] / t[:, None], B / t[:, None], Q * np.outer(t, t), R)
        # cheap control: the Cayley transform's condition grows as the weights' ratio squared
        # (docs/lqr.md, Sec. 10); refinement restores the accuracy up to 1e4 here, and at 1e8
        # the Cayley path fails and the extended pencil solves it
        compare_with_scipy(A, B, 1e4 * Q, R / 1e4)
        assert flexarm.dare(A, B, 1e8 * Q, R / 1e8).method == "pencil"
        compare_with_scipy(A, B, 1e8 * Q, R / 1e8)
        compare_with_scipy(A, 1e-4 * B, Q, R)  # an input that barely acts


def test_eigenvalues_near_the_unit_circle_agree_with_scipy():
    rng = np.random.default_rng(518)
    for k, radius in ((2, 1 - 1e-6), (4, 1 + 1e-7), (6, 1 - 1e-9), (10, 1.0)):
        angles = rng.uniform(0.1, 3.0, k // 2)
        blocks = [
            radius * np.array([[np.cos(w), -np.sin(w)], [np.sin(w), np.cos(w)]]) for w in angles
        ]
        V, _ = np.linalg.qr(rng.standard_normal((k, k)))
        A = V @ linalg.block_diag(*blocks) @ V.T
        _, B, Q, R = random_system(rng, k, 2)
        compare_with_scipy(A, B, Q, R)


def test_indefinite_q_is_solved_as_scipy_does():
    rng = np.random.default_rng(519)
    for n in (2, 6, 12):
        A, B, _, R = random_system(rng, n, 2)
        A *= 0.8 / np.abs(np.linalg.eigvals(A)).max()  # stable: Q = 0 is solvable
        W = rng.standard_normal((n, n))
        compare_with_scipy(A, B, 0.02 * (W + W.T), R)


def test_the_arm_model_sampled_at_the_loop_rate():
    """The paper's model at 1 kHz (exact zero-order hold) with the paper's weights."""
    scenario = load_scenario()
    model = scenario.model
    zoh = _core.zoh_discretize(model.A, model.B[:, 0], 1.0 / scenario.rate_hz)
    Q, R = scenario_weights(scenario)
    compare_with_scipy(zoh.Phi, zoh.Gamma[:, None], Q, R)


def test_dlqr_matches_python_control():
    control = pytest.importorskip("control")
    rng = np.random.default_rng(520)
    for n in (1, 4, 9):
        A, B, Q, R = random_system(rng, n, 2)
        K, S, E = flexarm.dlqr(A, B, Q, R)
        Kc, Sc, Ec = control.dlqr(A, B, Q, R)
        np.testing.assert_allclose(K, Kc, rtol=1e-8, atol=1e-10)
        np.testing.assert_allclose(S, Sc, rtol=1e-8, atol=1e-10 * abs(Sc).max())
        assert_same_set(E, Ec, rtol=1e-8, atol=1e-12)
        N = 0.1 * rng.standard_normal((n, 2))
        K, S, _ = flexarm.dlqr(A, B, Q + N @ np.linalg.solve(R, N.T), R, N)
        Kc, Sc, _ = control.dlqr(A, B, Q + N @ np.linalg.solve(R, N.T), R, N)
        np.testing.assert_allclose(K, Kc, rtol=1e-8, atol=1e-10)


def test_scalar_dare_is_the_golden_ratio():
    phi = (1 + 5**0.5) / 2
    K, S, E = flexarm.dlqr(1.0, 1.0, 1.0, 1.0)
    np.testing.assert_allclose(S, [[phi]], rtol=1e-14)
    np.testing.assert_allclose(K, [[1 / phi]], rtol=1e-14)
    np.testing.assert_allclose(E, [1 / phi**2], rtol=1e-14)


def test_bad_input_and_missing_solutions_are_named():
    A, B, Q, R = 0.5 * np.eye(2), np.ones((2, 1)), np.eye(2), np.eye(1)
    with pytest.raises(flexarm.InvalidParameterError, match="B must have n = 2 rows"):
        flexarm.dare(A, np.ones((3, 1)), Q, R)
    with pytest.raises(flexarm.InvalidParameterError, match="A must be square"):
        flexarm.dare(np.ones((2, 3)), B, Q, R)
    with pytest.raises(flexarm.InvalidParameterError, match="Q must be symmetric"):
        flexarm.dare(A, B, np.array([[1.0, 0.5], [0.0, 1.0]]), R)
    with pytest.raises(flexarm.InvalidParameterError, match="R must be symmetric positive semi"):
        flexarm.dare(A, B, Q, -1.0)
    with pytest.raises(flexarm.InvalidParameterError, match="method must be 'auto'"):
        flexarm.dare(A, B, Q, R, method="qz")
    with pytest.raises(flexarm.InvalidParameterError, match="method cayley needs R positive"):
        flexarm.dare(A, B, Q, 0.0, method="cayley")
    with pytest.raises(flexarm.InvalidParameterError, match="E must be nonsingular"):
        flexarm.dare(A, B, Q, R, E=np.zeros((2, 2)))
    with pytest.raises(flexarm.InvalidParameterError, match="S must be 2 x 1"):
        flexarm.dare(A, B, Q, R, S=np.ones((3, 1)))
    with pytest.raises(flexarm.InvalidParameterError, match="Q must be symmetric positive semi"):
        flexarm.dlqr(A, B, np.diag([1.0, -1.0]), R)
    with pytest.raises(flexarm.NotStabilizableError, match=r"eigenvalue 2 ") as err:
        flexarm.dare(np.diag([2.0, 0.5]), np.array([[0.0], [1.0]]), Q, R)
    assert isinstance(err.value, ValueError)
    rotation = np.array([[np.cos(0.3), -np.sin(0.3)], [np.sin(0.3), np.cos(0.3)]])
    with pytest.raises(flexarm.NotDetectableError, match="unit circle"):
        flexarm.dare(rotation, np.array([[0.0], [1.0]]), np.zeros((2, 2)), R)
    with pytest.raises(flexarm.NoStabilizingSolutionError, match="unit circle"):
        flexarm.dare(1.0, 1.0, -1.0, 1.0)
