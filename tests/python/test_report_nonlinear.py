"""The report's "Linear vs nonlinear" section: the crossing rates against a closed form, and
the slews against what the theory says of the two models' difference."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexarm.config import load_scenario
from flexarm.report.nonlinear import compare_slews, crossing_rates


def test_crossing_rates_of_a_power_law():
    """error = c rate^2 crosses e at sqrt(e / c): the log-log interpolation is exact for it."""
    c = 1e-3
    rates = np.geomspace(0.5, 40.0, 9)
    found = crossing_rates(rates[::-1], c * rates[::-1] ** 2, (0.01, 0.05, 0.2, 10.0))
    assert found[:3] == pytest.approx([math.sqrt(v / c) for v in (0.01, 0.05, 0.2)], rel=1e-12)
    assert found[3] is None  # not reached
    assert crossing_rates(rates, c * rates**2, (1e-4,)) == [None]  # passed at the slowest


def test_slow_slews_agree_and_the_difference_grows_as_the_rate_squared():
    """The two models differ by terms cubic in the motion (docs/theory.md, Eq. (6.6)-(6.8)), and
    the loops are linear: a slew of twice the angle in the same time has twice the hub rate and
    tip deflection, and a difference relative to the peak 4 times as large (the square of the
    amplitude), for both loops; a slow slew agrees to well under 1 % of its peak."""
    scenario = load_scenario()
    runs = compare_slews(scenario, [(20.0, 1.0), (40.0, 1.0)], settle_s=1.0)
    by_key = {(c.angle_deg, c.loop): c for c in runs}
    for loop in ("pd", "dfs-pd"):
        small, large = by_key[(20.0, loop)], by_key[(40.0, loop)]
        assert small.tip_error < 0.01
        assert large.peak_rate == pytest.approx(2 * small.peak_rate, rel=0.01)
        assert large.peak_tip_linear == pytest.approx(2 * small.peak_tip_linear, rel=1e-9)
        ratio = large.tip_error / small.tip_error
        assert ratio == pytest.approx(4.0, rel=0.1), (loop, large.tip_error, small.tip_error)


def test_on_the_nonlinear_plant_the_unstable_printed_gain_is_left_out():
    """With unit-tip modes the paper's printed LQR gain is unstable (its closed loop has a root
    in the right half-plane, test_report_context.py); on the nonlinear plant its growing run bends the beam
    out of the model's range, and the report leaves that run out and says so, with the rest."""
    from flexarm.report.context import PAPER_CONTROLLERS, build_context
    from flexarm.report.sections import responses_section

    ctx = build_context(
        load_scenario(
            overrides={
                "model.kind": "nonlinear",
                "model.normalization": "unit_tip",  # the reading where the printed gain fails
                "simulation.duration_s": 1.0,
            }
        )
    )
    assert ctx.lqr.paper.stable is False
    assert set(ctx.left_out) == {"lqr-paper"}
    assert "non-finite" in ctx.left_out["lqr-paper"]
    assert set(ctx.trajectories) == set(PAPER_CONTROLLERS) - {"lqr-paper"}
    text = " ".join(b.text for b in responses_section(ctx).blocks if hasattr(b, "text"))
    assert "left out" in text
