"""Options and output shared by the commands."""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from typing import IO, Any

from flexarm.config import Scenario, load_scenario, tomllib
from flexarm.io import to_jsonable

__all__ = [
    "add_scenario_arguments",
    "add_set_argument",
    "emit_json",
    "end_progress_line",
    "override_argument",
    "overrides_from_args",
    "path_argument",
    "progress",
    "scenario_from_args",
]


def path_argument(text: str) -> str:
    """argparse ``type`` of a file or folder argument: an empty string would mean the current
    folder (``Path("")``), which is never what was meant."""
    if not text:
        raise argparse.ArgumentTypeError("must name a file or folder, got an empty string")
    return text


def add_scenario_arguments(parser: argparse.ArgumentParser, *, modes: bool = True) -> None:
    """--scenario FILE (and --modes N): every command reads a scenario."""
    parser.add_argument(
        "--scenario",
        type=path_argument,
        metavar="FILE.toml",
        help="scenario file overriding the built-in paper scenario",
    )
    if modes:
        parser.add_argument(
            "--modes", type=int, metavar="N", help="number of assumed modes (model.n_modes)"
        )
    add_set_argument(parser)


def add_set_argument(parser: argparse.ArgumentParser) -> None:
    """--set KEY=VALUE (repeatable): the overrides, in ``args.overrides`` as (key, value)
    pairs (:func:`overrides_from_args` gives them as a mapping)."""
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        type=override_argument,
        default=[],
        metavar="KEY=VALUE",
        help="override one scenario key, e.g. --set beam.payload_mass=0.05 (a TOML value; "
        "a bare word is a string); repeatable, applied after --scenario",
    )


def overrides_from_args(args: argparse.Namespace) -> dict[str, Any]:
    """The --set overrides as a mapping of dotted keys (a key given twice: the last one)."""
    return dict(getattr(args, "overrides", None) or [])


def override_argument(text: str) -> tuple[str, Any]:
    """argparse ``type`` of --set: ``KEY=VALUE`` with VALUE read as a TOML value (``0.05``,
    ``[1, 2]``, ``true``, ``"x"``), or as a string when it is a bare word (``cycloidal``)."""
    key, sep, value = text.partition("=")
    key, value = key.strip(), value.strip()
    if not sep or not key or not value:
        raise argparse.ArgumentTypeError(f"must be KEY=VALUE, got {text!r}")
    try:
        return key, tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        return key, value
    except RecursionError:  # tomllib reads nested arrays and inline tables recursively
        raise argparse.ArgumentTypeError(
            f"the value of {key} nests arrays or inline tables too deeply to read; a "
            "scenario value is a number, a string or a list of them"
        ) from None


def scenario_from_args(args: argparse.Namespace, **overrides: Any) -> Scenario:
    """The scenario named by --scenario with --modes and the given dotted overrides."""
    extra: dict[str, Any] = {k: v for k, v in overrides.items() if v is not None}
    if getattr(args, "modes", None) is not None:
        extra["model.n_modes"] = args.modes
    extra.update(overrides_from_args(args))
    return load_scenario(getattr(args, "scenario", None), extra)


def emit_json(obj: Any, stream: IO[str] | None = None) -> None:
    """Machine-readable results on stdout."""
    json.dump(to_jsonable(obj), stream or sys.stdout, indent=2, allow_nan=False)
    (stream or sys.stdout).write("\n")


def progress(message: str) -> None:
    """Progress and logs go to stderr, never stdout."""
    print(message, file=sys.stderr, flush=True)


def progress_bar(label: str, unit: str, quiet: bool = False) -> Callable[[int, int], None]:
    """A ``progress(done, total)`` callback drawing ``label [####....] done/total unit (rate/s)``
    on stderr, the rate since the callback was made; a no-op when ``quiet``."""
    if quiet:
        return lambda done, total: None
    start = time.perf_counter()

    def draw(done: int, total: int) -> None:
        global _LINE_OPEN
        width = 30
        filled = width * done // max(total, 1)
        rate = done / max(time.perf_counter() - start, 1e-9)
        bar = "#" * filled + "." * (width - filled)
        sys.stderr.write(f"\r{label} [{bar}] {done}/{total} {unit} ({rate:,.0f}/s)")
        _LINE_OPEN = done < total
        if not _LINE_OPEN:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return draw


#: A progress bar is drawn on stderr without its newline yet.
_LINE_OPEN = False


def end_progress_line() -> None:
    """Ends a progress bar's line if one is open, so that a message after it (an error,
    "interrupted") is a line of its own."""
    global _LINE_OPEN
    if _LINE_OPEN:
        _LINE_OPEN = False
        sys.stderr.write("\n")
        sys.stderr.flush()
