"""flexarm.shaping: shapers against closed forms written here, residual vibration against an
exact simulation of a damped mode (matrix exponential of each segment), the digital split, the
reference profiles against numerical derivatives and closed forms, and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

import flexarm
from flexarm.shaping import SHAPER_KINDS


def singer_seering(binomial: list[float], f: float, zeta: float) -> tuple[np.ndarray, np.ndarray]:
    """(S1)-(S3): A_i ~ binomial_i K^i, t_i = i T_d / 2."""
    k = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    a = np.array([b * k**i for i, b in enumerate(binomial)])
    t = np.arange(len(binomial)) * 0.5 / (f * math.sqrt(1 - zeta**2))
    return a / a.sum(), t


def vibration(a: np.ndarray, t: np.ndarray, f: np.ndarray | float, zeta: float) -> np.ndarray:
    """(S4) written out independently: exp(-zeta w t_n) sqrt(C^2 + S^2)."""
    w = 2 * np.pi * np.atleast_1d(np.asarray(f, dtype=float))[:, None]
    wd = w * math.sqrt(1 - zeta**2)
    growth = np.exp(zeta * w * t[None, :])
    c = (a * growth * np.cos(wd * t)).sum(axis=1)
    s = (a * growth * np.sin(wd * t)).sum(axis=1)
    return np.exp(-zeta * w[:, 0] * t[-1]) * np.hypot(c, s)


def simulated_vibration(a: np.ndarray, t: np.ndarray, f: float, zeta: float) -> float:
    """Residual vibration of a shaped unit step in x'' + 2 zeta w x' + w^2 x = w^2 u, from the
    exact state at t_n (matrix exponential over each constant-input segment): the envelope
    of x - 1 at t_n over that of the unshaped step at 0, which is 1 / sqrt(1 - zeta^2)."""
    w = 2 * math.pi * f
    wd = w * math.sqrt(1 - zeta**2)
    aug = np.zeros((3, 3))
    aug[:2, :2] = [[0.0, 1.0], [-(w**2), -2 * zeta * w]]
    aug[1, 2] = w**2
    x = np.array([0.0, 0.0, 0.0])  # position, velocity, held input
    for i in range(len(t)):
        x[2] += a[i]
        if i + 1 < len(t):
            x = expm(aug * (t[i + 1] - t[i])) @ x
    e, de = x[0] - x[2], x[1]
    return math.hypot(e, (de + zeta * w * e) / wd) * math.sqrt(1 - zeta**2)


@pytest.mark.parametrize("zeta", [0.0, 0.01, 0.1, 0.4])
@pytest.mark.parametrize(
    ("kind", "binomial"), [("zv", [1, 1]), ("zvd", [1, 2, 1]), ("zvdd", [1, 3, 3, 1])]
)
def test_zv_family_is_singer_seering(kind, binomial, zeta):
    s = flexarm.shaper(kind, 13.32, zeta)
    a, t = singer_seering(binomial, 13.32, zeta)
    np.testing.assert_allclose(s.amplitudes, a, rtol=0, atol=1e-14)
    np.testing.assert_allclose(s.times_s, t, rtol=0, atol=1e-14)
    assert s.duration_s == pytest.approx(t[-1], abs=1e-15)


def test_undamped_zv_and_zvd_sensitivity_curves():
    f0 = 13.32
    ratio = np.linspace(0.0, 3.0, 601)
    cos = np.abs(np.cos(np.pi * ratio / 2))
    zv = flexarm.shaper("zv", f0).residual_vibration(ratio * f0, 0.0)
    zvd = flexarm.shaper("zvd", f0).residual_vibration(ratio * f0, 0.0)
    np.testing.assert_allclose(zv, cos, rtol=0, atol=1e-13)
    np.testing.assert_allclose(zvd, cos**2, rtol=0, atol=1e-13)


@pytest.mark.parametrize("zeta", [0.0, 0.01, 0.05, 0.2])
@pytest.mark.parametrize("vtol", [0.02, 0.05, 0.1])
def test_ei_has_vtol_at_the_design_frequency(zeta, vtol):
    s = flexarm.shaper("ei", 13.32, zeta, vtol=vtol)
    assert s.amplitudes.sum() == pytest.approx(1.0, abs=1e-13)
    assert vibration(s.amplitudes, s.times_s, 13.32, zeta)[0] == pytest.approx(vtol, abs=1e-11)
    # the design frequency is the top of the hump: V <= vtol between the zeros either side
    ratio = np.linspace(0.9, 1.1, 2001)
    assert vibration(s.amplitudes, s.times_s, ratio * 13.32, zeta).max() <= vtol * (1 + 1e-9)
    if zeta == 0.0:  # Singhose's undamped closed form
        np.testing.assert_allclose(
            s.amplitudes, [(1 + vtol) / 4, (1 - vtol) / 2, (1 + vtol) / 4], atol=1e-12
        )
        np.testing.assert_allclose(s.times_s, [0, 0.5 / 13.32, 1 / 13.32], atol=1e-12)


@pytest.mark.parametrize("zeta", [0.0, 0.02, 0.1])
def test_two_hump_ei_humps_reach_vtol_and_design_is_zero(zeta):
    vtol = 0.05
    s = flexarm.shaper("two_hump_ei", 13.32, zeta, vtol=vtol)
    # inside the outer zeros (near 0.66 and 1.35 f; beyond them V rises towards 1)
    v = vibration(s.amplitudes, s.times_s, np.linspace(0.7, 1.3, 12001) * 13.32, zeta)
    mid = len(v) // 2
    assert v[mid] < 1e-10
    assert v[:mid].max() == pytest.approx(vtol, abs=1e-7)
    assert v[mid:].max() == pytest.approx(vtol, abs=1e-7)


def test_um_zv_is_unity_magnitude_and_shorter_than_zv():
    for zeta in (0.0, 0.05, 0.2):
        s = flexarm.shaper("um_zv", 13.32, zeta)
        np.testing.assert_array_equal(s.amplitudes, [1.0, -1.0, 1.0])
        assert vibration(s.amplitudes, s.times_s, 13.32, zeta)[0] < 1e-12
        assert s.duration_s < flexarm.shaper("zv", 13.32, zeta).duration_s
    np.testing.assert_allclose(
        flexarm.shaper("um_zv", 13.32).times_s, [0, 1 / 6 / 13.32, 1 / 3 / 13.32], atol=1e-14
    )


@pytest.mark.parametrize("kind", SHAPER_KINDS)
@pytest.mark.parametrize("ratio", [0.8, 1.0, 1.17])
def test_simulated_single_mode_matches_the_closed_form(kind, ratio):
    f0, zeta = 13.32, 0.02
    s = flexarm.shaper(kind, f0, zeta)
    closed = s.residual_vibration(ratio * f0, zeta)
    simulated = simulated_vibration(s.amplitudes, s.times_s, ratio * f0, zeta)
    assert simulated == pytest.approx(closed, rel=1e-9, abs=1e-11)
    # the unshaped step has V = 1 by the same measure
    assert simulated_vibration(np.array([1.0]), np.array([0.0]), ratio * f0, zeta) == (
        pytest.approx(1.0, abs=1e-12)
    )


def test_multi_mode_shaper_suppresses_both_modes():
    s = flexarm.shaper("zvd", [13.32, 41.5], [0.01, 0.02])
    assert len(s.amplitudes) == 9
    for f, z in ((13.32, 0.01), (41.5, 0.02)):
        assert simulated_vibration(s.amplitudes, s.times_s, f, z) < 1e-9
    bands = s.insensitivity_band()
    assert bands.shape == (2, 2)
    assert bands[0, 0] < 13.32 < bands[0, 1] and bands[1, 0] < 41.5 < bands[1, 1]


def test_insensitivity_band_of_undamped_zvd_is_the_arccos():
    band = flexarm.shaper("zvd", 13.32).insensitivity_band(0.05)[0]
    low = 13.32 * 2 * math.acos(math.sqrt(0.05)) / math.pi
    assert band == pytest.approx([low, 2 * 13.32 - low], rel=1e-9)


@pytest.mark.parametrize("kind", SHAPER_KINDS)
def test_insensitivity_band_edges_are_where_the_simulated_mode_reaches_vtol(kind):
    # the band at Vtol from the closed form, checked on the exactly simulated damped mode:
    # V = Vtol at both edges, V <= Vtol inside, V > Vtol just outside
    f0, zeta, vtol = 13.32, 0.02, 0.05
    s = flexarm.shaper(kind, f0, zeta, vtol)
    ((low, high),) = s.insensitivity_band(vtol)
    assert low < f0 < high
    a, t = s.amplitudes, s.times_s
    for edge in (low, high):
        assert simulated_vibration(a, t, edge, zeta) == pytest.approx(vtol, rel=1e-7)
    for f in np.linspace(low, high, 9)[1:-1]:
        assert simulated_vibration(a, t, f, zeta) <= vtol * (1 + 1e-7)
    assert simulated_vibration(a, t, low * 0.99, zeta) > vtol
    assert simulated_vibration(a, t, high * 1.01, zeta) > vtol


def split(a: np.ndarray, t: np.ndarray, f: float, zeta: float, period: float) -> np.ndarray:
    """(S9) written out: impulse A at (k + alpha) T -> weights at k T and (k + 1) T that keep
    A exp((sigma + i omega_d) t); not yet scaled to sum 1."""
    sigma = zeta * 2 * np.pi * f
    theta = 2 * np.pi * f * math.sqrt(1 - zeta**2) * period
    weights = np.zeros(int(np.ceil(t[-1] / period)) + 2)
    for amplitude, time in zip(a, t, strict=True):
        k = int(np.floor(time / period + 1e-12))
        alpha = max(time / period - k, 0.0)
        weights[k] += amplitude * np.exp(sigma * alpha * period) * np.sin((1 - alpha) * theta)
        weights[k + 1] += amplitude * np.exp(-sigma * (1 - alpha) * period) * np.sin(alpha * theta)
    weights /= np.sin(theta)
    return np.trim_zeros(weights, "b")


@pytest.mark.parametrize("kind", SHAPER_KINDS)
def test_digital_split_keeps_the_design_zero_and_stays_near_the_continuous_curve(kind):
    f0, zeta, rate = 13.32, 0.02, 1000.0
    s = flexarm.shaper(kind, f0, zeta)
    d = s.digital(rate)
    assert d.weights.sum() == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(d.times_s, np.arange(len(d.weights)) / rate, atol=1e-15)
    raw = split(s.amplitudes, s.times_s, f0, zeta, 1 / rate)
    np.testing.assert_allclose(d.weights, raw / raw.sum(), rtol=0, atol=1e-14)
    # the split keeps the design phasor and the rescaling divides it by the raw sum; (S4)
    # measures from the last impulse, which is up to T later in the digital shaper
    at_design = simulated_vibration(d.weights, d.times_s, f0, zeta)
    later = math.exp(-zeta * 2 * np.pi * f0 * (d.duration_s - s.duration_s))
    expected = s.residual_vibration(f0, zeta) * later / raw.sum()
    assert at_design == pytest.approx(expected, abs=1e-11)
    if kind != "ei":  # zero at the design for every kind but EI (V = Vtol there)
        assert at_design < 1e-9
    grid = np.linspace(0.0, 3 * f0, 301)
    diff = np.abs(vibration(d.weights, d.times_s, grid, zeta) - s.residual_vibration(grid, zeta))
    # the split is exact at the design and second order in omega T elsewhere
    assert diff.max() < (2 * np.pi * 3 * f0 / rate) ** 2 / 4


def test_rounding_impulses_to_samples_instead_leaves_vibration():
    s = flexarm.shaper("zvd", 13.32, 0.02)
    rounded = np.round(s.times_s * 1000) / 1000
    assert vibration(s.amplitudes, rounded, 13.32, 0.02)[0] > 1e-3
    assert s.digital(1000).residual_vibration(13.32, 0.02) < 1e-12


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        (("zv", 0.0, 0.01), {}, "frequency"),
        (("zv", -13.0, 0.01), {}, "frequency"),
        (("zv", math.nan, 0.01), {}, "frequency"),
        (("zv", 13.0, 1.0), {}, "damping"),
        (("zv", 13.0, -0.1), {}, "damping"),
        (("ei", 13.0, 0.01), {"vtol": 0.0}, "vtol"),
        (("ei", 13.0, 0.01), {"vtol": 1.0}, "vtol"),
        (("zz", 13.0, 0.01), {}, "kind must be one of zv, zvd"),
        (("zv", [13.0, 40.0], [0.1, 0.2, 0.3]), {}, "damping_ratios"),
        (("zv", "abc", 0.01), {}, "frequencies_hz"),
    ],
)
def test_bad_shaper_input(args, kwargs, match):
    with pytest.raises(flexarm.InvalidParameterError, match=match):
        flexarm.shaper(*args, **kwargs)


def test_bad_digital_and_band_input():
    s = flexarm.shaper("zv", 13.32, 0.01)
    with pytest.raises(flexarm.InvalidParameterError, match="Nyquist"):
        s.digital(20.0)
    with pytest.raises(flexarm.InvalidParameterError, match="rate_hz"):
        s.digital(0.0)
    with pytest.raises(flexarm.InvalidParameterError, match="band is empty"):
        flexarm.shaper("ei", 13.32, 0.01, vtol=0.1).insensitivity_band(0.05)


# ---- reference profiles -------------------------------------------------------------------

PROFILES = [
    ("trapezoidal", {"max_rate": 2.0, "max_acceleration": 10.0}),
    ("trapezoidal", {"max_rate": 20.0, "max_acceleration": 10.0}),  # triangular
    ("cycloidal", {"duration_s": 0.8}),
    ("bang_bang", {"inertia": 0.05, "torque_limit": 1.0}),
    ("s_curve", {"max_rate": 2.0, "max_acceleration": 10.0, "max_jerk": 200.0}),
    ("s_curve", {"max_rate": 2.0, "max_acceleration": 10.0, "max_jerk": 20.0}),
]


@pytest.mark.parametrize(("kind", "limits"), PROFILES)
@pytest.mark.parametrize("angle", [1.0, -0.4])
def test_profile_rests_at_both_ends_and_derivatives_agree(kind, limits, angle):
    p = flexarm.reference(kind, angle, start_time_s=0.1, **limits)
    ends = p.evaluate(np.array([0.0, 0.1, p.end_time_s, p.end_time_s + 1.0]))
    np.testing.assert_array_equal(ends[:, 0], [0.0, 0.0, angle, angle])
    np.testing.assert_array_equal(ends[:, 1], [0.0, 0.0, 0.0, 0.0])
    t = np.linspace(0.1, p.end_time_s, 20001)
    r = p.evaluate(t)
    dt = t[1] - t[0]
    rate = np.gradient(r[:, 0], dt)
    acc = np.gradient(r[:, 1], dt)
    inner = slice(2, -2)
    np.testing.assert_allclose(rate[inner], r[inner, 1], atol=1e-3 * p.peak_rate)
    # acceleration jumps (trapezoid, bang-bang) spoil the difference only at the jump samples
    close = np.abs(acc[inner] - r[inner, 2]) <= 1e-3 * p.peak_acceleration
    assert close.mean() > 0.999
    assert np.abs(r[:, 1]).max() == pytest.approx(p.peak_rate, rel=1e-3)
    assert np.abs(r[:, 2]).max() == pytest.approx(p.peak_acceleration, rel=1e-3)


def test_bang_bang_time_is_the_closed_form():
    for angle, inertia, torque in ((1.0, 0.05, 1.0), (-2.0, 0.3, 0.7)):
        p = flexarm.reference("bang_bang", angle, inertia=inertia, torque_limit=torque)
        assert p.duration_s == pytest.approx(2 * math.sqrt(abs(angle) * inertia / torque), 1e-15)
        assert p.peak_acceleration == pytest.approx(torque / inertia)


def test_cycloid_is_the_closed_form():
    p = flexarm.reference("cycloidal", 1.2, duration_s=0.5)
    # one time gives a tuple: at mid-move r = A/2, r' = 2 A / T, r'' = 0
    assert p.evaluate(0.25) == pytest.approx((0.6, 2 * 1.2 / 0.5, 0.0), abs=1e-12)
    assert repr(p) == "ReferenceProfile(kind='cycloidal', angle=1.2, duration_s=0.5)"
    t = np.linspace(0.0, 0.5, 101)
    s = t / 0.5
    np.testing.assert_allclose(
        p.evaluate(t)[:, 0], 1.2 * (s - np.sin(2 * np.pi * s) / (2 * np.pi)), atol=1e-15
    )


@pytest.mark.parametrize(
    ("kind", "kwargs", "match"),
    [
        ("cycloidal", {"duration_s": 0.2, "inertia": 0.05, "torque_limit": 1.0}, "at least"),
        (
            "trapezoidal",
            {"max_rate": 2.0, "max_acceleration": 50.0, "inertia": 0.05, "torque_limit": 1.0},
            "torque limit",
        ),
        ("s_curve", {"max_rate": 2.0, "max_acceleration": 10.0, "max_jerk": -1.0}, "max_jerk"),
        ("bang_bang", {"inertia": 0.05}, "needs torque_limit"),
        ("cycloidal", {"duration_s": 0.5, "max_rate": 2.0}, "not a parameter"),
        ("cycloidal", {"duration_s": 0.5, "torque_limit": 2.0}, "both inertia"),
        ("step", {}, None),
        ("jump", {}, "profile kind"),
    ],
)
def test_bad_profile_input(kind, kwargs, match):
    if match is None:  # a valid step, then the same under a torque limit
        assert flexarm.reference(kind, 1.0).evaluate(np.array([0.0]))[0, 0] == 1.0
        with pytest.raises(flexarm.InvalidParameterError, match="not a parameter"):
            flexarm.reference(kind, 1.0, inertia=0.1, torque_limit=1.0)
        return
    with pytest.raises(flexarm.InvalidParameterError, match=match):
        flexarm.reference(kind, 1.0, **kwargs)
