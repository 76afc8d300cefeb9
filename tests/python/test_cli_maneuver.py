"""``flexarm maneuver``: the unshaped and shaped slews, their metrics, the CSV, bad input."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from flexarm.__main__ import main


def run_cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_zvd_json_has_both_runs_and_the_shaped_one_barely_vibrates(capsys):
    code, out, _ = run_cli(capsys, "maneuver", "--shaper", "zvd", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["default_slew"] and data["from_rest"] and data["shaper_design"] == "closed-loop"
    m = data["metrics"]
    assert set(m) == {"unshaped", "zvd"}
    assert m["zvd"]["residual_peak_m"] < 1e-2 * m["unshaped"]["residual_peak_m"]
    assert m["zvd"]["move_time_s"] - m["unshaped"]["move_time_s"] == pytest.approx(
        data["shaper_duration_s"], abs=1.5e-3
    )
    for run in m.values():
        assert abs(run["final_error_rad"]) < 1e-3
        assert run["target_rad"] == pytest.approx(0.5, rel=1e-15)


def test_text_output_and_csv(capsys, tmp_path):
    path = tmp_path / "slew.csv"
    code, out, _ = run_cli(
        capsys, "maneuver", "--shaper", "zv", "--duration", "1.0", "--csv", str(path)
    )
    assert code == 0
    assert "residual |w(L)| peak (mm)" in out and "unshaped" in out and "zv" in out
    with path.open() as f:
        rows = list(csv.reader(f))
    assert rows[0][:2] == ["t", "reference"]
    assert len(rows) == 1 + 1001
    r = np.array([float(row[1]) for row in rows[1:]])
    assert r[0] == 0.0 and r[-1] == pytest.approx(0.5, abs=1e-12)


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--tip-tolerance", "0"], "--tip-tolerance"),
        (["--shaper", "zvd", "--shaper-modes", "9"], "modes must be an integer in [1, 2]"),
        (["--shaper", "zvd", "--controller", "dfs-pd"], "delay"),
        (
            ["--shaper", "zvd", "--design-on", "scenario", "--modes", "1", "--shaper-modes", "2"],
            "modes",
        ),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, argv, words):
    code, _, err = run_cli(capsys, "maneuver", *argv)
    assert code == 2
    assert words in err and err.count("\n") == 1, err
