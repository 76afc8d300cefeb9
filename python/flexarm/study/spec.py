"""A study file: a scenario with a ``[study]`` table, an ``[uncertainty]`` table and,
optionally, a ``[sweep.grid]`` (the same grid as a sweep file), read into a
:class:`StudySpec`; and the runs it defines, drawn reproducibly.

::

    [study]
    controllers = ["dfs", "pd", "lqr"]   # every run is simulated with each of them
    target = { settling_time_s = 1.0, residual = 1e-4 }   # upper limits (optional)

    [uncertainty]
    samples = 500                        # Monte Carlo draws (per grid point)
    seed = 1
    [uncertainty.parameters]
    "beam.payload_mass" = { distribution = "uniform", low = 0.0, high = 0.05 }
    "beam.youngs_modulus" = { distribution = "normal", mean = 71e9, std = 3e9 }
    "model.damping.zeta1" = { distribution = "lognormal", median = 0.01, sigma = 0.3 }
    "noise.seed" = { values = [1, 2, 3] }

The runs are every combination of controller, grid point and sample; run ``i`` has the same
parameters whichever engine runs it, because they are drawn here, once, and shipped as arrays.
Docs: docs/studies.md.
"""

from __future__ import annotations

import itertools
import math
import zlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from flexarm import _core, controllers
from flexarm.config import Scenario, read_toml, scenario_from_mapping, short_repr
from flexarm.exceptions import ScenarioError
from flexarm.schema import check_choice, check_number
from flexarm.sweep import SWEEPABLE

__all__ = ["DISTRIBUTIONS", "METRICS", "TARGET_METRICS", "StudySpec", "load_study"]

E = ScenarioError

#: ``distribution`` of an uncertain parameter -> the keys it reads.
DISTRIBUTIONS: dict[str, tuple[str, ...]] = {
    "normal": ("mean", "std"),
    "uniform": ("low", "high"),
    "lognormal": ("median", "sigma"),  # log(x) ~ N(log(median), sigma^2)
}

#: The metrics of every run (simulate_batch_metrics), with their units.
METRICS: dict[str, str] = {
    "settling_time_s": "s",
    "tip_peak": "m",
    "tip_rms": "m",
    "torque_peak": "N m",
    "residual": "m",
}

#: Metrics a target may bound from above.
TARGET_METRICS = tuple(METRICS)

#: Tables whose keys may be uncertain: those a sweep may vary (docs/studies.md).
_VARIABLE_TABLES = SWEEPABLE


@dataclass(frozen=True)
class Distribution:
    """One uncertain parameter: ``kind`` in DISTRIBUTIONS or "values" (drawn uniformly from
    ``values``)."""

    key: str
    kind: str
    args: tuple[float, ...]

    def draw(self, seed: int, size: int) -> np.ndarray:
        """``size`` draws from this parameter's own stream: PCG64 seeded with (seed, a CRC of
        the key), so adding a parameter does not change the draws of the others."""
        rng = np.random.Generator(np.random.PCG64([seed, zlib.crc32(self.key.encode())]))
        with np.errstate(over="ignore", invalid="ignore"):  # refused below, by name
            if self.kind == "normal":
                mean, std = self.args
                out = mean + std * rng.standard_normal(size)
            elif self.kind == "uniform":
                low, high = self.args
                u = rng.random(size)
                if math.isfinite(high - low):
                    out = low + (high - low) * u
                else:  # a range wider than the largest double: the same draws, no overflow
                    out = low * (1.0 - u) + high * u
            elif self.kind == "lognormal":
                median, sigma = self.args
                out = median * np.exp(sigma * rng.standard_normal(size))
            else:
                out = np.asarray(self.args, dtype=float)[rng.integers(0, len(self.args), size)]
        if not np.all(np.isfinite(out)):
            bad = out[~np.isfinite(out)][0]
            raise ScenarioError(
                f"uncertainty.parameters.{self.key}: the {self.kind} distribution with "
                f"{', '.join(f'{a:g}' for a in self.args)} draws {bad} (beyond the largest "
                "double); narrow it"
            )
        return out


@dataclass(frozen=True)
class StudySpec:
    """A study: the base scenario (its TOML data, shipped to every worker), the controllers,
    the grid, the uncertain parameters and the target."""

    data: dict[str, Any]
    source: str
    controllers: tuple[str, ...]
    grid: dict[str, list[float]]
    uncertain: tuple[Distribution, ...]
    samples: int
    seed: int
    target: dict[str, float]

    @property
    def base(self) -> Scenario:
        return scenario_from_mapping(self.data, self.source)

    @property
    def parameters(self) -> list[str]:
        """The varied keys: the grid's, then the uncertain ones."""
        return [*self.grid, *(d.key for d in self.uncertain)]

    @property
    def grid_points(self) -> int:
        return math.prod(len(v) for v in self.grid.values())

    @property
    def size(self) -> int:
        """Runs: controllers x grid points x samples."""
        return len(self.controllers) * self.grid_points * self.samples

    def draws(self) -> np.ndarray:
        """The uncertain parameters of each sample, (samples, len(uncertain))."""
        columns = [d.draw(self.seed, self.samples) for d in self.uncertain]
        return np.column_stack(columns) if columns else np.zeros((self.samples, 0))

    def runs(self) -> tuple[np.ndarray, np.ndarray]:
        """Every run's controller index (R,) and parameters (R, len(parameters)), run id
        = row: by grid point, then sample, then controller (the controllers of one sample are
        neighbours, so that a chunk builds their plant once)."""
        points = np.array(list(itertools.product(*self.grid.values())), dtype=float)
        points = points.reshape(self.grid_points, len(self.grid))
        draws = self.draws()
        cases = np.hstack(
            [np.repeat(points, self.samples, axis=0), np.tile(draws, (self.grid_points, 1))]
        )
        k = len(self.controllers)
        controller = np.tile(np.arange(k), cases.shape[0])
        return controller, np.repeat(cases, k, axis=0)


def _distribution(key: str, value: Any) -> Distribution:
    name = f"uncertainty.parameters.{key}"
    if key.split(".")[0] not in _VARIABLE_TABLES:
        raise ScenarioError(
            f"{name}: only keys of {', '.join(_VARIABLE_TABLES)} can be uncertain (the "
            "simulation and analysis settings are common to the whole study)"
        )
    if not isinstance(value, Mapping):
        raise ScenarioError(
            f"{name} must be a table {{distribution = ..., ...}} or {{values = [...]}}, "
            f"got {short_repr(value)}"
        )
    if "values" in value:
        values = value["values"]
        if set(value) != {"values"} or not isinstance(values, list) or not values:
            raise ScenarioError(
                f"{name} must be {{values = [non-empty list]}}, got {short_repr(value)}"
            )
        return Distribution(
            key, "values", tuple(check_number(f"{name}.values", v, error=E) for v in values)
        )
    kind = check_choice(
        f"{name}.distribution", value.get("distribution"), list(DISTRIBUTIONS), error=E
    )
    keys = DISTRIBUTIONS[kind]
    unknown = set(value) - {"distribution", *keys}
    if unknown or any(k not in value for k in keys):
        raise ScenarioError(
            f"{name}: a {kind} distribution takes exactly {', '.join(keys)}, got "
            f"{', '.join(sorted(set(value) - {'distribution'}))}"
        )
    args = [check_number(f"{name}.{k}", value[k], error=E) for k in keys]
    if kind == "normal":
        check_number(f"{name}.std", args[1], lo=0.0, error=E)
    elif kind == "uniform" and not args[1] >= args[0]:
        raise ScenarioError(f"{name}.high must be >= low ({args[0]:g}), got {args[1]:g}")
    elif kind == "lognormal":
        check_number(f"{name}.median", args[0], lo=0.0, lo_open=True, error=E)
        check_number(f"{name}.sigma", args[1], lo=0.0, error=E)
    return Distribution(key, kind, tuple(args))


def _unknown(table: str, given: Mapping[str, Any], allowed: tuple[str, ...]) -> None:
    unknown = sorted(set(given) - set(allowed))
    if unknown:
        raise ScenarioError(f"unknown key '{table}.{unknown[0]}' (allowed: {', '.join(allowed)})")


def load_study(path: str | Path, overrides: Mapping[str, Any] | None = None) -> StudySpec:
    """Read a study file and check it whole (every key, and the base scenario with the first
    value of each parameter) before anything runs. ``overrides`` (dotted keys, as ``--set``
    gives them) change its base scenario, under the grid and the uncertain parameters.

    Raises
    ------
    ScenarioError
        Naming the bad key, the value and what is allowed.
    """
    from flexarm.sweep import _grid_values  # the sweep file's grid, as it reads it

    data = read_toml(path)
    study = data.pop("study", None)
    uncertainty = data.pop("uncertainty", None)
    sweep = data.pop("sweep", {})
    if not isinstance(study, Mapping):
        raise ScenarioError(f"study file {path} needs a [study] table")
    if not isinstance(uncertainty, Mapping):
        raise ScenarioError(f"study file {path} needs an [uncertainty] table")
    _unknown("study", study, ("controllers", "target"))
    _unknown("uncertainty", uncertainty, ("samples", "seed", "parameters"))
    if not isinstance(sweep, Mapping):
        raise ScenarioError(f"sweep must be a table, got {short_repr(sweep)}")
    _unknown("sweep", sweep, ("grid",))

    names = study.get("controllers")
    if not isinstance(names, list) or not names:
        raise ScenarioError(f"study.controllers must be a non-empty list, got {short_repr(names)}")
    chosen = tuple(
        check_choice("study.controllers", n, list(controllers.registry()), error=E) for n in names
    )
    target = study.get("target", {})
    if not isinstance(target, Mapping):
        raise ScenarioError(f"study.target must be a table, got {short_repr(target)}")
    _unknown("study.target", target, TARGET_METRICS)
    limits = {k: check_number(f"study.target.{k}", v, lo=0.0, error=E) for k, v in target.items()}

    samples = check_number(
        "uncertainty.samples", uncertainty.get("samples", 1), integer=True, lo=1, error=E
    )
    seed = check_number("uncertainty.seed", uncertainty.get("seed", 0), integer=True, lo=0, error=E)
    params = uncertainty.get("parameters", {})
    if not isinstance(params, Mapping):
        raise ScenarioError(f"uncertainty.parameters must be a table, got {short_repr(params)}")
    uncertain = tuple(_distribution(k, v) for k, v in params.items())
    grid_table = sweep.get("grid", {})
    if not isinstance(grid_table, Mapping):
        raise ScenarioError(f"sweep.grid must be a table, got {short_repr(grid_table)}")
    grid = {key: _grid_values(key, value) for key, value in grid_table.items()}
    both = set(grid) & {d.key for d in uncertain}
    if both:
        raise ScenarioError(f"'{sorted(both)[0]}' is both in sweep.grid and uncertain: choose one")

    base = scenario_from_mapping(data, str(path), overrides)
    spec = StudySpec(base.data, str(path), chosen, grid, uncertain, int(samples), int(seed), limits)
    _check_runs(base, spec.size)
    first = {
        **{k: v[0] for k, v in grid.items()},
        **{d.key: d.draw(spec.seed, 1)[0] for d in uncertain},
    }
    base.with_overrides(typed_overrides(base, first))  # every key exists, with a usable type
    return spec


def _check_runs(base: Scenario, runs: int) -> None:
    """The study's runs and the samples they simulate against the sweep limits
    (docs/limits.md), before anything runs."""
    limits = _core.limits
    samples = runs * (base.duration_s * base.rate_hz + 1)
    if runs > limits.MAX_SWEEP_POINTS or samples > limits.MAX_SWEEP_SAMPLES:
        raise ScenarioError(
            f"the study has {runs:.4g} runs of {base.duration_s * base.rate_hz + 1:.4g} samples;"
            f" the limits are {limits.MAX_SWEEP_POINTS:g} runs and "
            f"{limits.MAX_SWEEP_SAMPLES:g} samples (docs/limits.md): fewer samples, grid points "
            "or controllers, or a shorter duration"
        )


def parameter_types(base: Scenario, keys: Sequence[str]) -> list[Callable[[float], Any]]:
    """How each key's drawn value becomes its scenario value: ``round`` (the nearest integer)
    for an integer key (noise.seed, model.n_modes), ``float`` for the others."""
    out: list[Callable[[float], Any]] = []
    for key in keys:
        node: Any = base.data
        for part in key.split("."):
            node = node.get(part) if isinstance(node, Mapping) else None
        integer = isinstance(node, int) and not isinstance(node, bool)
        out.append(_nearest_integer if integer else float)
    return out


def _nearest_integer(value: float) -> Any:
    """``round(value)``; a value that is not finite stays as it is, for the key's check to
    refuse with its name (``round(inf)`` raises OverflowError)."""
    return round(value) if math.isfinite(value) else value


def typed_overrides(base: Scenario, values: Mapping[str, float]) -> dict[str, Any]:
    """Dotted overrides with each value in its key's type (:func:`parameter_types`)."""
    types = parameter_types(base, list(values))
    return {key: t(v) for (key, v), t in zip(values.items(), types, strict=True)}
