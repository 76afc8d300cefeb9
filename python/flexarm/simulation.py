"""Running a scenario's closed loop in the C++ core and holding the result."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexarm import _core
from flexarm.config import Scenario, state_names
from flexarm.exceptions import (
    FlexarmError,
    InvalidParameterError,
    NumericalError,
    ScenarioError,
)
from flexarm.lqr import design

__all__ = [
    "CONTROLLERS",
    "Trajectory",
    "make_controller",
    "register_controller",
    "run",
    "run_many",
]

ControllerFactory = Callable[[Scenario], Any]

#: Controller name -> factory building the C++ controller from a scenario. Ordered as the
#: report shows them.
CONTROLLERS: dict[str, ControllerFactory] = {}

#: A short description of each controller, for --help and the report.
DESCRIPTIONS: dict[str, str] = {}


def register_controller(
    name: str, description: str
) -> Callable[[ControllerFactory], ControllerFactory]:
    """Decorator adding a controller factory to :data:`CONTROLLERS`."""

    def add(factory: ControllerFactory) -> ControllerFactory:
        CONTROLLERS[name] = factory
        DESCRIPTIONS[name] = description
        return factory

    return add


@register_controller("open", "open loop, u = 0")
def _open(scenario: Scenario) -> Any:
    return _core.OpenLoop()


@register_controller("dfs", "delayed feedback, u = -k (theta(t) - theta(t - tau))")
def _dfs(scenario: Scenario) -> Any:
    c = scenario.section("controllers")["dfs"]
    return _core.DelayedFeedbackController(c["k"], scenario.dfs_delay_samples)


@register_controller("lqr-paper", "state feedback u = -K x with the paper's printed LQR gain")
def _lqr_paper(scenario: Scenario) -> Any:
    return _core.StateFeedbackController(scenario.paper_lqr_gain())


@register_controller(
    "lqr", "state feedback u = -K x, K designed on this model from [controllers.lqr] (Q, R)"
)
def _lqr(scenario: Scenario) -> Any:
    return _core.StateFeedbackController(design(scenario).K[0])


@register_controller("pd", "collocated PD, u = -(Kp theta + Kd theta')")
def _pd(scenario: Scenario) -> Any:
    c = scenario.section("controllers")["pd"]
    return _core.PdController(c["kp"], c["kd"])


def make_controller(scenario: Scenario, name: str) -> Any:
    """The C++ controller called ``name`` with the scenario's gains."""
    try:
        factory = CONTROLLERS[name]
    except KeyError:
        raise ScenarioError(
            f"controller must be one of {', '.join(CONTROLLERS)}; got {name!r}"
        ) from None
    return factory(scenario)


@dataclass(frozen=True)
class Trajectory:
    """One simulated run, sampled at the control instants t_k = k / rate.

    Attributes
    ----------
    controller : str
    time : ndarray (N+1,), s
    states : ndarray (N+1, 2 (n+1)), block order [theta, q, theta', q']
    control : ndarray (N+1,), N m; u_k is held over [t_k, t_k+1)
    outputs : ndarray (N+1, 4): hub angle (rad), hub velocity (rad/s), tip deflection (m),
        tip displacement L theta + w(L) (m)
    """

    controller: str
    n_modes: int
    time: np.ndarray
    states: np.ndarray
    control: np.ndarray
    outputs: np.ndarray

    @property
    def theta(self) -> np.ndarray:
        return self.outputs[:, 0]

    @property
    def theta_dot(self) -> np.ndarray:
        return self.outputs[:, 1]

    @property
    def tip_deflection(self) -> np.ndarray:
        return self.outputs[:, 2]

    @property
    def tip_displacement(self) -> np.ndarray:
        return self.outputs[:, 3]

    @property
    def modal(self) -> np.ndarray:
        """Modal coordinates q_1..q_n, (N+1, n)."""
        return self.states[:, 1 : self.n_modes + 1]

    @property
    def rate_hz(self) -> float:
        return float(1.0 / (self.time[1] - self.time[0]))

    def columns(self) -> tuple[list[str], np.ndarray]:
        """CSV columns: t, the states, u, tip_deflection (SI units)."""
        names = ["t", *state_names(self.n_modes), "u", "tip_deflection"]
        table = np.column_stack([self.time, self.states, self.control, self.tip_deflection])
        return names, table


def _options(scenario: Scenario) -> dict[str, Any]:
    sim = scenario.section("simulation")
    return {
        "rate_hz": scenario.rate_hz,
        "duration_s": scenario.duration_s,
        "substeps": scenario.substeps,
        "integrator": scenario.integrator,
        "rtol": sim["cvode_rtol"],
        "atol": sim["cvode_atol"],
        "method": sim["cvode_method"],
    }


def run_many(scenario: Scenario, controllers: Sequence[str]) -> dict[str, Trajectory]:
    """Simulate several controllers on the scenario in one C++ batch (all cores).

    Raises the error of the first run that failed, naming its controller."""
    items = [
        (scenario.model, make_controller(scenario, name), scenario.initial_state)
        for name in controllers
    ]
    result = _core.simulate_batch(items, states=True, **_options(scenario))
    for name, error, kind in zip(controllers, result["errors"], result["error_kinds"], strict=True):
        if kind == "numerical":
            raise NumericalError(f"{name}: {error}")
        if kind == "invalid":
            raise InvalidParameterError(f"{name}: {error}")
        if kind is not None:
            raise FlexarmError(f"{name}: {error}")
    return {
        name: Trajectory(
            name,
            scenario.n_modes,
            result["time"],
            result["states"][i],
            result["control"][i],
            result["outputs"][i],
        )
        for i, name in enumerate(controllers)
    }


def run(scenario: Scenario, controller: str) -> Trajectory:
    """Simulate ``controller`` on the scenario's model from its initial state.

    Raises
    ------
    NumericalError
        If the run diverges; the message names the controller as the scenario calls it.
    """
    try:
        result = _core.simulate(
            scenario.model,
            make_controller(scenario, controller),
            scenario.initial_state,
            **_options(scenario),
        )
    except NumericalError as err:
        raise NumericalError(f"controller {controller}: {err}") from None
    return Trajectory(
        controller,
        scenario.n_modes,
        result["time"],
        result["states"],
        result["control"],
        result["outputs"],
    )
