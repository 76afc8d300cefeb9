"""``python -m flexarm``: the command line."""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import threading
from collections.abc import Sequence
from typing import NoReturn

from flexarm._interrupt import EXIT_INTERRUPTED, is_command_line, restore_default_handler
from flexarm.exceptions import FlexarmError

__all__ = ["main"]

EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE, as a shell reports for a writer whose reader left


class _OneLineParser(argparse.ArgumentParser):
    """argparse with its errors on one line (usage stays available through --help)."""

    def error(self, message: str) -> NoReturn:
        message = " ".join(message.split())
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    from flexarm import __version__
    from flexarm.cli import COMMANDS

    parser = _OneLineParser(
        prog="flexarm",
        description="Model, simulate and control a single-link flexible manipulator "
        "(the DFS / LQR / PD study of the paper, and beyond).",
        allow_abbrev=False,
    )
    parser.add_argument("--version", action="version", version=f"flexarm {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, module in COMMANDS.items():
        cmd = sub.add_parser(name, help=module.HELP, description=module.HELP, allow_abbrev=False)
        module.populate_parser(cmd)
        cmd.set_defaults(_run=module.run)
    return parser


def _end_progress_line() -> None:
    """A progress bar cut short (an error, Ctrl-C) gets its newline before the message."""
    common = sys.modules.get("flexarm.cli.common")  # only if a command has loaded it
    if common is not None:
        with contextlib.suppress(OSError, ValueError):
            common.end_progress_line()


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (2 for input the user can fix, 130 after
    Ctrl-C). Every error is one line on stderr."""
    restore_default_handler()  # from here on Ctrl-C is a KeyboardInterrupt, caught below
    command = "flexarm"
    try:
        args = build_parser().parse_args(argv)
        command = f"flexarm {args.command}"
        return int(args._run(args))
    except BrokenPipeError:  # the reader has gone (`flexarm scenario | head -1`): not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no flush error at exit
        return EXIT_BROKEN_PIPE
    except (FlexarmError, ValueError, OSError) as err:
        _end_progress_line()
        print(f"{command}: error: {' '.join(str(err).split())}", file=sys.stderr)
        return 2
    except MemoryError as err:  # the one place a MemoryError (also C++'s bad_alloc) is told
        _end_progress_line()
        what = " ".join(str(err).split())
        print(
            f"{command}: error: out of memory{f' ({what})' if what else ''}: this computation "
            "needs more memory than the process may use; shorten or split it (docs/limits.md)",
            file=sys.stderr,
        )
        return 2
    except KeyboardInterrupt:
        _end_progress_line()
        print(f"{command}: interrupted", file=sys.stderr)
        if is_command_line() and threading.active_count() > 1:
            # a C++ call abandoned in a worker thread (simulation.call_interruptibly) must not
            # outlive the interpreter: at finalisation Python ends such a thread with a forced
            # unwind through C++ frames, which aborts the process (SIGABRT instead of 130)
            for stream in (sys.stdout, sys.stderr):
                with contextlib.suppress(OSError, ValueError):
                    stream.flush()
            os._exit(EXIT_INTERRUPTED)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
