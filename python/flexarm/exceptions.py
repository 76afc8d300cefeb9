"""Exceptions raised by flexarm.

Bad input raises a subclass of :class:`ValueError` whose message names the parameter, the
value given and what is allowed; a computation that cannot produce a trustworthy result
raises :class:`NumericalError`.
"""

from __future__ import annotations

__all__ = [
    "FlexarmError",
    "InvalidParameterError",
    "NoStabilizingSolutionError",
    "NotDetectableError",
    "NotStabilizableError",
    "NumericalError",
    "ScenarioError",
]


class FlexarmError(Exception):
    """Base class of every error flexarm raises on purpose."""


class InvalidParameterError(FlexarmError, ValueError):
    """A parameter is out of range, of the wrong shape or not finite."""


class ScenarioError(InvalidParameterError):
    """A scenario file or override has an unknown key, a wrong type or a bad value."""


class NumericalError(FlexarmError, RuntimeError):
    """A computation failed numerically (e.g. a simulation diverged)."""


class NotStabilizableError(InvalidParameterError):
    """(A, B) has an uncontrollable eigenvalue with Re >= 0 (PBH test); the message names it."""


class NotDetectableError(InvalidParameterError):
    """(Q, A) has a mode on the imaginary axis that the cost does not see; the message names it."""


class NoStabilizingSolutionError(NumericalError):
    """The Riccati equation has no stabilising solution that can be trusted (Hamiltonian
    eigenvalues on the imaginary axis, or a singular U11)."""
