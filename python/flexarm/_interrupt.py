"""Ctrl-C while the command line starts: exit quietly with status 130, not a traceback.

Imported first by ``flexarm/__init__.py``. Only when this process is the command line
(``python -m flexarm`` or the ``flexarm`` script) does it replace the SIGINT handler, for the
time the package imports; :func:`flexarm.__main__.main` then puts Python's handler back and
turns ``KeyboardInterrupt`` into the same quiet exit. A program that imports flexarm keeps
its own handler.
"""

from __future__ import annotations

import os
import signal
import sys
from types import FrameType

__all__ = ["EXIT_INTERRUPTED", "exit_quietly", "is_command_line", "restore_default_handler"]

EXIT_INTERRUPTED = 130  # 128 + SIGINT, what a shell reports for Ctrl-C


def exit_quietly(signum: int, frame: FrameType | None) -> None:
    """The SIGINT handler while the package imports: one line on stderr, status 130."""
    os.write(2, b"flexarm: interrupted\n")
    os._exit(EXIT_INTERRUPTED)  # nothing to flush or clean up yet


_MAIN_MODULES = ("flexarm", "flexarm.__main__")


def _is_command_line(argv: list[str]) -> bool:
    """Whether ``argv`` (the interpreter's, sys.orig_argv) runs flexarm's command line: reads
    the interpreter options up to ``-m MODULE``, ``-c``, or the script."""
    i = 1
    while i < len(argv):
        arg = argv[i]
        if not arg.startswith("-") or arg == "-":
            return os.path.basename(arg) == "flexarm"  # a script: the console script?
        if arg.startswith("--"):
            i += 2 if arg == "--check-hash-based-pycs" else 1
            continue
        for j, flag in enumerate(arg[1:], start=2):  # a cluster such as -Im
            if flag in "cmXW":
                value = arg[j:] or (argv[i + 1] if i + 1 < len(argv) else "")
                if flag == "c":
                    return False
                if flag == "m":
                    return value in _MAIN_MODULES
                i += 0 if arg[j:] else 1
                break
        i += 1
    return False


def is_command_line() -> bool:
    """Whether this process is flexarm's command line (not a program that imports it)."""
    return _is_command_line(getattr(sys, "orig_argv", []))


def restore_default_handler() -> None:
    """Python's SIGINT handler (KeyboardInterrupt) back, if this module replaced it."""
    if signal.getsignal(signal.SIGINT) is exit_quietly:
        signal.signal(signal.SIGINT, signal.default_int_handler)


if is_command_line() and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
    signal.signal(signal.SIGINT, exit_quietly)
