"""Argument checks of the public API that :mod:`flexarm.schema` (the checks of single values
and of the scenario tables) does not cover.

* :func:`vector` and :func:`matrix`: array arguments as float arrays, with None, complex and
  non-numeric input refused naming the argument (numpy would turn None into NaN and drop an
  imaginary part with only a warning);
* :func:`install`, run once when the package is imported, which makes pybind11's own argument
  errors in ``flexarm._core`` say what is wrong: instead of "incompatible function arguments"
  with the C++ signature and object addresses, the first argument of the wrong type is named
  with the type it must have in Python terms (a TypeError), an unknown keyword with the allowed
  ones, and an integer too large for C++ is an InvalidParameterError (a ValueError) naming the
  limit (docs/limits.md).

The limits come from ``flexarm._core.limits`` (cpp/include/flexarm/core/limits.hpp).
"""

from __future__ import annotations

import functools
import numbers
import types
from collections.abc import Callable
from typing import Any

import numpy as np

from flexarm import _core
from flexarm.exceptions import InvalidParameterError

__all__ = ["LIMITS", "install", "matrix", "vector"]

LIMITS = _core.limits

#: Integer arguments with a documented limit: name -> (limit, what one unit costs).
_NAMED_LIMITS: dict[str, tuple[float, str]] = {
    "n_modes": (LIMITS.MAX_MODES, "assumed modes"),
    "substeps": (LIMITS.MAX_SUBSTEPS, "RK4 steps per period"),
    "nodes": (LIMITS.MAX_NODES, "collocation nodes"),
    "count": (LIMITS.MAX_ROOTS, "roots"),
    "roots": (LIMITS.MAX_ROOTS, "roots"),
    "max_delay_samples": (LIMITS.MAX_DELAY_SCAN, "delay samples scanned"),
}

_C_INT = (-(2**31), 2**31 - 1)

#: Integer arguments of another C++ type than int: name -> their range.
_NAMED_RANGES: dict[str, tuple[int, int]] = {
    "noise_seed": (0, 2**64 - 1),  # std::uint64_t
}


def _describe(value: Any) -> str:
    """The value as a message shows it: numbers and short strings as written, anything else
    by its type (never an object address)."""
    if value is None or isinstance(value, (bool, numbers.Number, np.generic)):
        return repr(value.item() if isinstance(value, np.generic) else value)
    if isinstance(value, str):
        return repr(value) if len(value) <= 40 else repr(value[:37] + "...")
    if isinstance(value, np.ndarray):
        return f"an array of shape {value.shape} and dtype {value.dtype}"
    name = type(value).__name__
    return f"{'an' if name[:1].lower() in 'aeiou' else 'a'} {name}"


# ---- array checks called by the Python API ----------------------------------------------


def _real_array(name: str, value: Any, kind: str) -> np.ndarray:
    """``value`` as a float array; None, strings, objects and complex numbers are refused
    (numpy would turn None into NaN and drop an imaginary part with only a warning)."""
    try:
        arr = None if value is None else np.asarray(value)
    except (TypeError, ValueError):
        arr = None
    if arr is not None and arr.dtype.kind == "c":
        raise InvalidParameterError(
            f"{name} must be real, got complex entries (dtype {arr.dtype}); pass the real part "
            "explicitly if that is what you mean"
        )
    if arr is None or arr.dtype.kind not in "biuf":
        raise InvalidParameterError(f"{name} must be {kind}, got {_describe(value)}")
    return arr.astype(float, copy=False)


def vector(name: str, value: Any, *, empty: str = "") -> np.ndarray:
    """A non-empty, finite 1-D float array (a scalar is one entry); ``empty`` is added to the
    message for an empty one."""
    arr = np.atleast_1d(_real_array(name, value, "a 1-D array of real numbers"))
    if arr.ndim != 1:
        raise InvalidParameterError(f"{name} must be 1-D, got an array of shape {arr.shape}")
    if arr.size == 0:
        raise InvalidParameterError(f"{name} must not be empty{empty}")
    if not np.all(np.isfinite(arr)):
        raise InvalidParameterError(f"{name} must be finite, got {arr}")
    return arr


def matrix(name: str, value: Any, *, column: bool = False) -> np.ndarray:
    """A 2-D float array: a scalar is 1 x 1, a 1-D array a row (a column if ``column``).
    Complex, None and non-numeric input are refused (not silently converted)."""
    if type(value) is np.ndarray and value.dtype == np.float64 and value.ndim == 2:
        return value  # the common case, without the checks below
    arr = _real_array(name, value, "a real matrix (array-like of real numbers)")
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    elif arr.ndim == 1:
        arr = arr.reshape(-1, 1) if column else arr.reshape(1, -1)
    elif arr.ndim != 2:
        raise InvalidParameterError(f"{name} must be 2-D, got an array of shape {arr.shape}")
    return arr


# ---- pybind11's argument errors, explained ----------------------------------------------


def _split_top(text: str, sep: str = ",") -> list[str]:
    """``text`` split at ``sep`` outside brackets and quotes."""
    parts, depth, quote, start = [], 0, "", 0
    for i, ch in enumerate(text):
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
        elif depth == 0 and text.startswith(sep, i):
            parts.append(text[start:i])
            start = i + len(sep)
    parts.append(text[start:])
    return [p.strip() for p in parts if p.strip()]


def _signatures(doc: str | None) -> list[list[tuple[str, str, bool]]]:
    """The (name, annotation, has_default) parameters of each overload in a pybind11
    docstring."""
    out = []
    for line in (doc or "").splitlines():
        line = line.strip()
        if line[:1].isdigit() and ". " in line:
            line = line.split(". ", 1)[1]  # "1. f(...)" in an overloaded docstring
        head = line.find("(")
        if head <= 0 or not line[:head].replace("_", "").isalnum():
            continue
        depth = 0
        for end in range(head, len(line)):
            depth += {"(": 1, ")": -1}.get(line[end], 0)
            if depth == 0:
                break
        params = []
        for part in _split_top(line[head + 1 : end]):
            name, _, rest = part.partition(":")
            annotation, _, default = rest.partition("=")
            params.append((name.strip(), annotation.strip(), bool(default.strip())))
        out.append(params)
    return out


def _public(name: str) -> str:
    return name.replace("flexarm._core.", "flexarm.")


def _expected(annotation: str) -> tuple[str, Callable[[Any], bool]] | None:
    """What an annotated parameter accepts, in Python terms, and a test for a value; None if
    anything may do."""
    a = annotation
    if "SupportsComplex" in a:
        return "a number", lambda v: isinstance(v, numbers.Complex)
    if "SupportsFloat" in a:
        return "a real number", lambda v: isinstance(v, numbers.Real)
    if "SupportsInt" in a:
        return "an integer", lambda v: isinstance(v, numbers.Integral) and not isinstance(v, bool)
    if "NDArray" in a or "ArrayLike" in a:
        dims = "a matrix (2-D array)" if "[m, n]" in a else "a 1-D array"
        optional = a.endswith("| None")

        most = 2 if "[m, n]" in a else 1  # a vector may also be given as a column

        def is_real_array(v: Any) -> bool:
            if v is None:
                return optional
            try:
                arr = np.asarray(v)
            except (TypeError, ValueError):
                return False
            column = arr.ndim == 2 and arr.shape[1] == 1
            return bool(arr.dtype.kind in "biuf") and (arr.ndim <= most or (most == 1 and column))

        return f"{dims} of real numbers{' or None' if optional else ''}", is_real_array
    if a == "str":
        return "a string", lambda v: isinstance(v, str)
    if a == "bool":
        return "True or False", lambda v: isinstance(v, (bool, np.bool_))
    classes = []
    for part in _split_top(a, "|"):
        cls = getattr(_core, part.removeprefix("flexarm._core."), None)
        if not isinstance(cls, type):
            return None  # a type this module does not judge
        classes.append(cls)
    if not classes:
        return None
    names = [f"flexarm.{c.__name__}" for c in classes]
    text = f"a {names[0]}" if len(names) == 1 else f"one of {', '.join(names)}"
    return text, lambda v: isinstance(v, tuple(classes))


def _problem(
    label: str, params: list[tuple[str, str, bool]], args: tuple[Any, ...], kwargs: dict[str, Any]
) -> Exception | None:
    """The first reason this overload refuses the call, as the exception to raise."""
    named = [p for p in params if not p[0].startswith("*")]
    names = [p[0] for p in named]
    shown = [n for n in names if n != "self"]
    if len(args) > len(named) and not any(
        p[0].startswith("*") and not p[0].startswith("**") for p in params
    ):
        given = len(args) - (len(names) - len(shown))
        return TypeError(f"{label} takes at most {len(shown)} arguments, got {given}")
    bound = dict(zip(names, args, strict=False))  # args may stop before the defaults
    for key, value in kwargs.items():
        if key not in names:
            if any(p[0].startswith("**") for p in params):
                continue
            return TypeError(
                f"{label} got an unexpected keyword argument {key!r}; its arguments are "
                f"{', '.join(shown) or 'none'}"
            )
        if key in bound:
            return TypeError(f"{label} got {key!r} both by position and by keyword")
        bound[key] = value
    for name, _, has_default in named:
        if name not in bound and not has_default:
            return TypeError(f"{label} is missing the argument {name!r}")
    out_of_range: Exception | None = None
    for name, annotation, _ in named:
        if name == "self" or name not in bound:
            continue
        expected = _expected(annotation)
        if expected is None:
            continue
        text, accepts = expected
        value = bound[name]
        if not accepts(value):
            return TypeError(f"{label}: {name} must be {text}, got {_describe(value)}")
        lo, hi = _NAMED_RANGES.get(name, _C_INT)
        if text == "an integer" and out_of_range is None and not lo <= value <= hi:
            limit = _NAMED_LIMITS.get(name)
            bound_text = (
                f"the limit is {limit[0]:g} {limit[1]} (docs/limits.md)"
                if limit and value > hi
                else f"it must be an integer in [{lo}, {hi}]"
            )
            out_of_range = InvalidParameterError(
                f"{label}: {name} = {value} is {'too large' if value > hi else 'too small'}; "
                f"{bound_text}"
            )
    return out_of_range


def _explain(
    func: Any, label: str, args: tuple[Any, ...], kwargs: dict[str, Any]
) -> Exception | None:
    signatures = _signatures(func.__doc__)
    if len(signatures) > 1:  # an overloaded function's docstring starts with f(*args, **kwargs)
        signatures = [p for p in signatures if not all(n.startswith("*") for n, _, _ in p)]
    problems = [_problem(label, params, args, kwargs) for params in signatures]
    if not problems or any(p is None for p in problems):
        return None  # an overload accepts these types: the error is not about them
    return problems[0]


_PYBIND_MESSAGES = ("incompatible function arguments", "incompatible constructor arguments")


def _wrap(func: Any, label: str) -> Any:
    @functools.wraps(func)
    def call(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except TypeError as err:
            if not any(m in str(err) for m in _PYBIND_MESSAGES):
                raise
            better = _explain(func, label, args, kwargs)
            if better is None:
                raise
            raise better from None

    call.__wrapped_by_flexarm__ = True  # type: ignore[attr-defined]
    return call


def _wrap_setter(prop: property, label: str, attr: str) -> property:
    """The property with its setter's argument errors explained under the property's name
    (``BeamParameters.length = '0.9'``: "length must be a real number, got '0.9'")."""
    setter = prop.fset

    def fset(self: Any, value: Any) -> None:
        try:
            setter(self, value)  # type: ignore[misc]
        except TypeError as err:
            if not any(m in str(err) for m in _PYBIND_MESSAGES):
                raise
            # a setter has no docstring: its signatures are those the error lists,
            # "1. (self: flexarm._core.BeamParameters, arg0: ...) -> None"
            listed = "\n".join(
                "setter" + line.strip().split(". ", 1)[1]
                for line in str(err).splitlines()
                if line.strip()[:1].isdigit() and ". (" in line
            )
            for params in _signatures(listed):
                named = [p for p in params if p[0] != "self"]
                expected = _expected(named[0][1]) if len(named) == 1 else None
                if expected is not None and not expected[1](value):
                    raise TypeError(
                        f"{label}: {attr} must be {expected[0]}, got {_describe(value)}"
                    ) from None
            raise

    fset.__wrapped_by_flexarm__ = True  # type: ignore[attr-defined]
    return property(prop.fget, fset, prop.fdel, prop.__doc__)


def install(module: types.ModuleType = _core) -> None:
    """Wrap every function, constructor and method of the compiled module so that pybind11's
    argument errors are explained (idempotent)."""
    for name, obj in list(vars(module).items()):
        if name.startswith("_"):
            continue
        if isinstance(obj, types.BuiltinFunctionType):
            if not hasattr(obj, "__wrapped_by_flexarm__"):
                setattr(module, name, _wrap(obj, f"{name}()"))
        elif isinstance(obj, type) and obj.__module__ == module.__name__:
            for attr, member in list(vars(obj).items()):
                if getattr(member, "__wrapped_by_flexarm__", False):
                    continue
                if attr == "__init__":
                    setattr(obj, attr, _wrap(member, f"{name}()"))
                elif attr.startswith("_"):
                    continue
                elif isinstance(member, property) and member.fset is not None:
                    if getattr(member.fset, "__wrapped_by_flexarm__", False):
                        continue
                    setattr(obj, attr, _wrap_setter(member, f"{name}.{attr}", attr))
                elif isinstance(member, staticmethod):
                    setattr(obj, attr, staticmethod(_wrap(member.__func__, f"{name}.{attr}()")))
                elif type(member).__name__ == "instancemethod":
                    setattr(obj, attr, _wrap(member, f"{name}.{attr}()"))


install()
