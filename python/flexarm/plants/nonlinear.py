"""``model.kind = "nonlinear"``: the complete model of the same arm (docs/theory.md, Sec. 6), a
general plant stepped stage by stage by RK4 or by CVODE. Designs use its linearisation at
rest in the horizontal plane, the AMM model (as before the plant seam)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from flexarm import _core
from flexarm.exceptions import ScenarioError
from flexarm.plants import PlantKind, PlantModel
from flexarm.plants.amm import amm_linearization

if TYPE_CHECKING:
    from flexarm.config import Scenario

__all__ = ["PLANT"]


def _build(scenario: Scenario) -> PlantModel:
    model = scenario.model
    gravity = scenario.tables.model.gravity
    nonlinear = _core.NonlinearModel.from_linear(model, gravity=gravity)
    return PlantModel(
        "nonlinear",
        nonlinear,
        lambda: amm_linearization(model),
        False,
        model,
        f"the nonlinear model{f', gravity {gravity:g} m/s^2' if gravity else ''}",
    )


def _validate(scenario: Scenario) -> None:
    n_modes = scenario.tables.model.n_modes
    if n_modes > _core.NonlinearModel.MAX_MODES:
        raise ScenarioError(
            f"model.n_modes = {n_modes} is more than the nonlinear model's "
            f"{_core.NonlinearModel.MAX_MODES} (its fixed-size kernel)"
        )


PLANT = PlantKind(
    "nonlinear",
    "the complete model of the arm (docs/theory.md, Sec. 6): stage-by-stage RK4 or CVODE",
    _build,
    _validate,
    uses_amm=True,
    order=1,
)
