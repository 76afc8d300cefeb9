"""The one validator: typed, frozen tables read from TOML, and the checks of single values.

A scenario table is a frozen dataclass whose fields are declared with :func:`param` (a
default, a docstring with units and the limits). :func:`read_table` builds the dataclass from
a mapping and checks every value; :func:`check_number` and :func:`check_choice` are the same
checks for one value (used by the functions that take numbers directly). Every error is an
:class:`~flexarm.exceptions.InvalidParameterError` (a ``ValueError``), or the ``error`` class
asked for, whose message names the key, the value given and what is allowed.
"""

from __future__ import annotations

import dataclasses
import math
import reprlib
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cache
from typing import Any, TypeVar

from flexarm.exceptions import InvalidParameterError

_SHORT = reprlib.Repr()
_SHORT.maxlevel, _SHORT.maxstring, _SHORT.maxother = 2, 60, 60


def short_repr(value: object) -> str:
    """``repr(value)`` cut to a line, for error messages: a value read from a file may be
    nested thousands of levels deep or megabytes long."""
    return _SHORT.repr(value)


__all__ = ["check_choice", "check_number", "param", "read_table", "short_repr", "table_defaults"]

T = TypeVar("T")


def param(
    default: Any,
    doc: str,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    nonzero: bool = False,
    choices: Sequence[str] | None = None,
) -> Any:
    """A field of a scenario table: its default, a docstring (with units) and its limits.

    Parameters
    ----------
    default
        The value when the TOML table leaves the key out (a number, string, bool or tuple).
    doc : str
        What the value is, with its unit.
    lo, hi : float, optional
        Bounds; ``lo_open`` makes the lower one strict (value > lo).
    nonzero : bool
        Zero is not allowed.
    choices : sequence of str, optional
        The allowed strings (of a string, or of each entry of a list of strings).
    """
    meta = {
        "doc": doc,
        "lo": lo,
        "hi": hi,
        "lo_open": lo_open,
        "nonzero": nonzero,
        "choices": tuple(choices) if choices is not None else None,
    }
    if isinstance(default, type) and dataclasses.is_dataclass(default):
        return dataclasses.field(default_factory=default, metadata=meta)  # a nested table
    if isinstance(default, (list, tuple)):
        value = tuple(default)
        return dataclasses.field(default_factory=lambda: value, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _limits(integer: bool, lo: Any, hi: Any, lo_open: bool, hi_open: bool, nonzero: bool) -> str:
    """The limits as words: '> 0', 'in [1, 50]', 'non-zero' ('' if none)."""
    fmt = (lambda v: f"{v:d}") if integer else (lambda v: f"{v:g}")
    if lo is not None and hi is not None:
        return f"in {'(' if lo_open else '['}{fmt(lo)}, {fmt(hi)}{')' if hi_open else ']'}"
    if lo is not None:
        return f"{'>' if lo_open else '>='} {fmt(lo)}"
    if hi is not None:
        return f"{'<' if hi_open else '<='} {fmt(hi)}"
    return "non-zero" if nonzero else ""


def check_number(
    key: str,
    value: Any,
    *,
    integer: bool = False,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    nonzero: bool = False,
    error: type[Exception] = InvalidParameterError,
) -> Any:
    """``value`` as a float (an int with ``integer``) after checking it: finite, within
    [lo, hi] (``lo_open`` / ``hi_open`` make a bound strict), non-zero with ``nonzero``.

    Raises
    ------
    error (InvalidParameterError by default)
        "KEY must be ALLOWED, got VALUE": not a number, not finite, out of [lo, hi], zero.
    """
    limits = (integer, lo, hi, lo_open, hi_open, nonzero)  # in words only for a message
    if integer:
        if isinstance(value, bool) or not hasattr(value, "__index__"):
            raise error(f"{key} must be {_must_be('an integer', *limits)}, got {short_repr(value)}")
        value = int(value)  # also numpy integers
    else:
        number = "a finite number"
        if isinstance(value, (bool, str, bytes)) or value is None:
            raise error(f"{key} must be {_must_be(number, *limits)}, got {short_repr(value)}")
        try:
            value = float(value)  # also numpy scalars and 0-d arrays
        except (TypeError, ValueError):
            raise error(
                f"{key} must be {_must_be(number, *limits)}, got {short_repr(value)}"
            ) from None
        if not math.isfinite(value):
            raise error(f"{key} must be {_must_be('finite', *limits)}, got {value}")
    too_low = lo is not None and (value <= lo if lo_open else value < lo)
    too_high = hi is not None and (value >= hi if hi_open else value > hi)
    if too_low or too_high:
        kind = "an integer" if integer else "finite"
        raise error(f"{key} must be {_must_be(kind, *limits)}, got {short_repr(value)}")
    if nonzero and value == 0:
        raise error(f"{key} must be non-zero, got {value}")
    return value


def _must_be(kind: str, integer: bool, *limits: Any) -> str:
    """What check_number allows, in words: 'an integer in [1, 50]', 'finite and > 0', 'a
    finite number > 0'. Formatted only for a message: sweeps check thousands of good values."""
    words = _limits(integer, *limits)
    if not words:
        return kind
    return f"{kind} and {words}" if kind == "finite" else f"{kind} {words}"


def check_choice(
    key: str,
    value: Any,
    allowed: Sequence[str],
    *,
    error: type[Exception] = InvalidParameterError,
) -> str:
    """``value`` if it is one of ``allowed``. @raises error naming the key, value and choices."""
    if not isinstance(value, str) or value not in allowed:
        raise error(f"{key} must be one of {', '.join(allowed)}; got {short_repr(value)}")
    return value


@cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


@dataclass(frozen=True)
class _Field:
    """A table field, compiled once per dataclass: how to read and check its value."""

    # 'table', 'bool', 'str', 'int', 'float', 'tuple' (numbers), 'matrix' (rows of numbers of
    # one length) or 'strings'
    kind: str
    table: Any  # the nested dataclass of a 'table'
    choices: tuple[str, ...] | None
    limits: dict[str, Any]


@cache
def _compiled(cls: type) -> dict[str, _Field]:
    out = {}
    for f in dataclasses.fields(cls):
        hint = _hints(cls)[f.name]
        if dataclasses.is_dataclass(hint):
            kind = "table"
        elif typing.get_origin(hint) is tuple:  # tuple[float, ...], tuple[str, ...] or rows
            entry = typing.get_args(hint)[0]
            kind = (
                "strings"
                if entry is str
                else "matrix"
                if typing.get_origin(entry) is tuple
                else "tuple"
            )
        elif hint in (bool, str, int, float):
            kind = hint.__name__
        else:  # pragma: no cover - a schema author's mistake
            raise TypeError(f"{cls.__name__}.{f.name}: unsupported field type {hint!r}")
        meta = f.metadata
        limits = {
            "lo": meta.get("lo"),
            "hi": meta.get("hi"),
            "lo_open": bool(meta.get("lo_open")),
            "nonzero": bool(meta.get("nonzero")),
        }
        out[f.name] = _Field(kind, hint if kind == "table" else None, meta.get("choices"), limits)
    return out


def _read_value(key: str, spec: _Field, value: Any, error: type[Exception]) -> Any:
    kind = spec.kind
    if kind == "float":
        if not _is_number(value):  # what the file gave is not a number at all
            raise error(f"{key} must be a number, got {short_repr(value)}")
        return check_number(key, value, error=error, **spec.limits)
    if kind == "int":
        return check_number(key, value, integer=True, error=error, **spec.limits)
    if kind == "str":
        if spec.choices:
            return check_choice(key, value, spec.choices, error=error)
        if not isinstance(value, str):
            raise error(f"{key} must be a string, got {short_repr(value)}")
        return value
    if kind == "table":
        if not isinstance(value, Mapping):
            raise error(f"{key} must be a table, got {short_repr(value)}")
        return read_table(spec.table, value, key, error=error)
    if kind == "bool":
        if not isinstance(value, bool):
            raise error(f"{key} must be a boolean (true or false), got {short_repr(value)}")
        return value
    if kind == "strings":  # a list of strings, each one of the choices if given
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
            raise error(f"{key} must be a list of strings, got {short_repr(value)}")
        for v in value if spec.choices else ():
            if v not in spec.choices:
                allowed = ", ".join(spec.choices)
                raise error(f"{key} entries must be among {allowed}; got {short_repr(v)}")
        return tuple(value)
    if kind == "matrix":
        if not isinstance(value, (list, tuple)) or not all(
            isinstance(row, (list, tuple)) and all(_is_number(v) for v in row) for row in value
        ):
            raise error(f"{key} must be a list of rows of numbers, got {short_repr(value)}")
        rows = tuple(tuple(float(v) for v in row) for row in value)
        if len({len(row) for row in rows}) > 1:
            raise error(f"{key} must have rows of one length, got lengths {[len(r) for r in rows]}")
        if not all(math.isfinite(v) for row in rows for v in row):
            raise error(f"{key} must be finite")
        return rows
    # tuple of numbers
    if not isinstance(value, (list, tuple)) or not all(_is_number(v) for v in value):
        raise error(f"{key} must be a list of numbers, got {short_repr(value)}")
    values = tuple(float(v) for v in value)
    if not all(math.isfinite(v) for v in values):
        raise error(f"{key} must be finite, got {short_repr(list(values))}")
    limits = spec.limits
    if limits["lo"] is not None or limits["hi"] is not None or limits["nonzero"]:
        for i, v in enumerate(values):  # each entry within the field's limits
            check_number(f"{key}[{i}]", v, error=error, **limits)
    return values


def read_table(
    cls: type[T],
    data: Mapping[str, Any],
    prefix: str,
    *,
    error: type[Exception] = InvalidParameterError,
) -> T:
    """The frozen dataclass ``cls`` from the TOML table ``data`` at dotted key ``prefix``.

    Keys left out take the field's default; a key the dataclass does not have is an error.

    Raises
    ------
    error (InvalidParameterError by default)
        Naming the dotted key, the value and what is allowed.
    """
    fields = _compiled(cls)
    values = {}
    for key, value in data.items():
        spec = fields.get(key)
        if spec is None:
            raise error(f"unknown key '{prefix}.{key}' (allowed here: {', '.join(sorted(fields))})")
        values[key] = _read_value(f"{prefix}.{key}", spec, value, error)
    return cls(**values)


def table_defaults(cls: type) -> dict[str, Any]:
    """The defaults of a table as TOML-like data (tuples as lists, nested tables as dicts)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        kind = _hints(cls)[f.name]
        if dataclasses.is_dataclass(kind):
            out[f.name] = table_defaults(kind)  # type: ignore[arg-type]
        elif f.default_factory is not dataclasses.MISSING:
            out[f.name] = list(f.default_factory())
        else:
            out[f.name] = f.default
    return out
