"""The report: every file written, self-contained HTML, a consistent paper table."""

from __future__ import annotations

import json
import re

import pytest

from flexarm.__main__ import main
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
    data = json.loads((report_dir / "metrics.json").read_text())
    rows = {r["claim"]: r for r in data["paper_comparison"]}
    m = data["controllers"]
    close = lambda model, paper: abs(model - paper) <= RELATIVE_TOLERANCE * abs(paper)  # noqa: E731
    verdict = lambda ok: "agree" if ok else "disagree"  # noqa: E731
    freqs = data["scenario"]["effective"]["natural_frequencies_hz"]
    for i, paper in enumerate((16.0, 55.0)):
        row = rows[f"natural frequency of mode {i + 1} (Sec. 5, Fig. 5)"]
        assert row["verdict"] == verdict(close(freqs[i], paper))
    vel = m["open"]["hub_velocity"]
    assert rows["open-loop hub velocity range"]["verdict"] == verdict(
        close(vel["min"], -4.0) and close(vel["max"], 6.0)
    )
    hub = m["open"]["hub_angle"]
    assert rows["open-loop steady-state hub angle"]["verdict"] == verdict(
        close(hub["steady_state"], 0.014)
    )
    for name, label in (("dfs", "DFS"), ("pd", "PD"), ("lqr-paper", "LQR (paper's gain)")):
        ts = m[name]["tip_deflection"]["settling_time_s"]
        row = rows[f"{label}: vibration settles within 0.25 s"]
        assert row["verdict"] == verdict(ts is not None and ts <= 0.25 * (1 + RELATIVE_TOLERANCE))
        assert f"{label}: steady state at zero hub angle" in rows
        assert f"{label}: fourfold faster settling than open loop" in rows
    # every claim of the paper is in the table, whatever this run shows
    for claim in (
        "open-loop settling time of the hub angle",
        "open-loop modal displacement range",
        "ranking by vibration reduction (Fig. 9)",
        "LQR reduces the PSD at the first mode only",
    ):
        assert claim in rows
    assert any(c.startswith("DFS with k = 55") for c in rows)
    assert all(r["verdict"] in ("agree", "disagree", NOT_ASSESSED) for r in rows.values())
    md = (report_dir / "report.md").read_text()
    assert "| claim | paper | this model | verdict | interpretation |" in md


def test_index_html_in_a_browser(report_dir):
    from browser import load_page

    page = load_page(report_dir / "index.html")
    source = (report_dir / "index.html").read_text()
    assert page["errors"] == []
    assert len(page["images"]) == source.count("<img") > 5
    assert all(width > 0 for width in page["images"])  # every figure decoded and shown
    rows = [t.count("<tr>") for t in source.split("<table>")[1:]]
    assert page["tables"] == rows and min(rows) >= 2  # each table with its header and rows
