"""Delayed feedback with a PD outer loop on the hub: u = Kp (r - theta) + Kd (r' - theta')
- k (theta(t) - theta(t - tau)). DFS alone has no action at DC (a constant theta gives
u = 0), so it cannot position the hub; the PD does, the DFS damps (docs/shaping.md, Sec. 7).
The DFS part is the scenario's ``[controllers.dfs]``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from flexarm import _core
from flexarm.controllers import Controller, dfs
from flexarm.schema import param

if TYPE_CHECKING:
    from flexarm.config import Scenario


@dataclass(frozen=True)
class DfsPdParams:
    """``[controllers.dfs_pd]``: the outer PD's gains (the paper's PD)."""

    kp: float = param(1.2, "proportional gain on r - theta, N m/rad")
    kd: float = param(0.8, "derivative gain on r' - theta', N m s/rad")


def build(scenario: Scenario) -> Any:
    p: DfsPdParams = scenario.tables.controllers["dfs_pd"]
    return _core.SumController([_core.PdController(p.kp, p.kd), dfs.build(scenario)])


def reference_law(model: Any, controller: Any) -> Any:
    pd, delayed = controller.parts
    w = model.hub_velocity_index
    kp, kd, gain, d = pd.kp, pd.kd, delayed.gain, delayed.delay_samples
    return lambda k, x, hist: -(kp * x[0] + kd * x[w]) - gain * (x[0] - hist[max(k - d, 0)])


CONTROLLER = Controller(
    name="dfs-pd",
    description="DFS with a PD outer loop, u = -(Kp (theta - r) + Kd (theta' - r')) "
    "- k (theta(t) - theta(t - tau))",
    build=build,
    params=DfsPdParams,
    table="dfs_pd",
    label="DFS + PD",
    order=15,
    reference_law=reference_law,
)
