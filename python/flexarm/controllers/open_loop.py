"""Open loop, u = 0: the reference every closed loop is compared with."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from flexarm import _core
from flexarm.controllers import Controller
from flexarm.controllers.realization import state_feedback

if TYPE_CHECKING:
    from flexarm.config import Scenario


def build(scenario: Scenario) -> Any:
    return _core.OpenLoop()


def reference_law(model: Any, controller: Any) -> Any:
    return lambda k, x, hist: 0.0


CONTROLLER = Controller(
    name="open",
    description="open loop, u = 0",
    build=build,
    label="open loop",
    order=0,
    reference_law=reference_law,
    law_type=_core.OpenLoop,
    realize=lambda law, lin: state_feedback(lin, np.zeros(lin.n_states)),
)
