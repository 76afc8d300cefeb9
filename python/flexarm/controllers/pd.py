"""Collocated PD on the hub (paper Sec. 4.3): u = -(Kp theta + Kd theta')."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from flexarm import _core
from flexarm.controllers import Controller
from flexarm.controllers.realization import hub_pd
from flexarm.schema import param

if TYPE_CHECKING:
    from flexarm.config import Scenario


@dataclass(frozen=True)
class PdParams:
    """``[controllers.pd]``: the paper's PD gains."""

    kp: float = param(1.2, "proportional gain on the hub angle, N m/rad")
    kd: float = param(0.8, "derivative gain on the hub velocity, N m s/rad")


def build(scenario: Scenario) -> Any:
    p: PdParams = scenario.tables.controllers["pd"]
    return _core.PdController(p.kp, p.kd)


def reference_law(model: Any, controller: Any) -> Any:
    w = model.hub_velocity_index
    kp, kd = controller.kp, controller.kd
    return lambda k, x, hist: -(kp * x[0] + kd * x[w])


CONTROLLER = Controller(
    name="pd",
    description="collocated PD, u = -(Kp theta + Kd theta')",
    build=build,
    params=PdParams,
    table="pd",
    label="PD",
    order=40,
    reference_law=reference_law,
    law_type=_core.PdController,
    realize=lambda law, lin: hub_pd(lin, law.kp, law.kd),
)
