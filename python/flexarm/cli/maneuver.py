"""``flexarm maneuver``: a rest-to-rest hub slew, unshaped and shaped, and its metrics."""

from __future__ import annotations

import argparse
import csv
import math
from typing import IO

from flexarm.cli.common import add_scenario_arguments, emit_json, path_argument, scenario_from_args
from flexarm.exceptions import InvalidParameterError
from flexarm.io import atomic_write, check_output_file
from flexarm.signals import SHAPERS, describe
from flexarm.simulation import CONTROLLERS, DESCRIPTIONS, Trajectory
from flexarm.slew import closed_loop_design, run_slews, slew_scenario, uses_default_slew

HELP = (
    "run a rest-to-rest hub slew, unshaped and with an input shaper, and print its metrics "
    "(the scenario's [reference], or a default 0.5 rad trapezoidal slew)"
)

_ROWS = (
    ("move_time_s", "move time", "s", 1.0, ".3f"),
    ("overshoot", "hub overshoot", "%", 100.0, ".2f"),
    ("final_error_rad", "final hub error", "mrad", 1e3, "+.3f"),
    ("residual_peak_m", "residual |w(L)| peak", "mm", 1e3, ".4f"),
    ("residual_rms_m", "residual w(L) RMS", "mm", 1e3, ".4f"),
    ("peak_torque_nm", "peak torque", "N m", 1.0, ".4f"),
    ("settle_time_s", "settle time", "s", 1.0, ".3f"),
)


def populate_parser(parser: argparse.ArgumentParser) -> None:
    add_scenario_arguments(parser)
    parser.add_argument(
        "--controller",
        default="pd-ff",
        choices=list(CONTROLLERS),
        help="the tracking controller (default pd-ff); "
        + "; ".join(f"{k}: {v}" for k, v in DESCRIPTIONS.items()),
    )
    parser.add_argument(
        "--shaper",
        choices=SHAPERS,
        help="input shaper in the loop (reference.shaper; default the scenario's)",
    )
    parser.add_argument(
        "--shaper-modes",
        type=int,
        metavar="N",
        help="modes the shaper is designed on, from the first (reference.shaper_modes)",
    )
    parser.add_argument(
        "--design-on",
        choices=["closed-loop", "scenario"],
        default="closed-loop",
        help="closed-loop (default): design the shaper on the modes of the loop the controller "
        "closes; scenario: on [reference] shaper_frequencies_hz, or else the model's modes",
    )
    parser.add_argument(
        "--tip-tolerance",
        type=float,
        default=1e-3,
        metavar="M",
        help="tip position tolerance of the settle time, m (default 0.001)",
    )
    parser.add_argument(
        "--from-x0",
        action="store_true",
        help="start from the scenario's initial state instead of rest",
    )
    parser.add_argument("--duration", type=float, metavar="S", help="simulated time, s")
    parser.add_argument("--json", action="store_true", help="machine-readable output on stdout")
    parser.add_argument(
        "--csv",
        type=path_argument,
        metavar="FILE",
        help="write the (shaped) run: t, r, the states, u, tip_deflection (only on success)",
    )


def _write_csv(traj: Trajectory, stream: IO[str]) -> None:
    names, table = traj.columns()
    writer = csv.writer(stream)
    writer.writerow([names[0], "reference", *names[1:]])
    for row, r in zip(table, traj.reference, strict=True):
        writer.writerow([f"{row[0]:.17g}", f"{r:.17g}", *(f"{v:.17g}" for v in row[1:])])


def run(args: argparse.Namespace) -> int:
    if args.csv is not None:
        check_output_file(args.csv)
    from flexarm.analysis.maneuver import maneuver_metrics
    from flexarm.schema import check_number

    check_number("--tip-tolerance", args.tip_tolerance, lo=0.0, lo_open=True)
    base = scenario_from_args(args, **{"simulation.duration_s": args.duration})
    default_slew = uses_default_slew(base)
    shaped = slew_scenario(
        base,
        {"reference.shaper": args.shaper, "reference.shaper_modes": args.shaper_modes},
        from_rest=not args.from_x0,
    )
    kind = shaped.tables.reference.shaper
    if kind != "none" and args.design_on == "closed-loop":
        modes = shaped.tables.reference.shaper_modes
        shaped = shaped.with_overrides(closed_loop_design(shaped, args.controller, modes))
    runs = {"unshaped": shaped.with_overrides({"reference.shaper": "none"})}
    if kind != "none":
        runs[kind] = shaped
    trajectories = run_slews(runs, args.controller)
    metrics = {}
    for label, traj in trajectories.items():
        try:
            metrics[label] = maneuver_metrics(
                traj, args.tip_tolerance, length_m=shaped.tables.beam.length
            )
        except InvalidParameterError as err:
            raise InvalidParameterError(f"{label} run: {err}") from None
    main = trajectories[kind if kind != "none" else "unshaped"]
    if args.csv is not None:
        atomic_write(args.csv, lambda stream: _write_csv(main, stream))
    freqs = [f / (2 * math.pi) for f in shaped.linearization.natural_frequencies]
    if args.json:
        emit_json(
            {
                "controller": args.controller,
                "default_slew": default_slew,
                "from_rest": not args.from_x0,
                "shaper": kind,
                "shaper_design": args.design_on,
                "shaper_duration_s": None
                if kind == "none"
                else float(shaped.signals["shaper_weights"].size - 1) / shaped.rate_hz,
                "scenario": shaped.to_json(),
                "metrics": {label: m.to_dict() for label, m in metrics.items()},
            }
        )
        return 0
    note = " (the default slew: the scenario has no [reference])" if default_slew else ""
    summary = describe(shaped.tables)
    print(f"{summary[0]}{note}")
    print(
        f"controller {args.controller}: {DESCRIPTIONS[args.controller]}; "
        f"{'from the scenario x0' if args.from_x0 else 'from rest'}"
    )
    lin = shaped.linearization
    print(
        f"model: {lin.n_flexible_modes} modes, "
        + ", ".join(
            f"{f:.4g} Hz (zeta {z:.3g})" for f, z in zip(freqs, lin.damping_ratios, strict=True)
        )
        + f"; {shaped.duration_s:g} s at {shaped.rate_hz:g} Hz"
    )
    for line in summary[1:]:
        if line.startswith("shaper") and args.design_on == "closed-loop":
            line = line.replace(" on ", " on the closed loop's modes ", 1)
        print(line)
    labels = list(metrics)
    print(f"  {'':30s}" + "".join(f"{label:>14s}" for label in labels))
    for key, name, unit, factor, fmt in _ROWS:
        cells = []
        for label in labels:
            value = getattr(metrics[label], key)
            cells.append("not settled" if value is None else format(value * factor, fmt))
        text = f"{name} ({unit})" + (
            f" [tip {args.tip_tolerance * 1e3:g} mm]" if key == "settle_time_s" else ""
        )
        print(f"  {text:30s}" + "".join(f"{c:>14s}" for c in cells))
    if args.csv is not None:
        print(f"  trajectory written to {args.csv}")
    return 0
