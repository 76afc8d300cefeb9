"""The scenario's loop signals: ``[reference]``, ``[disturbance]``, ``[noise]``, ``[actuator]``.

``[noise]`` also holds the encoder's resolution (``hub_angle_counts_per_rev``: the hub angle
read in steps of 2 pi / counts) and ``[actuator]`` the computation delay (``delay_samples``:
the command computed at t_k is applied from t_(k+d)); docs/delay-stability.md, Sec. 9.

Each table is a frozen dataclass read by :func:`flexarm.schema.read_table`, like every other
scenario table; :func:`loop_signals` turns them into the keyword arguments of
``_core.simulate`` (or the signals entry of a ``_core.simulate_batch`` item): one sample per
control instant t_k = k / rate, k = 0..N. With every table at its default the dict is empty
and the loop takes its fast path, so the paper's runs are unchanged.

Where the signals enter the loop: docs/architecture.md, Sec. 2; the sensors and their units:
docs/theory.md, Sec. 7.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexarm import _core
from flexarm.exceptions import InvalidParameterError
from flexarm.schema import param
from flexarm.shaping import SHAPER_KINDS, model_shaper, reference, shaper

__all__ = [
    "REFERENCE_KINDS",
    "SHAPERS",
    "ActuatorTable",
    "DisturbanceTable",
    "NoiseTable",
    "ReferenceTable",
    "describe",
    "hub_angle_step",
    "loop_shaper",
    "loop_signals",
    "reference_profile",
    "sample_times",
    "tracked_reference",
]

#: ``reference.kind``: "none" regulates to theta = 0; the others are the profiles of
#: :func:`flexarm.reference` (docs/shaping.md).
REFERENCE_KINDS = ("none", "step", "trapezoidal", "cycloidal", "bang_bang", "s_curve")

#: ``reference.shaper``: "none", or a kind of :func:`flexarm.shaper` run inside the loop.
SHAPERS = ("none", *SHAPER_KINDS)

# the profile keys each kind reads (the others of the table are ignored for that kind)
_PROFILE_KEYS = {
    "step": (),
    "trapezoidal": ("max_rate", "max_acceleration"),
    "cycloidal": ("duration_s",),
    "bang_bang": ("torque_limit",),
    "s_curve": ("max_rate", "max_acceleration", "max_jerk"),
}


#: The largest noise seed: the C++ core's seed is an unsigned 64-bit integer.
NOISE_SEED_MAX = 2**64 - 1


@dataclass(frozen=True)
class ReferenceTable:
    """``[reference]``: the hub-angle reference r(t), a rest-to-rest move from 0 to ``angle``."""

    kind: str = param("none", "profile (none: regulate to 0)", choices=REFERENCE_KINDS)
    angle: float = param(0.0, "the move, rad", lo=-1e3, hi=1e3)
    start_s: float = param(0.0, "when the move starts, s", lo=0.0)
    duration_s: float = param(1.0, "move time, s (cycloidal)", lo=0.0, lo_open=True)
    max_rate: float = param(
        1.0, "|r'| limit, rad/s (trapezoidal, s_curve)", lo=0.0, lo_open=True, hi=1e4
    )
    max_acceleration: float = param(
        10.0, "|r''| limit, rad/s^2 (trapezoidal, s_curve)", lo=0.0, lo_open=True, hi=1e8
    )
    max_jerk: float = param(200.0, "|r'''| limit, rad/s^3 (s_curve)", lo=0.0, lo_open=True, hi=1e12)
    torque_limit: float = param(
        0.5,
        "u_max, N m (bang_bang: the torque of the move about the rigid inertia)",
        lo=0.0,
        lo_open=True,
        hi=1e6,
    )
    shaper: str = param("none", "input shaper run in the loop on r, r', r''", choices=SHAPERS)
    shaper_modes: int = param(
        1, "modes the shaper is designed on, from the first", lo=1, hi=_core.limits.MAX_MODES
    )
    shaper_vtol: float = param(
        0.05, "tolerable vibration of the EI kinds, in (0, 1)", lo=0.0, lo_open=True, hi=1.0
    )
    shaper_frequencies_hz: tuple[float, ...] = param(
        (), "design the shaper on these frequencies, Hz, instead of the model's modes"
    )
    shaper_damping_ratios: tuple[float, ...] = param(
        (), "their damping ratios (one per frequency, or one for all; empty: 0)"
    )


@dataclass(frozen=True)
class DisturbanceTable:
    """``[disturbance]``: steps of hub torque and of tip force, held from their start time."""

    torque: float = param(0.0, "hub torque disturbance, N m (added to u)", lo=-1e6, hi=1e6)
    torque_start_s: float = param(0.0, "when the torque disturbance starts, s", lo=0.0)
    tip_force: float = param(0.0, "transverse force at the tip, N", lo=-1e6, hi=1e6)
    tip_force_start_s: float = param(0.0, "when the tip force starts, s", lo=0.0)
    tip_force_duration_s: float = param(
        0.0, "how long the tip force lasts, s (0: to the end of the run)", lo=0.0
    )


@dataclass(frozen=True)
class NoiseTable:
    """``[noise]``: Gaussian measurement noise, one standard deviation per sensor, in its
    unit; counter-based, so a run's noise depends on (seed, sample, sensor) alone."""

    seed: int = param(0, "noise seed (an unsigned 64-bit integer)", lo=0, hi=NOISE_SEED_MAX)
    hub_angle: float = param(0.0, "rad", lo=0.0, hi=1e3)
    hub_rate: float = param(0.0, "rad/s", lo=0.0, hi=1e6)
    tip_deflection: float = param(0.0, "m", lo=0.0, hi=1e3)
    root_strain: float = param(0.0, "strain (dimensionless)", lo=0.0, hi=1.0)
    tip_acceleration: float = param(0.0, "m/s^2", lo=0.0, hi=1e9)
    hub_angle_counts_per_rev: int = param(
        0,
        "encoder counts per revolution: the hub angle read in steps of 2 pi / counts, rad "
        "(0: not quantised)",
        lo=0,
        hi=1_000_000_000,
    )

    def std(self) -> dict[str, float]:
        """Sensor name -> standard deviation, the non-zero ones."""
        return {s: getattr(self, s) for s in _core.SENSORS if getattr(self, s) > 0.0}


@dataclass(frozen=True)
class ActuatorTable:
    """``[actuator]``: the hub motor's limits (0: none)."""

    saturation: float = param(0.0, "|u| limit, N m (0: none)", lo=0.0, hi=1e6)
    rate_limit: float = param(0.0, "|du/dt| limit, N m/s (0: none)", lo=0.0, hi=1e12)
    delay_samples: int = param(
        0,
        "computation delay: control periods between measurement and actuation (0: none)",
        lo=0,
        hi=_core.limits.MAX_DELAY_SAMPLES,
    )


def hub_angle_step(counts_per_rev: int) -> float:
    """The encoder's quantisation step of the hub angle, 2 pi / counts, rad (0: none)."""
    return 0.0 if counts_per_rev == 0 else 2.0 * math.pi / counts_per_rev


def sample_times(rate_hz: float, duration_s: float) -> np.ndarray:
    """The control instants t_k = k / rate, k = 0..N, N = round(duration * rate), s."""
    steps = math.floor(duration_s * rate_hz + 0.5)  # std::llround, as the C++ loop counts
    return np.arange(steps + 1) / rate_hz


def reference_profile(table: ReferenceTable, model: Callable[[], Any]) -> Any:
    """The table's profile (``flexarm.reference``), or None for kind "none". A bang-bang
    move uses the plant's rigid-body inertia J about the hub (M[0, 0] of the AMM; ``model()``
    gives the plant's :class:`~flexarm.plants.Linearization`, read only then)."""
    if table.kind == "none":
        return None
    limits = {key: getattr(table, key) for key in _PROFILE_KEYS[table.kind]}
    if table.kind == "bang_bang":
        limits["inertia"] = model().require_rigid_inertia("reference.kind = 'bang_bang'")
    return reference(table.kind, table.angle, start_time_s=table.start_s, **limits)


def loop_shaper(table: ReferenceTable, model: Callable[[], Any], rate_hz: float) -> Any:
    """The table's shaper at the control rate (a bound ``DigitalShaper``: ``weights``), designed
    on ``shaper_frequencies_hz`` and ``shaper_damping_ratios`` when given, otherwise on the
    model's first ``shaper_modes`` modes (:func:`flexarm.shaping.model_shaper`); or None.

    Raises
    ------
    InvalidParameterError
        A shaper without a reference, more modes than the model has, a vtol outside (0, 1),
        or a design frequency at or above the Nyquist frequency rate_hz / 2.
    """
    if table.shaper == "none":
        return None
    if table.kind == "none":
        raise InvalidParameterError(
            f"reference.shaper = {table.shaper!r} shapes a reference: set reference.kind to one "
            f"of {', '.join(REFERENCE_KINDS[1:])}"
        )
    try:
        if table.shaper_frequencies_hz:
            zeta = table.shaper_damping_ratios or (0.0,)
            design = shaper(table.shaper, table.shaper_frequencies_hz, zeta, table.shaper_vtol)
        else:
            design = model_shaper(table.shaper, model(), table.shaper_modes, table.shaper_vtol)
    except ValueError as err:
        raise InvalidParameterError(f"reference.shaper = {table.shaper!r}: {err}") from None
    return design.digital(rate_hz)


def tracked_reference(signals: dict[str, Any]) -> np.ndarray | None:
    """The hub-angle reference the controller tracks, rad: ``signals["reference"]`` convolved
    with ``signals["shaper_weights"]`` (y_k = sum_j w_j r_{k-j}, r_{k<0} = r_0) as the loop's
    shaper does, or unshaped; None without a reference."""
    r = signals.get("reference")
    if r is None:
        return None
    w = signals.get("shaper_weights")
    if w is None:
        return np.asarray(r)
    w = np.asarray(w, dtype=float)
    padded = np.concatenate([np.full(w.size - 1, r[0]), r])
    return np.convolve(padded, w, mode="valid")


def _held_step(t: np.ndarray, value: float, start: float, duration: float = 0.0) -> np.ndarray:
    on = t >= start - 1e-12 * max(1.0, start)  # the sample at the start time sees it
    if duration > 0.0:
        on &= t < start + duration - 1e-12 * max(1.0, start + duration)
    return np.where(on, value, 0.0)


def loop_signals(
    tables: Any, model: Callable[[], Any], rate_hz: float, duration_s: float
) -> dict[str, Any]:
    """The signals of the scenario's tables as ``_core.simulate`` keywords (empty when every
    table is at its default).

    Parameters
    ----------
    tables : ScenarioTables
        Read from ``reference``, ``disturbance``, ``noise`` and ``actuator``.
    model : callable
        ``model()`` gives the plant's :class:`~flexarm.plants.Linearization`, called only for
        the rigid inertia of a bang-bang reference and the modes of a shaper.
    rate_hz, duration_s : float
        The loop's rate (Hz) and length (s).
    """
    out: dict[str, Any] = {}
    t = sample_times(rate_hz, duration_s)
    profile = reference_profile(tables.reference, model)
    if profile is not None:
        values = np.asarray(profile.evaluate(t))
        out["reference"] = np.ascontiguousarray(values[:, 0])
        out["reference_rate"] = np.ascontiguousarray(values[:, 1])
        out["reference_acceleration"] = np.ascontiguousarray(values[:, 2])
    digital = loop_shaper(tables.reference, model, rate_hz)
    if digital is not None:
        out["shaper_weights"] = np.asarray(digital.weights)
    d = tables.disturbance
    if d.torque != 0.0:
        out["torque_disturbance"] = _held_step(t, d.torque, d.torque_start_s)
    if d.tip_force != 0.0:
        out["tip_force"] = _held_step(t, d.tip_force, d.tip_force_start_s, d.tip_force_duration_s)
    std = tables.noise.std()
    if std:
        out["noise_std"] = std
        out["noise_seed"] = tables.noise.seed
    if tables.noise.hub_angle_counts_per_rev > 0:
        out["quantization"] = {"hub_angle": hub_angle_step(tables.noise.hub_angle_counts_per_rev)}
    a = tables.actuator
    if a.saturation > 0.0:
        out["saturation"] = a.saturation
    if a.rate_limit > 0.0:
        out["rate_limit"] = a.rate_limit
    if a.delay_samples > 0:
        out["actuator_delay_samples"] = a.delay_samples
    return out


def describe(tables: Any) -> list[str]:
    """One line per active signal table, for the command line's summary (empty when the
    loop has no signals)."""
    lines = []
    r = tables.reference
    if r.kind != "none":
        keys = ", ".join(f"{k} {getattr(r, k):g}" for k in _PROFILE_KEYS[r.kind])
        lines.append(
            f"reference: {r.kind} move to {r.angle:g} rad from {r.start_s:g} s"
            + (f" ({keys})" if keys else "")
        )
    if r.shaper != "none":
        if r.shaper_frequencies_hz:
            zeta = r.shaper_damping_ratios or (0.0,) * len(r.shaper_frequencies_hz)
            if len(zeta) == 1:
                zeta = zeta * len(r.shaper_frequencies_hz)
            on = ", ".join(
                f"{f:.4g} Hz (zeta {z:.3g})"
                for f, z in zip(r.shaper_frequencies_hz, zeta, strict=False)
            )
        else:
            on = f"the model's first {r.shaper_modes} mode(s)"
        vtol = f", vtol {r.shaper_vtol:g}" if r.shaper in ("ei", "two_hump_ei") else ""
        lines.append(f"shaper: {r.shaper} on {on}{vtol}, in the loop on r, r', r''")
    d = tables.disturbance
    if d.torque != 0.0:
        lines.append(f"disturbance: hub torque {d.torque:g} N m from {d.torque_start_s:g} s")
    if d.tip_force != 0.0:
        until = f" for {d.tip_force_duration_s:g} s" if d.tip_force_duration_s > 0 else ""
        lines.append(
            f"disturbance: tip force {d.tip_force:g} N from {d.tip_force_start_s:g} s{until}"
        )
    std = tables.noise.std()
    if std:
        noise = ", ".join(f"{k} {v:g}" for k, v in std.items())
        lines.append(f"noise (std, SI units): {noise}; seed {tables.noise.seed}")
    counts = tables.noise.hub_angle_counts_per_rev
    if counts > 0:
        lines.append(
            f"encoder: hub angle in steps of 2 pi / {counts} = {hub_angle_step(counts):.4g} rad"
        )
    a = tables.actuator
    if a.saturation > 0 or a.rate_limit > 0 or a.delay_samples > 0:
        limits = [f"|u| <= {a.saturation:g} N m"] if a.saturation > 0 else []
        limits += [f"|du/dt| <= {a.rate_limit:g} N m/s"] if a.rate_limit > 0 else []
        limits += [f"applied {a.delay_samples} sample(s) late"] if a.delay_samples > 0 else []
        lines.append(f"actuator: {', '.join(limits)}")
    return lines
