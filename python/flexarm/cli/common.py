"""Options and output shared by the commands."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

import numpy as np

from flexarm.config import Scenario, load_scenario

__all__ = [
    "add_scenario_arguments",
    "atomic_write",
    "atomic_write_bytes",
    "emit_json",
    "progress",
    "scenario_from_args",
    "to_jsonable",
]


def add_scenario_arguments(parser: argparse.ArgumentParser, *, modes: bool = True) -> None:
    """--scenario FILE (and --modes N): every command reads a scenario."""
    parser.add_argument(
        "--scenario",
        metavar="FILE.toml",
        help="scenario file overriding the built-in paper scenario",
    )
    if modes:
        parser.add_argument(
            "--modes", type=int, metavar="N", help="number of assumed modes (model.n_modes)"
        )


def scenario_from_args(args: argparse.Namespace, **overrides: Any) -> Scenario:
    """The scenario named by --scenario with --modes and the given dotted overrides."""
    extra: dict[str, Any] = {k: v for k, v in overrides.items() if v is not None}
    if getattr(args, "modes", None) is not None:
        extra["model.n_modes"] = args.modes
    return load_scenario(getattr(args, "scenario", None), extra)


def to_jsonable(value: Any) -> Any:
    """numpy arrays and scalars, complex numbers and tuples as plain JSON values.
    JSON has no NaN or infinity: NaN becomes null and +-inf the strings "inf" / "-inf", so a
    reader sees them for what they are instead of a parse error or a made-up number."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return to_jsonable(value.item())
    if isinstance(value, complex):
        return [to_jsonable(value.real), to_jsonable(value.imag)]
    if isinstance(value, float) and not math.isfinite(value):
        return None if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return value


def emit_json(obj: Any, stream: IO[str] | None = None) -> None:
    """Machine-readable results on stdout."""
    json.dump(to_jsonable(obj), stream or sys.stdout, indent=2, allow_nan=False)
    (stream or sys.stdout).write("\n")


def atomic_write(path: str | Path, write: Callable[[IO[str]], None]) -> None:
    """Write a text file through a temporary file in the same folder, then rename it over the
    target: a failure part-way never leaves a truncated file or loses the old one."""
    _atomic(path, "w", write)


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """:func:`atomic_write` for bytes."""
    _atomic(path, "wb", lambda stream: stream.write(data))


def _atomic(path: str | Path, mode: str, write: Callable[[Any], object]) -> None:
    path = Path(path)
    if not path.parent.exists():
        raise FileNotFoundError(f"folder {path.parent} does not exist (for {path})")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp creates 0600; give the file the usual mode
    try:
        text = {"encoding": "utf-8", "newline": ""} if "b" not in mode else {}
        with os.fdopen(fd, mode, **text) as stream:
            write(stream)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def progress(message: str) -> None:
    """Progress and logs go to stderr, never stdout."""
    print(message, file=sys.stderr, flush=True)
