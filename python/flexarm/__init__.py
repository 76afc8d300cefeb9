"""flexarm: modelling, simulation and vibration control of flexible robot manipulators."""

from __future__ import annotations

from flexarm import _core
from flexarm._core import (
    AmmModel,
    BeamParameters,
    Damping,
    DelayedFeedbackController,
    OpenLoop,
    PdController,
    StateFeedbackController,
    clamped_free_eigenvalue,
    delay_in_samples,
)
from flexarm.exceptions import (
    FlexarmError,
    InvalidParameterError,
    NumericalError,
    ScenarioError,
)

__version__: str = _core.__version__
HAS_CVODE: bool = _core.HAS_CVODE

__all__ = [
    "HAS_CVODE",
    "AmmModel",
    "BeamParameters",
    "Damping",
    "DelayedFeedbackController",
    "FlexarmError",
    "InvalidParameterError",
    "NumericalError",
    "OpenLoop",
    "PdController",
    "ScenarioError",
    "StateFeedbackController",
    "__version__",
    "clamped_free_eigenvalue",
    "delay_in_samples",
]
