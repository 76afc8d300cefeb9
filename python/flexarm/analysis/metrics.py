"""Time-domain metrics of a run: settling time, steady state, ranges, control effort."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexarm.analysis.psd import Spectrum, psd, psd_peaks, reduction_db
from flexarm.exceptions import InvalidParameterError
from flexarm.schema import check_number

__all__ = [
    "SettlingResult",
    "decaying_batch",
    "residual_batch",
    "settling",
    "settling_batch",
    "trajectory_metrics",
]


@dataclass(frozen=True)
class SettlingResult:
    """``time_s`` is None when the signal has not settled within the run."""

    time_s: float | None
    steady_state: float
    settled: bool


def _check_settling_args(band: float, steady_window: float) -> None:
    check_number("band", band, lo=0.0, lo_open=True, hi=1.0, hi_open=True)
    check_number("steady_window", steady_window, lo=0.0, lo_open=True, hi=0.5)


def settling_batch(
    t: np.ndarray, y: np.ndarray, band: float = 0.02, steady_window: float = 0.05
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`settling` for many signals at once: ``y`` is (B, N) on the common time base ``t``
    (N,). Returns (settling time, NaN where not settled; steady state; settled flag), each (B,).
    A signal with a non-finite sample has not settled (time NaN, steady state NaN).
    """
    t = np.asarray(t, dtype=float)
    y = np.atleast_2d(np.asarray(y, dtype=float))
    if t.ndim != 1 or t.size < 2 or y.shape[-1] != t.size:
        raise InvalidParameterError(
            f"t and y must be 1-D of the same length >= 2, got {t.shape} and {y.shape}"
        )
    _check_settling_args(band, steady_window)
    n = t.size
    tail = max(1, round(steady_window * n))
    y_inf = y[:, -tail:].mean(axis=1)
    dev = np.abs(y - y_inf[:, None])
    peak = dev.max(axis=1)
    outside = dev > band * peak[:, None]
    any_outside = outside.any(axis=1)
    last = np.where(any_outside, n - 1 - np.argmax(outside[:, ::-1], axis=1), -1)
    settled = last < n - tail  # not outside the band anywhere in the final window
    time = np.where(settled, t[np.maximum(last, 0)], np.nan)
    time = np.where(any_outside, time, 0.0)  # a constant signal has settled at once
    settled = settled | ~any_outside
    finite = np.isfinite(y).all(axis=1)
    return (np.where(finite, time, np.nan), np.where(finite, y_inf, np.nan), settled & finite)


def decaying_batch(y: np.ndarray, steady_window: float = 0.05) -> np.ndarray:
    """Whether each signal of ``y`` (B, N) is not growing: its largest deviation from the
    steady state (the mean over the final ``steady_window`` fraction) in the second half of
    the run (samples k >= N // 2) is below the largest in the first half, or it has no
    deviation at all. (B,) bools; False for a signal with a non-finite sample."""
    y = np.atleast_2d(np.asarray(y, dtype=float))
    tail = max(1, round(steady_window * y.shape[1]))
    dev = np.abs(y - y[:, -tail:].mean(axis=1)[:, None])
    half = y.shape[1] // 2
    first, second = dev[:, :half].max(axis=1, initial=0.0), dev[:, half:].max(axis=1)
    decaying = ((first == 0.0) & (second == 0.0)) | (second < first)
    return decaying & np.isfinite(y).all(axis=1)


def residual_batch(t: np.ndarray, y: np.ndarray, start_s: np.ndarray | float) -> np.ndarray:
    """Residual vibration: max |y| of each signal of ``y`` (B, N) over t >= ``start_s`` (the
    end of the maneuver, s; per signal or one for all), in the signal's unit. NaN where no
    sample is that late."""
    t = np.asarray(t, dtype=float)
    y = np.atleast_2d(np.asarray(y, dtype=float))
    dev = np.abs(y)
    start = np.broadcast_to(np.asarray(start_s, dtype=float), (y.shape[0],))
    after = t[None, :] >= (start - 1e-12 * np.maximum(1.0, start))[:, None]
    out = np.where(after, dev, -np.inf).max(axis=1)
    return np.where(after.any(axis=1), out, np.nan)


def settling(
    t: np.ndarray, y: np.ndarray, band: float = 0.02, steady_window: float = 0.05
) -> SettlingResult:
    """Settling time: the last instant at which |y(t) - y_inf| exceeds ``band`` times
    max |y(t) - y_inf|.

    y_inf, the steady state of the simulated loop, is the mean of y over the final
    ``steady_window`` fraction of the run. The signal counts as settled only if it stays inside
    the band over that whole final window; otherwise ``time_s`` is None.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.shape != y.shape or t.ndim != 1 or t.size < 2:
        raise InvalidParameterError(
            f"t and y must be 1-D of the same length >= 2, got {t.shape} and {y.shape}"
        )
    if not np.all(np.isfinite(y)):
        raise InvalidParameterError("y must be finite to have a settling time")
    time, y_inf, settled = settling_batch(t, y[None, :], band, steady_window)
    return SettlingResult(float(time[0]) if settled[0] else None, float(y_inf[0]), bool(settled[0]))


def _signal_metrics(t: np.ndarray, y: np.ndarray, band: float, window: float) -> dict[str, Any]:
    s = settling(t, y, band, window)
    return {
        "settling_time_s": s.time_s,
        "settled": s.settled,
        "steady_state": s.steady_state,
        "min": float(y.min()),
        "max": float(y.max()),
    }


def trajectory_metrics(
    traj: Any,
    analysis: Any,
    open_loop: Spectrum | None = None,
    open_loop_peaks_hz: np.ndarray | None = None,
    *,
    spectrum: Spectrum | None = None,
) -> dict[str, Any]:
    """The metrics of one run (see the issue's list and docs/metrics.md).

    ``traj`` is a :class:`flexarm.simulation.Trajectory`; ``analysis`` the scenario's
    [analysis] table (a :class:`flexarm.scenario_tables.AnalysisTable`, or its TOML mapping). With
    ``open_loop`` (the open-loop tip-deflection PSD) and its modal peaks, ``reduction_db`` is
    added. ``spectrum``, the run's own tip-deflection PSD, is computed unless given.
    """
    a = analysis if isinstance(analysis, Mapping) else dataclasses.asdict(analysis)
    band, window = a["settling_band"], a["steady_window"]
    if spectrum is None:
        spectrum = psd(traj.tip_deflection, traj.rate_hz, a["psd_segment_s"], a["psd_overlap"])
    metrics: dict[str, Any] = {
        "hub_angle": _signal_metrics(traj.time, traj.theta, band, window),
        "hub_velocity": _signal_metrics(traj.time, traj.theta_dot, band, window),
        "tip_deflection": _signal_metrics(traj.time, traj.tip_deflection, band, window),
        "modal": [{"min": float(q.min()), "max": float(q.max())} for q in np.asarray(traj.modal).T],
        "control": {
            "max_abs": float(np.max(np.abs(traj.control))),
            "rms": float(np.sqrt(np.mean(traj.control**2))),
        },
        # a plant not in block order (n_modes 0) keeps every peak its PSD has
        "psd_peaks_hz": psd_peaks(spectrum, max_peaks=traj.n_modes or None).tolist(),
    }
    if open_loop is not None and open_loop_peaks_hz is not None:
        metrics["reduction_db"] = [
            {"mode": i + 1, "frequency_hz": float(f), "reduction_db": float(r)}
            for i, (f, r) in enumerate(
                zip(
                    open_loop_peaks_hz,
                    reduction_db(open_loop, spectrum, open_loop_peaks_hz),
                    strict=True,
                )
            )
        ]
    return metrics
