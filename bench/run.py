#!/usr/bin/env python3
"""Runs flexarm's benchmarks (``make bench``; never part of ``make test``).

Builds the CMake target ``flexarm_bench`` in the C++ build directory (the C++ benchmarks are
excluded from ``all``), then runs every ``bench/bench_*.py`` with this interpreter and every
``bench_*`` executable under ``<build-dir>/bench``, in name order, printing their output.
Exit status: 0 if all succeeded, 1 if any failed, 2 for a bad build directory.

    python bench/run.py --build-dir build/cpp [--no-build] [--only NAME]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _cmake() -> str:
    beside = Path(sys.executable).parent / "cmake"
    return str(beside) if beside.exists() else (shutil.which("cmake") or "cmake")


def _executables(build_dir: Path) -> list[Path]:
    bench_dir = build_dir / "bench"
    if not bench_dir.is_dir():
        return []
    return sorted(p for p in bench_dir.glob("bench_*") if p.is_file() and os.access(p, os.X_OK))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0], allow_abbrev=False)
    parser.add_argument("--build-dir", type=Path, required=True, help="C++ build directory")
    parser.add_argument("--no-build", action="store_true", help="do not build flexarm_bench")
    parser.add_argument("--only", help="run only the benchmarks whose name contains this")
    args = parser.parse_args(argv)

    build_dir: Path = args.build_dir
    if not (build_dir / "CMakeCache.txt").exists():
        print(
            f"bench/run.py: {build_dir} is not a configured CMake build directory",
            file=sys.stderr,
        )
        return 2
    if not args.no_build:
        jobs = os.environ.get("JOBS", "2")
        build = [_cmake(), "--build", str(build_dir), "--target", "flexarm_bench", "-j", jobs]
        if subprocess.run(build, check=False).returncode != 0:
            print("bench/run.py: building flexarm_bench failed", file=sys.stderr)
            return 1

    commands: list[tuple[str, list[str]]] = []
    for script in sorted(HERE.glob("bench_*.py")):
        commands.append((script.name, [sys.executable, str(script)]))
    for exe in _executables(build_dir):
        commands.append((exe.name, [str(exe)]))
    if args.only:
        commands = [(name, cmd) for name, cmd in commands if args.only in name]
    if not commands:
        print("bench/run.py: no benchmarks found", file=sys.stderr)
        return 1

    failed = []
    for name, command in commands:
        print(f"==> {name}", flush=True)
        if subprocess.run(command, cwd=HERE.parent, check=False).returncode != 0:
            failed.append(name)
    if failed:
        print(f"bench/run.py: failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
