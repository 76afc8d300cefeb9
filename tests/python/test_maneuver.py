"""Maneuvers: the shaper inside the loop against a NumPy convolution, the maneuver metrics
against closed forms of a single damped mode, the tracking controllers reaching the target, and
the scenario's shaper keys."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

import flexarm
from flexarm import _core, simulation
from flexarm.analysis.maneuver import maneuver_metrics
from flexarm.config import load_scenario
from flexarm.exceptions import InvalidParameterError, ScenarioError
from flexarm.slew import closed_loop_design, closed_loop_modes, run_slews, slew_scenario

SLEW = {
    "reference.kind": "trapezoidal",
    "reference.angle": 0.5,
    "reference.start_s": 0.1,
    "initial_state.values": [0.0] * 6,
}


def shaped_by_hand(r: np.ndarray, w: np.ndarray) -> np.ndarray:
    """y_k = sum_j w_j r_{k-j}, r_{k<0} = r_0, written out."""
    return np.array([sum(w[j] * r[max(k - j, 0)] for j in range(w.size)) for k in range(r.size)])


def test_the_loops_shaped_reference_is_the_convolution_with_the_digital_shaper():
    # PD with kp = 1, kd = 0 reads u = r_shaped - theta: the loop's shaped reference is u + theta
    s = load_scenario(
        overrides={
            **SLEW,
            "reference.shaper": "zvd",
            "reference.shaper_modes": 2,
            "controllers.pd.kp": 1.0,
            "controllers.pd.kd": 0.0,
            "simulation.duration_s": 0.6,
        }
    )
    traj = simulation.run(s, "pd")
    f = np.asarray(s.model.natural_frequencies) / (2 * np.pi)
    design = flexarm.shaper("zvd", f, np.asarray(s.model.damping_ratios))
    w = np.asarray(design.digital(s.rate_hz).weights)
    assert w.size > 90  # both modes: the convolution of two split ZVD factors
    expected = shaped_by_hand(s.signals["reference"], w)
    np.testing.assert_allclose(traj.control + traj.theta, expected, rtol=0, atol=1e-14)
    np.testing.assert_allclose(traj.reference, expected, rtol=0, atol=1e-14)
    # unshaped, the same PD reads the profile itself
    plain = simulation.run(s.with_overrides({"reference.shaper": "none"}), "pd")
    np.testing.assert_allclose(plain.control + plain.theta, s.signals["reference"], atol=1e-14)


def numpy_loop(s, kp: float, kd: float, J: float, r, r_dot, r_ddot) -> np.ndarray:
    """The feed-forward PD on the RK4 step map (docs/theory.md, Eq. (5.1)) written out."""
    A, b = np.asarray(s.model.A), np.asarray(s.model.B)[:, 0]
    T = 1.0 / s.rate_hz
    Z = A * T
    eye = np.eye(A.shape[0])
    R = eye + Z @ (eye / 2 + Z @ (eye / 6 + Z / 24))
    P, G = eye + Z @ R, T * R @ b
    x = np.zeros(A.shape[0])
    w = s.model.hub_velocity_index
    out = np.zeros((r.size, x.size))
    for k in range(r.size):
        out[k] = x
        u = kp * (r[k] - x[0]) + kd * (r_dot[k] - x[w]) + J * r_ddot[k]
        x = P @ x + G * u
    return out


def test_feedforward_pd_is_the_law_written_out():
    s = load_scenario(overrides={**SLEW, "simulation.duration_s": 0.5})
    traj = simulation.run(s, "pd-ff")
    J = float(np.asarray(s.model.mass)[0, 0])
    sig = s.signals
    expected = numpy_loop(
        s, 1.2, 0.8, J, sig["reference"], sig["reference_rate"], sig["reference_acceleration"]
    )
    scale = np.abs(expected).max(axis=0)
    assert np.max(np.abs(traj.states - expected) / scale) < 1e-10
    # J is the rigid inertia: hub + beam about the hub, I_h + rho A L^3 / 3
    beam = s.tables.beam
    rho_a = beam.density * beam.width * beam.thickness
    assert J == pytest.approx(beam.hub_inertia + rho_a * beam.length**3 / 3, rel=1e-12)


@pytest.mark.parametrize("controller", ["pd-ff", "pd", "lqr", "dfs-pd"])
def test_a_slew_with_each_tracking_controller_reaches_the_target(controller):
    s = slew_scenario(load_scenario(overrides={"simulation.duration_s": 6.0}))
    traj = simulation.run(s, controller)
    m = maneuver_metrics(traj)
    assert abs(m.final_error_rad) < 2e-3 * 0.5, controller
    assert m.settle_time_s is not None
    # the residual is w(L) = sum phi_i(L) q_i after the move, phi_i(L) from the mode shapes
    after = traj.time >= m.reference_end_s - 1e-12
    phi_tip = s.model.mode_shape(np.array([s.model.beam.length]))[0]
    w = traj.states[after, 1 : s.n_modes + 1] @ phi_tip
    assert m.residual_peak_m == pytest.approx(np.abs(w).max(), rel=1e-12)
    assert m.residual_rms_m == pytest.approx(np.sqrt(np.mean(w**2)), rel=1e-12)
    assert m.peak_torque_nm == pytest.approx(np.abs(traj.control).max(), rel=1e-15)


def test_dfs_alone_cannot_position_the_hub():
    s = slew_scenario(load_scenario(overrides={"simulation.duration_s": 1.0}))
    m = maneuver_metrics(simulation.run(s, "dfs"), length_m=0.9)
    assert m.final_error_rad == pytest.approx(-0.5, abs=1e-3)  # the hub has not moved


def test_open_loop_modes_are_the_models_and_pd_moves_them():
    s = load_scenario()
    f = np.asarray(s.model.natural_frequencies) / (2 * np.pi)
    found = closed_loop_modes(s, "open")
    np.testing.assert_allclose([m[0] for m in found], f, rtol=1e-10)
    np.testing.assert_allclose([m[1] for m in found], s.model.damping_ratios, rtol=1e-8)
    # the PD holds the light hub (I_h is 1.4 % of J): the first mode moves towards the
    # clamped-free beam's 3.27 Hz (exact, hub ratio -> infinity)
    clamped = _core.exact_eigenvalues(1e12, 0.0, 0.0, 1)[0]
    beam = s.tables.beam
    ei = beam.youngs_modulus * beam.width * beam.thickness**3 / 12
    rho_a = beam.density * beam.width * beam.thickness
    f_clamped = (clamped / beam.length) ** 2 * math.sqrt(ei / rho_a) / (2 * math.pi)
    assert f_clamped == pytest.approx(3.27, abs=0.01)
    assert closed_loop_modes(s, "pd-ff")[0][0] == pytest.approx(f_clamped, rel=0.05)
    with pytest.raises(InvalidParameterError, match="delay"):
        closed_loop_modes(s, "dfs-pd")


def test_zvd_on_the_closed_loop_removes_the_residual_vibration_and_on_the_model_not():
    base = slew_scenario(load_scenario())
    zvd = {"reference.shaper": "zvd", "reference.shaper_modes": 2}
    closed = base.with_overrides({**zvd, **closed_loop_design(base, "pd-ff", 2)})
    runs = run_slews({"none": base, "model": base.with_overrides(zvd), "closed": closed}, "pd-ff")
    m = {k: maneuver_metrics(runs[k]) for k in runs}
    assert m["closed"].residual_peak_m < 1e-3 * m["none"].residual_peak_m
    assert m["model"].residual_peak_m > 0.2 * m["none"].residual_peak_m
    # the shaper delays the move by its length
    delay = (closed.signals["shaper_weights"].size - 1) / base.rate_hz
    assert m["closed"].move_time_s - m["none"].move_time_s == pytest.approx(delay, abs=1.5e-3)


# ---- the metrics against closed forms of one damped mode ----------------------------------


def mode_step_response(t: np.ndarray, f: float, zeta: float, a, times) -> np.ndarray:
    """x(t) of x'' + 2 zeta w x' + w^2 x = w^2 sum_i A_i H(t - t_i), from rest."""
    w = 2 * math.pi * f
    wd = w * math.sqrt(1 - zeta**2)
    x = np.zeros_like(t)
    for amplitude, ti in zip(a, times, strict=True):
        tau = np.clip(t - ti, 0.0, None)
        step = 1 - np.exp(-zeta * w * tau) * (
            np.cos(wd * tau) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * tau)
        )
        x += amplitude * np.where(t >= ti, step, 0.0)
    return x


def synthetic(t, theta, w, r, length=0.9, u=None) -> SimpleNamespace:
    """A trajectory-like object with the outputs a maneuver reads."""
    outputs = np.column_stack([theta, np.gradient(theta, t), w, length * theta + w])
    return SimpleNamespace(
        time=t,
        reference=r,
        outputs=outputs,
        control=np.zeros_like(t) if u is None else u,
        theta=outputs[:, 0],
        tip_deflection=outputs[:, 2],
        tip_displacement=outputs[:, 3],
    )


def shaped_mode(f_mode: float, zeta: float, a, times, *, rate=10000.0, t_end=1.0):
    """The hub follows the shaped step r exactly; the tip lags as the mode: tip displacement
    L x, so w(L) = L (x - r)."""
    times = np.asarray(times) + 0.05  # the step starts after a sample at rest
    t = np.arange(round(t_end * rate) + 1) / rate
    r = sum(ai * (t >= ti) for ai, ti in zip(a, times, strict=True)).astype(float)
    x = mode_step_response(t, f_mode, zeta, a, times)
    return synthetic(t, r, 0.9 * (x - r), r)


def zv(f: float, zeta: float):
    k = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    return np.array([1.0, k]) / (1 + k), np.array([0.0, 0.5 / (f * math.sqrt(1 - zeta**2))])


def test_zv_shaped_step_leaves_no_residual_and_the_unshaped_its_closed_form_amplitude():
    f, zeta = 5.0, 0.02
    unshaped = maneuver_metrics(shaped_mode(f, zeta, [1.0], [0.0]))
    # x - 1 = -exp(-zeta w t)(cos + ...): |w(L)| peaks at L at the move's end
    assert unshaped.residual_peak_m == pytest.approx(0.9, rel=1e-12)
    a, times = zv(f, zeta)
    shaped = maneuver_metrics(shaped_mode(f, zeta, a, times))
    assert shaped.residual_peak_m < 1e-12
    assert shaped.move_time_s == pytest.approx(times[-1], abs=2.5e-4)  # to a sample


@pytest.mark.parametrize("ratio", [0.7, 1.25])
def test_residual_ratio_off_design_is_the_closed_form_curve(ratio):
    # undamped: the ZV-shaped residual is V = |cos(pi w / (2 w_m))| times the unshaped
    f_design = 5.0
    a, times = zv(f_design, 0.0)
    shaped = maneuver_metrics(shaped_mode(ratio * f_design, 0.0, a, times))
    unshaped = maneuver_metrics(shaped_mode(ratio * f_design, 0.0, [1.0], [0.0]))
    v = abs(math.cos(math.pi * ratio / 2))
    assert shaped.residual_peak_m / unshaped.residual_peak_m == pytest.approx(v, rel=1e-4)


def test_residual_rms_of_an_undamped_mode_over_whole_periods_is_amplitude_over_root_two():
    t = np.arange(5000) / 10000.0  # 5 periods of 10 Hz, 1000 samples each
    r = np.ones_like(t)
    r[0] = 0.0  # the step is at the first sample; the move ends at t = 1e-4
    w = -0.9 * np.cos(2 * math.pi * 10.0 * t)
    w[0] = 0.0
    m = maneuver_metrics(synthetic(t, r, w, r))
    tail = w[1:]
    assert m.residual_rms_m == pytest.approx(0.9 / math.sqrt(2), rel=2e-3)
    assert m.residual_rms_m == pytest.approx(np.sqrt(np.mean(tail**2)), rel=1e-12)


def test_settle_time_and_overshoot_of_a_damped_mode_are_the_closed_forms():
    f, zeta, tol = 4.0, 0.05, 0.01
    rate = 10000.0
    t = np.arange(round(5.0 * rate) + 1) / rate
    r = np.where(t >= 0.1, 1.0, 0.0)
    x = mode_step_response(t, f, zeta, [1.0], [0.1])
    # the hub itself is the mode (theta = x), no deflection: tip error L |x - 1|
    m = maneuver_metrics(synthetic(t, x, np.zeros_like(t), r, length=1.0), tip_tolerance_m=tol)
    w = 2 * math.pi * f
    assert m.overshoot == pytest.approx(
        math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)), rel=1e-5
    )
    # the envelope exp(-zeta w t) / sqrt(1 - zeta^2) reaches tol at t_env; the last excursion
    # past tol is within half a damped period before it
    t_env = math.log(1 / (tol * math.sqrt(1 - zeta**2))) / (zeta * w)
    half = 0.5 / (f * math.sqrt(1 - zeta**2))
    assert t_env - half - 1e-4 <= m.settle_time_s - (0.1 - 1e-4) <= t_env + 1e-4


def test_metrics_refuse_what_is_not_a_maneuver():
    t = np.linspace(0, 1, 11)
    with pytest.raises(InvalidParameterError, match=r"\[reference\]"):
        maneuver_metrics(synthetic(t, t, t, None))
    with pytest.raises(InvalidParameterError, match="does not move"):
        maneuver_metrics(synthetic(t, t, t, np.ones_like(t)))
    with pytest.raises(InvalidParameterError, match="tip_tolerance_m"):
        maneuver_metrics(synthetic(t, t, t, t), tip_tolerance_m=0.0)


# ---- the scenario's shaper keys --------------------------------------------------------------


@pytest.mark.parametrize(
    ("overrides", "words"),
    [
        ({"reference.shaper": "zvd"}, "reference.kind"),  # nothing to shape
        ({**SLEW, "reference.shaper": "zvd", "reference.shaper_modes": 3}, "modes"),
        ({**SLEW, "reference.shaper": "ei", "reference.shaper_vtol": 1.0}, "vtol"),
        ({**SLEW, "reference.shaper": "ei", "reference.shaper_vtol": 0.0}, "shaper_vtol"),
        ({**SLEW, "reference.shaper": "zz"}, "reference.shaper"),
        ({**SLEW, "reference.shaper": "zv", "simulation.rate_hz": 20.0}, "Nyquist"),
    ],
)
def test_bad_shaper_keys_are_named(overrides, words):
    with pytest.raises(ScenarioError, match=words):
        load_scenario(overrides=overrides)


def test_bad_loop_signals_are_refused_by_the_core():
    m = load_scenario().model
    c = _core.PdController(1.2, 0.8)
    with pytest.raises(ValueError, match=r"shaper_weights.*sum to 1"):
        _core.simulate(m, c, np.zeros(6), duration_s=0.1, shaper_weights=np.array([0.5, 0.6]))
    with pytest.raises(ValueError, match="reference_acceleration"):
        _core.simulate(m, c, np.zeros(6), duration_s=0.1, reference_acceleration=np.zeros(3))
    with pytest.raises(ValueError, match="inertia"):
        _core.PdFeedforwardController(1.2, 0.8, -1.0)
