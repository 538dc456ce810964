"""The general engine's bound batch kernel on arrays packed beforehand (benchmark helper).

:func:`looplab.engine.mimo._batch_groups` packs a batch's jobs, stacks the per-run arrays of
one structure and calls the batch kernel (``run_batch_over`` over the bound loop); :func:`packed` does the same once and
returns a call of the kernel alone, so that a benchmark times the engine's own throughput
without the per-run Python set-up (packing, seeding the generators, naming the metrics).
The arrays the loop advances in place (controller, reference and plant states, the two
noise streams) are copied before each call, so every call runs the same runs.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np


def packed(jobs, lanes: int, backend: str = "numba", batch: bool = True):
    """``(go, n_runs)``: ``go()`` runs ``jobs`` (the general engine's ``(plant, ctrl, ref, run,
    sensors, dist, seed)``, all of one structure; metrics only) through the
    bound batch kernel ``lanes`` at a time, on arrays packed here; returns the metrics array.
    ``batch=False``: the bound single-run kernel (``run_lanes``) instead, every job a lane of
    one call on this thread (``lanes`` unused)."""
    from looplab.core.pcg64 import pcg64_state
    from looplab.engine import mimo as M

    jobs = list(jobs)
    plant, ctrl, ref, run, sensors, dist, _ = jobs[0]
    base = M.pack(plant, ctrl, ref, replace(run, record=False), sensors, dist, 0)
    rows = []
    for j in jobs:
        if tuple(id(v) for v in j[:6]) != tuple(id(v) for v in jobs[0][:6]):
            raise ValueError("packed: the jobs must share their records (a Monte Carlo over seeds)")
        seed = j[6]
        rows.append((*base.per_run[:9], pcg64_state(seed), M._process_stream(seed, base.per_run[8])))
    per = [np.ascontiguousarray(np.stack([r[a] for r in rows])) for a in range(len(base.per_run))]
    fn = M._loop(backend, plant, ctrl, ref, base.cfg[M.K.C_METHOD], batch, M.sizes(base, per))
    n = len(jobs)
    trace = np.zeros((n, base.nrec, base.ncol))
    met = np.zeros((n, base.nmet))
    nl = 1 if backend == "python" else int(lanes)

    def go():
        runs = (*per[:2], per[2].copy(), per[3], per[4].copy(), per[5].copy(), *per[6:9], per[9].copy(), per[10].copy())
        if hasattr(M.K, "R_MET"):  # the loop's arguments as records (issue 24)
            args = (*((nl,) if batch else ()), (*runs, trace, met), base.cfg, base.shared)
        else:  # sources before it: one argument per array
            args = (*((nl,) if batch else ()), *runs[:6], base.cfg, base.shared, *runs[6:], trace, met)
        if backend == "python" or not batch:
            M._call(fn, backend, args)
        else:
            import numba

            with numba.parallel_chunksize(1):  # as the engine's batch: one lane group at a time
                fn(*args)
        return met

    return go, n
