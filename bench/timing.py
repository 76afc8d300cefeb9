"""The timing helper every Python benchmark uses (bench/README.md)."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Sequence


def median_time(
    fn: Callable[[], object],
    repeats: int,
    budget_s: float = 4.0,
    warm_up: bool = False,
    min_runs: int = 3,
) -> float:
    """Median wall time (s) of ``fn`` over at most ``repeats`` calls, stopping early once
    ``budget_s`` seconds have passed and ``min_runs`` calls were timed."""
    if warm_up:
        fn()
    times: list[float] = []
    start = time.perf_counter()
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
        if time.perf_counter() - start > budget_s and len(times) >= min_runs:
            break
    return statistics.median(times)


def alternating_medians(
    fns: Sequence[Callable[[], object]], repeats: int, budget_s: float = 4.0, min_runs: int = 5
) -> list[float]:
    """Median wall time (s) of each of ``fns``, called in turn (one call of each per round, so
    that a change of the machine's load reaches all of them alike), over at most ``repeats``
    rounds, stopping early once ``budget_s`` seconds have passed and ``min_runs`` rounds were
    timed. Each is called once before the timing."""
    for fn in fns:
        fn()
    times: list[list[float]] = [[] for _ in fns]
    start = time.perf_counter()
    for _ in range(repeats):
        for fn, t in zip(fns, times):
            t0 = time.perf_counter()
            fn()
            t.append(time.perf_counter() - t0)
        if time.perf_counter() - start > budget_s and len(times[0]) >= min_runs:
            break
    return [statistics.median(t) for t in times]
