"""The report's fidelity sections (flexarm.report.fidelity)."""

from __future__ import annotations

import pytest
from matplotlib.figure import Figure

import flexarm
from flexarm.config import load_scenario
from flexarm.report.context import build_context
from flexarm.report.document import FigureBlock, Paragraph, Table
from flexarm.report.fidelity import convergence_section, verification_section


@pytest.fixture(scope="module")
def ctx():
    return build_context(load_scenario(overrides={"simulation.duration_s": 0.3}))


def test_convergence_section(ctx):
    section = convergence_section(ctx)
    assert section.key == "convergence"
    tables = [b for b in section.blocks if isinstance(b, Table)]
    figures = [b for b in section.blocks if isinstance(b, FigureBlock)]
    assert len(tables) == 1 and len(figures) == 1 and isinstance(figures[0].figure, Figure)
    text = " ".join(b.text for b in section.blocks if isinstance(b, Paragraph))
    assert "2-mode model" in text and "16 and 55 Hz" in text
    conv = section.metrics["convergence"]
    assert set(conv) == {"no payload", "with payload"}
    bare, loaded = conv["no payload"], conv["with payload"]
    assert bare["payload_mass_kg"] == 0 and loaded["payload_mass_kg"] > 0
    assert all(
        a > b
        for a, b in zip(bare["exact_frequencies_hz"], loaded["exact_frequencies_hz"], strict=True)
    )
    assert all(e >= 0 for e in bare["relative_errors"]["10"])


def test_verification_section(ctx):
    section = verification_section(ctx)
    assert section.key == "verification"
    results = section.metrics["verification"]
    assert set(results) == set(ctx.trajectories)
    for r in results.values():
        assert "history" not in r
        assert r["rk4_order"] == pytest.approx(4.0, abs=0.3)
        if flexarm.HAS_CVODE:
            assert r["cvode_vs_exact_worst"] < 1e-6
    figures = [b for b in section.blocks if isinstance(b, FigureBlock)]
    assert len(figures) == 1
