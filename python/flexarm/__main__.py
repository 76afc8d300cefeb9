"""``python -m flexarm``: the command line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from flexarm.cli import COMMANDS
from flexarm.exceptions import FlexarmError

__all__ = ["main"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="flexarm",
        description="Model, simulate and control a single-link flexible manipulator "
        "(the DFS / LQR / PD study of the paper, and beyond).",
        allow_abbrev=False,
    )
    from flexarm import __version__

    parser.add_argument("--version", action="version", version=f"flexarm {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, module in COMMANDS.items():
        cmd = sub.add_parser(name, help=module.HELP, description=module.HELP, allow_abbrev=False)
        module.populate_parser(cmd)
        cmd.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (2 for input the user can fix)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._run(args))
    except (FlexarmError, ValueError) as err:
        print(f"flexarm {args.command}: error: {err}", file=sys.stderr)
        return 2
    except OSError as err:
        print(f"flexarm {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"flexarm {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
