"""``flexarm scenario``: print the built-in paper scenario as a starting point."""

from __future__ import annotations

import argparse
import sys

from flexarm.scenario_tables import default_scenario_text

HELP = "print the built-in paper scenario (TOML) to start a scenario file from"


def populate_parser(parser: argparse.ArgumentParser) -> None:
    parser.epilog = "example: python -m flexarm scenario > my.toml"


def run(args: argparse.Namespace) -> int:
    sys.stdout.write(default_scenario_text())
    return 0
