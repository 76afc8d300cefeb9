"""``model.kind = "statespace"``: a plant given by its matrices A, B, C, D, continuous or
discrete, with named channels: in the ``[model.statespace]`` table, in an ``.npz`` file, or
from a ``control.StateSpace`` (:func:`flexarm.interop.statespace_scenario`). It is what an
identified model is, and the AMM's own matrices reproduce the AMM's runs bit for bit.

The input is the hub torque (``torque``), optionally with the tip force (``tip_force``) as a
second column of B; each output is one of the loop's channels (:data:`OUTPUT_NAMES`). The
loop reads a sensor as ``sensors x + sensor_rates x'``; a feed-through D u (an accelerometer)
is realised as ``c x'`` with ``c = D b^T / (b^T b)`` and ``C - c A`` on x, which is exact,
so D may be non-zero only on the tip acceleration. A discrete model (``dt > 0``, a zero-order
hold) runs as its continuous equivalent (the matrix logarithm of the hold, exact at its own
sample time, ``scipy.linalg.logm``), stepped by the loop's RK4 like any linear plant.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from flexarm import _core
from flexarm.exceptions import ScenarioError
from flexarm.plants import PlantKind, PlantModel
from flexarm.plants.linearization import OUTPUT_NAMES, Linearization
from flexarm.schema import param

if TYPE_CHECKING:
    from flexarm.config import Scenario

__all__ = ["PLANT", "StateSpaceTable", "linearization", "loop_plant"]

INPUT_NAMES = ("torque", "tip_force")
_SENSORS = OUTPUT_NAMES[:5]  # _core.SENSORS, in order
_RECORDED = ("hub_angle", "hub_rate", "tip_deflection", "tip_displacement")  # _core outputs


@dataclass(frozen=True)
class StateSpaceTable:
    """``[model.statespace]``: the plant x' = A x + B u, y = C x + D u (model.kind =
    'statespace'), inline or from ``file``."""

    file: str = param(
        "",
        "an .npz file with arrays A, B, C, D (and dt; optionally the string arrays states, "
        "inputs, outputs), relative to the scenario file; '' to give the matrices here",
    )
    A: tuple[tuple[float, ...], ...] = param((), "n x n state matrix, SI units")
    B: tuple[tuple[float, ...], ...] = param((), "n x m: one column per input")
    C: tuple[tuple[float, ...], ...] = param((), "p x n: one row per output")
    D: tuple[tuple[float, ...], ...] = param((), "p x m feed-through (empty: zero)")
    dt: float = param(
        0.0, "sample time of a discrete model (zero-order hold), s; 0: continuous", lo=0.0
    )
    states: tuple[str, ...] = param((), "the n state names (empty: x1..xn)")
    inputs: tuple[str, ...] = param(("torque",), "the m input names", choices=INPUT_NAMES)
    outputs: tuple[str, ...] = param(
        (), "the p output names, one per row of C", choices=OUTPUT_NAMES
    )
    positions: int = param(
        0,
        "n/2 when x = [theta, q_1..q_n, theta', q_1'..q_n'] (the AMM's block order, which the "
        "paper's LQR weights and x0 readings use); 0: another state basis",
        lo=0,
    )
    rigid_inertia: float = param(
        0.0,
        "J of the rigid arm about the hub, kg m^2 (feed-forward, move limits); 0: unknown",
        lo=0.0,
    )


def _matrix(key: str, value: Any) -> np.ndarray:
    a = np.array(value, dtype=float) if len(value) else np.zeros((0, 0))
    if a.ndim != 2:
        raise ScenarioError(
            f"{key} must be a matrix (a list of rows of equal length), got shape {a.shape}"
        )
    if not np.all(np.isfinite(a)):
        raise ScenarioError(f"{key} must be finite")
    return a


def _names(key: str, value: Any) -> tuple[str, ...]:
    names = np.asarray(value)
    if names.ndim != 1 or names.dtype.kind not in "US":
        raise ScenarioError(
            f"{key} must be a 1-D array of strings, got {names.dtype} {names.shape}"
        )
    return tuple(str(v) for v in names)


def _read_file(path: Path) -> dict[str, Any]:
    try:
        with np.load(path, allow_pickle=False) as f:
            arrays = {k: f[k] for k in f.files}
    except (OSError, ValueError) as err:
        raise ScenarioError(f"model.statespace.file: cannot read {path}: {err}") from None
    out: dict[str, Any] = {}
    for key in ("A", "B", "C", "D"):
        if key in arrays:
            out[key] = arrays[key]
    missing = [k for k in ("A", "B", "C") if k not in out]
    if missing:
        raise ScenarioError(f"model.statespace.file {path} has no array {', '.join(missing)}")
    if "dt" in arrays:
        out["dt"] = float(np.asarray(arrays["dt"]).reshape(()))
    for key in ("states", "inputs", "outputs"):
        if key in arrays:
            out[key] = _names(f"model.statespace.file {path}: {key}", arrays[key])
    unknown = sorted(set(arrays) - {"A", "B", "C", "D", "dt", "states", "inputs", "outputs"})
    if unknown:
        raise ScenarioError(
            f"model.statespace.file {path} has arrays {unknown} flexarm does not read "
            "(allowed: A, B, C, D, dt, states, inputs, outputs)"
        )
    return out


def _given(scenario: Scenario) -> dict[str, Any]:
    """The table's matrices and names, from the file where one is given (the file's arrays
    replace the table's)."""
    t: StateSpaceTable = scenario.tables.model.statespace
    given: dict[str, Any] = {
        "A": _matrix("model.statespace.A", t.A),
        "B": _matrix("model.statespace.B", t.B),
        "C": _matrix("model.statespace.C", t.C),
        "D": _matrix("model.statespace.D", t.D),
        "dt": t.dt,
        "states": t.states,
        "inputs": t.inputs,
        "outputs": t.outputs,
    }
    if t.file:
        path = Path(t.file)
        if not path.is_absolute() and Path(scenario.source).is_file():
            path = Path(scenario.source).parent / path
        for key, value in _read_file(path).items():
            given[key] = _matrix(f"model.statespace.file: {key}", value) if key in "ABCD" else value
        for key in ("inputs", "outputs"):
            bad = [
                v for v in given[key] if v not in (INPUT_NAMES if key == "inputs" else OUTPUT_NAMES)
            ]
            if bad:
                allowed = ", ".join(INPUT_NAMES if key == "inputs" else OUTPUT_NAMES)
                raise ScenarioError(
                    f"model.statespace.file: {key} entries must be among {allowed}; got {bad[0]!r}"
                )
    return given


def _checked(scenario: Scenario) -> dict[str, Any]:
    g = _given(scenario)
    A, B, C, D = g["A"], g["B"], g["C"], g["D"]
    n = A.shape[0]
    limit = _core.limits.MAX_STATES
    if n < 1 or A.shape != (n, n):
        raise ScenarioError(
            f"model.statespace.A must be square with n >= 1 rows, got shape {A.shape}"
        )
    if n > limit:
        raise ScenarioError(f"model.statespace.A must have at most {limit} states, got {n}")
    inputs, outputs = tuple(g["inputs"]), tuple(g["outputs"])
    if inputs[:1] != ("torque",) or len(set(inputs)) != len(inputs):
        raise ScenarioError(
            "model.statespace.inputs must be ['torque'] or ['torque', 'tip_force'], got "
            f"{list(inputs)}"
        )
    if B.shape != (n, len(inputs)):
        raise ScenarioError(
            f"model.statespace.B must be {n} x {len(inputs)} (states x inputs "
            f"{list(inputs)}), got {B.shape}"
        )
    if not outputs or len(set(outputs)) != len(outputs):
        raise ScenarioError(
            f"model.statespace.outputs must name each row of C once, got {list(outputs)}"
        )
    if C.shape != (len(outputs), n):
        raise ScenarioError(
            f"model.statespace.C must be {len(outputs)} x {n} (outputs {list(outputs)} x "
            f"states), got {C.shape}"
        )
    if D.size == 0:
        D = np.zeros((len(outputs), len(inputs)))
    if D.shape != (len(outputs), len(inputs)):
        raise ScenarioError(
            f"model.statespace.D must be {len(outputs)} x {len(inputs)} (outputs x inputs) or "
            f"empty, got {D.shape}"
        )
    for i, name in enumerate(outputs):
        if name != "tip_acceleration" and np.any(D[i] != 0.0):
            raise ScenarioError(
                f"model.statespace.D: the output {name!r} has a feed-through {D[i].tolist()}; "
                "only tip_acceleration may (the loop reads the others from the state)"
            )
    for name in ("hub_angle", "hub_rate"):
        if name not in outputs:
            raise ScenarioError(
                f"model.statespace.outputs must include {name!r} (every law and metric reads "
                f"the hub), got {list(outputs)}"
            )
    states = tuple(g["states"]) or tuple(f"x{i + 1}" for i in range(n))
    if len(states) != n:
        raise ScenarioError(f"model.statespace.states must name the {n} states, got {len(states)}")
    dt = float(g["dt"])
    if dt > 0.0:
        A, B = _continuous(A, B, dt)
    return {"A": A, "B": B, "C": C, "D": D, "states": states, "inputs": inputs, "outputs": outputs}


def _continuous(Ad: np.ndarray, Bd: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The continuous (A, B) whose zero-order hold over dt is (Ad, Bd): the matrix logarithm
    of [[Ad, Bd], [0, I]] / dt. @raises ScenarioError where no real logarithm exists."""
    from scipy.linalg import logm

    n, m = Bd.shape
    M = np.block([[Ad, Bd], [np.zeros((m, n)), np.eye(m)]])
    lam = np.linalg.eigvals(Ad)
    if np.any(np.abs(lam) < 1e-12) or np.any((np.abs(lam.imag) < 1e-12) & (lam.real < 0)):
        raise ScenarioError(
            "model.statespace: the discrete A has an eigenvalue at 0 or on the negative real "
            "axis, so no continuous model holds to it; give the continuous model (dt = 0)"
        )
    L = logm(M) / dt
    if np.iscomplexobj(L):
        if np.max(np.abs(L.imag)) > 1e-8 * max(1.0, float(np.max(np.abs(L.real)))):
            raise ScenarioError(
                "model.statespace: the discrete model has no real continuous equivalent"
            )
        L = L.real
    return L[:n, :n].copy(), L[:n, n:].copy()


def _rate_readout(
    c: np.ndarray, d: np.ndarray, A: np.ndarray, B: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The row pair (s, r) that reads c x + d u as s x + r x' with x' = A x + B u: r the
    least-norm solution of r B = d, s = c - r A (exact where d lies in the row space of B)."""
    if np.all(d == 0.0):
        return c, np.zeros_like(c)
    r = np.linalg.lstsq(B.T, d, rcond=None)[0]
    if np.abs(r @ B - d).max() > 1e-12 * np.abs(d).max():
        raise ScenarioError(
            f"model.statespace.D: the tip acceleration's feed-through {d.tolist()} is not that "
            "of any read-out of x' (r B = D has no solution: B's columns are dependent)"
        )
    return c - r @ A, r


def linearization(scenario: Scenario) -> Linearization:
    c = _checked(scenario)
    t: StateSpaceTable = scenario.tables.model.statespace
    n = c["A"].shape[0]
    positions = t.positions
    if positions and 2 * positions != n:
        raise ScenarioError(
            f"model.statespace.positions must be n / 2 = {n / 2:g} or 0, got {positions}"
        )
    block = positions >= 2
    tip_force = "tip_force" in c["inputs"]
    return Linearization(
        c["A"],
        c["B"][:, :1],
        c["C"],
        c["D"][:, :1],
        c["states"],
        ("torque",),
        c["outputs"],
        E=c["B"][:, 1] if tip_force else None,
        DE=c["D"][:, 1] if tip_force else None,
        hub_angle_index=0 if block else None,
        hub_velocity_index=positions if block else None,
        n_modes=positions - 1 if block else None,
        rigid_inertia=t.rigid_inertia if t.rigid_inertia > 0.0 else None,
    )


def loop_plant(lin: Linearization) -> Any:
    """The ``_core.LinearPlant`` the loop steps: the outputs and sensors placed by name."""
    n = lin.n_states
    b = lin.B[:, 0]
    e = lin.E if lin.E is not None else np.zeros(n)
    B = np.column_stack([b, e])  # x' = A x + b u + e w, which the x' read-out sees
    D = np.column_stack([lin.D[:, 0], np.zeros(len(lin.outputs)) if lin.DE is None else lin.DE])
    sensors = np.zeros((5, n))
    rates = np.zeros((5, n))
    outputs = np.zeros((4, n))
    for i, name in enumerate(lin.outputs):
        s, r = _rate_readout(lin.C[i], D[i], lin.A, B)
        if name in _SENSORS:
            sensors[_SENSORS.index(name)], rates[_SENSORS.index(name)] = s, r
        if name in _RECORDED:
            outputs[_RECORDED.index(name)] = lin.C[i]
    hub = lin.hub_angle_index if lin.hub_angle_index is not None else 0
    rate = lin.hub_velocity_index if lin.hub_velocity_index is not None else min(1, n - 1)
    try:
        return _core.LinearPlant(lin.A, b, e, outputs, sensors, rates, hub, rate)
    except ValueError as err:
        raise ScenarioError(f"model.statespace: {err}") from None


def _build(scenario: Scenario) -> PlantModel:
    lin = linearization(scenario)
    source = scenario.tables.model.statespace.file or "[model.statespace]"
    return PlantModel(
        "statespace",
        loop_plant(lin),
        lambda: lin,
        True,
        None,
        f"a state-space plant of {lin.n_states} states ({source})",
    )


PLANT = PlantKind(
    "statespace",
    "a linear plant given by A, B, C, D ([model.statespace], an .npz file, or control.StateSpace)",
    _build,
    order=2,
)
