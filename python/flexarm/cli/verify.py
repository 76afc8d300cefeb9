"""``flexarm verify``: how far RK4 and the AMM model are from the truth, for every scenario."""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from flexarm import _core
from flexarm.cli.common import add_scenario_arguments, emit_json, progress, scenario_from_args
from flexarm.simulation import CONTROLLERS

HELP = (
    "compare RK4 at the scenario's rate with CVODE at tight tolerance and with the exact "
    "zero-order-hold discretisation, for every controller; and the AMM with the exact beam"
)


def populate_parser(parser: argparse.ArgumentParser) -> None:
    add_scenario_arguments(parser)
    parser.add_argument(
        "--controller",
        action="append",
        choices=list(CONTROLLERS),
        help="only this controller (repeatable; default: every one)",
    )
    parser.add_argument("--duration", type=float, metavar="S", help="simulated time, s")
    parser.add_argument("--rate", type=float, metavar="HZ", help="control rate, Hz")
    parser.add_argument("--substeps", type=int, metavar="N", help="RK4 steps per period")
    parser.add_argument(
        "--rtol",
        type=float,
        metavar="R",
        help="CVODE relative tolerance of the reference (default: "
        "flexarm.analysis.fidelity.TIGHT_RTOL)",
    )
    parser.add_argument(
        "--atol",
        type=float,
        metavar="A",
        help="CVODE absolute tolerance of the reference (default: "
        "flexarm.analysis.fidelity.TIGHT_ATOL)",
    )
    parser.add_argument("--json", action="store_true", help="machine-readable output on stdout")


def _fmt(value: float | None) -> str:
    return "-" if value is None else f"{value:.2e}"


def run(args: argparse.Namespace) -> int:
    scenario = scenario_from_args(
        args,
        **{
            "simulation.duration_s": args.duration,
            "simulation.rate_hz": args.rate,
            "simulation.substeps": args.substeps,
        },
    )
    # SciPy (through the analysis) is imported once the input is known to be good: errors
    # and --help stay quick
    from flexarm.analysis.fidelity import TIGHT_ATOL, TIGHT_RTOL
    from flexarm.verification import check_arguments, verify_scenario

    if args.rtol is None:
        args.rtol = TIGHT_RTOL
    if args.atol is None:
        args.atol = TIGHT_ATOL
    check_arguments(scenario, args.rtol, args.atol)  # an error is the only line on stderr
    progress(f"flexarm verify: {scenario.source}, {scenario.n_modes} modes")
    results = verify_scenario(scenario, args.controller, rtol=args.rtol, atol=args.atol)
    model = scenario.model
    amm_hz = np.asarray(model.natural_frequencies) / (2 * math.pi)
    exact_hz = np.asarray(_core.exact_frequencies(model.beam, model.n_modes)) / (2 * math.pi)
    model_check: dict[str, Any] = {
        "amm_frequencies_hz": amm_hz,
        "exact_frequencies_hz": exact_hz,
        "relative_errors": (amm_hz - exact_hz) / exact_hz,
    }
    if args.json:
        emit_json(
            {
                "scenario": scenario.to_json(),
                "has_cvode": _core.HAS_CVODE,
                "model": model_check,
                "controllers": results,
            }
        )
        return 0

    print(
        f"{scenario.n_modes} modes, {scenario.rate_hz:g} Hz, {scenario.substeps} RK4 step(s) "
        f"per period, {scenario.duration_s:g} s; CVODE BDF reference at rtol {args.rtol:g}, "
        f"atol {args.atol:g}"
        + ("" if _core.HAS_CVODE else " (not available: flexarm was built without CVODE)")
    )
    print(
        "errors: max over time of |difference| / peak of the signal, worst of the outputs "
        "(hub angle, hub velocity, tip deflection, tip displacement)"
    )
    print(
        f"{'controller':<12} {'RK4-CVODE':>10} {'RK4-exact':>10} {'CVODE-exact':>12} "
        f"{'RK4 order':>9} {'N(wh)^5/120':>12}"
    )
    for name, r in results.items():
        order = "-" if r["rk4_order"] is None else f"{r['rk4_order']:.2f}"
        print(
            f"{name:<12} {_fmt(r['rk4_vs_cvode_worst']):>10} {_fmt(r['rk4_vs_exact_worst']):>10} "
            f"{_fmt(r['cvode_vs_exact_worst']):>12} {order:>9} {r['rk4_estimate']:>12.2e}"
        )
        if r["rk4_refused"]:
            print(f"  RK4 refused: {r['rk4_refused']}")
    print(
        "exact: x+ = e^(A T) x + (int_0^T e^(A s) ds) B u (SciPy expm), the held control "
        "integrated without error; RK4 order: log2 of the error ratio with 1 and 2 x substeps"
    )
    errs = ", ".join(f"{e:+.2%}" for e in model_check["relative_errors"])
    print(
        f"model: the {scenario.n_modes}-mode AMM against the exact Euler-Bernoulli beam "
        f"({', '.join(f'{f:.2f}' for f in exact_hz)} Hz): {errs}"
    )
    return 0
