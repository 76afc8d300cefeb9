"""The report: every file written, self-contained HTML, a consistent paper table."""

from __future__ import annotations

import json
import re

import pytest

from flexarm.__main__ import main
from flexarm.report.paper import RELATIVE_TOLERANCE


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    assert main(["report", "--out", str(out), "--quiet"]) == 0
    return out


def test_all_files_are_written(report_dir):
    for name in ("index.html", "report.md", "metrics.json"):
        assert (report_dir / name).stat().st_size > 0
    figures = sorted(p.name for p in (report_dir / "figures").glob("*.png"))
    for expected in (
        "fig5_open.png",
        "fig6_dfs.png",
        "fig7_lqr-paper.png",
        "fig8_pd.png",
        "fig9_reduction.png",
    ):
        assert expected in figures
    for name in ("open", "dfs", "lqr-paper", "pd"):
        assert (report_dir / "data" / f"trajectory_{name}.csv").exists()
    assert (report_dir / "data" / "psd_tip_deflection.csv").exists()


def test_html_is_self_contained(report_dir):
    html = (report_dir / "index.html").read_text()
    assert html.count("data:image/png;base64,") >= 5
    assert not re.search(r"(src|href)=['\"](?!data:|#)", html)
    assert "Paper vs. this model" in html


def test_metrics_json_carries_the_scenario_and_each_controller(report_dir):
    data = json.loads((report_dir / "metrics.json").read_text())
    assert set(data["controllers"]) == {"open", "dfs", "lqr-paper", "pd"}
    assert data["scenario"]["effective"]["area_moment_m4"] == pytest.approx(5.1924e-11, rel=1e-4)
    assert data["scenario"]["model"]["damping"]["kind"] == "stiffness_ratio"


def test_paper_table_verdicts_follow_from_the_numbers(report_dir):
    rows = json.loads((report_dir / "metrics.json").read_text())["paper_comparison"]
    assert len(rows) >= 10
    freq_rows = [r for r in rows if r["claim"].startswith("natural frequency")]
    assert len(freq_rows) == 2
    for row, paper in zip(freq_rows, (16.0, 55.0), strict=True):
        model = float(row["model"].split()[0])
        expected = "agree" if abs(model - paper) <= RELATIVE_TOLERANCE * paper else "disagree"
        assert row["verdict"] == expected
    assert all(r["verdict"] in ("agree", "disagree") for r in rows)
    md = (report_dir / "report.md").read_text()
    assert "| claim | paper | this model | verdict | interpretation |" in md
