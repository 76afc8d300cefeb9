"""The report's "Slewing maneuver" section: shaped slews against the unshaped one, and the
payload study's exact-beam prediction against an independent solve of the clamped-free beam
with a tip mass."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from flexarm.config import load_scenario
from flexarm.report.context import build_context
from flexarm.report.document import FigureBlock, Table
from flexarm.report.maneuver import PAYLOADS_KG, SHAPERS, maneuver_section
from flexarm.report.sections import SECTION_BUILDERS


@pytest.fixture(scope="module")
def section():
    ctx = build_context(load_scenario(overrides={"simulation.duration_s": 0.3}))
    return maneuver_section(ctx)


def clamped_tip_mass_root(mu: float) -> float:
    """First root b of 1 + cos b cosh b + mu b (cos b sinh b - sin b cosh b) = 0, the
    clamped-free beam with a tip mass mu = m_p / (rho A L) (a standard textbook form)."""

    def f(b: float) -> float:
        return (
            1
            + math.cos(b) * math.cosh(b)
            + mu * b * (math.cos(b) * math.sinh(b) - math.sin(b) * math.cosh(b))
        )

    return brentq(f, 0.3, 1.8751040687 + 1e-9)


def test_the_section_is_registered_and_has_its_tables_and_figures(section):
    assert maneuver_section in SECTION_BUILDERS
    assert section.title == "Slewing maneuver"
    tables = [b for b in section.blocks if isinstance(b, Table)]
    assert len(tables) == 2
    assert len(tables[0].rows) == 1 + 2 * len(SHAPERS) + 1  # unshaped, 2 x shapers, open loop
    assert len([b for b in section.blocks if isinstance(b, FigureBlock)]) == 3


def test_shapers_on_the_closed_loop_remove_the_residual_vibration(section):
    runs = section.metrics["maneuver"]["runs"]
    unshaped = runs["unshaped"]["residual_peak_m"]
    assert runs["ZVD, modes 1-2"]["residual_peak_m"] < 1e-3 * unshaped
    assert runs["ZV, mode 1"]["residual_peak_m"] < 0.05 * unshaped
    # longer shapers: longer moves; the open-loop design leaves much of the vibration
    assert runs["ZVD, mode 1"]["move_time_s"] > runs["ZV, mode 1"]["move_time_s"]
    assert runs["ZVD, open-loop modes 1-2"]["residual_peak_m"] > 0.2 * unshaped


def test_the_payload_prediction_is_the_clamped_beam_with_a_tip_mass(section):
    s = load_scenario()
    beam = s.tables.beam
    beam_mass = beam.density * beam.width * beam.thickness * beam.length
    r = section.metrics["maneuver"]["robustness"]
    f = np.asarray(r["exact_f1_hz"])
    b0 = clamped_tip_mass_root(0.0)
    for m, fm in zip(PAYLOADS_KG, f, strict=True):
        b = clamped_tip_mass_root(m / beam_mass)
        assert fm / f[0] == pytest.approx((b / b0) ** 2, rel=1e-8)
    # at the design payload the ZV and ZVD residuals vanish, in closed form and simulated
    for kind in ("zv", "zvd"):
        assert r["exact"][kind][0] < 1e-12
        assert r["simulated"][kind][0] < 0.01
    # EI holds V = Vtol at its design frequency
    assert r["exact"]["ei"][0] == pytest.approx(0.05, rel=1e-6)
    # ZVD is more robust than ZV over the whole range, by either measure
    for how in ("exact", "simulated"):
        assert np.all(np.asarray(r[how]["zvd"])[1:] < np.asarray(r[how]["zv"])[1:])
