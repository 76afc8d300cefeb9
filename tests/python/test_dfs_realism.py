"""How real is the DFS result (flexarm.dfs_realism, docs/delay-stability.md, Sec. 9): the
computation delay, encoder quantisation, modal damping, a constant torque and the hub's rest
angle, against closed forms, a lifted loop written in NumPy/SciPy and simulation."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
import scipy.linalg as sl

import flexarm
from flexarm import dfs_realism, simulation
from flexarm.__main__ import main
from flexarm.config import load_scenario
from flexarm.exceptions import ScenarioError

K, TAU, D = 55.0, 0.005, 5


def numpy_lifted_radius(model: flexarm.AmmModel, k: float, d: int, c: int, fs: float) -> float:
    """Spectral radius of the DFS loop with d samples of delay and c >= 1 of computation delay,
    written here: the state [x; theta_{k-1..k-d}; v_{k-1..k-c}], the z = 1 of the free hub
    dropped (the eigenvalue nearest 1)."""
    A, b = np.asarray(model.A), np.asarray(model.B)[:, 0]
    n = A.shape[0]
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n], aug[:n, n] = A / fs, b / fs
    E = sl.expm(aug)
    Phi, Gamma = E[:n, :n], E[:n, n]
    size = n + d + c
    L = np.zeros((size, size))
    L[:n, :n] = Phi
    L[n, 0] = 1.0  # theta_k enters the angle buffer
    for i in range(1, d):
        L[n + i, n + i - 1] = 1.0
    # v_k = -k (theta_k - theta_{k-d}) enters the command buffer; u_k = v_{k-c}
    L[n + d, 0] += -k
    L[n + d, n + d - 1] += k
    for i in range(1, c):
        L[n + d + i, n + d + i - 1] = 1.0
    L[:n, n + d + c - 1] = Gamma
    z = np.linalg.eigvals(L)
    z = np.delete(z, np.argmin(np.abs(z - 1.0)))
    return float(np.max(np.abs(z)))


def test_computation_delay_radius_matches_a_lifted_loop_written_in_numpy() -> None:
    m = load_scenario().model
    for c in (1, 2):
        r = flexarm.delay_stability(m, k=K, tau=TAU, computation_delay_samples=c)
        assert r.sampled.computation_delay_samples == c
        assert r.sampled.spectral_radius == pytest.approx(
            numpy_lifted_radius(m, K, D, c, 1000.0), rel=1e-9
        )
        # the largest stable d with c: the NumPy radius is < 1 there and >= 1 one sample on
        dstar = r.sampled.max_stable_delay_samples
        assert numpy_lifted_radius(m, K, dstar, c, 1000.0) < 1.0
        assert numpy_lifted_radius(m, K, dstar + 1, c, 1000.0) >= 1.0


def test_computation_delay_key_delays_the_applied_torque_by_whole_samples() -> None:
    s = load_scenario(overrides={"actuator.delay_samples": 1})
    assert s.signals["actuator_delay_samples"] == 1
    run = simulation.run(s, "dfs")
    theta = run.states[:, 0]
    past = np.concatenate([np.full(D, theta[0]), theta])  # pre-history theta(0)
    commands = -K * (theta - past[: theta.size])
    assert run.control[0] == 0.0
    np.testing.assert_allclose(run.control[1:], commands[:-1], rtol=0, atol=1e-15)


def test_encoder_key_quantises_the_hub_angle_the_controller_reads() -> None:
    counts = 4096
    s = load_scenario(overrides={"noise.hub_angle_counts_per_rev": counts})
    q = 2 * math.pi / counts
    assert s.signals["quantization"] == {"hub_angle": pytest.approx(q, rel=1e-15)}
    run = simulation.run(s, "dfs")
    np.testing.assert_allclose(
        run.measurements[:, 0], q * np.round(run.states[:, 0] / q), rtol=0, atol=1e-18
    )


@pytest.mark.parametrize(
    ("key", "value", "allowed"),
    [
        ("actuator.delay_samples", -1, "an integer in [0, "),
        ("actuator.delay_samples", 1.5, "an integer in [0, "),
        ("noise.hub_angle_counts_per_rev", -4096, "an integer in [0, 1000000000]"),
        ("model.damping.kind", "modall", "one of"),
    ],
)
def test_bad_realism_keys_are_refused_naming_the_key(key: str, value: object, allowed: str) -> None:
    with pytest.raises(ScenarioError, match=re.escape(key.split(".")[-1])) as err:
        load_scenario(overrides={key: value})
    assert allowed in str(err.value)


def test_modal_ratios_of_the_wrong_length_are_refused() -> None:
    with pytest.raises(ScenarioError, match=r"damping\.ratios .* got 3"):
        load_scenario(
            overrides={"model.damping.kind": "modal", "model.damping.ratios": [0.01, 0.02, 0.03]}
        )


def test_modal_damping_gives_each_mode_its_ratio_by_scipy() -> None:
    ratios = [0.01, 0.02, 0.005, 0.03, 0.01]
    s = load_scenario(
        overrides={
            "model.n_modes": 5,
            "model.damping.kind": "modal",
            "model.damping.ratios": ratios,
        }
    )
    m = s.model
    w = np.sqrt(sl.eigh(np.asarray(m.stiffness), np.asarray(m.mass), eigvals_only=True)[1:])
    z = np.asarray(ratios)
    expected = np.concatenate([-z * w + 1j * w * np.sqrt(1 - z * z), [0.0]])
    lam = np.linalg.eigvals(np.asarray(m.A))
    lam = lam[lam.imag >= 0]  # the upper half and one of the two zeros
    lam = np.delete(lam, np.argsort(np.abs(lam))[1])  # the second zero eigenvalue
    from helpers import assert_same_set

    assert_same_set(lam, expected, rtol=1e-9, atol=1e-6)


def test_dfs_band_of_negative_damping_is_seen_by_the_closed_loop_roots() -> None:
    # The sign of the damping DFS adds (from its phase w tau at each modal frequency, first
    # order) against the shift of each weakly coupled mode's root, open -> closed loop.
    s = load_scenario(
        overrides={
            "model.n_modes": 6,
            "model.damping.kind": "modal",
            "model.damping.ratios": [0.01],
        }
    )
    m = s.model
    band = dfs_realism.dfs_damping_band(m, K, TAU)
    r = flexarm.delay_stability(m, k=K, tau=TAU, roots=12, sampled=False)
    closed = np.array([root.s for root in r.rightmost_roots])
    lam = np.linalg.eigvals(np.asarray(m.A))
    for i, mode in enumerate(band):
        f = mode["frequency_hz"]
        negative = 1 / (2 * TAU) < f < 1 / TAU
        assert (mode["added_damping_ratio"] < 0) == negative
        if i < 2:
            continue  # modes 1-2 move the hub most: not a small perturbation
        w = 2 * math.pi * f
        open_root = lam[np.argmin(np.abs(lam - (-0.01 * w + 1j * w)))]
        cl = closed[np.argmin(np.abs(closed.imag - open_root.imag))]
        shift = cl.real - open_root.real
        assert np.sign(shift) == -np.sign(mode["added_damping_ratio"]), (i + 1, f, shift)
        if i >= 4:  # modes 5 and 6 are weakly coupled: first order is close
            assert -shift / w == pytest.approx(mode["added_damping_ratio"], rel=0.3)


def test_constant_torque_drift_rate_is_the_closed_form() -> None:
    for damping in ({}, {"model.damping.kind": "rayleigh", "model.damping.alpha": 0.5}):
        d = 0.01
        s = load_scenario(
            overrides={"disturbance.torque": d, "simulation.duration_s": 3.0, **damping}
        )
        run = simulation.run(s, "dfs")
        t, theta = run.time[-500:], run.states[-500:, 0]
        slope = np.polyfit(t, theta, 1)[0]
        v = dfs_realism.drift_rate(s.model, K, TAU, d)
        J = float(np.asarray(s.model.mass)[0, 0])
        assert v == pytest.approx(d / (K * TAU + s.model.rayleigh_alpha * J), rel=1e-15)
        assert slope == pytest.approx(v, rel=1e-6)
        assert np.max(np.abs(run.tip_deflection[-500:])) < 1e-3


def test_rest_angle_is_the_closed_form_for_the_sampled_loop() -> None:
    x_any = [0.01, 1e-3, -5e-4, 0.2, 1e-2, -3e-3]
    cases = [
        {},
        {"actuator.delay_samples": 1, "controllers.dfs.tau_s": 0.004},  # d = 5 is unstable
        {
            "initial_state.values": x_any,
            "model.damping.kind": "rayleigh",
            "model.damping.alpha": 0.5,
        },
    ]
    for extra in cases:
        s = load_scenario(overrides={"simulation.duration_s": 4.0, **extra})
        run = simulation.run(s, "dfs")
        x0 = s.initial_state
        M = np.asarray(s.model.mass)
        tau = s.tables.controllers["dfs"].tau_s
        expected = dfs_realism.rest_angle(s.model, K, tau, x0)
        alpha = s.model.rayleigh_alpha
        closed = x0[0] + (M[0] @ x0[3:] + alpha * M[0, 1:] @ x0[1:3]) / (K * tau + alpha * M[0, 0])
        assert expected == pytest.approx(closed, rel=1e-14)
        moved = abs(expected - x0[0])
        assert moved > 0
        assert run.states[-1, 0] == pytest.approx(expected, abs=1e-6 * moved), extra


def test_tangential_contact_is_classified_as_touching() -> None:
    # |P(jw)|^2 - |Q|^2 = (w^2 - 1/2)^2 for P = s^2 + s + 1, Q = sqrt(3)/2
    r = flexarm.quasipolynomial_stability([1.0, 1.0, 1.0], [math.sqrt(3) / 2], tau=1.0)
    assert len(r.crossings) == 1
    assert r.crossings[0].direction == 0
    assert r.crossings[0].omega_rad_s == pytest.approx(1 / math.sqrt(2), rel=1e-6)
    assert r.stable_intervals_s == ((0.0, math.inf),)
    assert r.stable and r.stable_by_roots


def test_realism_command_prints_every_case_as_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["stability", "--realism", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    cases = {c["option"]: c for c in out["cases"]}
    assert set(cases) == {
        "computation delay",
        "modal damping",
        "encoder quantisation",
        "constant torque",
        "hub rest angle",
    }
    m = load_scenario().model
    delay = cases["computation delay"]
    assert delay["stable"] == (numpy_lifted_radius(m, K, D, 1, 1000.0) < 1.0)
    c = delay["max_stable_computation_delay_samples"]
    if c > 0:  # the NumPy loop is written for c >= 1
        assert numpy_lifted_radius(m, K, D, c, 1000.0) < 1.0
    assert numpy_lifted_radius(m, K, D, c + 1, 1000.0) >= 1.0
    torque = cases["constant torque"]
    assert torque["drift_rate_rad_s"] == pytest.approx(0.01 / (K * TAU), rel=1e-12)
    assert torque["simulated_drift_rad_s"] == pytest.approx(torque["drift_rate_rad_s"], rel=1e-4)
    for run in cases["encoder quantisation"]["runs"]:
        assert run["torque_step_n_m"] == pytest.approx(K * 2 * math.pi / run["counts_per_rev"])


def test_stability_command_follows_the_scenario_computation_delay(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["stability", "--set", "actuator.delay_samples=1", "--json"]) == 0
    sampled = json.loads(capsys.readouterr().out)["sampled"]
    assert sampled["computation_delay_samples"] == 1
    m = load_scenario().model
    radius = numpy_lifted_radius(m, K, D, 1, 1000.0)
    assert sampled["spectral_radius"] == pytest.approx(radius, rel=1e-9)
    assert sampled["stable"] is bool(radius < 1.0)


def test_an_unstable_point_is_not_assessed_by_simulation() -> None:
    # k = 150 N m/rad at 5 ms is unstable (docs/delay-stability.md, Sec. 4): the cases that
    # simulate say so instead of failing
    s = load_scenario(overrides={"controllers.dfs.k": 150.0})
    cases = {c.option: c for c in dfs_realism.dfs_realism(s)}
    for name in ("encoder quantisation", "constant torque", "hub rest angle"):
        assert cases[name].stable is False
        assert cases[name].margin.startswith("not assessed: ")
