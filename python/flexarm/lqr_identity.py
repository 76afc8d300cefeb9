"""A structural test of a state-feedback gain: can it be an LQR gain of this model at all?

For a second-order model M q'' + D q' + K q = b u in the state x = [q, q'],

    A = [[0, I], [-M^-1 K, -M^-1 D]],   B = [0; M^-1 b],

a state weight with no velocity terms, Q = blkdiag(Q_p, 0) (the paper's Q = 10 blkdiag(I, 0)),
and a scalar R > 0, write the Riccati solution in blocks P = [[P11, P12], [P12^T, P22]], so
that K = R^-1 B^T P has the position part K_p = R^-1 b~^T P12^T and the velocity part
K_v = R^-1 b~^T P22, with b~ = M^-1 b. The (2, 2) block of the CARE
A^T P + P A - R K^T K + Q = 0 is

    P12 + P12^T - D~^T P22 - P22 D~ - R K_v^T K_v = 0,   D~ = M^-1 D;

taken between b~ and b~ (b~^T P12 b~ = R K_p b~, b~^T P22 = R K_v) it leaves, divided by R, one
scalar identity between the entries of the gain (docs/lqr.md, Sec. 7):

    2 K_p b~ = 2 K_v D~ b~ + (K_v b~)^2.

Neither Q_p nor R appears: a gain that violates it is no LQR gain of the model for any
position-only weight and any R; one that satisfies it may be. :func:`velocity_identity`
evaluates both sides and their relative difference, and the difference that rounding the gain's
entries to a given number of decimals could cause on its own.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from flexarm import validate as check
from flexarm.exceptions import InvalidParameterError
from flexarm.schema import check_number

__all__ = ["FLOATING_POINT_TOLERANCE", "VelocityIdentity", "velocity_identity"]

#: |residual| a gain computed in double precision may show (the solver's own rounding).
FLOATING_POINT_TOLERANCE = 1e-9


@dataclass(frozen=True)
class VelocityIdentity:
    """Both sides of 2 K_p b~ = 2 K_v D~ b~ + (K_v b~)^2 for one gain.

    Attributes
    ----------
    position_term : float
        2 K_p b~, 1/s^2 (K_p in N m per unit position, b~ in 1/(kg m^2) for the hub row).
    damping_term : float
        2 K_v D~ b~, 1/s^2.
    velocity_term : float
        (K_v b~)^2, 1/s^2.
    residual : float
        (position - damping - velocity) / (|position| + |damping| + velocity), in [-1, 1]:
        0 for every LQR gain with a position-only Q; +-1 when one side is negligible beside the
        other.
    rounding : float
        The largest |residual| that rounding each entry of an exact LQR gain to ``decimals``
        decimals could give (first order), 0 without ``decimals``.
    """

    position_term: float
    damping_term: float
    velocity_term: float
    residual: float
    rounding: float

    @property
    def tolerance(self) -> float:
        """|residual| up to which the gain may be an LQR gain: rounding plus floating point."""
        return self.rounding + FLOATING_POINT_TOLERANCE

    @property
    def satisfied(self) -> bool:
        return abs(self.residual) <= self.tolerance

    def to_dict(self) -> dict[str, Any]:
        return {
            "position_term": self.position_term,
            "damping_term": self.damping_term,
            "velocity_term": self.velocity_term,
            "residual": self.residual,
            "rounding": self.rounding,
            "tolerance": self.tolerance,
            "satisfied": self.satisfied,
        }


def _second_order_parts(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """M^-1 D and M^-1 b from A and B, after checking their second-order structure."""
    n2 = A.shape[0]
    if A.shape != (n2, n2) or n2 % 2 or B.shape != (n2, 1):
        raise InvalidParameterError(
            f"A must be 2n x 2n and B 2n x 1 (the state [q, q']), got {A.shape} and {B.shape}"
        )
    n = n2 // 2
    scale = max(float(np.abs(A).max()), 1.0)
    if (
        np.abs(A[:n, :n]).max() > 1e-12 * scale
        or np.abs(A[:n, n:] - np.eye(n)).max() > 1e-12 * scale
        or np.abs(B[:n]).max() > 1e-12 * max(float(np.abs(B).max()), 1e-300)
    ):
        raise InvalidParameterError(
            "A and B must have the second-order form A = [[0, I], [-M^-1 K, -M^-1 D]], "
            "B = [0; M^-1 b] (the state [q, q'])"
        )
    return -A[n:, n:], B[n:, 0]


def velocity_identity(A: Any, B: Any, K: Any, *, decimals: int | None = None) -> VelocityIdentity:
    """Evaluate the velocity-block identity of the CARE for the gain K (u = -K x).

    Parameters
    ----------
    A : array_like, shape (2n, 2n)
        [[0, I], [-M^-1 K, -M^-1 D]], 1/s^2 and 1/s blocks.
    B : array_like, shape (2n,) or (2n, 1)
        [0; M^-1 b].
    K : array_like, shape (2n,)
        The gain in the order of A's state [q, q'].
    decimals : int, optional
        The decimals the entries of K are given to (the paper prints 4): sets ``rounding``.

    Returns
    -------
    VelocityIdentity

    Raises
    ------
    InvalidParameterError
        Shapes that do not match, non-finite entries, A and B not of the second-order form,
        decimals < 0.
    """
    a = check.matrix("A", A)
    b = check.matrix("B", B, column=True)
    k = np.asarray(K, dtype=float).reshape(-1)
    if k.shape != (a.shape[0],) or not np.all(np.isfinite(k)):
        raise InvalidParameterError(
            f"K must be {a.shape[0]} finite numbers (the states of A), got {k.tolist()}"
        )
    d_tilde, b_tilde = _second_order_parts(a, b)
    n = b_tilde.size
    k_p, k_v = k[:n], k[n:]
    position = 2.0 * float(k_p @ b_tilde)
    damping = 2.0 * float(k_v @ (d_tilde @ b_tilde))
    velocity = float(k_v @ b_tilde) ** 2
    scale = abs(position) + abs(damping) + velocity
    residual = (position - damping - velocity) / scale if scale > 0 else 0.0
    rounding = 0.0
    if decimals is not None:
        step = 0.5 * 10.0 ** -int(check_number("decimals", decimals, integer=True, lo=0))
        # first-order change of (position - damping - velocity) per entry of K
        gradient = np.concatenate(
            [2.0 * b_tilde, -2.0 * (d_tilde @ b_tilde) - 2.0 * float(k_v @ b_tilde) * b_tilde]
        )
        rounding = step * float(np.abs(gradient).sum()) / scale if scale > 0 else 0.0
    return VelocityIdentity(position, damping, velocity, float(residual), rounding)
