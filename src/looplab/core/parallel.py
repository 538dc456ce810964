"""Independent pieces of a study on both cores: one process per piece, results in order.

Why processes: numba compiles under a lock that holds the GIL, so two threads never compile
at once, while two processes do; and a study's first run is mostly compiles (a loop per
plant, controller, reference and feature set, 10-15 CPU s each). Pieces that need different
compiled loops (the flagship's actuator readings) build them side by side; each process fills
numba's disk cache, shared by file, so the next run loads every loop whichever process made it.

Why ``spawn``: a forked child of a process that has started numba's threading layer (any
earlier ``parallel=True`` batch) may hang in it; a spawned child starts clean, for ~1 s of
imports. The pieces must be top-level functions with picklable arguments and results.

The numbers do not depend on ``jobs``: each piece computes what it would alone (its own
seeds, no state shared), so ``jobs=1`` and ``jobs=2`` give the same bits (tested).
Ctrl-C: children ignore SIGINT; the parent's handler (:mod:`looplab.core.interrupt`) ends them.
"""

from __future__ import annotations

import os
import signal
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

T = TypeVar("T")

#: the environment variable that caps the processes (``1``: everything in this process)
ENV = "LOOPLAB_JOBS"


def default_jobs() -> int:
    """``LOOPLAB_JOBS`` if set (a whole number >= 1), else the cores this process may use."""
    text = os.environ.get(ENV, "").strip()
    if text:
        try:
            n = int(text)
        except ValueError:
            n = 0
        if n < 1:
            raise ValueError(f"{ENV}={text!r}: allowed a whole number >= 1")
        return n
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def map_processes(fn: Callable[..., T], pieces: Sequence[tuple[Any, ...]], jobs: int | None = None) -> list[T]:
    """``[fn(*piece) for piece in pieces]``, spread over ``jobs`` processes (default
    :func:`default_jobs`, at most one per piece); in this process where that is one."""
    if jobs is None:
        jobs = default_jobs()
    if not (isinstance(jobs, int) and jobs >= 1):
        raise ValueError(f"jobs={jobs!r}: allowed a whole number >= 1")
    n = min(jobs, len(pieces))
    if n <= 1:
        return [fn(*p) for p in pieces]
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    ex = ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("spawn"), initializer=_ignore_sigint)
    try:
        futures = [ex.submit(fn, *p) for p in pieces]
        return [f.result() for f in futures]
    except BaseException:
        # Ctrl-C or a failed piece: no waiting for the others' compiles
        for proc in list(getattr(ex, "_processes", {}).values()):
            proc.kill()
        ex.shutdown(wait=False, cancel_futures=True)
        raise
    finally:
        ex.shutdown(wait=True)
