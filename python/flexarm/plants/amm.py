"""``model.kind = "linear"``: the paper's assumed-modes model (Eq. (7)), stepped on the
precomputed RK4 step map (the fast path)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from flexarm import _core
from flexarm.exceptions import ScenarioError
from flexarm.plants import PlantKind, PlantModel
from flexarm.plants.block_order import state_names
from flexarm.plants.linearization import OUTPUT_NAMES, Linearization

if TYPE_CHECKING:
    from flexarm.config import Scenario

__all__ = ["PLANT", "amm_linearization"]


def amm_linearization(model: Any) -> Linearization:
    """The AMM model as a :class:`Linearization`: its A and b, the sensors of the loop
    (docs/theory.md, Eq. (7.1)-(7.3); the tip accelerometer's row is C = c A, D = c b of its
    x' read-out c) and the tip displacement, the tip-force column e."""
    plant = _core.make_plant(model)
    A = np.asarray(model.A, dtype=float)
    B = np.asarray(model.B, dtype=float)
    rates = np.asarray(plant.sensor_rates, dtype=float)
    C = np.vstack([np.asarray(plant.sensors) + rates @ A, np.asarray(model.C)[3:4]])
    # a product with the vector b, as the LQG design computed it before (gemv, not gemm: its bits)
    D = np.vstack([(rates @ B[:, 0])[:, None], np.zeros((1, 1))])
    n = model.n_modes
    return Linearization(
        A,
        B,
        C,
        D,
        tuple(state_names(n)),
        ("torque",),
        OUTPUT_NAMES,
        E=np.asarray(plant.e, dtype=float),
        DE=np.r_[rates @ np.asarray(plant.e, dtype=float), 0.0],
        hub_angle_index=0,
        hub_velocity_index=model.hub_velocity_index,
        n_modes=n,
        rigid_inertia=float(np.asarray(model.mass)[0, 0]),
        modal_frequencies=np.asarray(model.natural_frequencies),
        modal_damping=np.asarray(model.damping_ratios),
    )


def _build(scenario: Scenario) -> PlantModel:
    model = scenario.model
    return PlantModel(
        "linear", model, lambda: amm_linearization(model), True, model, "the linear AMM model"
    )


def _validate(scenario: Scenario) -> None:
    gravity = scenario.tables.model.gravity
    if gravity != 0.0:
        raise ScenarioError(
            f"model.gravity = {gravity:g} m/s^2 needs model.kind = 'nonlinear' (the "
            "linear AMM is the arm in the horizontal plane); set model.kind or gravity = 0"
        )


PLANT = PlantKind(
    "linear",
    "the paper's linear assumed-modes model (Eq. (7)): the fast RK4 step-map path",
    _build,
    _validate,
    uses_amm=True,
    order=0,
)
