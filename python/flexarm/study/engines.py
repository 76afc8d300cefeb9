"""The engines that run a study's chunks: ``local`` (the C++ batch on all cores of this
machine) and ``dask`` (dask.distributed: a LocalCluster, or an existing cluster by address).

Both run the same chunks of run ids and parameters through the same
:func:`flexarm.study.runner.prepare_chunk` and :func:`~flexarm.study.runner.simulate_chunk`
(``run_chunk`` on a Dask worker; the local engine overlaps one chunk's build with the batch
of the one before), so they give bitwise the same metrics for the same study (the C++
results do not depend on the thread or the process that computes them).
"""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Callable, Iterator
from functools import partial
from typing import Any

import numpy as np

from flexarm.exceptions import FlexarmError, InvalidParameterError
from flexarm.schema import check_choice, check_number, short_repr
from flexarm.study.runner import Chunk, prepare_chunk, run_chunk, simulate_chunk
from flexarm.study.spec import StudySpec

__all__ = ["CHUNK", "ENGINES", "check_engine", "chunks", "max_workers", "run_study"]

#: Runs per chunk at most: the scheduler costs about 1 ms a task and a run about 30 us, so
#: thousands of runs a task keep that overhead to a few percent.
CHUNK = 2000

ENGINES = ("local", "dask")

Progress = Callable[[int, int], None]


def chunks(spec: StudySpec, size: int) -> Iterator[Chunk]:
    """The study's runs in blocks of ``size`` consecutive run ids."""
    controller, values = spec.runs()
    for start in range(0, len(controller), size):
        stop = min(start + size, len(controller))
        yield Chunk(np.arange(start, stop), controller[start:stop], values[start:stop])


def _chunk_size(total: int, workers: int) -> int:
    """CHUNK, or fewer so that every worker gets a few chunks of a small study."""
    return max(1, min(CHUNK, math.ceil(total / (4 * max(workers, 1)))))


def _args(spec: StudySpec) -> tuple[Any, ...]:
    return (spec.data, spec.source, spec.controllers, spec.parameters)


def _local(spec: StudySpec, progress: Progress, threads: int) -> list[dict[str, np.ndarray]]:
    """The chunks in order, the Python build of each (:func:`prepare_chunk`) overlapping the
    C++ batch of the one before."""
    from flexarm.simulation import pipelined

    parts, done = [], 0
    for _, part in pipelined(
        "study",
        partial(prepare_chunk, *_args(spec)),
        partial(simulate_chunk, threads=threads),
        chunks(spec, CHUNK),
    ):
        parts.append(part)
        done += len(part["run_id"])
        progress(done, spec.size)
    return parts


#: Scheduler addresses the dask engine connects to: tls:// needs certificates and ucx:// the
#: UCX transport, neither of which it configures.
SCHEDULER_PROTOCOLS = ("tcp://",)


def max_workers() -> int:
    """The most LocalCluster worker processes: one per core (each is a Python process of about
    120 MB; more than the cores only share them)."""
    return os.cpu_count() or 1


def check_engine(engine: str, scheduler: str | None, workers: int | None) -> None:
    """The engine's arguments, before the study is read or anything starts.

    Raises
    ------
    InvalidParameterError
        An unknown engine, a scheduler or workers without the dask engine, a scheduler address
        that is not tcp://HOST:PORT, workers outside [1, cores].
    """
    check_choice("engine", engine, ENGINES)
    if scheduler is not None:
        if engine != "dask":
            raise InvalidParameterError(f"--scheduler {scheduler} needs --engine dask")
        if not isinstance(scheduler, str) or not scheduler.startswith(SCHEDULER_PROTOCOLS):
            raise InvalidParameterError(
                f"scheduler must be an address tcp://HOST:PORT, got {short_repr(scheduler)} "
                "(tls:// and ucx:// need a security or transport set-up that flexarm does "
                "not make; connect through tcp://)"
            )
    if workers is not None:
        if scheduler is not None:
            raise InvalidParameterError(
                "workers sets the size of a LocalCluster: it does not apply with a scheduler"
            )
        check_number("workers", workers, integer=True, lo=1, hi=max_workers())


def _dask(
    spec: StudySpec, progress: Progress, scheduler: str | None, workers: int | None
) -> list[dict[str, np.ndarray]]:
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise FlexarmError(
            "the dask engine needs dask.distributed: pip install 'flexarm[dask]'"
        ) from None
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(
            # no more processes than runs: each costs about 120 MB
            n_workers=max(1, min(workers or max_workers(), spec.size)),
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            # the workers' own log lines (a WARNING for each worker Ctrl-C stops) are not
            # flexarm's output: its errors reach here as exceptions
            silence_logs=logging.CRITICAL,
        )
    try:
        with Client(cluster if cluster is not None else scheduler) as client:
            n_workers = max(1, len(client.scheduler_info()["workers"]))
            args = client.scatter(_args(spec), broadcast=True)  # the study once per worker
            futures = {
                client.submit(_run_dask_chunk, args, chunk, pure=False, retries=2): len(
                    chunk.run_id
                )
                for chunk in chunks(spec, _chunk_size(spec.size, n_workers))
            }
            parts, done = [], 0
            for future in as_completed(futures):
                parts.append(future.result())
                done += futures[future]
                progress(done, spec.size)
            return parts
    finally:
        if cluster is not None:
            cluster.close()


def _run_dask_chunk(args: tuple[Any, ...], chunk: Chunk) -> dict[str, np.ndarray]:
    data, source, controllers, parameters = args
    # one C++ thread per Dask worker thread
    return run_chunk(data, source, controllers, parameters, chunk, threads=1)


def run_study(
    spec: StudySpec,
    engine: str = "local",
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    threads: int = 0,
    progress: Progress = lambda done, total: None,
) -> dict[str, np.ndarray]:
    """Run every run of the study; the metrics of run i in row i.

    Parameters
    ----------
    engine : {'local', 'dask'}
    scheduler : str, optional
        dask: the address of an existing scheduler (tcp://host:port); without it a
        LocalCluster of ``workers`` processes (default: one per core) on this machine.
    threads : int
        local: C++ threads (0: all cores).
    progress : callable(done, total)
        Called after each chunk.

    Raises
    ------
    FlexarmError
        If a run id came back missing or twice (it never should: a chunk a dead worker held
        is run again, and its result is taken once).
    """
    check_engine(engine, scheduler, workers)
    if engine == "local":
        parts = _local(spec, progress, threads)
    elif engine == "dask":
        parts = _dask(spec, progress, scheduler, workers)
    else:
        raise FlexarmError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    return _assemble(parts, spec.size)


def _assemble(parts: list[dict[str, np.ndarray]], total: int) -> dict[str, np.ndarray]:
    """The chunks' columns in run-id order, each run id exactly once."""
    run_id = np.concatenate([p["run_id"] for p in parts]) if parts else np.zeros(0, np.int64)
    counts = np.bincount(run_id, minlength=total)
    if len(counts) != total or not np.all(counts == 1):
        missing = np.flatnonzero(counts[:total] == 0)
        raise FlexarmError(
            f"the study returned {len(run_id)} results for {total} runs "
            f"({len(missing)} missing, {int(np.sum(counts > 1))} repeated)"
        )
    order = np.argsort(run_id, kind="stable")
    return {key: np.concatenate([p[key] for p in parts])[order] for key in parts[0]}
