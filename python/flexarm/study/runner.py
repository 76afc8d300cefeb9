"""Running a study's runs: one chunk is a block of run ids with their parameters (numpy
arrays) in and their metrics (numpy arrays) out, so that any engine can ship it. The worker
rebuilds the scenario from the study's TOML data; nothing bound from C++ is pickled.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np

from flexarm import _core
from flexarm.config import Scenario, scenario_from_mapping
from flexarm.exceptions import FlexarmError
from flexarm.simulation import make_controller, options
from flexarm.study.spec import METRICS, parameter_types

__all__ = ["STATUS", "Batch", "Chunk", "prepare_chunk", "run_chunk", "simulate_chunk"]

#: The status column: how each run ended (``_core.BATCH_STATUS``, whose 'invalid' also covers
#: a run whose parameters make no scenario, e.g. a negative stiffness).
STATUS: tuple[str, ...] = tuple(_core.BATCH_STATUS)
_INVALID = STATUS.index("invalid")


@dataclass(frozen=True)
class Chunk:
    """The work of one task: run ids (n,), controller index (n,), parameters (n, p)."""

    run_id: np.ndarray
    controller: np.ndarray
    values: np.ndarray


_BASES: dict[str, Scenario] = {}  # per worker process: the base scenario of each study


def _base(data: Mapping[str, Any], source: str) -> Scenario:
    key = repr(data)
    if key not in _BASES:
        _BASES.clear()
        _BASES[key] = scenario_from_mapping(data, source)
    return _BASES[key]


def _is_controller_key(key: str) -> bool:
    return key.startswith("controllers.")


@dataclass(frozen=True)
class Batch:
    """A chunk's runs built for the C++ batch (:func:`prepare_chunk`): the items of the runs
    that have a scenario, the row of each in the chunk (-1: none, its error in ``errors``),
    and the batch's options."""

    run_id: np.ndarray
    items: list[tuple[Any, ...]]
    residual_from: np.ndarray
    index: np.ndarray
    errors: list[str | None]
    options: dict[str, Any]


def prepare_chunk(
    data: Mapping[str, Any],
    source: str,
    controllers: Sequence[str],
    parameters: Sequence[str],
    chunk: Chunk,
) -> Batch:
    """Build the scenario, plant and controller of each of a chunk's runs (in Python).

    Each run's plant (beam, model, initial state, signals) comes from the base scenario with
    all of the run's parameters; its controller from the base scenario with only the
    ``controllers.*`` ones: a design such as the LQR is made on the nominal model, and the
    study asks how it fares on the others. A run whose parameters make no scenario gets its
    error instead of an item."""
    base = _base(data, source)
    n = len(chunk.run_id)
    types = parameter_types(base, parameters)
    law_cols = [j for j, key in enumerate(parameters) if _is_controller_key(key)]
    plant_cols = [j for j, key in enumerate(parameters) if not _is_controller_key(key)]
    law_keys = [parameters[j] for j in law_cols]
    plant_keys = [parameters[j] for j in plant_cols]
    # each plant and controller scenario built once per distinct set of its values in the
    # chunk (the controllers of one sample share its plant)
    plants: dict[tuple[Any, ...], Any] = {}
    laws: dict[tuple[Any, ...], Any] = {}
    items: list[tuple[Any, ...]] = []
    residual_from: list[float] = []
    index = np.full(n, -1)
    errors: list[str | None] = [None] * n
    names = [controllers[c] for c in chunk.controller.tolist()]
    for i, values in enumerate(chunk.values.tolist()):
        try:
            typed = [convert(v) for convert, v in zip(types, values, strict=True)]
            model, x0, signals, start = _once(
                plants, tuple(typed[j] for j in plant_cols), _plant, base, plant_keys
            )
            law = _once(laws, tuple(typed[j] for j in law_cols), _scenario, base, law_keys)
            controller = make_controller(law, names[i])
        except (FlexarmError, ValueError) as err:
            errors[i] = str(err)
            continue
        index[i] = len(items)
        items.append((model, controller, x0, *signals))
        residual_from.append(start)
    a = base.tables.analysis
    return Batch(
        np.asarray(chunk.run_id, dtype=np.int64),
        items,
        np.asarray(residual_from, dtype=float),
        index,
        errors,
        {
            **options(base),
            "divergence_factor": _core.DIVERGENCE_FACTOR,
            "settling_band": a.settling_band,
            "steady_window": a.steady_window,
        },
    )


def simulate_chunk(batch: Batch, threads: int = 0) -> dict[str, np.ndarray]:
    """Simulate a prepared chunk in one C++ batch (which releases the GIL) and return its
    metrics.

    Returns
    -------
    dict of ndarray (n,)
        'run_id', 'status' (index into STATUS), 'stable' (bool), the METRICS (NaN where a
        run did not complete), and 'error' (object: None or the message).
    """
    result = _core.simulate_batch_metrics(
        batch.items, batch.residual_from, **batch.options, threads=threads
    )
    n = len(batch.run_id)
    ran = batch.index >= 0
    out: dict[str, np.ndarray] = {"run_id": batch.run_id}
    status = np.full(n, _INVALID, dtype=np.int8)
    status[ran] = result["status"]
    out["status"] = status
    stable = np.zeros(n, dtype=bool)
    stable[ran] = result["stable"]
    out["stable"] = stable
    for metric in METRICS:
        column = np.full(n, np.nan)
        column[ran] = result[metric]
        out[metric] = column
    errors = list(batch.errors)
    for j in np.flatnonzero(ran).tolist():
        errors[j] = result["errors"][batch.index[j]]
    out["error"] = np.array(errors, dtype=object)
    return out


def run_chunk(
    data: Mapping[str, Any],
    source: str,
    controllers: Sequence[str],
    parameters: Sequence[str],
    chunk: Chunk,
    threads: int = 0,
) -> dict[str, np.ndarray]:
    """Simulate a chunk's runs in one C++ batch and return their metrics:
    :func:`simulate_chunk` of :func:`prepare_chunk`."""
    return simulate_chunk(prepare_chunk(data, source, controllers, parameters, chunk), threads)


def _once(
    cache: dict[tuple[Any, ...], Any],
    values: tuple[Any, ...],
    build: Callable[[Scenario, dict[str, Any]], Any],
    base: Scenario,
    keys: Sequence[str],
) -> Any:
    """``build(base, overrides)``, or the error it raised, once per distinct values."""
    found = cache.get(values)
    if found is None:
        try:
            found = build(base, dict(zip(keys, values, strict=True)))
        except (FlexarmError, ValueError) as err:
            found = err
        cache[values] = found
    if isinstance(found, Exception):
        raise found.with_traceback(None)
    return found


def _scenario(base: Scenario, overrides: dict[str, Any]) -> Scenario:
    return base.with_overrides(overrides) if overrides else base


def _plant(base: Scenario, overrides: dict[str, Any]) -> tuple[Any, ...]:
    """A run's plant: (model, x0, the signals as a batch item's tail, the maneuver's end)."""
    scenario = _scenario(base, overrides)
    signals = scenario.signals
    return (
        scenario.plant,
        scenario.initial_state,
        (signals,) if signals else (),
        scenario.cached("study.reference", partial(_reference_end, scenario)),
    )


def _reference_end(scenario: Scenario) -> float:
    """When the scenario's maneuver ends, s: the first sample from which the reference the
    loop tracks (shaped, if the scenario has a shaper) stays at its final value, as
    python/flexarm/analysis/maneuver.py finds it; 0 without a reference."""
    from flexarm.signals import tracked_reference

    r = tracked_reference(scenario.signals)
    if r is None:
        return 0.0
    eps = 1e-12 * max(float(np.abs(r).max()), 1e-300)
    away = np.flatnonzero(np.abs(r - r[-1]) > eps)
    return (int(away[-1]) + 1) / scenario.rate_hz if away.size else 0.0
