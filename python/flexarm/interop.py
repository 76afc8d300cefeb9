"""python-control interop: a scenario's plant as a ``control.StateSpace``, and a
``control.StateSpace`` (python-control 0.10 or later) as a scenario's plant
(``model.kind = "statespace"``, :mod:`flexarm.plants.statespace`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from flexarm.config import Scenario, load_scenario
from flexarm.exceptions import InvalidParameterError

__all__ = ["statespace_scenario", "to_statespace"]


def _control() -> Any:
    try:
        import control
    except ImportError:  # pragma: no cover - an optional dependency
        raise InvalidParameterError(
            "this needs python-control (pip install 'control>=0.10')"
        ) from None
    return control


def to_statespace(scenario: Scenario, *, tip_force: bool = False) -> Any:
    """The scenario's plant, linearised at rest, as a ``control.StateSpace`` with named
    states, inputs and outputs (``Scenario.linearization``).

    Parameters
    ----------
    scenario : Scenario
    tip_force : bool
        Also the tip force (N) as a second input, where the plant has one.

    Returns
    -------
    control.StateSpace
        Continuous; inputs ``torque`` (N m) [and ``tip_force``], outputs the plant's channels
        (hub_angle rad, hub_rate rad/s, tip_deflection m, root_strain, tip_acceleration
        m/s^2, tip_displacement m, as it has them).
    """
    control = _control()
    lin = scenario.linearization
    B, D, inputs = lin.B, lin.D, list(lin.inputs)
    if tip_force:
        if lin.E is None:
            raise InvalidParameterError("tip_force: this plant has no tip-force input")
        d_w = np.zeros(len(lin.outputs)) if lin.DE is None else lin.DE
        B = np.column_stack([lin.B, lin.E])
        D = np.column_stack([lin.D, d_w])
        inputs.append("tip_force")
    return control.ss(
        lin.A,
        B,
        lin.C,
        D,
        states=list(lin.states),
        inputs=inputs,
        outputs=list(lin.outputs),
        name=scenario.source,
    )


def statespace_scenario(
    system: Any,
    scenario: Scenario | None = None,
    *,
    outputs: Sequence[str] | None = None,
    inputs: Sequence[str] | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> Scenario:
    """A scenario whose plant is ``system`` (``model.kind = "statespace"``), the other tables
    those of ``scenario`` (default: the paper's).

    Parameters
    ----------
    system : control.StateSpace
        Continuous (dt = 0) or discrete with a sample time (dt > 0, a zero-order hold).
    outputs, inputs : sequence of str, optional
        The flexarm channel of each output and input (default: the system's labels), e.g.
        ``outputs=["hub_angle", "hub_rate", "tip_deflection"]``.
    overrides : mapping, optional
        Dotted-key overrides on top, e.g. ``{"model.statespace.rigid_inertia": 2.1e-3}``
        or an initial state ``{"initial_state.values": [...]}`` (default: at rest).

    Raises
    ------
    ScenarioError
        For a system flexarm cannot run (see :mod:`flexarm.plants.statespace`).
    """
    control = _control()
    if not isinstance(system, control.StateSpace):
        raise InvalidParameterError(
            f"system must be a control.StateSpace, got {type(system).__name__}"
        )
    dt = system.dt
    if dt is True:
        raise InvalidParameterError(
            "system.dt is True (discrete with no sample time): give the sample time in s"
        )
    table = {
        "A": np.asarray(system.A, dtype=float).tolist(),
        "B": np.asarray(system.B, dtype=float).tolist(),
        "C": np.asarray(system.C, dtype=float).tolist(),
        "D": np.asarray(system.D, dtype=float).tolist(),
        "dt": float(dt or 0.0),
        "states": list(system.state_labels),
        "inputs": list(inputs if inputs is not None else system.input_labels),
        "outputs": list(outputs if outputs is not None else system.output_labels),
    }
    base = scenario if scenario is not None else load_scenario()
    # x0 at rest: the base scenario's x0 is a state of its own plant, not of this one
    given = {
        "model.kind": "statespace",
        "model.statespace": table,
        "initial_state.values": [0.0] * int(np.asarray(system.A).shape[0]),
        "initial_state.order": "block",
        **(overrides or {}),
    }
    return base.with_overrides(given)
