"""Every law's linear loop (flexarm.controllers.realization) against independent references:
the C++ lifted delay loop, the separation principle, a loop written out by hand, and runs."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import assert_same_set

from flexarm import _core
from flexarm.closed_loop import analyse_loop
from flexarm.config import load_scenario
from flexarm.controllers import build, registry
from flexarm.controllers.realization import realize
from flexarm.exceptions import NumericalError
from flexarm.simulation import run, sampled_spectral_radius


@pytest.fixture(scope="module")
def scenario():
    return load_scenario()


def test_every_registered_controller_says_how_its_law_is_realised(scenario):
    lin = scenario.linearization
    for name in registry():
        loop = realize(build(scenario, name), lin)
        assert loop is not None, name
        assert loop.R.shape[1] == lin.n_states


@pytest.mark.parametrize("computation_delay", [0, 1, 3])
@pytest.mark.parametrize("d", [1, 5, 9])
def test_the_delay_line_as_a_state_space_law_gives_the_lifted_loops_roots(
    scenario, d, computation_delay
):
    """The generic realisation of DFS (a delay line of d samples, the persistent z = 1 left
    out) against the C++ lifted loop with its deflation: two algorithms."""
    lin = scenario.linearization
    loop = realize(_core.DelayedFeedbackController(55.0, d), lin)
    generic = dataclasses.replace(loop, delay=None)
    exact = loop.sampled(lin, 1000.0, computation_delay)
    mine = generic.sampled(lin, 1000.0, computation_delay)
    assert mine.spectral_radius == pytest.approx(exact.spectral_radius, rel=1e-10)
    big = np.abs(exact.eigenvalues) > 1e-6  # the delay line's zeros are defective: ill-posed
    assert_same_set(
        mine.eigenvalues[np.abs(mine.eigenvalues) > 1e-6], exact.eigenvalues[big], rtol=1e-7
    )


@pytest.mark.parametrize("form", ["current", "predictor"])
def test_lqg_loop_roots_are_the_regulator_and_estimator_poles(scenario, form):
    """The separation principle: eig of the LQG loop = eig(Phi - Gamma K) and eig(A - L C)
    (the filter's predictor poles for both forms)."""
    s = scenario.with_overrides({"controllers.lqg.form": form})
    from flexarm.controllers.lqg import design

    lqg = design(s)
    loop = realize(build(s, "lqg"), s.linearization).sampled(s.linearization, s.rate_hz)
    expected = np.r_[lqg.regulator_poles, lqg.estimator_poles]
    z = loop.eigenvalues
    if lqg.augmented:  # the filter's d_(k-1) state has no plant counterpart: one more root
        assert z.size == expected.size
    assert_same_set(z, expected, rtol=1e-8, atol=1e-12)


def test_pd_with_a_computation_delay_against_a_loop_written_out(scenario):
    """u_k computed from x_k is applied at k + 1: the loop matrix built by hand."""
    lin = scenario.linearization
    kp, kd = 1.2, 0.8
    zoh = _core.zoh_discretize(lin.A, lin.B[:, 0], 1e-3)
    phi, gamma = np.asarray(zoh.Phi), np.asarray(zoh.Gamma)
    n = lin.n_states
    K = np.zeros(n)
    K[0], K[lin.hub_velocity_index] = kp, kd
    T = np.zeros((n + 1, n + 1))
    T[:n, :n], T[:n, n], T[n, :n] = phi, gamma, -K
    loop = realize(_core.PdController(kp, kd), lin).sampled(lin, 1000.0, 1)
    assert_same_set(loop.eigenvalues, np.linalg.eigvals(T), rtol=1e-10, atol=1e-14)


def test_the_pre_run_check_refuses_pd_under_a_computation_delay_that_diverges(scenario):
    """PD with one sample of computation delay: its radius is above 1, and the run (which
    the check now judges) is refused before it runs instead of diverging."""
    s = scenario.with_overrides({"actuator.delay_samples": 1})
    radius = sampled_spectral_radius(s, build(s, "pd"))
    assert radius is not None and radius > 1.0
    with pytest.raises(NumericalError, match="unstable before it runs"):
        run(s, "pd")


def test_pd_ff_and_lqg_have_their_closed_loop_modes(scenario):
    pd, pdff = analyse_loop(scenario, "pd"), analyse_loop(scenario, "pd-ff")
    assert pdff.modes == pd.modes  # the feed-forward adds no feedback
    lqg = analyse_loop(scenario, "lqg")
    assert lqg.continuous_stable is None and lqg.stable
    assert lqg.sampled_radius < 1.0


def test_a_saturated_law_is_not_judged_by_its_linear_range(scenario):
    s = scenario.with_overrides({"controllers.pd_saturated.kp": -50.0})
    assert sampled_spectral_radius(s, build(s, "pd-saturated")) is None
