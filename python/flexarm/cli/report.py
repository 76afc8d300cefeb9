"""``flexarm report``: run the paper's study and write the report."""

from __future__ import annotations

import argparse

from flexarm.cli.common import add_scenario_arguments, path_argument, progress, scenario_from_args

HELP = "run the paper's four scenarios and write the report (HTML, Markdown, JSON, PNG, CSV)"


def populate_parser(parser: argparse.ArgumentParser) -> None:
    add_scenario_arguments(parser)
    parser.add_argument(
        "--out",
        type=path_argument,
        default="flexarm-report",
        metavar="DIR",
        help="output folder, replaced as a whole when the report is complete; it must be new, "
        "empty or an earlier report (default: ./flexarm-report)",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress on stderr")
    parser.add_argument(
        "--sections",
        type=_section_list,
        metavar="NAME[,NAME...]",
        help="build only these sections, e.g. scenario,stability (default: all; an unknown "
        "name is refused with the list)",
    )


def _section_list(text: str) -> list[str]:
    """argparse ``type`` of --sections; the names are checked by write_report (the section
    list lives with the report, whose import is too slow for the parser)."""
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise argparse.ArgumentTypeError("must name at least one section")
    return names


def run(args: argparse.Namespace) -> int:
    scenario = scenario_from_args(args)
    from flexarm.report import write_report  # matplotlib: once the scenario is known good

    write_report(
        scenario,
        args.out,
        progress=(lambda m: None) if args.quiet else progress,
        sections=args.sections,
    )
    print(f"{args.out}/index.html")
    return 0
