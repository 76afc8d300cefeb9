"""``flexarm study``: a robustness study (``[uncertainty]``, optionally over a
``[sweep.grid]``) run by the local or the Dask engine, written as a folder."""

from __future__ import annotations

import argparse

from flexarm.cli.common import (
    add_set_argument,
    emit_json,
    overrides_from_args,
    path_argument,
    progress_bar,
)

HELP = "run a robustness study ([uncertainty] table) and write its runs and summary"


def populate_parser(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--scenario",
        type=path_argument,
        required=True,
        metavar="FILE.toml",
        help="study file: a scenario with [study] and [uncertainty] tables (docs/studies.md)",
    )
    add_set_argument(parser)
    parser.add_argument(
        "--engine",
        choices=("local", "dask"),
        default="local",
        help="local: the C++ batch on all cores (default); dask: dask.distributed",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="dask: an existing scheduler, tcp://host:port (default: a LocalCluster here)",
    )
    parser.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="dask without --scheduler: LocalCluster worker processes (default: one per core)",
    )
    parser.add_argument(
        "--out",
        type=path_argument,
        default="flexarm-study",
        metavar="DIR",
        help="output folder, replaced as a whole (default: flexarm-study)",
    )
    parser.add_argument(
        "--table",
        choices=("parquet", "csv"),
        default="parquet",
        help="format of the table of runs (parquet needs pyarrow)",
    )
    parser.add_argument("--json", action="store_true", help="the summary as JSON on stdout")
    parser.add_argument("--quiet", action="store_true", help="no progress bar on stderr")


def run(args: argparse.Namespace) -> int:
    from flexarm.exceptions import InvalidParameterError
    from flexarm.study import format_summary, load_study, write_study
    from flexarm.study.engines import check_engine

    check_engine(args.engine, args.scheduler, args.workers)  # before the study is read
    if args.table == "parquet":
        try:
            import pyarrow  # noqa: F401 - only whether it is there
        except ImportError:
            raise InvalidParameterError(
                "--table parquet needs pyarrow (pip install 'flexarm[dask]'); or --table csv"
            ) from None
    spec = load_study(args.scenario, overrides_from_args(args))
    progress = progress_bar("study", "runs", args.quiet)
    summary = write_study(
        spec,
        args.out,
        engine=args.engine,
        scheduler=args.scheduler,
        workers=args.workers,
        table_format=args.table,
        progress=progress,
    )
    if args.json:
        emit_json(summary)
    else:
        print(format_summary(summary))
        print(f"written to {args.out}/ (index.html, summary.json, runs.{args.table})")
    return 0
