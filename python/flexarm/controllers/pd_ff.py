"""PD tracking the hub reference with the rigid-body torque feed-forward:
u = Kp (r - theta) + Kd (r' - theta') + J r'' (docs/shaping.md, Sec. 7)."""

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
class PdFfParams:
    """``[controllers.pd_ff]``: the paper's PD gains on the tracking error, and whether to add
    the feed-forward J r'' (J = M[0, 0], the model's rigid-body inertia about the hub)."""

    kp: float = param(1.2, "proportional gain on r - theta, N m/rad")
    kd: float = param(0.8, "derivative gain on r' - theta', N m s/rad")
    feedforward: bool = param(True, "add the rigid-body torque J r''")


def inertia(scenario: Scenario) -> float:
    """J, kg m^2: the rigid arm's inertia about the hub (hub, beam and payload; M[0, 0] of
    the AMM)."""
    return scenario.linearization.require_rigid_inertia("controllers.pd_ff.feedforward")


def build(scenario: Scenario) -> Any:
    p: PdFfParams = scenario.tables.controllers["pd_ff"]
    return _core.PdFeedforwardController(p.kp, p.kd, inertia(scenario) if p.feedforward else 0.0)


def reference_law(model: Any, controller: Any) -> Any:
    # the law at regulation (r = 0), which is what `flexarm verify` runs
    w = model.hub_velocity_index
    kp, kd = controller.kp, controller.kd
    return lambda k, x, hist: -(kp * x[0] + kd * x[w])


CONTROLLER = Controller(
    name="pd-ff",
    description="PD on the tracking error with rigid-body feed-forward, "
    "u = Kp (r - theta) + Kd (r' - theta') + J r''",
    build=build,
    params=PdFfParams,
    table="pd_ff",
    label="PD + feed-forward",
    order=50,
    reference_law=reference_law,
    law_type=_core.PdFeedforwardController,
    realize=lambda law, lin: hub_pd(lin, law.kp, law.kd),  # the feed-forward is no feedback
)
