"""``flexarm readings``: which reading of the paper's open choices reproduces which claims."""

from __future__ import annotations

import argparse
from typing import Any

from flexarm.cli.common import add_scenario_arguments, emit_json, scenario_from_args
from flexarm.exceptions import InvalidParameterError
from flexarm.paper_claims import CLAIMS
from flexarm.readings import ReadingResult, Study, run_study

HELP = (
    "the readings study: every reading of what the paper leaves open (mode normalisation and "
    "sign, x0 and gain order, damping) and which of the paper's claims each reproduces"
)


def populate_parser(parser: argparse.ArgumentParser) -> None:
    add_scenario_arguments(parser)
    parser.add_argument(
        "--top", type=int, metavar="N", help="print only the N best readings (default: all)"
    )
    parser.add_argument("--json", action="store_true", help="machine-readable output on stdout")


def _row(r: ReadingResult, width: list[int]) -> str:
    marks = [f"{r.verdicts[c.key].mark:>{w}}" for c, w in zip(CLAIMS, width, strict=True)]
    return f"{r.reproduced:>3} {r.label:<46} {' '.join(marks)} {r.identity.residual:>8.3f}"


def print_table(study: Study, top: int | None = None) -> None:
    """The readings as rows (best first), the claims as columns: Y reproduced, - not,
    ? cannot be assessed; claims marked * are not counted."""
    width = [max(len(c.short), 1) for c in CLAIMS]
    counted = sum(c.counted for c in CLAIMS)
    print(
        f"{len(study.results)} readings x {len(CLAIMS)} claims ({counted} counted); Y reproduced, "
        "- not, ? cannot be assessed; * not counted (another view of a claim); eps: the "
        "printed gain's velocity-identity residual (0 for any LQR gain of the model)"
    )
    header = " ".join(f"{c.short:>{w}}" for c, w in zip(CLAIMS, width, strict=True))
    print(f"{'#':>3} {'reading':<46} {header} {'eps':>8}")
    rows = study.results if top is None else study.results[:top]
    for r in rows:
        print(_row(r, width))
    print(f"{'':>3} {'-' * 46}")
    print(_row(study.base, width) + "   (the scenario as given)")
    print("\nclaims:")
    for c in CLAIMS:
        print(f"  {c.short:<7} {c.text}: paper {c.paper}")


def run(args: argparse.Namespace) -> int:
    if args.top is not None and args.top < 1:
        raise InvalidParameterError(f"--top must be a whole number >= 1, got {args.top}")
    scenario = scenario_from_args(args)
    study = run_study(scenario)
    if args.json:
        data: dict[str, Any] = study.to_dict()
        if args.top is not None:
            data["readings"] = data["readings"][: args.top]
        emit_json({**data, "scenario": scenario.to_json()})
        return 0
    print_table(study, args.top)
    return 0
