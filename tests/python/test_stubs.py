"""The type stubs of flexarm._core (python/flexarm/_core/, written by `make stubs`) are the
ones the generator writes for the compiled module: a name added, removed or retyped in
python/bindings/ without `make stubs` fails here."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import flexarm

pytest.importorskip("pybind11_stubgen", reason="make test installs pybind11-stubgen")


def _tree(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): p.read_text("utf-8") for p in sorted(root.rglob("*.pyi"))}


def test_the_stubs_are_the_generated_ones(tmp_path: Path) -> None:
    subprocess.run(
        [sys.executable, "-m", "pybind11_stubgen", "flexarm._core", "-o", str(tmp_path)],
        check=True,
        capture_output=True,
        text=True,
        timeout=300,
    )
    generated = _tree(tmp_path / "flexarm" / "_core")
    shipped = _tree(Path(flexarm.__file__).parent / "_core")
    assert generated, "the generator wrote no stubs"
    assert sorted(shipped) == sorted(generated), "stub files differ: run `make stubs`"
    for name, text in generated.items():
        assert shipped[name] == text, f"{name} is not what the module gives: run `make stubs`"
