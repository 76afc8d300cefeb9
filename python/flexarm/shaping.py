"""Input shapers and hub-angle reference profiles (docs/shaping.md).

:func:`shaper` designs a ZV, ZVD, ZVDD, EI, two-hump EI or unity-magnitude negative (UM-ZV)
shaper for one or more modes in the C++ core and returns it as a bound
:class:`~flexarm._core.Shaper` (``amplitudes``, ``times_s``, ``duration_s``,
``residual_vibration()``, ``insensitivity_band()``, ``digital()``); :func:`model_shaper` takes
the modes from an AMM model. :func:`reference` builds a
rest-to-rest reference profile r(t) (the C++ runtime block) whose ``evaluate(t)`` gives r, r'
and r''. :func:`to_dict` is the one JSON view of a shaper (the command line's).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from flexarm import _core
from flexarm._core import DigitalShaper, ReferenceProfile, Shaper
from flexarm.exceptions import InvalidParameterError
from flexarm.schema import check_number

__all__ = [
    "PROFILE_KINDS",
    "SHAPER_KINDS",
    "DigitalShaper",
    "ReferenceProfile",
    "Shaper",
    "model_shaper",
    "reference",
    "shaper",
    "to_dict",
]

SHAPER_KINDS: tuple[str, ...] = ("zv", "zvd", "zvdd", "ei", "two_hump_ei", "um_zv")

# The parameters each profile kind needs, then those it also accepts (a torque limit to check).
_PROFILE_PARAMETERS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "step": ((), ()),
    "trapezoidal": (("max_rate", "max_acceleration"), ("inertia", "torque_limit")),
    "cycloidal": (("duration_s",), ("inertia", "torque_limit")),
    "bang_bang": (("inertia", "torque_limit"), ()),
    "s_curve": (("max_rate", "max_acceleration", "max_jerk"), ("inertia", "torque_limit")),
}
PROFILE_KINDS: tuple[str, ...] = tuple(_PROFILE_PARAMETERS)


def _vector(name: str, value: Any) -> np.ndarray:
    """A float scalar or 1-D sequence as a 1-D array; InvalidParameterError otherwise."""
    try:
        arr = np.atleast_1d(np.asarray(value, dtype=float))
    except (TypeError, ValueError):
        raise InvalidParameterError(
            f"{name} must be a number or a sequence of numbers, got {value!r}"
        ) from None
    if arr.ndim != 1 or arr.size == 0:
        raise InvalidParameterError(f"{name} must be a number or a 1-D sequence, got {value!r}")
    return arr


def shaper(
    kind: str,
    frequencies_hz: float | Any,
    damping_ratios: float | Any = 0.0,
    vtol: float = 0.05,
) -> Shaper:
    """Design an input shaper for one mode or, by convolution, for several.

    Parameters
    ----------
    kind : {"zv", "zvd", "zvdd", "ei", "two_hump_ei", "um_zv"}
        Zero vibration (and derivative, second derivative): Singer-Seering closed forms;
        extra-insensitive (V = vtol at the design frequency) and two-hump EI; the
        unity-magnitude negative shaper UM-ZV (amplitudes +1, -1, +1).
    frequencies_hz : float or sequence of float
        Natural frequency of each mode to suppress, Hz, > 0.
    damping_ratios : float or sequence of float
        Damping ratio of each mode in [0, 1); one value applies to every mode.
    vtol : float
        Tolerable residual vibration of the EI kinds in (0, 1), and the default level of
        ``insensitivity_band()``.

    Returns
    -------
    Shaper
        ``amplitudes`` (sum 1), ``times_s`` (s), ``duration_s`` (s),
        ``residual_vibration(frequency_hz, damping_ratio)``, ``insensitivity_band(vtol=None)``
        (Hz, one row per mode), ``digital(rate_hz)``.

    Raises
    ------
    InvalidParameterError
        An unknown kind, a frequency <= 0, a damping ratio outside [0, 1), vtol outside
        (0, 1), or damping ratios that do not match the frequencies.
    NumericalError
        The EI, two-hump EI or UM-ZV equations did not converge (high damping ratios).
    """
    if not isinstance(kind, str):
        raise InvalidParameterError(f"kind must be a string, one of {SHAPER_KINDS}, got {kind!r}")
    f = _vector("frequencies_hz", frequencies_hz)
    z = _vector("damping_ratios", damping_ratios)
    if z.size == 1 and f.size > 1:
        z = np.full(f.size, z[0])
    if z.size != f.size:
        raise InvalidParameterError(
            f"damping_ratios must have one entry or one per frequency ({f.size}), got {z.size}"
        )
    vtol = check_number("vtol", vtol, lo=0.0, hi=1.0, lo_open=True, hi_open=True)
    return _core.design_shaper(kind, f, z, vtol)


def model_shaper(kind: str, model: Any, modes: int = 1, vtol: float = 0.05) -> Shaper:
    """The shaper of ``kind`` for the first ``modes`` flexible modes of a model, at their
    natural frequencies and damping ratios (those ``flexarm modes`` prints).

    Parameters
    ----------
    kind : str
        As for :func:`shaper`.
    model : AmmModel or Linearization
        E.g. ``scenario.linearization`` (or ``scenario.model``).
    modes : int
        How many modes, from the first, 1 <= modes <= the model's flexible modes.
    vtol : float
        As for :func:`shaper`.
    """
    available = int(np.asarray(model.natural_frequencies).size)
    if not (isinstance(modes, int) and 1 <= modes <= available):
        raise InvalidParameterError(
            f"modes must be an integer in [1, {available}] (the model's modes), got {modes!r}"
        )
    frequencies = np.asarray(model.natural_frequencies)[:modes] / (2 * np.pi)
    return shaper(kind, frequencies, np.asarray(model.damping_ratios)[:modes], vtol)


def to_dict(s: Shaper, vtol: float | None = None) -> dict[str, Any]:
    """The JSON view of a shaper: its design, impulses and insensitivity bands (Hz) at vtol
    (default the shaper's)."""
    return {
        "kind": s.kind,
        "frequencies_hz": s.frequencies_hz,
        "damping_ratios": s.damping_ratios,
        "vtol": s.vtol if vtol is None else vtol,
        "amplitudes": s.amplitudes,
        "times_s": s.times_s,
        "duration_s": s.duration_s,
        "insensitivity_band_hz": s.insensitivity_band(vtol),
    }


def reference(
    kind: str,
    angle: float,
    *,
    start_time_s: float = 0.0,
    duration_s: float | None = None,
    max_rate: float | None = None,
    max_acceleration: float | None = None,
    max_jerk: float | None = None,
    inertia: float | None = None,
    torque_limit: float | None = None,
) -> ReferenceProfile:
    """A hub-angle reference profile r(t) for a rest-to-rest move from 0 to ``angle``.

    Parameters
    ----------
    kind : {"step", "trapezoidal", "cycloidal", "bang_bang", "s_curve"}
        step: r jumps at start_time_s. trapezoidal: needs max_rate, max_acceleration.
        cycloidal: needs duration_s. bang_bang: the fastest move under a torque limit, needs
        inertia and torque_limit. s_curve: needs max_rate, max_acceleration, max_jerk.
    angle : float
        The move, rad (either sign).
    start_time_s : float
        When the move starts, s, >= 0.
    duration_s : float, optional
        Cycloidal move time, s.
    max_rate, max_acceleration, max_jerk : float, optional
        Limits on |r'| (rad/s), |r''| (rad/s^2), |r'''| (rad/s^3).
    inertia : float, optional
        Rigid-body inertia J about the hub, kg m^2 (the model's ``mass[0, 0]``).
    torque_limit : float, optional
        u_max, N m. For bang_bang the torque used; for the other kinds (with inertia) a limit
        that J max|r''| must respect.

    Returns
    -------
    ReferenceProfile
        ``evaluate(t_s)`` -> array (n, 3) of r (rad), r' (rad/s), r'' (rad/s^2) (a tuple of
        three floats for one time);
        ``duration_s``, ``end_time_s``, ``peak_rate``, ``peak_acceleration``.

    Raises
    ------
    InvalidParameterError
        An unknown kind, a missing parameter or one the kind does not take, a non-positive
        limit, or a profile the torque limit cannot realise.
    """
    if kind not in _PROFILE_PARAMETERS:
        raise InvalidParameterError(f"profile kind must be one of {PROFILE_KINDS}, got {kind!r}")
    given = {
        "duration_s": duration_s,
        "max_rate": max_rate,
        "max_acceleration": max_acceleration,
        "max_jerk": max_jerk,
        "inertia": inertia,
        "torque_limit": torque_limit,
    }
    needed, optional = _PROFILE_PARAMETERS[kind]
    for name, value in given.items():
        if value is None and name in needed:
            raise InvalidParameterError(f"the {kind} profile needs {name}")
        if value is not None and name not in needed + optional:
            takes = ", ".join(needed + optional) or "no limits"
            raise InvalidParameterError(
                f"{name} is not a parameter of the {kind} profile ({takes})"
            )
    if kind != "bang_bang" and (inertia is None) != (torque_limit is None):
        raise InvalidParameterError(
            f"the {kind} profile checks a torque limit only with both inertia and torque_limit"
        )
    values = {name: 0.0 if value is None else float(value) for name, value in given.items()}
    return _core.reference_profile(
        kind,
        float(angle),
        float(start_time_s),
        values["duration_s"],
        values["max_rate"],
        values["max_acceleration"],
        values["max_jerk"],
        values["inertia"],
        values["torque_limit"],
    )
