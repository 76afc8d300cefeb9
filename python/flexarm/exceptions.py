"""Exceptions raised by flexarm.

Bad input raises a subclass of :class:`ValueError` whose message names the parameter, the
value given and what is allowed; a computation that cannot produce a trustworthy result
raises :class:`NumericalError`.
"""

from __future__ import annotations

__all__ = ["FlexarmError", "InvalidParameterError", "NumericalError", "ScenarioError"]


class FlexarmError(Exception):
    """Base class of every error flexarm raises on purpose."""


class InvalidParameterError(FlexarmError, ValueError):
    """A parameter is out of range, of the wrong shape or not finite."""


class ScenarioError(InvalidParameterError):
    """A scenario file or override has an unknown key, a wrong type or a bad value."""


class NumericalError(FlexarmError, RuntimeError):
    """A computation failed numerically (e.g. a simulation diverged)."""
