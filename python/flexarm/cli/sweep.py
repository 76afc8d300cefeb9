"""``flexarm sweep``: a parameter grid from a sweep file, run as one C++ batch."""

from __future__ import annotations

import argparse
import csv
import time
from typing import IO, Any

from flexarm.cli.common import (
    add_set_argument,
    emit_json,
    overrides_from_args,
    path_argument,
    progress_bar,
)
from flexarm.io import atomic_write, check_output_file

HELP = "simulate every point of a parameter grid ([sweep] table) and write its metrics"


def populate_parser(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--scenario",
        type=path_argument,
        required=True,
        metavar="FILE.toml",
        help="scenario file with a [sweep] table (see docs/performance.md)",
    )
    add_set_argument(parser)
    parser.add_argument(
        "--csv", type=path_argument, metavar="FILE", help="write one row per point (on success)"
    )
    parser.add_argument("--json", action="store_true", help="all rows as JSON on stdout")
    parser.add_argument("--threads", type=int, default=0, help="worker threads (0: all cores)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar on stderr")


def run(args: argparse.Namespace) -> int:
    if args.csv is not None:
        check_output_file(args.csv)  # before the sweep, not after it
    from flexarm.sweep import columns, load_sweep, run_sweep  # SciPy: after the quick checks

    spec = load_sweep(args.scenario, overrides_from_args(args))
    start = time.perf_counter()
    progress = progress_bar("sweep", "points", args.quiet)
    rows = run_sweep(spec, progress, threads=args.threads)
    header = columns(rows, spec)
    if args.csv is not None:

        def write(stream: IO[str]) -> None:
            writer = csv.DictWriter(stream, fieldnames=header, extrasaction="ignore")
            writer.writeheader()
            writer.writerows(rows)

        atomic_write(args.csv, write)
    failed = sum(r["error"] is not None for r in rows)
    if args.json:
        emit_json(
            {
                "controller": spec.controller,
                "grid": spec.grid,
                "scenario": spec.base.to_json(),
                "points": rows,
            }
        )
    else:
        print(
            f"{len(rows)} points ({failed} failed) of controller {spec.controller} in "
            f"{time.perf_counter() - start:.2f} s"
            + (f"; written to {args.csv}" if args.csv is not None else "")
        )
        best: dict[str, Any] | None = min(
            (r for r in rows if r["error"] is None and r["tip_deflection_settling_time_s"]),
            key=lambda r: r["tip_deflection_settling_time_s"],
            default=None,
        )
        if best is not None:
            params = ", ".join(f"{k} = {best[k]:g}" for k in spec.grid)
            print(
                f"fastest tip-deflection settling: {best['tip_deflection_settling_time_s']:.3f} s"
                f" at {params}"
            )
    return 0
