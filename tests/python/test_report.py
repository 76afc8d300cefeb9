"""The report: every file written, self-contained HTML, a consistent paper table."""

from __future__ import annotations

import json
import re

import pytest

from flexarm.__main__ import main
from flexarm.paper_claims import CLAIMS
from flexarm.report.paper import NOT_ASSESSED, RELATIVE_TOLERANCE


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
    assert set(data["controllers"]) == {"open", "dfs", "lqr-paper", "lqr", "pd"}
    assert data["scenario"]["effective"]["area_moment_m4"] == pytest.approx(5.1924e-11, rel=1e-4)
    assert data["scenario"]["model"]["damping"]["kind"] == "stiffness_ratio"


def test_paper_table_verdicts_follow_from_the_numbers(report_dir):
    # the table is judged on the readings study's batch; the report's own runs (metrics.json
    # "controllers", trajectory_metrics of single runs) are a second computation of the same
    data = json.loads((report_dir / "metrics.json").read_text())
    rows = {r["key"]: r for r in data["paper_comparison"]}
    m = data["controllers"]
    close = lambda model, paper: abs(model - paper) <= RELATIVE_TOLERANCE * abs(paper)  # noqa: E731
    verdict = lambda ok: "agree" if ok else "disagree"  # noqa: E731
    freqs = data["scenario"]["effective"]["natural_frequencies_hz"]
    for i, paper in enumerate((16.0, 55.0)):
        assert rows[f"f{i + 1}"]["verdict"] == verdict(close(freqs[i], paper))
    vel = m["open"]["hub_velocity"]
    assert rows["ol_vel"]["verdict"] == verdict(close(vel["min"], -4.0) and close(vel["max"], 6.0))
    tip = m["open"]["tip_deflection"]
    peak = max(abs(tip["min"]), abs(tip["max"]))
    assert rows["ol_w"]["verdict"] == verdict(close(peak, 0.03))
    for name in ("dfs", "pd"):
        times = [
            m[name][k]["settling_time_s"] for k in ("hub_angle", "hub_velocity", "tip_deflection")
        ]
        fast = None not in times and max(times) <= 0.25 * (1 + RELATIVE_TOLERANCE)
        assert rows[f"{name}_ts"]["verdict"] == verdict(fast)
        if tip["settling_time_s"] is None:  # an open loop that never settles in the run
            assert rows[f"{name}_4x"]["verdict"] == NOT_ASSESSED
    # every claim of the paper is in the table, whatever this run shows
    assert set(rows) == {c.key for c in CLAIMS}
    assert all(r["verdict"] in ("agree", "disagree", NOT_ASSESSED) for r in rows.values())
    md = (report_dir / "report.md").read_text()
    assert "| claim | paper | this model | verdict | interpretation | other readings |" in md
    assert "## Which reading of the paper?" in md


def test_index_html_in_a_browser(report_dir):
    from browser import load_page

    page = load_page(report_dir / "index.html")
    source = (report_dir / "index.html").read_text()
    assert page["errors"] == []
    assert len(page["images"]) == source.count("<img") > 5
    assert all(width > 0 for width in page["images"])  # every figure decoded and shown
    rows = [t.count("<tr>") for t in source.split("<table>")[1:]]
    assert page["tables"] == rows and min(rows) >= 2  # each table with its header and rows
