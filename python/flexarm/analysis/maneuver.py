"""Metrics of a rest-to-rest maneuver (a hub-angle slew), pure functions of a trajectory.

The move is the reference the controller tracked (``Trajectory.reference``, shaped when the
scenario has a shaper): it starts at the last sample at its initial value and ends at the first
sample from which it stays at its final value r_f. After that end the arm should be at rest;
what is left is the residual vibration of the tip deflection w(L). docs/shaping.md, Sec. 8.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from flexarm.exceptions import InvalidParameterError
from flexarm.schema import check_number

__all__ = ["ManeuverMetrics", "maneuver_metrics"]


@dataclass(frozen=True)
class ManeuverMetrics:
    """What a slew did.

    Attributes
    ----------
    target_rad : float
        The reference's final value r_f, rad.
    start_s, reference_end_s : float
        The last sample at the reference's initial value, and the first from which it stays at
        r_f, s (the sampled move: to one control period).
    move_time_s : float
        reference_end_s - start_s, s (the profile's duration plus the shaper's).
    final_error_rad : float
        theta - r_f at the last sample, rad.
    overshoot : float
        The hub's largest excursion past r_f in the direction of the move, as a fraction of
        the move |r_f - r_0| (0: none).
    residual_peak_m, residual_rms_m : float
        Peak and RMS of the tip deflection w(L) from reference_end_s to the end of the run, m.
    peak_torque_nm : float
        max |u| over the run, N m.
    settle_time_s : float or None
        From start_s to the first sample after which the tip's position error
        |L theta + w(L) - L r_f| stays within tip_tolerance_m, s; None if it has not settled by
        the end of the run.
    tip_tolerance_m : float
        The tolerance of settle_time_s, m.
    """

    target_rad: float
    start_s: float
    reference_end_s: float
    move_time_s: float
    final_error_rad: float
    overshoot: float
    residual_peak_m: float
    residual_rms_m: float
    peak_torque_nm: float
    settle_time_s: float | None
    tip_tolerance_m: float

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _arm_length(
    theta: np.ndarray, tip_displacement: np.ndarray, tip_deflection: np.ndarray
) -> float:
    """L from the outputs' rows: L theta = (L theta + w(L)) - w(L), at the largest |theta|."""
    k = int(np.argmax(np.abs(theta)))
    if theta[k] == 0.0:
        raise InvalidParameterError("the trajectory's hub never moves: no maneuver to measure")
    return float((tip_displacement[k] - tip_deflection[k]) / theta[k])


def maneuver_metrics(
    trajectory: Any, tip_tolerance_m: float = 1e-3, length_m: float | None = None
) -> ManeuverMetrics:
    """The metrics of a rest-to-rest maneuver.

    Parameters
    ----------
    trajectory : Trajectory
        A run with a reference (``trajectory.reference``, rad, one sample per control instant)
        that moves: a scenario with a ``[reference]`` kind other than "none".
    tip_tolerance_m : float
        The tip position tolerance of the settle time, m, > 0.
    length_m : float, optional
        The arm's length L, m, for the tip position L r_f of the target (``beam.length``);
        default: from the outputs, L theta = (L theta + w(L)) - w(L), which needs a hub that
        moves.

    Returns
    -------
    ManeuverMetrics

    Raises
    ------
    InvalidParameterError
        Without a reference, with a reference that does not move, with a non-finite run, or
        a tolerance that is not > 0.
    """
    check_number("tip_tolerance_m", tip_tolerance_m, lo=0.0, lo_open=True)
    r = trajectory.reference
    if r is None:
        raise InvalidParameterError(
            "maneuver metrics need a run with a reference: set [reference] kind to one of "
            "step, trapezoidal, cycloidal, bang_bang, s_curve"
        )
    r = np.asarray(r, dtype=float)
    t = np.asarray(trajectory.time, dtype=float)
    theta, w = trajectory.theta, trajectory.tip_deflection
    u = np.asarray(trajectory.control, dtype=float)
    if r.shape != t.shape:
        raise InvalidParameterError(
            f"the reference must have one sample per control instant ({t.size}), got {r.size}"
        )
    if not (np.isfinite(trajectory.outputs).all() and np.isfinite(u).all()):
        raise InvalidParameterError("the run is not finite: no maneuver metrics")
    r0, rf = r[0], r[-1]
    scale = max(abs(r0), abs(rf), float(np.abs(r).max()))
    eps = 1e-12 * max(scale, 1e-300)
    moving = np.flatnonzero(np.abs(r - r0) > eps)
    if moving.size == 0:
        raise InvalidParameterError("the reference does not move: no maneuver to measure")
    start = max(int(moving[0]) - 1, 0)
    away = np.flatnonzero(np.abs(r - rf) > eps)
    end = int(away[-1]) + 1 if away.size else 0
    move = rf - r0
    overshoot = 0.0
    if move != 0.0:
        overshoot = max(0.0, float(np.max(np.sign(move) * (theta - rf)))) / abs(move)
    residual = w[end:]
    if length_m is None:
        length = _arm_length(theta, trajectory.tip_displacement, w)
    else:
        length = check_number("length_m", length_m, lo=0.0, lo_open=True)
    tip_error = np.abs(trajectory.tip_displacement - length * rf)
    outside = np.flatnonzero(tip_error > tip_tolerance_m)
    settle: float | None
    if outside.size == 0:
        settle = 0.0
    elif outside[-1] == t.size - 1:
        settle = None
    else:
        settle = float(t[outside[-1] + 1] - t[start])
    return ManeuverMetrics(
        target_rad=float(rf),
        start_s=float(t[start]),
        reference_end_s=float(t[end]),
        move_time_s=float(t[end] - t[start]),
        final_error_rad=float(theta[-1] - rf),
        overshoot=overshoot,
        residual_peak_m=float(np.abs(residual).max()),
        residual_rms_m=float(math.sqrt(np.mean(residual**2))),
        peak_torque_nm=float(np.abs(u).max()),
        settle_time_s=settle,
        tip_tolerance_m=float(tip_tolerance_m),
    )
