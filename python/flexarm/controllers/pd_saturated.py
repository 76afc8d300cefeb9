"""Collocated PD with actuator saturation: u = clip(-(Kp theta + Kd theta'), -u_max, u_max)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from flexarm import _core
from flexarm.controllers import Controller
from flexarm.controllers.realization import hub_pd
from flexarm.schema import param

if TYPE_CHECKING:
    from flexarm.config import Scenario


@dataclass(frozen=True)
class PdSaturatedParams:
    """``[controllers.pd_saturated]``: the paper's PD gains with a torque limit.

    The paper gives no actuator limit; 1 N m is an illustrative one, above the paper's PD
    torques from its initial state, so the default law acts as the plain PD there.
    """

    kp: float = param(1.2, "proportional gain on the hub angle, N m/rad")
    kd: float = param(0.8, "derivative gain on the hub velocity, N m s/rad")
    u_max: float = param(1.0, "torque limit, N m", lo=0.0, lo_open=True)


def build(scenario: Scenario) -> Any:
    p: PdSaturatedParams = scenario.tables.controllers["pd_saturated"]
    return _core.PdSaturatedController(p.kp, p.kd, p.u_max)


def reference_law(model: Any, controller: Any) -> Any:
    w = model.hub_velocity_index
    kp, kd, u_max = controller.kp, controller.kd, controller.u_max
    return lambda k, x, hist: float(np.clip(-(kp * x[0] + kd * x[w]), -u_max, u_max))


CONTROLLER = Controller(
    name="pd-saturated",
    description="collocated PD with a torque limit, u = clip(-(Kp theta + Kd theta'), +-u_max)",
    build=build,
    params=PdSaturatedParams,
    table="pd_saturated",
    label="PD (saturated)",
    order=45,
    reference_law=reference_law,
    law_type=_core.PdSaturatedController,
    realize=lambda law, lin: hub_pd(lin, law.kp, law.kd).within_limits(),
)
