"""Many closed loops of one structure at once: metrics only, or decimated traces.

A batch is a list of jobs ``(plant, ctrl, ref, loop, sensor, dist, seed)``, the records
:func:`looplab.engine.simulate.simulate` takes. Jobs that share a structure (the same
plant, output and controller kernels, the same vector sizes, run length and loop
configuration) are stacked into arrays and handed to :func:`run_batch_kernel`, which
calls the *same* :func:`looplab.engine.loop.run_loop` once per group of ``lanes`` runs
inside a :func:`looplab.core.kernel.prange` loop: interpreted, that is a plain ``for`` (one
lane); compiled, numba spreads the groups over the cores, and each core interleaves the
runs of its group (see :mod:`looplab.engine.loop`). There is no second copy of the loop,
the plant or the controllers.

Memory stays bounded: each run draws its sensor noise inside the loop from its own
seed's stream (numpy's ``default_rng(seed)`` numbers, :mod:`looplab.core.pcg64`), so a
run holds 32 bytes of generator state instead of its noise; metrics-only runs keep no
trace, and traces are held per chunk of runs. Every run depends only on its own inputs,
so results are bit-identical whatever the chunk size, the number of lanes or the number
of threads.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ..core.kernel import bound, kernel, prange
from ..core.pcg64 import pcg64_state
from ..signals.reference import smoother_matrices
from . import loop as L
from .result import SimResult, metrics_dict
from ..core.pcg64 import quiet
from .simulate import BACKENDS, loop_for, pack_config, reference_array

#: trace bytes held at once, per chunk of runs (8 MB: ~110 flagship runs with full traces)
CHUNK_BYTES = 8 * 2**20

#: most runs per kernel call: ~0.3 s of a flagship batch on 2 cores, so a progress bar
#: moves; the tail of each call (the last lane group) costs well under 1 % at this size
MAX_CHUNK = 1024

#: runs interleaved per core by the compiled loop (see looplab.engine.loop). One core,
#: flagship loop (benchmarks/results/profile_loop.json): 8 lanes 9.2e6 periods/s, 16 lanes
#: 1.06e7, 32 lanes 1.08e7. 16, because groups are handed to the cores whole: the 100 seeds of
#: one study point make 7 groups of 16 (52 and 48 runs per core) but 4 of 32 (64 and 36)
LANES = 16


@kernel(parallel=True, nogil=True)
def run_batch_kernel(run_loop, lanes, pp, cp, cs, x, cfg, ref, ridx, phi, gam, dist, wsig, widx, rng, trace, met):
    """Run ``met.shape[0]`` closed loops, ``lanes`` at a time; row ``i`` of every stacked
    array belongs to run ``i``, and all share ``cfg``, ``phi`` and ``gam``.

    ``run_loop`` is :func:`looplab.engine.loop.run_loop` with its model and controller
    bound (:func:`looplab.engine.simulate.loop_for`), passed in rather than called by name
    so that it is called, not inlined, into the parallel loop: the single run and the batch
    then share one compiled loop and the batch compiles fast. Bind this kernel in turn
    (:func:`batch_for`) to call it compiled: numba then caches it on disk. ``ref[ridx[i]]`` and ``wsig[widx[i]]`` are shared tables (one per
    distinct reference or disturbance signal); ``trace`` is (runs, rows, columns) with
    rows 0 for metrics only.
    """
    n = met.shape[0]
    for g in prange((n + lanes - 1) // lanes):
        a = g * lanes
        b = min(a + lanes, n)
        run_loop(
            pp[a:b],
            cp[a:b],
            cs[a:b],
            x[a:b],
            cfg,
            ref,
            ridx[a:b],
            phi,
            gam,
            dist[a:b],
            wsig,
            widx[a:b],
            rng[a:b],
            trace[a:b],
            met[a:b],
        )


def batch_for(backend: str, plant, ctrl):
    """:func:`run_batch_kernel` with the loop of ``plant`` and ``ctrl`` bound: a function
    ``kern(lanes, pp, cp, cs, x, cfg, ref, ridx, phi, gam, dist, wsig, widx, rng, trace, met)``;
    on ``"numba"`` parallel over the cores and loaded from numba's on-disk cache when an
    earlier process compiled the same kernels."""
    return bound(run_batch_kernel, backend, run_loop=loop_for(backend, plant, ctrl))


@dataclass
class _Prepared:
    """One job's configuration and tables, packed for the kernel (its parameters, states
    and generator are stacked per chunk by :func:`_pack`)."""

    key: tuple
    cfg: np.ndarray
    ref: np.ndarray
    phi: np.ndarray
    gam: np.ndarray
    dist: np.ndarray
    wsig: np.ndarray
    seed: object
    nrec: int


def _prepare(jobs, record: bool, cache: dict) -> list[_Prepared]:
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
        cfg = pack_config(plant, ctrl, ref, loop, sensor)
        if not (math.isfinite(wdt) and wdt > 0):
            raise ValueError(f"wdt={wdt!r}: the disturbance grid step must be > 0")
        cfg[L.E_WDT] = wdt
        n = int(cfg[L.E_NCTRL])
        rkey = ("ref", id(ref), n)
        if rkey not in cache:
            cache[rkey] = (ref, reference_array(ref, n))  # keep ref alive so its id stays unique
        refarr = cache[rkey][1]
        skey = ("smoother", ctrl.Ts, ref.T)
        if skey not in cache:
            cache[skey] = smoother_matrices(ctrl.Ts, ref.T)
        phi, gam = cache[skey]
        if wsig is None:
            warr = np.zeros((0, 1))
        else:
            wkey = ("wsig", id(wsig))
            if wkey not in cache:
                cache[wkey] = (wsig, np.ascontiguousarray(wsig, dtype=float).reshape(len(wsig), -1))
            warr = cache[wkey][1]
        darr = np.ascontiguousarray(dist, dtype=float).reshape(-1, 3)
        nrec = (n + loop.decimate - 1) // loop.decimate if record else 0
        # lanes share the configuration: it is part of the key
        key = (
            plant.deriv,
            plant.output,
            ctrl.step,
            cfg.tobytes(),
            len(plant.params),
            len(ctrl.params),
            len(ctrl.state0),
            len(plant.x0),
            n,
            refarr.shape[1],
            warr.shape,
            nrec,
        )
        out.append(_Prepared(key, cfg, refarr, phi, gam, darr, warr, seed, nrec))
    return out


def _chunk_size(nrec: int, ncol: int, chunk: int | None, unit: int = 1) -> int:
    """Runs per kernel call: ``chunk``, or as many as fit in CHUNK_BYTES (at most
    MAX_CHUNK) rounded down to a multiple of ``unit`` (lanes x threads: a chunk whose lane
    groups do not share out evenly leaves a core idle at its end)."""
    if chunk is not None:
        if not (isinstance(chunk, (int, np.integer)) and chunk >= 1):
            raise ValueError(f"chunk={chunk!r}: must be a whole number >= 1")
        return int(chunk)
    size = max(1, min(MAX_CHUNK, CHUNK_BYTES // (8 * nrec * ncol + 1)))
    return max(unit, size // unit * unit)


def _pack(part, prep, jobs, nrec, ncol):
    """The kernel's stacked arrays for the runs ``part``."""
    m = len(part)
    pp = np.stack([np.asarray(jobs[j][0].params, float) for j in part])
    cp = np.stack([np.asarray(jobs[j][1].params, float) for j in part])
    cs = np.stack([np.asarray(jobs[j][1].state0, float) for j in part])
    x = np.stack([np.asarray(jobs[j][0].x0, float) for j in part])
    # shared tables: one row per distinct array, indexed per run
    refs, ridx = _table([prep[j].ref for j in part])
    wsigs, widx = _table([prep[j].wsig for j in part])
    nw = max(prep[j].dist.shape[0] for j in part)
    # windows (0, 0, 0) are never active (t_on <= t < t_off fails), so padding adds nothing
    dist = np.zeros((m, nw, 3))
    for r, j in enumerate(part):
        d = prep[j].dist
        dist[r, : d.shape[0]] = d
    rng = np.stack([pcg64_state(prep[j].seed) for j in part])
    return pp, cp, cs, x, refs, ridx, dist, wsigs, widx, rng, np.zeros((m, nrec, ncol)), np.zeros((m, L.N_MET))


def _run_group(idx, prep, jobs, backend, chunk, record, tick, lanes):
    """Run the jobs ``idx`` (one structure) chunk by chunk; yields (job index, met row, trace)."""
    first = jobs[idx[0]]
    plant, ctrl = first[0], first[1]
    p0 = prep[idx[0]]
    kern = batch_for(backend, plant, ctrl)
    ncol = L.N_TR + len(plant.x0)
    if backend == "python":
        # interpreted runs gain nothing from chunks or lanes; one run per call keeps the
        # progress bar live
        size = _chunk_size(p0.nrec, ncol, 1 if chunk is None else chunk)
        lanes, schedule = 1, quiet
    else:
        import numba

        size = _chunk_size(p0.nrec, ncol, chunk, lanes * numba.get_num_threads())
        # hand out one lane group at a time: a diverged run ends early and must not leave
        # a core idle behind a static split
        schedule = functools.partial(numba.parallel_chunksize, 1)
    for start in range(0, len(idx), size):
        part = idx[start : start + size]
        pp, cp, cs, x, refs, ridx, dist, wsigs, widx, rng, trace, met = _pack(part, prep, jobs, p0.nrec, ncol)
        with schedule():
            kern(lanes, pp, cp, cs, x, p0.cfg, refs, ridx, p0.phi, p0.gam, dist, wsigs, widx, rng, trace, met)
        for r, j in enumerate(part):
            yield j, met[r], (trace[r] if record else None)
        if tick is not None:
            tick(len(part))


def _table(arrays):
    ids, rows, index = {}, [], np.empty(len(arrays), dtype=np.int64)
    for i, a in enumerate(arrays):
        k = id(a)
        if k not in ids:
            ids[k] = len(rows)
            rows.append(a)
        index[i] = ids[k]
    return np.ascontiguousarray(np.stack(rows)), index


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
        Runs per kernel call (None: as many as fit in ~8 MB of traces, at most
        ``MAX_CHUNK``; one run per call when interpreted). The results do not depend on it.
    progress : bool
        Show a tqdm bar over the runs.
    lanes : int
        Runs of one configuration interleaved per core by the compiled loop (1: one run
        at a time). The results do not depend on it.

    Returns
    -------
    met : ndarray (runs, N_MET)
        Kernel metrics vectors (see :func:`looplab.engine.result.metrics_dict`).
    traces : list or None
        Per job the trace array (rows recorded, columns ``TRACE_NAMES`` + states).
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend={backend!r}: allowed {', '.join(BACKENDS)}")
    if not (isinstance(lanes, (int, np.integer)) and not isinstance(lanes, bool) and 1 <= lanes <= 64):
        raise ValueError(f"lanes={lanes!r}: must be a whole number from 1 to 64")
    jobs = list(jobs)
    prep = _prepare(jobs, record, {})
    groups: dict[tuple, list[int]] = {}
    for i, p in enumerate(prep):
        groups.setdefault(p.key, []).append(i)
    met = np.zeros((len(jobs), L.N_MET))
    traces: list | None = [None] * len(jobs) if record else None
    bar = None
    tick = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), desc="runs", unit="run")
        tick = bar.update
    try:
        for idx in groups.values():
            for j, m, tr in _run_group(idx, prep, jobs, backend, chunk, record, tick, int(lanes)):
                met[j] = m
                if traces is not None:
                    traces[j] = tr[: int(m[L.M_NREC])].copy()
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
