"""Scenario loading, overrides and validation."""

from __future__ import annotations

import numpy as np
import pytest

import flexarm
from flexarm.config import load_scenario, state_names, to_block_order
from flexarm.controllers import dfs, lqr_paper
from flexarm.scenario_tables import default_scenario_text


def test_default_is_the_papers_study():
    s = load_scenario()
    assert s.n_modes == 2
    assert s.rate_hz == 1000.0
    eff = s.effective()
    assert eff["area_moment_m4"] == pytest.approx(0.019008 * 0.0032004**3 / 12, rel=1e-12)
    assert eff["area_moment_m4"] == pytest.approx(5.1924e-11, rel=1e-4)
    assert eff["dfs_delay_samples"] == 5
    np.testing.assert_array_equal(s.initial_state, [0, 0, 1e-3, 0, 1e-5, 0])


def test_file_overrides_and_dotted_overrides(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text("[model]\nn_modes = 4\n[beam]\npayload_mass = 0.1\n")
    s = load_scenario(path, {"simulation.duration_s": 0.5})
    assert s.n_modes == 4
    assert s.duration_s == 0.5
    assert s.model.beam.payload_mass == 0.1
    assert s.source == str(path)
    # the paper's 6-entry x0 is read for 2 modes, modes 3 and 4 start at rest
    x0 = s.initial_state
    assert x0.shape == (10,)
    assert x0[2] == 1e-3 and x0[6] == 1e-5
    assert np.count_nonzero(x0) == 2


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[beam]\nlenght = 1.0\n", "unknown key 'beam.lenght'"),
        ("[beam]\nlength = 'long'\n", "beam.length must be a number"),
        ("[beam]\nlength = -1.0\n", "beam.length must be finite and > 0, got -1"),
        ("[beam]\ndensity = nan\n", "beam.density"),
        ("[model]\nn_modes = 0\n", "model.n_modes must be an integer in [1, 50], got 0"),
        ("[model]\nn_modes = 2.5\n", "model.n_modes must be an integer"),
        ("[model]\nnormalization = 'unit'\n", "model.normalization must be one of"),
        ("[model.damping]\nzeta1 = 1.5\n", "damping.zeta1"),
        (
            "[initial_state]\nvalues = [0, 1]\n",
            "initial_state.values must have 2 (n_modes + 1) = 6 entries, got 2",
        ),
        ("[simulation]\nrate_hz = 0\n", "simulation.rate_hz must be finite and > 0"),
        ("[simulation]\nsubsteps = 0\n", "simulation.substeps must be an integer >= 1"),
        ("[controllers.dfs]\nk = 0\n", "controllers.dfs.k must be non-zero"),
        ("model = 3\n", "model must be a table"),
        ("[beam\n", "not valid TOML"),
    ],
)
def test_bad_scenarios_name_the_key(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(flexarm.ScenarioError, match=None) as info:
        load_scenario(path)
    assert message in str(info.value)
    assert isinstance(info.value, ValueError)


def test_missing_file_is_a_scenario_error(tmp_path):
    with pytest.raises(flexarm.ScenarioError, match="cannot read scenario file"):
        load_scenario(tmp_path / "nope.toml")


def test_one_mode_reads_the_papers_vector_without_q2():
    s = load_scenario(overrides={"model.n_modes": 1, "initial_state.order": "pairs"})
    # pairs [theta, theta', q1, q1', q2, q2'] = [0, 0, 1e-3, 0, 1e-5, 0] -> q1 = 1e-3, q2 dropped
    np.testing.assert_array_equal(s.initial_state, [0.0, 1e-3, 0.0, 0.0])
    np.testing.assert_array_equal(
        lqr_paper.gain(load_scenario(overrides={"model.n_modes": 1})),
        [3.1623, 2.1991, 0.4476, 0.5333],
    )


def test_delay_must_be_whole_samples_only_when_dfs_is_used():
    s = load_scenario(overrides={"simulation.rate_hz": 500.0})
    assert s.effective()["dfs_delay_samples"] is None
    with pytest.raises(flexarm.ScenarioError, match=r"controllers.dfs.tau_s: .*2.5 samples"):
        _ = dfs.delay_samples(s)


def test_state_orders_map_to_block_order():
    # label each entry by what it is in each reading and check it lands in its block slot
    n = 3
    names = state_names(n)  # block order
    printed = ["theta", "theta_dot", "q1", "q2", "q3", "q1_dot", "q2_dot", "q3_dot"]
    pairs = ["theta", "theta_dot", "q1", "q1_dot", "q2", "q2_dot", "q3", "q3_dot"]
    for order, layout in (("printed", printed), ("pairs", pairs), ("block", names)):
        values = np.arange(8.0)
        block = to_block_order(values, order, n)
        for i, name in enumerate(layout):
            assert block[names.index(name)] == values[i], (order, name)


def test_paper_gain_reading():
    block = lqr_paper.gain(load_scenario())
    np.testing.assert_array_equal(block, [3.1623, 2.1991, 8.1477, 0.4476, 0.5333, 5.1509])
    printed = load_scenario(overrides={"controllers.lqr_paper.gain_order": "printed"})
    # printed order [theta, theta', q1, q2, q1', q2'] -> block [theta, q1, q2, theta', q1', q2']
    np.testing.assert_array_equal(
        lqr_paper.gain(printed), [3.1623, 8.1477, 0.4476, 2.1991, 0.5333, 5.1509]
    )


def test_default_text_is_the_packaged_file():
    text = default_scenario_text()
    assert "[controllers.dfs]" in text and "tau_s = 0.005" in text


@pytest.mark.parametrize(
    "overrides",
    [
        {"controllers.dfs.k": 30},
        {"model.n_modes": 3, "beam.payload_mass": 0.1},
        {"simulation.rate_hz": 2000, "controllers.pd.kp": 2.0, "initial_state.order": "pairs"},
    ],
)
def test_overrides_read_only_what_they_touch_and_agree_with_a_full_read(overrides):
    base = load_scenario()
    fast = base.with_overrides(overrides)
    full = load_scenario(overrides=overrides)
    assert fast.data == full.data and fast.tables == full.tables
    assert base.data == load_scenario().data  # the base is not changed


def test_overrides_are_checked_like_a_file():
    with pytest.raises(flexarm.ScenarioError, match=r"controllers\.dfs\.k must be non-zero"):
        load_scenario().with_overrides({"controllers.dfs.k": 0.0})
    with pytest.raises(flexarm.ScenarioError, match=r"unknown key 'modle'"):
        load_scenario().with_overrides({"modle.n_modes": 3})


_SIGNALS = {"reference.kind": "cycloidal", "reference.angle": 0.5, "noise.hub_angle": 1e-5}


def _assert_same_signals(a, b):
    assert a.keys() == b.keys()
    for key in a:
        if isinstance(a[key], dict):
            assert a[key] == b[key], key
        else:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)


@pytest.mark.parametrize(
    ("overrides", "shared"),
    [
        ({"controllers.dfs.k": 30.0}, {"initial_state", "signals"}),
        ({"reference.angle": 0.2, "noise.seed": 7}, {"initial_state"}),
        ({"initial_state.values": [0.01, 0.0, 0.0, 0.0, 0.0, 0.0]}, {"signals"}),
        ({"model.n_modes": 3, "beam.payload_mass": 0.1}, set()),
    ],
)
def test_derived_values_shared_or_computed_again_equal_a_full_read(overrides, shared):
    base = load_scenario(overrides=_SIGNALS)
    fast = base.with_overrides(overrides)
    full = load_scenario(overrides={**_SIGNALS, **overrides})
    # shared: the base's own objects; computed again: new ones (x0 and the signals are not
    # cached across scenarios, so identity tells which)
    assert (fast.initial_state is base.initial_state) == ("initial_state" in shared)
    assert (fast.signals is base.signals) == ("signals" in shared)
    np.testing.assert_array_equal(fast.initial_state, full.initial_state)
    _assert_same_signals(fast.signals, full.signals)
    for matrix in ("A", "B", "C", "natural_frequencies"):
        np.testing.assert_array_equal(getattr(fast.model, matrix), getattr(full.model, matrix))


def test_overrides_rerun_the_checks_that_read_what_they_touch():
    three = load_scenario(overrides={"model.n_modes": 3, "controllers.lqr_paper.gain": [1.0] * 8})
    # a controller's check after a change of the plant's tables, and of its own
    with pytest.raises(flexarm.ScenarioError, match=r"lqr_paper\.gain must have .* = 6 entries"):
        three.with_overrides({"model.n_modes": 2})
    with pytest.raises(flexarm.ScenarioError, match=r"lqr_paper\.gain must have .* = 8 entries"):
        three.with_overrides({"controllers.lqr_paper.gain": [1.0] * 5})
    with pytest.raises(flexarm.ScenarioError, match=r"lqg\.noise_std must have one entry"):
        three.with_overrides({"controllers.lqg.noise_std": [1.0, 2.0, 3.0]})
    base = load_scenario()
    with pytest.raises(flexarm.ScenarioError, match=r"^\[simulation\]: duration_s \* rate_hz"):
        base.with_overrides({"simulation.duration_s": 1e9})
    with pytest.raises(flexarm.ScenarioError, match=r"initial_state\.values must have .* 6"):
        base.with_overrides({"initial_state.values": [0.0] * 5})
    with pytest.raises(flexarm.ScenarioError, match=r"model\.gravity = 9\.81 m/s\^2 needs"):
        base.with_overrides({"model.gravity": 9.81})
    with pytest.raises(flexarm.ScenarioError, match=r"damping\.zeta1 must be a damping ratio"):
        base.with_overrides({"model.damping.zeta1": -0.5})
    with pytest.raises(flexarm.ScenarioError, match=r"unknown key 'controllers\.dsf'"):
        base.with_overrides({"controllers.dfs.k": 0.0, "controllers.dsf.k": 1.0})
