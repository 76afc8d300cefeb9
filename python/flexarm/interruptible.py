"""C++ calls that Ctrl-C interrupts (they release the GIL): one call, or a pipeline of
batches overlapped with the Python work that prepares them. Below every module that runs
the C++ core (the analyses, the simulation, studies and sweeps)."""

from __future__ import annotations

import math
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any, TypeVar

__all__ = ["DIRECT_CALL_S", "PROGRESS_AFTER_S", "call_interruptibly", "pipelined"]

T = TypeVar("T")
P = TypeVar("P")

#: A call still running after this long shows a progress line on stderr, s.
PROGRESS_AFTER_S = 2.0

#: A call expected to take at most this long (``expected_s`` of call_interruptibly) runs on
#: the calling thread, s. Ctrl-C then takes effect when it returns, at most this long later:
#: well under what a person notices (about 0.1 s), and the progress line would not have shown
#: before PROGRESS_AFTER_S anyway. A worker thread's start and join cost 0.1 to 0.2 ms here,
#: five to ten times the paper's whole run (docs/performance.md).
DIRECT_CALL_S = 0.05


def call_interruptibly(
    label: str,
    func: Callable[..., T],
    *args: Any,
    quiet: bool = False,
    expected_s: float = math.inf,
    **kwargs: Any,
) -> T:
    """Run a C++ call that releases the GIL in a worker thread, so that Ctrl-C reaches the
    main thread at once (KeyboardInterrupt, which the command line turns into exit status
    130) instead of after the call; a call still running after PROGRESS_AFTER_S shows the
    elapsed time on stderr (unless ``quiet``: the caller shows its own progress). Outside the
    main thread it is a plain call, and so is a call whose ``expected_s`` (a bound on its
    time, e.g. :func:`flexarm.simulation.expected_run_s`) is at most DIRECT_CALL_S: the
    thread would cost more than the call, and Ctrl-C takes effect when the call returns.

    The interrupted computation is abandoned, not stopped: it ends with the process (the
    command line exits), or runs to completion in the background in a library session.
    """
    if expected_s <= DIRECT_CALL_S:
        return func(*args, **kwargs)
    if threading.current_thread() is not threading.main_thread():
        return func(*args, **kwargs)
    outcome: dict[str, Any] = {}

    def target() -> None:
        try:
            outcome["value"] = func(*args, **kwargs)
        except BaseException as err:  # handed to the main thread below
            outcome["error"] = err

    worker = threading.Thread(target=target, name=f"flexarm: {label}", daemon=True)
    start = time.monotonic()
    worker.start()
    worker.join(PROGRESS_AFTER_S)
    shown = False
    try:
        while worker.is_alive():
            if not quiet:
                shown = True
                elapsed = time.monotonic() - start
                sys.stderr.write(f"\r{label}: running for {elapsed:.0f} s (Ctrl-C stops)")
                sys.stderr.flush()
            worker.join(1.0)
    finally:  # end the progress line, also when Ctrl-C interrupts the wait
        if shown:
            done = "" if worker.is_alive() else f", done in {time.monotonic() - start:.1f} s"
            sys.stderr.write(f"\r{label}{done}{' ' * 24}\n")
            sys.stderr.flush()
    if "error" in outcome:
        raise outcome["error"]
    return outcome["value"]  # type: ignore[no-any-return]


def pipelined(
    label: str,
    prepare: Callable[[Any], P],
    simulate: Callable[[P], T],
    work: Iterable[Any],
) -> Iterator[tuple[P, T]]:
    """``(prepare(w), simulate(prepare(w)))`` for each ``w`` of ``work``, in order, with the
    Python and the C++ work overlapped: ``simulate`` (a C++ batch that releases the GIL)
    runs in a worker thread while this thread prepares the next ``w`` and the caller uses
    the result yielded before. At most two prepared inputs and two results exist at once.
    Ctrl-C interrupts the wait for a result at once; the batch then running is finished
    before the exception leaves (a batch is a fraction of a second).
    """
    with ThreadPoolExecutor(1, thread_name_prefix=f"flexarm: {label}") as pool:
        running: tuple[P, Future[T]] | None = None
        for w in work:
            prepared = prepare(w)
            if running is None:
                running = (prepared, pool.submit(simulate, prepared))
                continue
            previous, future = running
            result = future.result()
            running = (prepared, pool.submit(simulate, prepared))
            yield previous, result
        if running is not None:
            yield running[0], running[1].result()
