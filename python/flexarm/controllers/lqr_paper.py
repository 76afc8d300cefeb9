"""State feedback u = -K x with the paper's printed LQR gain (paper Sec. 4.2)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from flexarm import _core
from flexarm.controllers import Controller
from flexarm.controllers._state_feedback import reference_law
from flexarm.controllers.realization import state_feedback
from flexarm.plants.block_order import read_state_vector
from flexarm.schema import param

if TYPE_CHECKING:
    from flexarm.config import Scenario


@dataclass(frozen=True)
class LqrPaperParams:
    """``[controllers.lqr_paper]``: the gain as the paper prints it."""

    gain: tuple[float, ...] = param(
        (3.1623, 2.1991, 8.1477, 0.4476, 0.5333, 5.1509),
        "K as printed: 2 (n_modes + 1) entries, or the paper's 6 read for 2 modes",
    )
    gain_order: str = param(
        "block",
        "how to read it: block | printed (as initial_state.order)",
        choices=("block", "printed"),
    )


def gain(scenario: Scenario) -> np.ndarray:
    """The paper's printed gain in the model's block order (zeros for modes > 2)."""
    p: LqrPaperParams = scenario.tables.controllers["lqr_paper"]
    return read_state_vector(p.gain, p.gain_order, scenario.n_modes, "controllers.lqr_paper.gain")


def build(scenario: Scenario) -> Any:
    return _core.StateFeedbackController(gain(scenario))


def effective(scenario: Scenario) -> dict[str, Any]:
    if scenario.block_modes is None:
        return {"lqr_paper_gain_block_order": None}  # a plant in another basis: no reading
    return {"lqr_paper_gain_block_order": gain(scenario).tolist()}


def validate(scenario: Scenario) -> None:
    """The gain's length against the model's modes (a plant whose state is not in block
    order has no reading of it: building the law says so)."""
    if scenario.block_modes is not None:
        gain(scenario)


CONTROLLER = Controller(
    name="lqr-paper",
    description="state feedback u = -K x with the paper's printed LQR gain",
    build=build,
    params=LqrPaperParams,
    table="lqr_paper",
    label="LQR (paper's gain)",
    order=20,
    reference_law=reference_law,
    effective=effective,
    validate=validate,
    law_type=_core.StateFeedbackController,
    realize=lambda law, lin: state_feedback(lin, law.gain),
)
