"""How the controller and plant registries find their modules, as pytest finds plugins."""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Iterable, Sequence
from typing import Any, TypeVar

T = TypeVar("T")

__all__ = ["discover", "require_unique"]


def discover(path: Iterable[str], package: str, attr: str, cls: type[T]) -> list[T]:
    """Import every module of ``package`` (its ``__path__``) whose name does not start with
    an underscore, and collect each one's ``attr`` that is a ``cls``."""
    found: list[T] = []
    for info in pkgutil.iter_modules(path):
        if info.name.startswith("_"):
            continue
        spec = getattr(importlib.import_module(f"{package}.{info.name}"), attr, None)
        if isinstance(spec, cls):
            found.append(spec)
    return found


def require_unique(owner: str, what: str, values: Sequence[Any]) -> None:
    """@raises RuntimeError when two of the ``owner`` modules declare the same ``what``."""
    dup = {v for v in values if values.count(v) > 1}
    if dup:
        raise RuntimeError(f"two {owner} modules declare the {what} {sorted(dup)[0]!r}")
