"""``flexarm verify``, ``modes --exact`` and ``simulate --integrator`` end to end."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import flexarm
from flexarm.__main__ import main
from flexarm.simulation import CONTROLLERS


def run_cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_verify_json_covers_every_controller(capsys):
    code, out, _ = run_cli(capsys, "verify", "--duration", "0.3", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["has_cvode"] == flexarm.HAS_CVODE
    assert set(data["controllers"]) == set(CONTROLLERS)
    for name, r in data["controllers"].items():
        assert r["rk4_order"] == pytest.approx(4.0, abs=0.3), name
        assert 0 < r["rk4_vs_exact_worst"] < r["rk4_estimate"], name
    exact = flexarm.exact_frequencies(flexarm.BeamParameters(), 2) / (2 * math.pi)
    np.testing.assert_allclose(data["model"]["exact_frequencies_hz"], exact, rtol=1e-12)
    assert all(e > 0 for e in data["model"]["relative_errors"])


@pytest.mark.cvode
def test_verify_json_cvode_columns(capsys):
    code, out, _ = run_cli(capsys, "verify", "--duration", "0.3", "--controller", "pd", "--json")
    assert code == 0
    r = json.loads(out)["controllers"]["pd"]
    assert r["cvode_vs_exact_worst"] < 1e-6
    assert r["rk4_vs_cvode_worst"] == pytest.approx(r["rk4_vs_exact_worst"], rel=0.05)


def test_verify_text_reports_a_refused_rk4_run(capsys):
    # named reading, zeta1 = 1 %: with stiffness-proportional damping the fast modes' damping
    # scales with zeta1, and with it RK4's stability limit and the remedy it suggests
    code, out, _ = run_cli(
        capsys,
        "verify",
        "--modes",
        "10",
        "--duration",
        "0.05",
        "--controller",
        "open",
        "--set",
        "model.damping.zeta1=0.01",
    )
    assert code == 0
    assert "RK4-CVODE" in out and "RK4 refused" in out and "substeps >= 2" in out
    assert "10-mode AMM against the exact Euler-Bernoulli beam" in out


def test_modes_exact_json(capsys):
    code, out, _ = run_cli(capsys, "modes", "--modes", "4", "--exact", "--json")
    assert code == 0
    data = json.loads(out)
    exact = flexarm.exact_frequencies(flexarm.BeamParameters(), 4) / (2 * math.pi)
    np.testing.assert_allclose(data["exact_frequencies_hz"], exact, rtol=1e-12)
    errs = np.array(data["relative_errors"])
    np.testing.assert_allclose(errs, (np.array(data["frequencies_hz"]) - exact) / exact)
    assert np.all(errs > 0)


def test_modes_without_exact_has_no_exact_key(capsys):
    code, out, _ = run_cli(capsys, "modes", "--json")
    assert code == 0 and "exact_frequencies_hz" not in json.loads(out)


def test_modes_exact_text(capsys):
    code, out, _ = run_cli(capsys, "modes", "--exact")
    assert code == 0
    assert "exact (Hz)" in out and "13.3104" in out


def test_simulate_refuses_rk4_beyond_its_stability_limit(capsys):
    code, out, err = run_cli(
        capsys,
        "simulate",
        "--controller",
        "pd",
        "--modes",
        "10",
        "--duration",
        "0.1",
        "--set",
        "model.damping.zeta1=0.01",  # the reading of the test above
    )
    assert code == 2 and out == ""
    assert "substeps >= 2" in err and "Traceback" not in err


@pytest.mark.cvode
def test_simulate_with_cvode_is_close_to_rk4(capsys):
    results = {}
    for integrator in ("rk4", "cvode"):
        code, out, _ = run_cli(
            capsys,
            "simulate",
            "--controller",
            "pd",
            "--duration",
            "0.5",
            "--integrator",
            integrator,
            "--rtol",
            "1e-10",
            "--json",
        )
        assert code == 0
        results[integrator] = json.loads(out)
    assert results["cvode"]["scenario"]["simulation"]["integrator"] == "cvode"
    a = results["rk4"]["metrics"]["tip_deflection"]
    b = results["cvode"]["metrics"]["tip_deflection"]
    assert a["max"] == pytest.approx(b["max"], rel=1e-3)
    assert a["min"] == pytest.approx(b["min"], rel=1e-3)


@pytest.mark.skipif(flexarm.HAS_CVODE, reason="flexarm was built with CVODE")
def test_simulate_cvode_not_built(capsys):
    code, _, err = run_cli(capsys, "simulate", "--controller", "pd", "--integrator", "cvode")
    assert code == 2 and "libsundials-dev" in err


@pytest.mark.parametrize(
    "args, message",
    [
        (["--rtol", "0"], "simulation.cvode_rtol"),
        (["--atol", "-1"], "simulation.cvode_atol"),
    ],
)
def test_simulate_bad_cvode_options(capsys, args, message):
    code, _, err = run_cli(capsys, "simulate", "--controller", "pd", "--integrator", "cvode", *args)
    assert code == 2 and message in err


def test_bad_cvode_method_in_a_scenario_file(capsys, tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('[simulation]\ncvode_method = "rk45"\n')
    code, _, err = run_cli(capsys, "simulate", "--controller", "pd", "--scenario", str(path))
    assert code == 2 and "simulation.cvode_method" in err
