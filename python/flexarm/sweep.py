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
from flexarm.analysis.psd import Spectrum, psd, psd_at, psd_peaks, reduction_db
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


#: The tables an open-loop reference run reads (its model and x0; no signals).
_OPEN_LOOP_TABLES = ("beam", "model", "initial_state")


def _open_loop_key(point: Mapping[str, float]) -> tuple[float, ...]:
    """Points with the same key share one open-loop reference run: the point's values of
    the grid keys in _OPEN_LOOP_TABLES (the rest of those tables is the base's)."""
    return tuple(v for k, v in point.items() if k.split(".")[0] in _OPEN_LOOP_TABLES)


@dataclass(frozen=True)
class _Batch:
    """A chunk of points built for the C++ batch: their rows, the items of those that have a
    scenario (``index``: each point's item, None for one that has none) and the open-loop
    reference runs it adds (key -> item)."""

    points: list[dict[str, float]]
    rows: list[dict[str, Any]]
    items: list[tuple[Any, ...]]
    index: list[int | None]
    references: dict[tuple[float, ...], int]


def _build(spec: SweepSpec, points: list[dict[str, float]], requested: set[Any]) -> _Batch:
    """The points' scenarios and batch items (Python), and an open-loop reference run for
    each key not ``requested`` by an earlier chunk (added to it)."""
    items: list[tuple[Any, ...]] = []
    index: list[int | None] = []
    rows = []
    for point in points:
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
        except (FlexarmError, ValueError) as err:
            row["error"] = str(err)
            index.append(None)
        rows.append(row)
    references: dict[tuple[float, ...], int] = {}
    for point, i in zip(points, index, strict=True):
        key = _open_loop_key(point)
        if i is not None and key not in requested:
            model, _, x0 = items[i][:3]
            items.append((model, _core.OpenLoop(), x0))
            references[key] = len(items) - 1
            requested.add(key)
    return _Batch(points, rows, items, index, references)


def _finish(
    spec: SweepSpec,
    batch: _Batch,
    result: dict[str, Any],
    open_loop: dict[tuple[float, ...], tuple[Spectrum, np.ndarray]],
) -> list[dict[str, Any]]:
    """The chunk's rows with the metrics of its simulated batch (``open_loop``: the spectrum
    and peaks of each reference so far; this chunk's are added)."""
    analysis = spec.base.tables.analysis
    rate, segment, overlap = spec.base.rate_hz, analysis.psd_segment_s, analysis.psd_overlap
    t, control, errors = result["time"], result["control"], result["errors"]
    # each signal as its own (B, S) array: the passes below read a quarter of the memory
    outputs = result["outputs"]
    theta, tip = np.ascontiguousarray(outputs[:, :, 0]), np.ascontiguousarray(outputs[:, :, 2])
    for key, reference in batch.references.items():
        # the whole spectrum, for its peaks (a failed run's NaN rows: zeros, no peaks)
        ref = psd(np.nan_to_num(tip[reference]), rate, segment, overlap)
        n_modes = len(batch.items[reference][2]) // 2 - 1
        open_loop[key] = (ref, psd_peaks(ref, max_peaks=n_modes))
    band, window = analysis.settling_band, analysis.steady_window
    theta_ts, theta_ss, _ = settling_batch(t, theta, band, window)
    tip_ts, _, _ = settling_batch(t, tip, band, window)
    tip_peak = np.abs(tip).max(axis=1)
    u_max, u_rms = np.abs(control).max(axis=1), np.sqrt(np.mean(control**2, axis=1))
    # each point's reductions at its reference's peaks: its PSD in those bins only
    ran: dict[tuple[float, ...], list[int]] = {}
    for point, row, i in zip(batch.points, batch.rows, batch.index, strict=True):
        if i is not None and errors[i] is not None:
            row["error"] = errors[i]
        if row["error"] is None and i is not None:
            ran.setdefault(_open_loop_key(point), []).append(i)
    reductions: dict[int, np.ndarray] = {}
    finite = np.isfinite(tip).all(axis=1)  # as every run that completed is
    for key, ran_items in ran.items():
        ref, peaks = open_loop[key]
        rows_ok = [i for i in ran_items if finite[i]]
        closed = psd_at(tip[rows_ok], rate, peaks, segment, overlap)
        reductions.update(zip(rows_ok, reduction_db(ref, closed, peaks), strict=True))
    for row, i in zip(batch.rows, batch.index, strict=True):
        if row["error"] is not None or i is None:
            continue
        row.update(
            {
                "hub_angle_settling_time_s": _nan_to_none(theta_ts[i]),
                "hub_angle_steady_state": float(theta_ss[i]),
                "tip_deflection_settling_time_s": _nan_to_none(tip_ts[i]),
                "tip_deflection_peak_abs": float(tip_peak[i]),
                "control_max_abs": float(u_max[i]),
                "control_rms": float(u_rms[i]),
            }
        )
        for m, r in enumerate(reductions.get(i, ()), start=1):
            row[f"reduction_db_mode{m}"] = float(r)
    return batch.rows


def run_sweep(
    spec: SweepSpec,
    progress: Callable[[int, int], None] = lambda done, total: None,
    threads: int = 0,
) -> list[dict[str, Any]]:
    """Simulate every grid point; one row (dict) per point with its parameters, the metrics
    of METRIC_COLUMNS, reduction_db_mode<i> at the open-loop modal peaks and ``error`` (None,
    or why the point could not be run).

    The points go in chunks, one C++ batch each. (Overlapping a chunk's metrics with the
    next one's batch, as the study's local engine does, gained next to nothing on 2 cores,
    both streaming the trajectories through memory, and would double the memory held.)"""
    points = spec.points()
    chunk_size = _chunk_size(spec)
    requested: set[tuple[float, ...]] = set()
    open_loop: dict[tuple[float, ...], tuple[Spectrum, np.ndarray]] = {}
    rows: list[dict[str, Any]] = []
    while chunk := list(itertools.islice(points, chunk_size)):
        batch = _build(spec, chunk, requested)
        result = call_interruptibly(
            "sweep",
            _core.simulate_batch,
            batch.items,
            quiet=True,
            **options(spec.base),
            threads=threads,
        )
        rows.extend(_finish(spec, batch, result, open_loop))
        progress(len(rows), spec.size)
    return rows


def _nan_to_none(value: float) -> float | None:
    return None if math.isnan(value) else float(value)


def columns(rows: Sequence[Mapping[str, Any]], spec: SweepSpec) -> list[str]:
    """CSV columns: the grid keys, the metrics, the reductions, error."""
    reductions = sorted({k for r in rows for k in r if k.startswith("reduction_db_mode")})
    return [*spec.grid, *METRIC_COLUMNS, *reductions, "error"]
