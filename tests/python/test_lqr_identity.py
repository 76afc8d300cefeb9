"""The velocity-block identity of the CARE (flexarm.lqr_identity) against SciPy's Riccati
solutions, a closed form and flexarm's own LQR design."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from flexarm.config import load_scenario
from flexarm.exceptions import InvalidParameterError
from flexarm.lqr import lqr, paper_weights
from flexarm.lqr_identity import velocity_identity


def _random_second_order(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """A, B of M q'' + D q' + K q = b u with M > 0, K >= 0, D >= 0 drawn at random."""
    x = rng.standard_normal((n, n))
    mass = x @ x.T + n * np.eye(n)
    y = rng.standard_normal((n, n))
    stiffness = y @ y.T
    damping = 0.1 * stiffness + 0.05 * np.eye(n)
    b = rng.standard_normal(n)
    minv = np.linalg.inv(mass)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ stiffness, -minv @ damping]])
    B = np.concatenate([np.zeros(n), minv @ b])[:, None]
    return A, B


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_scipy_lqr_gains_with_position_only_weights_satisfy_it(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 2 + seed
    A, B = _random_second_order(rng, n)
    w = rng.standard_normal((n, n))
    Q = scipy.linalg.block_diag(w @ w.T, np.zeros((n, n)))
    R = float(rng.uniform(0.1, 10.0))
    P = scipy.linalg.solve_continuous_are(A, B, Q, np.array([[R]]))
    K = (B.T @ P / R).ravel()
    result = velocity_identity(A, B, K)
    assert abs(result.residual) < 1e-9
    assert result.satisfied


def test_velocity_weights_leave_the_residual_the_closed_form_predicts() -> None:
    # with Q = blkdiag(Q_p, Q_v): 2 K_p b~ - 2 K_v D~ b~ - (K_v b~)^2 = -b~^T Q_v b~ / R
    rng = np.random.default_rng(7)
    n = 3
    A, B = _random_second_order(rng, n)
    qv = np.diag(rng.uniform(0.5, 2.0, n))
    Q = scipy.linalg.block_diag(np.eye(n), qv)
    R = 0.7
    P = scipy.linalg.solve_continuous_are(A, B, Q, np.array([[R]]))
    K = (B.T @ P / R).ravel()
    result = velocity_identity(A, B, K)
    b_tilde = B[n:, 0]
    difference = result.position_term - result.damping_term - result.velocity_term
    np.testing.assert_allclose(difference, -(b_tilde @ qv @ b_tilde) / R, rtol=1e-8)
    assert not result.satisfied


def test_double_integrator_closed_form() -> None:
    # J theta'' = u, Q = diag(q, 0), R = r: K = [sqrt(q / r), sqrt(2 J sqrt(q / r))]
    J, q, r = 0.04, 10.0, 2.0
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([0.0, 1.0 / J])
    kp = np.sqrt(q / r)
    result = velocity_identity(A, B, [kp, np.sqrt(2 * J * kp)])
    assert abs(result.residual) < 1e-14
    assert not velocity_identity(A, B, [kp, 1.1 * np.sqrt(2 * J * kp)]).satisfied


@pytest.mark.parametrize("normalization", ["unit_tip", "mass", "classical"])
@pytest.mark.parametrize(
    "damping",
    [
        {"model.damping.zeta1": 0.01},
        {"model.damping.kind": "modal_ratios", "model.damping.zeta1": 0.01},
        {},  # the default
    ],
)
def test_flexarm_designed_gain_satisfies_it_and_survives_printing(
    normalization: str, damping: dict
) -> None:
    s = load_scenario(overrides={"model.normalization": normalization, **damping})
    model = s.model
    K = lqr(model.A, model.B, *paper_weights(2))[0].ravel()
    assert abs(velocity_identity(model.A, model.B, K).residual) < 1e-9
    # the same gain printed to 4 decimals, as the paper prints its own, stays within the bound
    printed = velocity_identity(model.A, model.B, np.round(K, 4), decimals=4)
    assert printed.satisfied
    # and the bound is small: a residual of 0.1 cannot come from the fourth decimal
    assert printed.rounding < 0.05


def test_a_perturbed_velocity_gain_fails() -> None:
    model = load_scenario().model
    K = lqr(model.A, model.B, *paper_weights(2))[0].ravel()
    K[3] *= 1.05  # the hub-velocity gain
    assert not velocity_identity(model.A, model.B, K, decimals=4).satisfied


def test_bad_input_is_named() -> None:
    A = np.array([[0.0, 1.0], [-1.0, -0.1]])
    with pytest.raises(InvalidParameterError, match="K must be 2 finite numbers"):
        velocity_identity(A, [0.0, 1.0], [1.0])
    with pytest.raises(InvalidParameterError, match="second-order form"):
        velocity_identity(np.array([[1.0, 1.0], [-1.0, -0.1]]), [0.0, 1.0], [1.0, 1.0])
    with pytest.raises(InvalidParameterError, match="decimals"):
        velocity_identity(A, [0.0, 1.0], [1.0, 1.0], decimals=-1)
    with pytest.raises(InvalidParameterError, match="2n x 2n"):
        velocity_identity(np.eye(3), [0.0, 1.0, 1.0], [1.0, 1.0, 1.0])
