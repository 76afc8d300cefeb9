"""The AMM's state in block order, x = [theta, q_1..q_n, theta', q_1'..q_n'] (paper Eq. (7)),
and the other orders a state-sized vector (x0, a gain) may be written in."""

from __future__ import annotations

import numpy as np

from flexarm.exceptions import ScenarioError

__all__ = ["INITIAL_STATE_ORDERS", "read_state_vector", "state_names", "to_block_order"]

INITIAL_STATE_ORDERS = ("block", "printed", "pairs")


def to_block_order(values: np.ndarray, order: str, n_modes: int) -> np.ndarray:
    """Map a state vector read in ``order`` to the model's block order.

    Parameters
    ----------
    values : ndarray, shape (2 (n+1),)
        The vector as written.
    order : {'block', 'printed', 'pairs'}
        'block' is [theta, q_1..q_n, theta', q_1'..q_n'] (paper Eq. (7));
        'printed' is [theta, theta', q_1..q_n, q_1'..q_n'];
        'pairs' is [theta, theta', q_1, q_1', ..., q_n, q_n'].
    n_modes : int

    Returns
    -------
    ndarray, shape (2 (n+1),), in block order.
    """
    n = n_modes
    values = np.asarray(values, dtype=float)
    if values.shape != (2 * (n + 1),):
        raise ScenarioError(f"state vector must have {2 * (n + 1)} entries, got {values.size}")
    if order == "block":
        return values.copy()
    out = np.empty_like(values)
    if order == "printed":
        out[0], out[n + 1] = values[0], values[1]
        out[1 : n + 1] = values[2 : n + 2]
        out[n + 2 :] = values[n + 2 :]
    elif order == "pairs":
        out[0], out[n + 1] = values[0], values[1]
        out[1 : n + 1] = values[2::2]
        out[n + 2 :] = values[3::2]
    else:
        raise ScenarioError(f"order must be one of {INITIAL_STATE_ORDERS}, got {order!r}")
    return out


def read_state_vector(
    values: tuple[float, ...] | list[float], order: str, n_modes: int, key: str
) -> np.ndarray:
    """A state-sized vector (x0, a gain) in the model's block order: either written for n_modes
    (2 (n_modes + 1) entries) or the paper's 6 entries for 2 modes, read for 2 modes and then
    extended with zeros for modes 3..n (n_modes > 2) or cut to mode 1 (n_modes = 1: the
    entries of q_2 and q_2' are dropped).

    Raises
    ------
    ScenarioError
        Naming ``key`` for a vector of another length.
    """
    size = 2 * (n_modes + 1)
    if len(values) == size:
        return to_block_order(np.asarray(values, dtype=float), order, n_modes)
    if len(values) != 6:
        paper = " (or the paper's 6, read for 2 modes)" if size != 6 else ""
        raise ScenarioError(
            f"{key} must have 2 (n_modes + 1) = {size} entries{paper}, got {len(values)}"
        )
    two = to_block_order(np.asarray(values, dtype=float), order, 2)
    kept = min(n_modes, 2)
    out = np.zeros(size)
    out[0 : kept + 1] = two[0 : kept + 1]
    out[n_modes + 1 : n_modes + 2 + kept] = two[3 : 4 + kept]
    return out


def state_names(n_modes: int) -> list[str]:
    """Names of the states in the model's block order."""
    q = [f"q{i + 1}" for i in range(n_modes)]
    return ["theta", *q, "theta_dot", *[f"{name}_dot" for name in q]]
