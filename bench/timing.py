"""The timing helper every Python benchmark uses (bench/README.md)."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable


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
