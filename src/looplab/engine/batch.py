"""Many single-output closed loops at once: metrics only, or decimated traces.

A batch is a list of jobs ``(plant, ctrl, ref, loop, sensor, dist, seed)`` (or with
``wsig, wdt`` appended), the records :func:`looplab.engine.simulate.simulate` takes. Each
becomes the general engine's records (:func:`looplab.engine.simulate.system_records`, once
per distinct set of records), and the general engine's batch runs them
(:func:`looplab.engine.mimo.run_system_batch`'s stacking: jobs of one structure share one
compiled loop, ``lanes`` runs interleaved per core, the lane groups spread over the
cores). There is no second copy of the loop, the plant or the controllers.

Memory stays bounded: each run draws its sensor noise inside the loop from its own
seed's stream (numpy's ``default_rng(seed)`` numbers, :mod:`looplab.core.pcg64`), so a
run holds 32 bytes of generator state instead of its noise; metrics-only runs keep no
trace, and traces are held per chunk of runs. Every run depends only on its own inputs,
so results are bit-identical whatever the chunk size, the number of lanes or the number
of threads.
"""

from __future__ import annotations

import numpy as np

from . import result as RS
from .result import SimResult, metrics_dict
from .simulate import BACKENDS, n_periods, system_records, tuned_arrays

#: trace bytes held at once, per chunk of runs (8 MB: ~110 flagship runs with full traces)
CHUNK_BYTES = 8 * 2**20

#: most runs per kernel call when a progress bar is shown (~0.3 s of a flagship batch on 2
#: cores, so the bar moves)
MAX_CHUNK = 1024

#: runs interleaved per core by the compiled loop. 16, because groups are handed to the
#: cores whole: the 100 seeds of one study point make 7 groups of 16 (52 and 48 runs per
#: core) but 4 of 32 (64 and 36)
LANES = 16


def _records(jobs) -> list:
    """Each job as the general engine's job ``(plant, ctrl, ref, run, sensors, dist, seed)``;
    jobs that share their records (a Monte Carlo over seeds) share the converted ones."""
    cache: dict[tuple, tuple] = {}
    out = []
    for job in jobs:
        if len(job) == 7:
            plant, ctrl, ref, loop, sensor, dist, seed = job
            wsig, wdt = None, 1.0
        elif len(job) == 9:
            plant, ctrl, ref, loop, sensor, dist, seed, wsig, wdt = job
        else:
            raise ValueError(
                f"job: need (plant, ctrl, ref, loop, sensor, dist, seed[, wsig, wdt]), got {len(job)} items"
            )
        # the jobs list keeps every record alive for the call, so the ids stay theirs
        key = (id(plant), id(ctrl), id(ref), id(loop), id(sensor), id(dist), id(wsig), wdt)
        rec = cache.get(key)
        if rec is None:
            rec = cache[key] = system_records(plant, ctrl, ref, loop, sensor, dist, wsig, wdt)
        out.append((*rec, seed))
    return out


def _chunk_size(jobs, chunk: int | None, record: bool, progress: bool) -> int:
    """Runs per call of the general batch: ``chunk``; else, with traces, as many as fit in
    CHUNK_BYTES; with a progress bar, MAX_CHUNK; else all."""
    if chunk is not None:
        if not (isinstance(chunk, (int, np.integer)) and not isinstance(chunk, bool) and chunk >= 1):
            raise ValueError(f"chunk={chunk!r}: must be a whole number >= 1")
        return int(chunk)
    if record and jobs:
        plant, ctrl, _, loop = jobs[0][:4]
        rows = (n_periods(loop, ctrl.Ts) + loop.decimate - 1) // loop.decimate
        return max(1, CHUNK_BYTES // (8 * rows * (RS.N_TR + 10 + len(plant.x0)) + 1))
    return MAX_CHUNK if progress else max(1, len(jobs))


def run_batch(
    jobs,
    backend: str = "numba",
    record: bool = False,
    chunk: int | None = None,
    progress: bool = False,
    lanes: int = LANES,
):
    """Run every job; returns ``(met, traces)``.

    Parameters
    ----------
    jobs : sequence
        Tuples ``(plant, ctrl, ref, loop, sensor, dist, seed)`` or with ``wsig, wdt``
        appended (see :func:`looplab.engine.simulate.simulate`).
    backend : str
        ``"numba"`` (compiled, parallel over the cores) or ``"python"`` (interpreted).
    record : bool
        False: metrics only (no trace memory). True: each job's trace, decimated by its
        ``loop.decimate``.
    chunk : int or None
        Runs per call of the engine (None: as many as fit in ~8 MB of traces; with a
        progress bar at most ``MAX_CHUNK``). The results do not depend on it.
    progress : bool
        Show a tqdm bar over the runs (False: where the command line shows bars,
        :func:`looplab.core.progress.bar`, a transient one).
    lanes : int
        Runs of one configuration interleaved per core by the compiled loop (1: one run
        at a time). The results do not depend on it.

    Returns
    -------
    met : ndarray (runs, N_MET)
        Metrics vectors (layout ``looplab.engine.result.M_*``; see
        :func:`looplab.engine.result.metrics_dict`).
    traces : list or None
        Per job the trace array (rows recorded, columns ``TRACE_NAMES`` + states).
    """
    from .mimo import _batch_groups

    if backend not in BACKENDS:
        raise ValueError(f"backend={backend!r}: allowed {', '.join(BACKENDS)}")
    if not (isinstance(lanes, (int, np.integer)) and not isinstance(lanes, bool) and 1 <= lanes <= 64):
        raise ValueError(f"lanes={lanes!r}: must be a whole number from 1 to 64")
    jobs = list(jobs)
    size = _chunk_size(jobs, chunk, record, progress)
    recs = _records(jobs)
    met = np.zeros((len(jobs), RS.N_MET))
    traces: list | None = [None] * len(jobs) if record else None
    from ..core import progress as P

    bar = P.bar(len(jobs), True if progress else None)
    try:
        for a in range(0, len(jobs), size):
            part = recs[a : a + size]
            for idx, trace, gmet, _, _ in _batch_groups(part, backend, record, int(lanes)):
                plant = part[idx[0]][0]
                tr, m = tuned_arrays(trace, gmet, len(plant.disturbances), plant.nx)
                for r, i in enumerate(idx):
                    met[a + i] = m[r]
                    if traces is not None:
                        traces[a + i] = tr[r, : int(m[r, RS.M_NREC])].copy()
                if bar is not None:  # per chunk of the engine (about CHUNK_S each)
                    bar.update(len(idx))
    finally:
        if bar is not None:
            bar.close()
    return met, traces


def run_metrics(jobs, backend: str = "numba", progress: bool = False, chunk: int | None = None, lanes: int = LANES):
    """Run ``jobs`` (tuples ``(plant, ctrl, ref, loop, sensor, dist, seed)``) without traces;
    returns a list of metrics dicts in order."""
    met, _ = run_batch(jobs, backend=backend, record=False, chunk=chunk, progress=progress, lanes=lanes)
    return [metrics_dict(row) for row in met]


def run_results(
    jobs,
    backend: str = "numba",
    progress: bool = False,
    chunk: int | None = None,
    meta: list | None = None,
    lanes: int = LANES,
) -> list[SimResult]:
    """Run ``jobs`` with traces (each decimated by its ``loop.decimate``); a
    :class:`~looplab.engine.result.SimResult` per job, as :func:`simulate` returns."""
    jobs = list(jobs)
    met, traces = run_batch(jobs, backend=backend, record=True, chunk=chunk, progress=progress, lanes=lanes)
    out = []
    for i, job in enumerate(jobs):
        plant, ctrl, _, loop = job[:4]
        out.append(SimResult.from_kernel(traces[i], met[i], plant, ctrl, loop, (meta[i] if meta else {})))
    return out
