"""Delayed feedback (paper Sec. 4.1): u = -k (theta(t) - theta(t - tau))."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from flexarm import _core
from flexarm.controllers import Controller
from flexarm.controllers.realization import delayed_hub
from flexarm.exceptions import ScenarioError
from flexarm.schema import param

if TYPE_CHECKING:
    from flexarm.config import Scenario


@dataclass(frozen=True)
class DfsParams:
    """``[controllers.dfs]``: the paper's DFS design point."""

    k: float = param(55.0, "gain, N m/rad", nonzero=True)
    tau_s: float = param(0.005, "delay, s; a whole number of samples at simulation.rate_hz")


def delay_samples(scenario: Scenario) -> int:
    """The delay in samples at the scenario's rate.

    Raises
    ------
    ScenarioError
        If ``controllers.dfs.tau_s`` is not a whole number of samples.
    """
    tau = scenario.tables.controllers["dfs"].tau_s
    try:
        return int(_core.delay_in_samples(tau, scenario.rate_hz))
    except ValueError as err:
        raise ScenarioError(f"controllers.dfs.tau_s: {err}") from None


def build(scenario: Scenario) -> Any:
    return _core.DelayedFeedbackController(
        scenario.tables.controllers["dfs"].k, delay_samples(scenario)
    )


def reference_law(model: Any, controller: Any) -> Any:
    gain, d = controller.gain, controller.delay_samples
    # pre-history theta(t) = theta(0) for t < 0
    return lambda k, x, hist: -gain * (x[0] - hist[max(k - d, 0)])


def effective(scenario: Scenario) -> dict[str, Any]:
    try:
        samples: int | None = delay_samples(scenario)
    except ScenarioError:
        samples = None  # only an error when the DFS controller is used
    return {"dfs_delay_samples": samples}


CONTROLLER = Controller(
    name="dfs",
    description="delayed feedback, u = -k (theta(t) - theta(t - tau))",
    build=build,
    params=DfsParams,
    table="dfs",
    label="DFS",
    order=10,
    reference_law=reference_law,
    effective=effective,
    law_type=_core.DelayedFeedbackController,
    realize=lambda law, lin: delayed_hub(lin, law.gain, law.delay_samples),
)
