"""Running a study's runs: one chunk is a block of run ids with their parameters (numpy
arrays) in and their metrics (numpy arrays) out, so that any engine can ship it. The worker
rebuilds the scenario from the study's TOML data; nothing bound from C++ is pickled.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np

from flexarm import _core
from flexarm.config import Scenario, scenario_from_mapping
from flexarm.exceptions import FlexarmError
from flexarm.simulation import make_controller, options
from flexarm.study.spec import METRICS, typed_overrides

__all__ = ["STATUS", "Chunk", "run_chunk"]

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


def run_chunk(
    data: Mapping[str, Any],
    source: str,
    controllers: Sequence[str],
    parameters: Sequence[str],
    chunk: Chunk,
    threads: int = 0,
) -> dict[str, np.ndarray]:
    """Simulate a chunk's runs in one C++ batch and return their metrics.

    Each run's plant (beam, model, initial state, signals) comes from the base scenario with
    all of the run's parameters; its controller from the base scenario with only the
    ``controllers.*`` ones: a design such as the LQR is made on the nominal model, and the
    study asks how it fares on the others.

    Returns
    -------
    dict of ndarray (n,)
        'run_id', 'status' (index into STATUS), 'stable' (bool), the METRICS (NaN where a
        run did not complete), and 'error' (object: None or the message).
    """
    base = _base(data, source)
    n = len(chunk.run_id)
    items: list[tuple[Any, ...]] = []
    index = np.full(n, -1)
    residual_from: list[float] = []
    errors: list[str | None] = [None] * n
    # the plant's and the controller's scenarios, each built once per distinct set of its
    # values in the chunk (the controllers of one sample share its plant)
    plants: dict[tuple[Any, ...], Scenario | Exception] = {}
    laws: dict[tuple[Any, ...], Scenario | Exception] = {}
    for i in range(n):
        values = dict(zip(parameters, chunk.values[i].tolist(), strict=True))
        name = controllers[int(chunk.controller[i])]
        try:
            overrides = typed_overrides(base, values)
            scenario = _cached(
                plants, base, {k: v for k, v in overrides.items() if not _is_controller_key(k)}
            )
            law_scenario = _cached(
                laws, base, {k: v for k, v in overrides.items() if _is_controller_key(k)}
            )
            law = make_controller(law_scenario, name)
            signals = scenario.signals
            items.append(
                (scenario.model, law, scenario.initial_state) + ((signals,) if signals else ())
            )
            residual_from.append(
                scenario.cached("study.reference", partial(_reference_end, scenario))
            )
            index[i] = len(items) - 1
        except (FlexarmError, ValueError) as err:
            errors[i] = str(err)
    result = _core.simulate_batch_metrics(
        items,
        np.asarray(residual_from, dtype=float),
        **options(base),
        threads=threads,
        divergence_factor=_core.DIVERGENCE_FACTOR,
        settling_band=base.tables.analysis.settling_band,
        steady_window=base.tables.analysis.steady_window,
    )
    ran = index >= 0
    out: dict[str, np.ndarray] = {"run_id": np.asarray(chunk.run_id, dtype=np.int64)}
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
    for j in np.flatnonzero(ran).tolist():
        errors[j] = result["errors"][index[j]]
    out["error"] = np.array(errors, dtype=object)
    return out


def _cached(
    cache: dict[tuple[Any, ...], Scenario | Exception], base: Scenario, overrides: dict[str, Any]
) -> Scenario:
    """``base.with_overrides(overrides)``, or its error, once per distinct overrides."""
    key = tuple(overrides.items())
    if key not in cache:
        try:
            cache[key] = base.with_overrides(overrides) if overrides else base
        except (FlexarmError, ValueError) as err:
            cache[key] = err
    found = cache[key]
    if isinstance(found, Exception):
        raise found
    return found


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
