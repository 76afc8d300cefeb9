"""Parameter sweeps: a grid of scenario overrides, simulated in one C++ batch on all cores,
with the metrics of every point computed on the stacked trajectories at once.

A sweep file is a scenario file with a [sweep] table::

    [sweep]
    controller = "dfs"
    [sweep.grid]
    "controllers.dfs.k" = [10.0, 30.0, 55.0]
    "controllers.dfs.tau_s" = { start = 0.001, stop = 0.01, num = 10 }

Every combination of the grid's values is one point (here 3 x 10 = 30).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from flexarm import _core, controllers
from flexarm.analysis.metrics import settling_batch
from flexarm.analysis.psd import Spectrum, psd, psd_peaks, reduction_db
from flexarm.config import Scenario, read_toml, scenario_from_mapping, short_repr
from flexarm.exceptions import FlexarmError, ScenarioError
from flexarm.schema import check_choice, check_number
from flexarm.simulation import call_interruptibly, make_controller, options

__all__ = ["SweepSpec", "load_sweep", "run_sweep"]

#: Points simulated per C++ batch at most; fewer when their trajectories would pass the
#: memory limit (docs/limits.md).
CHUNK = 2000
_LIMITS = _core.limits

METRIC_COLUMNS = (
    "hub_angle_settling_time_s",
    "hub_angle_steady_state",
    "tip_deflection_settling_time_s",
    "tip_deflection_peak_abs",
    "control_max_abs",
    "control_rms",
)


@dataclass(frozen=True)
class SweepSpec:
    base: Scenario
    controller: str
    grid: dict[str, list[float]]

    @property
    def size(self) -> int:
        return math.prod(len(v) for v in self.grid.values())

    def points(self) -> Iterator[dict[str, float]]:
        keys = list(self.grid)
        for values in itertools.product(*(self.grid[k] for k in keys)):
            yield dict(zip(keys, values, strict=True))


#: Tables a sweep may vary. The [simulation] and [analysis] tables are common to the whole
#: batch (one time base, one set of metric definitions), so the grid cannot vary them.
SWEEPABLE = (
    "beam",
    "model",
    "initial_state",
    "controllers",
    "reference",
    "disturbance",
    "noise",
    "actuator",
)

E = ScenarioError  # the error class of every check of a sweep file


def _is_number(v: object) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _grid_values(key: str, value: Any) -> list[float]:
    if key.split(".")[0] not in SWEEPABLE:
        raise ScenarioError(
            f"sweep.grid cannot vary '{key}': only keys of {', '.join(SWEEPABLE)} (the "
            "simulation and analysis settings are common to the whole sweep)"
        )
    if isinstance(value, list) and value and all(_is_number(v) for v in value):
        return list(value)
    if isinstance(value, Mapping) and set(value) == {"start", "stop", "num"}:
        num = check_number(f"sweep.grid.{key}.num", value["num"], integer=True, lo=1, error=E)
        if num > _LIMITS.MAX_SWEEP_POINTS:
            raise ScenarioError(
                f"sweep.grid.{key}.num = {num} points would need {_points_memory(num)} for the "
                f"results; the limit is {_LIMITS.MAX_SWEEP_POINTS:g} points (docs/limits.md)"
            )
        start, stop = (
            check_number(f"sweep.grid.{key}.{end}", value[end], error=E)
            for end in ("start", "stop")
        )
        return [float(v) for v in np.linspace(start, stop, num)]
    raise ScenarioError(
        f"sweep.grid.{key} must be a non-empty list of numbers or a table "
        f"{{start, stop, num}}, got {short_repr(value)}"
    )


def load_sweep(path: str | Path) -> SweepSpec:
    """Read a sweep file. @raises ScenarioError naming the bad key."""
    data = read_toml(path)
    sweep = data.pop("sweep", None)
    if not isinstance(sweep, Mapping):
        raise ScenarioError(f"sweep file {path} needs a [sweep] table")
    unknown = set(sweep) - {"controller", "grid"}
    if unknown:
        raise ScenarioError(f"unknown key 'sweep.{sorted(unknown)[0]}' (allowed: controller, grid)")
    controller = check_choice(
        "sweep.controller", sweep.get("controller"), list(controllers.registry()), error=E
    )
    grid_table = sweep.get("grid")
    if not isinstance(grid_table, Mapping) or not grid_table:
        raise ScenarioError("sweep.grid must be a table with at least one parameter")
    base = scenario_from_mapping(data, str(path))
    grid = {key: _grid_values(key, value) for key, value in grid_table.items()}
    _check_size(base, grid)
    base.with_overrides({key: values[0] for key, values in grid.items()})  # keys and types
    return SweepSpec(base, controller, grid)


#: Results kept per point (a dict of about 15 floats and strings), bytes: for messages.
_ROW_BYTES = 1500


def _points_memory(points: float) -> str:
    return str(_LIMITS.format_bytes(points * _ROW_BYTES))


def _check_size(base: Scenario, grid: Mapping[str, list[float]]) -> None:
    """The grid's points (the product of its axes) and the samples they simulate, against the
    limits, before any point is built."""
    points = math.prod(len(v) for v in grid.values())
    axes = " x ".join(str(len(v)) for v in grid.values())
    if points > _LIMITS.MAX_SWEEP_POINTS:
        raise ScenarioError(
            f"the sweep grid has {axes} = {points:.4g} points and would need "
            f"{_points_memory(points)} for the results alone; the limit is "
            f"{_LIMITS.MAX_SWEEP_POINTS:g} points (docs/limits.md)"
        )
    samples = points * (base.duration_s * base.rate_hz + 1)
    if samples > _LIMITS.MAX_SWEEP_SAMPLES:
        raise ScenarioError(
            f"the sweep simulates {points} points x {base.duration_s * base.rate_hz + 1:.4g} "
            f"samples = {samples:.4g} samples; the limit is {_LIMITS.MAX_SWEEP_SAMPLES:g} "
            "(docs/limits.md): fewer points or a shorter duration"
        )


def _chunk_size(spec: SweepSpec) -> int:
    """Points per C++ batch: CHUNK, or fewer so that the batch's trajectories (counted as the
    C++ check counts them, with the states of the largest model in the grid) fit the memory
    limit."""
    n_modes = max([spec.base.n_modes, *map(int, spec.grid.get("model.n_modes", []))])
    samples = spec.base.duration_s * spec.base.rate_hz + 1
    per_point = _LIMITS.trajectory_bytes(samples, 2 * (n_modes + 1))
    # each point may bring its open-loop reference run into the same batch
    return max(1, min(CHUNK, int(_LIMITS.MAX_TRAJECTORY_BYTES // (2 * per_point))))


def _open_loop_key(scenario: Scenario) -> str:
    """Points with the same key share one open-loop reference run."""
    return repr([scenario.data["beam"], scenario.data["model"], scenario.data["initial_state"]])


def run_sweep(
    spec: SweepSpec,
    progress: Callable[[int, int], None] = lambda done, total: None,
    threads: int = 0,
) -> list[dict[str, Any]]:
    """Simulate every grid point; one row (dict) per point with its parameters, the metrics
    of METRIC_COLUMNS, reduction_db_mode<i> at the open-loop modal peaks and ``error`` (None,
    or why the point could not be run)."""
    analysis = spec.base.tables.analysis
    rows: list[dict[str, Any]] = []
    points = spec.points()
    chunk_size = _chunk_size(spec)
    done = 0
    open_loop: dict[str, tuple[Spectrum, np.ndarray]] = {}
    while True:
        chunk = list(itertools.islice(points, chunk_size))
        if not chunk:
            break
        items: list[tuple[Any, ...]] = []
        index: list[int | None] = []
        refs: list[str | None] = []  # each point's open-loop reference
        chunk_rows = []
        for point in chunk:
            row: dict[str, Any] = dict(point)
            row["error"] = None
            try:
                scenario = spec.base.with_overrides(point)
                signals = scenario.signals  # a point's reference, noise, ... (empty by default)
                items.append(
                    (
                        scenario.plant,
                        make_controller(scenario, spec.controller),
                        scenario.initial_state,
                    )
                    + ((signals,) if signals else ())
                )
                index.append(len(items) - 1)
                refs.append(_open_loop_key(scenario))
            except (FlexarmError, ValueError) as err:
                row["error"] = str(err)
                index.append(None)
                refs.append(None)
            chunk_rows.append(row)
        # open-loop references, one per distinct model and initial state
        pending: dict[str, int] = {}
        for i, key in zip(index, refs, strict=True):
            if key is not None and key not in open_loop and key not in pending:
                model, _, x0 = items[i][:3]  # type: ignore[index]
                items.append((model, _core.OpenLoop(), x0))
                pending[key] = len(items) - 1
        result = call_interruptibly(
            "sweep", _core.simulate_batch, items, quiet=True, **options(spec.base), threads=threads
        )
        t, outputs, control, errors = (
            result["time"],
            result["outputs"],
            result["control"],
            result["errors"],
        )
        # failed rows are NaN; give Welch zeros there (their metrics are not written)
        spectra = psd(
            np.nan_to_num(outputs[:, :, 2]),
            spec.base.rate_hz,
            analysis.psd_segment_s,
            analysis.psd_overlap,
        )
        freq, density = spectra.frequency, spectra.density
        for key, i in pending.items():
            ref = Spectrum(freq, density[i])
            n_modes = len(items[i][2]) // 2 - 1
            open_loop[key] = (ref, psd_peaks(ref, max_peaks=n_modes))
        band, window = analysis.settling_band, analysis.steady_window
        theta_ts, theta_ss, _ = settling_batch(t, outputs[:, :, 0], band, window)
        tip_ts, _, _ = settling_batch(t, outputs[:, :, 2], band, window)
        for row, i, key in zip(chunk_rows, index, refs, strict=True):
            if i is not None and errors[i] is not None:
                row["error"] = errors[i]
            if row["error"] is None and i is not None and key is not None:
                row.update(
                    {
                        "hub_angle_settling_time_s": _nan_to_none(theta_ts[i]),
                        "hub_angle_steady_state": float(theta_ss[i]),
                        "tip_deflection_settling_time_s": _nan_to_none(tip_ts[i]),
                        "tip_deflection_peak_abs": float(np.max(np.abs(outputs[i, :, 2]))),
                        "control_max_abs": float(np.max(np.abs(control[i]))),
                        "control_rms": float(np.sqrt(np.mean(control[i] ** 2))),
                    }
                )
                ref, peaks = open_loop[key]
                reductions = reduction_db(ref, Spectrum(freq, density[i]), peaks)
                for m, r in enumerate(reductions, start=1):
                    row[f"reduction_db_mode{m}"] = float(r)
        rows.extend(chunk_rows)
        done += len(chunk)
        progress(done, spec.size)
    return rows


def _nan_to_none(value: float) -> float | None:
    return None if math.isnan(value) else float(value)


def columns(rows: Sequence[Mapping[str, Any]], spec: SweepSpec) -> list[str]:
    """CSV columns: the grid keys, the metrics, the reductions, error."""
    reductions = sorted({k for r in rows for k in r if k.startswith("reduction_db_mode")})
    return [*spec.grid, *METRIC_COLUMNS, *reductions, "error"]
