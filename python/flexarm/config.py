"""Scenarios: the paper's study as a TOML file, user overrides, validation.

A scenario is the built-in ``scenarios/paper.toml`` with a user file and command-line
overrides merged on top, read into one frozen dataclass per TOML table
(:class:`ScenarioTables`) by the one validator, :func:`flexarm.schema.read_table`. A key the
tables do not have, a value of another type or out of its limits is a
:class:`~flexarm.exceptions.ScenarioError` naming the key, the value and what is allowed. The
``[controllers.*]`` tables are those of the controller modules (:mod:`flexarm.controllers`).
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
from collections.abc import Callable, Mapping
from dataclasses import InitVar, dataclass, field
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from flexarm import _core, controllers
from flexarm.exceptions import ScenarioError
from flexarm.schema import param, read_table, short_repr, table_defaults
from flexarm.signals import (
    ActuatorTable,
    DisturbanceTable,
    NoiseTable,
    ReferenceTable,
    loop_signals,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = [
    "INITIAL_STATE_ORDERS",
    "AnalysisTable",
    "BeamTable",
    "DampingTable",
    "InitialStateTable",
    "ModelTable",
    "Scenario",
    "ScenarioTables",
    "SimulationTable",
    "default_scenario_text",
    "load_scenario",
    "read_state_vector",
    "read_toml",
    "scenario_from_mapping",
    "short_repr",
    "to_block_order",
]

INITIAL_STATE_ORDERS = ("block", "printed", "pairs")
MAX_MODES = _core.limits.MAX_MODES

T = TypeVar("T")


# ---- the tables ---------------------------------------------------------------------------
# Physical checks of [beam] and [model.damping] (lengths > 0, damping ratios in [0, 1), ...)
# live in the C++ model, which names the key; here only the types.


@dataclass(frozen=True)
class BeamTable:
    """``[beam]``: the beam, hub and payload (paper Sec. 2)."""

    length: float = param(0.9, "L, m")
    width: float = param(0.019008, "b, m")
    thickness: float = param(0.0032004, "h, m")
    youngs_modulus: float = param(71e9, "E, N/m^2")
    density: float = param(2710.0, "rho, kg/m^3")
    hub_inertia: float = param(5.8598e-4, "I_h, kg m^2")
    payload_mass: float = param(0.0, "m_p, kg (tip point mass)")
    payload_inertia: float = param(0.0, "J_p, kg m^2 (payload rotary inertia about its centre)")


@dataclass(frozen=True)
class DampingTable:
    """``[model.damping]``: Rayleigh damping D = alpha M + beta K, or modal damping (one
    ratio per flexible mode, the rigid mode undamped; docs/theory.md, Eq. (3.7))."""

    kind: str = param(
        "stiffness_ratio",
        "how the damping is given",
        choices=("stiffness_ratio", "modal_ratios", "rayleigh", "modal"),
    )
    zeta1: float = param(0.01, "damping ratio of flexible mode 1 (stiffness_ratio, modal_ratios)")
    zeta2: float = param(0.01, "damping ratio of flexible mode 2 (modal_ratios)")
    alpha: float = param(0.0, "1/s (rayleigh)")
    beta: float = param(0.0, "s (rayleigh)")
    ratios: tuple[float, ...] = param(
        (0.01,), "damping ratio of each flexible mode, or one for every mode (modal)"
    )


@dataclass(frozen=True)
class ModelTable:
    """``[model]``: the assumed-modes model, and the plant the loop drives with it."""

    kind: str = param(
        "linear",
        "the plant: the paper's linear AMM, or the complete model of docs/theory.md, Sec. 6 "
        "(controllers are designed on the linear model either way)",
        choices=("linear", "nonlinear"),
    )
    gravity: float = param(
        0.0, "g, m/s^2, in the plane of motion (nonlinear only; 0: horizontal plane)", lo=0.0
    )
    n_modes: int = param(2, "clamped-free assumed modes", lo=1, hi=MAX_MODES)
    normalization: str = param(
        "unit_tip", "mode normalisation", choices=("unit_tip", "mass", "classical")
    )
    damping: DampingTable = param(DampingTable, "damping")  # noqa: RUF009 - a dataclasses.field


@dataclass(frozen=True)
class InitialStateTable:
    """``[initial_state]``: x0 as written and how to read it."""

    values: tuple[float, ...] = param((0.0, 0.0, 1e-3, 0.0, 1e-5, 0.0), "x0, SI units")
    order: str = param("block", "block | printed | pairs", choices=INITIAL_STATE_ORDERS)


@dataclass(frozen=True)
class SimulationTable:
    """``[simulation]``: the sampled-data loop."""

    rate_hz: float = param(1000.0, "control and sampling rate, Hz", lo=0.0, lo_open=True)
    duration_s: float = param(2.0, "simulated time, s", lo=0.0, lo_open=True)
    substeps: int = param(1, "RK4 plant steps per control period", lo=1)
    integrator: str = param("rk4", "plant integrator", choices=("rk4", "cvode"))
    cvode_method: str = param("bdf", "CVODE method (cvode only)", choices=("bdf", "adams"))
    cvode_rtol: float = param(1e-8, "CVODE relative tolerance", lo=1e-14, hi=1e-2)
    cvode_atol: float = param(1e-12, "CVODE absolute tolerance, SI units", lo=0.0, lo_open=True)

    def options(self) -> dict[str, Any]:
        """The keyword arguments of ``_core.simulate`` / ``simulate_batch``: the one mapping
        from the scenario to the simulation options."""
        return {
            "rate_hz": self.rate_hz,
            "duration_s": self.duration_s,
            "substeps": self.substeps,
            "integrator": self.integrator,
            "rtol": self.cvode_rtol,
            "atol": self.cvode_atol,
            "method": self.cvode_method,
        }


@dataclass(frozen=True)
class AnalysisTable:
    """``[analysis]``: the definitions of the PSD and the metrics."""

    psd_segment_s: float = param(1.0, "Welch segment length (Hann window), s", lo=0.0, lo_open=True)
    psd_overlap: float = param(0.5, "overlap, a fraction of a segment", lo=0.0, hi=0.95)
    settling_band: float = param(
        0.02, "settling: last time |y - y_inf| > band max |y - y_inf|", lo=1e-6, hi=0.5
    )
    steady_window: float = param(
        0.05, "y_inf: mean over this final fraction of the run", lo=1e-3, hi=0.5
    )


#: The top-level tables but [controllers] (one per controller module).
_TABLES: dict[str, type] = {
    "beam": BeamTable,
    "model": ModelTable,
    "initial_state": InitialStateTable,
    "simulation": SimulationTable,
    "reference": ReferenceTable,
    "disturbance": DisturbanceTable,
    "noise": NoiseTable,
    "actuator": ActuatorTable,
    "analysis": AnalysisTable,
}


@dataclass(frozen=True)
class ScenarioTables:
    """Every table of a scenario, typed and validated.

    ``controllers`` maps a controller's table name (``"dfs"``, ``"lqr_paper"``, ...) to its
    parameters (the dataclass of its module in :mod:`flexarm.controllers`)."""

    beam: BeamTable
    model: ModelTable
    initial_state: InitialStateTable
    simulation: SimulationTable
    reference: ReferenceTable
    disturbance: DisturbanceTable
    noise: NoiseTable
    actuator: ActuatorTable
    controllers: Mapping[str, Any]
    analysis: AnalysisTable


def _controller_tables() -> dict[str, type]:
    return {
        c.table: c.params
        for c in controllers.registry().values()
        if c.table is not None and c.params is not None
    }


def _read_top(name: str, value: Any) -> Any:
    """One of the tables of ``_TABLES``, read and checked."""
    if not isinstance(value, Mapping):
        raise ScenarioError(f"{name} must be a table, got {value!r}")
    return read_table(_TABLES[name], value, name, error=ScenarioError)


def _controller_schema(table: str, schemas: Mapping[str, type]) -> type:
    """The dataclass of ``[controllers.<table>]``. @raises ScenarioError for no such table."""
    if table not in schemas:
        raise ScenarioError(
            f"unknown key 'controllers.{table}' (allowed here: {', '.join(sorted(schemas))})"
        )
    return schemas[table]


def _read_controller(table: str, value: Any, schemas: Mapping[str, type]) -> Any:
    """One controller's table, ``[controllers.<table>]``, read and checked."""
    cls = _controller_schema(table, schemas)
    if not isinstance(value, Mapping):
        raise ScenarioError(f"controllers.{table} must be a table, got {value!r}")
    return read_table(cls, value, f"controllers.{table}", error=ScenarioError)


def _read_controllers(given: Any) -> dict[str, Any]:
    """Every controller's table: those ``given``, in their order, then the defaults."""
    if not isinstance(given, Mapping):
        raise ScenarioError(f"controllers must be a table, got {given!r}")
    schemas = _controller_tables()
    for key in given:  # an unknown table before any value is read
        _controller_schema(key, schemas)
    return {
        table: _read_controller(table, given.get(table, {}), schemas)
        for table in [*given, *(t for t in schemas if t not in given)]
    }


def _check_top_keys(data: Mapping[str, Any]) -> None:
    allowed = [*_TABLES, "controllers"]
    for key in data:
        if key not in allowed:
            raise ScenarioError(f"unknown key '{key}' (allowed here: {', '.join(sorted(allowed))})")


def read_tables(data: Mapping[str, Any]) -> ScenarioTables:
    """The typed tables of a merged scenario tree. @raises ScenarioError naming the key."""
    _check_top_keys(data)
    tables = {name: _read_top(name, data.get(name, {})) for name in _TABLES}
    return ScenarioTables(controllers=_read_controllers(data.get("controllers", {})), **tables)


def _as_data(value: Any) -> Any:
    """A table as TOML-like data (tuples as lists)."""
    if isinstance(value, (int, float, str)):  # most of a table: the cheapest test first
        return value
    if dataclasses.is_dataclass(value):
        return {f.name: _as_data(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {k: _as_data(v) for k, v in value.items()}
    if isinstance(value, tuple):
        return list(value)
    return value


def default_scenario_text() -> str:
    """The built-in paper scenario, as TOML text."""
    return resources.files("flexarm.scenarios").joinpath("paper.toml").read_text("utf-8")


def _default_data() -> dict[str, Any]:
    """paper.toml, plus the defaults of every controller table it does not have."""
    data = tomllib.loads(default_scenario_text())
    tables = data.setdefault("controllers", {})
    for table, cls in _controller_tables().items():
        tables.setdefault(table, table_defaults(cls))
    return data


def _merged(
    base: Mapping[str, Any], override: Mapping[str, Any], prefix: str = ""
) -> dict[str, Any]:
    """``base`` with ``override`` merged on top (both TOML-like trees), copying only the tables
    the override reaches: the others are shared with ``base``, which is left as it was (sweeps
    and studies make thousands of these). Only the shape is checked here: a table given a
    plain value; the values are checked when the tables are read."""
    out = dict(base)
    for key, value in override.items():
        dotted = f"{prefix}{key}"
        if isinstance(base.get(key), dict):
            if not isinstance(value, Mapping):
                raise ScenarioError(f"{dotted} must be a table, got {short_repr(value)}")
            out[key] = _merged(base[key], value, dotted + ".")
        else:
            out[key] = _copy_tree(value) if isinstance(value, Mapping) else value
    return out


# No valid scenario nests tables deeper than this; below it a tree is not copied (it will be
# refused by the validator, which reads only the first level it does not know), so that a
# file nested thousands of levels deep gives its one-line error instead of a RecursionError.
_COPY_DEPTH = 8


def _copy_tree(data: Mapping[str, Any], depth: int = 0) -> dict[str, Any]:
    """A copy of a scenario tree (tables of numbers, strings and lists of numbers): much
    cheaper than copy.deepcopy, which matters in sweeps of thousands of points."""
    if depth >= _COPY_DEPTH:
        return dict(data)
    return {
        k: _copy_tree(v, depth + 1)
        if isinstance(v, Mapping)
        else (list(v) if isinstance(v, list) else v)
        for k, v in data.items()
    }


def _dotted_to_nested(overrides: Mapping[str, Any]) -> dict[str, Any]:
    nested: dict[str, Any] = {}
    for dotted, value in overrides.items():
        node = nested
        *parents, leaf = dotted.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return nested


def to_block_order(values: np.ndarray, order: str, n_modes: int) -> np.ndarray:
    """Map a state vector read in ``order`` to the model's block order.

    Parameters
    ----------
    values : ndarray, shape (2 (n+1),)
        The vector as written.
    order : {'block', 'printed', 'pairs'}
        'block' is [theta, q_1..q_n, theta', q_1'..q_n'] (paper Eq. (7));
        'printed' is [theta, theta', q_1..q_n, q_1'..q_n'];
        'pairs' is [theta, theta', q_1, q_1', ..., q_n, q_n'].
    n_modes : int

    Returns
    -------
    ndarray, shape (2 (n+1),), in block order.
    """
    n = n_modes
    values = np.asarray(values, dtype=float)
    if values.shape != (2 * (n + 1),):
        raise ScenarioError(f"state vector must have {2 * (n + 1)} entries, got {values.size}")
    if order == "block":
        return values.copy()
    out = np.empty_like(values)
    if order == "printed":
        out[0], out[n + 1] = values[0], values[1]
        out[1 : n + 1] = values[2 : n + 2]
        out[n + 2 :] = values[n + 2 :]
    elif order == "pairs":
        out[0], out[n + 1] = values[0], values[1]
        out[1 : n + 1] = values[2::2]
        out[n + 2 :] = values[3::2]
    else:
        raise ScenarioError(f"order must be one of {INITIAL_STATE_ORDERS}, got {order!r}")
    return out


def read_state_vector(
    values: tuple[float, ...] | list[float], order: str, n_modes: int, key: str
) -> np.ndarray:
    """A state-sized vector (x0, a gain) in the model's block order: either written for n_modes
    (2 (n_modes + 1) entries) or the paper's 6 entries for 2 modes, read for 2 modes and then
    extended with zeros for modes 3..n (n_modes > 2) or cut to mode 1 (n_modes = 1: the
    entries of q_2 and q_2' are dropped).

    Raises
    ------
    ScenarioError
        Naming ``key`` for a vector of another length.
    """
    size = 2 * (n_modes + 1)
    if len(values) == size:
        return to_block_order(np.asarray(values, dtype=float), order, n_modes)
    if len(values) != 6:
        paper = " (or the paper's 6, read for 2 modes)" if size != 6 else ""
        raise ScenarioError(
            f"{key} must have 2 (n_modes + 1) = {size} entries{paper}, got {len(values)}"
        )
    two = to_block_order(np.asarray(values, dtype=float), order, 2)
    kept = min(n_modes, 2)
    out = np.zeros(size)
    out[0 : kept + 1] = two[0 : kept + 1]
    out[n_modes + 1 : n_modes + 2 + kept] = two[3 : 4 + kept]
    return out


_MODEL_CACHE: dict[str, _core.AmmModel] = {}
_MODEL_CACHE_SIZE = 256

#: The tables each derived value of a scenario (a cached property) is computed from: a
#: scenario made by :meth:`Scenario.with_overrides` shares those of its base whose tables the
#: overrides did not touch.
_DERIVED_FROM: dict[str, frozenset[str]] = {
    "model": frozenset({"beam", "model"}),
    "nonlinear_model": frozenset({"beam", "model"}),
    "initial_state": frozenset({"initial_state", "model"}),
    "signals": frozenset(
        {"beam", "model", "simulation", "reference", "disturbance", "noise", "actuator"}
    ),
}


@dataclass(frozen=True)
class Scenario:
    """A validated scenario.

    ``tables`` holds the typed tables (read once, at construction); ``data`` is the same
    scenario as a TOML-like tree (what JSON outputs and overrides work on)."""

    data: dict[str, Any] = field(repr=False)
    source: str = "built-in paper scenario"
    #: Given only by :meth:`with_overrides`, which re-reads just the tables it changes.
    tables: ScenarioTables = field(default=None, repr=False, compare=False)  # type: ignore[assignment]
    #: Given only by :meth:`with_overrides`: the scenario it starts from and the tables it
    #: changed (``controllers.<table>`` for a controller's), to share and check the rest.
    derived_from: InitVar[tuple[Scenario, frozenset[str]] | None] = None
    _cache: dict[str, Any] = field(init=False, repr=False, compare=False, default_factory=dict)

    def __post_init__(self, derived_from: tuple[Scenario, frozenset[str]] | None) -> None:
        if self.tables is None:
            tables = read_tables(self.data)
            object.__setattr__(self, "tables", tables)
            object.__setattr__(self, "data", _as_data(tables))  # the values as read (1 -> 1.0)
        touched = None
        if derived_from is not None:
            base, touched = derived_from
            for name, tables_read in _DERIVED_FROM.items():
                if name in base.__dict__ and touched.isdisjoint(tables_read):
                    self.__dict__[name] = base.__dict__[name]  # what cached_property stores
        self._validate(touched)

    # ---- construction -----------------------------------------------------------------
    def with_overrides(self, overrides: Mapping[str, Any], source: str | None = None) -> Scenario:
        """A new scenario with dotted-key overrides, e.g. ``{"model.n_modes": 4}``.

        Only the tables the overrides touch are copied, read and checked again, and only the
        derived values (the model, x0, the signals) that depend on them are computed again
        (sweeps and studies make thousands of these); the rest is shared with this scenario,
        which is immutable."""
        nested = _dotted_to_nested(overrides)
        _check_top_keys(nested)
        data = _merged(self.data, nested)  # new dicts along the overrides' paths only
        parts: dict[str, Any] = {}
        touched: set[str] = set()
        for key, given in nested.items():
            if key == "controllers":
                schemas = _controller_tables()
                for table in given:  # an unknown table before any value is read
                    _controller_schema(table, schemas)
                tables = dict(self.tables.controllers)
                for table in given:
                    tables[table] = _read_controller(table, data[key][table], schemas)
                    data[key][table] = _as_data(tables[table])
                    touched.add(f"controllers.{table}")
                parts[key] = tables
            else:
                parts[key] = _read_top(key, data[key])
                data[key] = _as_data(parts[key])
                touched.add(key)
        return Scenario(
            data,
            source or self.source,
            dataclasses.replace(self.tables, **parts),
            (self, frozenset(touched)),
        )

    def cached(self, key: str, compute: Callable[[], T]) -> T:
        """``compute()`` once per scenario: results derived from the scenario alone (a design,
        an analysis) that several callers need. The scenario is immutable, so they never go
        stale."""
        if key not in self._cache:
            self._cache[key] = compute()
        return self._cache[key]  # type: ignore[no-any-return]

    # ---- typed views ------------------------------------------------------------------
    def section(self, name: str) -> dict[str, Any]:
        """A top-level table as TOML-like data, e.g. ``scenario.section("analysis")``; the
        typed one is ``scenario.tables.<name>``."""
        value = self.data[name]
        assert isinstance(value, dict)
        return value

    @property
    def n_modes(self) -> int:
        return self.tables.model.n_modes

    @property
    def rate_hz(self) -> float:
        return self.tables.simulation.rate_hz

    @property
    def duration_s(self) -> float:
        return self.tables.simulation.duration_s

    @property
    def substeps(self) -> int:
        return self.tables.simulation.substeps

    @property
    def integrator(self) -> str:
        return self.tables.simulation.integrator

    def beam(self) -> _core.BeamParameters:
        beam = _core.BeamParameters()
        for f in dataclasses.fields(BeamTable):
            setattr(beam, f.name, getattr(self.tables.beam, f.name))
        return beam

    def damping(self) -> _core.Damping:
        d = self.tables.model.damping
        if d.kind == "rayleigh":
            return _core.Damping.rayleigh(d.alpha, d.beta)
        if d.kind == "modal_ratios":
            return _core.Damping.modal_ratios(d.zeta1, d.zeta2)
        if d.kind == "modal":
            return _core.Damping.modal(np.asarray(d.ratios, dtype=float))
        return _core.Damping.stiffness_ratio(d.zeta1)

    @cached_property
    def model(self) -> _core.AmmModel:
        """The AMM model of this scenario (built once, and shared by scenarios with the same
        [beam] and [model] tables: the model is immutable)."""
        key = json.dumps([self.data["beam"], self.data["model"]], sort_keys=True)
        model = _MODEL_CACHE.get(key)
        if model is None:
            model = _core.AmmModel(
                self.beam(), self.n_modes, self.tables.model.normalization, self.damping()
            )
            _check_derived(model)
            if len(_MODEL_CACHE) >= _MODEL_CACHE_SIZE:
                _MODEL_CACHE.pop(next(iter(_MODEL_CACHE)))
            _MODEL_CACHE[key] = model
        return model

    @cached_property
    def nonlinear_model(self) -> _core.NonlinearModel:
        """The complete model of the same arm (docs/theory.md, Sec. 6), with [model] gravity."""
        return _core.NonlinearModel.from_linear(self.model, gravity=self.tables.model.gravity)

    @property
    def plant(self) -> _core.AmmModel | _core.NonlinearModel:
        """What the loop drives, by ``model.kind``: the AMM model (linear, the fast step-map
        path) or the nonlinear model (a general plant: stage-by-stage RK4 or CVODE). The one
        place the plant is chosen; the controllers are designed on :attr:`model`."""
        return self.model if self.tables.model.kind == "linear" else self.nonlinear_model

    @cached_property
    def initial_state(self) -> np.ndarray:
        """x0 in the model's block order [theta, q, theta', q']."""
        s = self.tables.initial_state
        return read_state_vector(s.values, s.order, self.n_modes, "initial_state.values")

    @cached_property
    def signals(self) -> dict[str, Any]:
        """The loop's signals from [reference], [disturbance], [noise] and [actuator], as
        ``_core.simulate`` keywords (empty at the defaults: the fast path)."""
        try:
            return loop_signals(self.tables, self.model, self.rate_hz, self.duration_s)
        except ValueError as err:
            raise ScenarioError(f"[reference]: {err}") from None

    def effective(self) -> dict[str, Any]:
        """The values the model actually uses, including those derived from the options (and
        those each controller module derives from its table)."""
        model = self.model
        beam = model.beam
        out: dict[str, Any] = {
            "area_moment_m4": beam.second_moment,
            "beam_mass_kg": beam.beam_mass,
            "beam_inertia_kg_m2": beam.beam_inertia,
            "rayleigh_alpha_per_s": model.rayleigh_alpha,
            "rayleigh_beta_s": model.rayleigh_beta,
            "damping_ratios": model.damping_ratios.tolist(),
            "natural_frequencies_hz": (model.natural_frequencies / (2 * math.pi)).tolist(),
            "initial_state_block_order": self.initial_state.tolist(),
            "state_order": state_names(self.n_modes),
        }
        for c in controllers.registry().values():
            if c.effective is not None:
                out.update(c.effective(self))
        return out

    def to_json(self) -> dict[str, Any]:
        """The scenario as written plus its effective values, for every JSON output."""
        return {"source": self.source, **_copy_tree(self.data), "effective": self.effective()}

    # ---- validation across tables -----------------------------------------------------------
    def _validate(self, touched: frozenset[str] | None = None) -> None:
        """Every check across tables; with ``touched`` (the tables with_overrides changed)
        only those that read one of them: the others held for the scenario it started from.
        The derived values it shares (``_DERIVED_FROM``) are not computed again."""

        def changed(*tables: str) -> bool:
            return touched is None or not touched.isdisjoint(tables)

        sim = self.tables.simulation
        if changed("simulation", "model"):
            try:  # sizes before anything is allocated (docs/limits.md)
                _core.limits.check_run_size(
                    sim.duration_s, sim.rate_hz, float(sim.substeps), 2 * (self.n_modes + 1)
                )
            except ValueError as err:
                raise ScenarioError(f"[simulation]: {err}") from None
        self.initial_state  # noqa: B018 - its length against n_modes
        # a controller's check reads its own table and the plant's (Controller.validate)
        plant = touched is None or any(not t.startswith("controllers.") for t in touched)
        for c in controllers.registry().values():
            if c.validate is not None and (plant or changed(f"controllers.{c.table}")):
                c.validate(self)
        try:
            self.model  # noqa: B018 - physical checks live in the C++ model and _check_derived
        except ValueError as err:
            raise ScenarioError(str(err)) from None
        self.signals  # noqa: B018 - a reference profile its limits cannot realise
        m = self.tables.model
        if m.kind == "linear" and m.gravity != 0.0:
            raise ScenarioError(
                f"model.gravity = {m.gravity:g} m/s^2 needs model.kind = 'nonlinear' (the "
                "linear AMM is the arm in the horizontal plane); set model.kind or gravity = 0"
            )
        if m.kind == "nonlinear" and m.n_modes > _core.NonlinearModel.MAX_MODES:
            raise ScenarioError(
                f"model.n_modes = {m.n_modes} is more than the nonlinear model's "
                f"{_core.NonlinearModel.MAX_MODES} (its fixed-size kernel)"
            )


def _check_derived(model: _core.AmmModel) -> None:
    """Every derived quantity finite, and positive where it must be: a last net under the C++
    range checks of the beam, so that no NaN or zero frequency reaches a result."""
    derived = {
        "natural frequencies": (np.asarray(model.natural_frequencies), True),
        "damping ratios": (np.asarray(model.damping_ratios), False),
        "state matrix A": (np.asarray(model.A), False),
        "input matrix B": (np.asarray(model.B), False),
    }
    for name, (values, positive) in derived.items():
        if not np.all(np.isfinite(values)) or (positive and not np.all(values > 0)):
            raise ScenarioError(
                f"the [beam] and [model] parameters give {name} that are not finite"
                f"{' and > 0' if positive else ''} ({values.ravel()[:4]}); bring them to a "
                "physical range"
            )


def state_names(n_modes: int) -> list[str]:
    """Names of the states in the model's block order."""
    q = [f"q{i + 1}" for i in range(n_modes)]
    return ["theta", *q, "theta_dot", *[f"{name}_dot" for name in q]]


def load_scenario(
    path: str | Path | None = None, overrides: Mapping[str, Any] | None = None
) -> Scenario:
    """The built-in paper scenario, with a TOML file and dotted-key overrides merged on top.

    Raises
    ------
    ScenarioError
        For a file that cannot be read or parsed, an unknown key, a wrong type or a bad value.
    """
    user = read_toml(path) if path is not None else {}
    return scenario_from_mapping(user, str(path) if path is not None else None, overrides)


def read_toml(path: str | Path) -> dict[str, Any]:
    """A TOML file as a dict. @raises ScenarioError if it cannot be read or parsed."""
    try:
        text = Path(path).read_text("utf-8")
    except OSError as err:
        raise ScenarioError(f"cannot read scenario file {path}: {err.strerror}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(f"scenario file {path} is not valid TOML: {err}") from None
    except RecursionError:  # tomllib parses nested inline tables and arrays recursively
        raise ScenarioError(
            f"scenario file {path} nests inline tables or arrays too deeply to read; a "
            "scenario nests at most 3 levels (e.g. model.damping.kind)"
        ) from None


def scenario_from_mapping(
    user: Mapping[str, Any],
    source: str | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> Scenario:
    """The built-in paper scenario with ``user`` (nested tables, as read from TOML) and then
    dotted-key ``overrides`` merged on top."""
    data = _merged(_default_data(), user)
    if overrides:
        data = _merged(data, _dotted_to_nested(overrides))
    return Scenario(data, source or "built-in paper scenario")
