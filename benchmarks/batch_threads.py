"""Could a batch drop its own compiled wrapper? (issue 25: a cold flagship run compiles 16 loops
and 12 batch wrappers, ``run_batch_lanes``, parallel=True.)

    python benchmarks/batch_threads.py CASE [--seeds N] [--calls C] [--rounds R]

The alternative measured here: the single-run binding (``run_lanes``, compiled with
``nogil=True``) called by Python threads, one per numba thread, each taking the next lane group
from a shared counter (as ``numba.parallel_chunksize(1)`` hands them out). Prints one JSON line:
whether the bits equal the compiled batch's, the compile (or load) seconds of each binding's
first call in this process, and the warm seconds per call of both (median of ``--rounds``
rounds, each the mean of ``--calls`` calls; rounds alternate the two). CASE: ``flagship`` (the
CTC, metrics only), ``wood-berry`` (PI, short runs: a call's fixed cost shows).
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import statistics
import threading
import time
from dataclasses import replace

import numpy as np


def records(case: str):
    if case == "flagship":
        from looplab.plants.birotor.setup import BirotorScenario
        from looplab.plants.birotor.system import general_engine_records

        plant, ctrl, ref, run, sensors, dist = general_engine_records(BirotorScenario())
        return plant, ctrl, ref, replace(run, record=False), sensors, dist
    from looplab import registry as R

    pm = R.plant("wood-berry")
    cm = R.get_controller("pi", pm)
    p, c, sc = R.split_settings({"sigma": "0.01"}, pm, cm, pm.scenario())
    plant, ctrl, ref, run, sensors, dist = pm.records(p, cm, c, sc)
    return plant, ctrl, ref, replace(run, record=False), sensors, dist


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case", choices=("flagship", "wood-berry"))
    ap.add_argument("--seeds", type=int, default=64)
    ap.add_argument("--calls", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args()

    import numba

    from looplab.core import kernel as KN
    from looplab.engine import mimo as M
    from looplab.engine import mimo_loop as K

    # the single-run binding with nogil (its own cache folder: the options are in the digest)
    KN._OPTIONS.setdefault(id(K.run_lanes), {})["nogil"] = True
    rec = records(a.case)
    plant, ctrl, ref = rec[:3]
    base = M.pack(*rec, 0)
    per = [np.ascontiguousarray(np.stack([M._reseeded(base, s).per_run[i] for s in range(a.seeds)])) for i in range(11)]
    consts = M.sizes(base, per)
    method = base.cfg[K.C_METHOD]
    n, lanes, nthreads = a.seeds, M.LANES, numba.get_num_threads()

    def fresh():
        runs = list(per)
        for i in (K.R_CS, K.R_RS, K.R_X, K.R_RNG, K.R_RNG2):
            runs[i] = runs[i].copy()
        return (*runs, np.zeros((n, base.nrec, base.ncol)), np.zeros((n, base.nmet)))

    # the single-run loop first: the batch wrapper's own compile is then what its first call adds
    t = time.perf_counter()
    single = M._loop("numba", plant, ctrl, ref, method, False, consts)
    single(K.runs_rows(fresh(), 0, 1), base.cfg, base.shared)
    first_single = time.perf_counter() - t
    t = time.perf_counter()
    batch = M._loop("numba", plant, ctrl, ref, method, True, consts)
    r_batch = fresh()
    with numba.parallel_chunksize(1):
        batch(lanes, r_batch, base.cfg, base.shared)
    first_batch = time.perf_counter() - t

    def threaded(runs):
        groups = (n + lanes - 1) // lanes
        counter = itertools.count()

        def worker():
            while True:
                g = next(counter)  # atomic under the GIL: each group once, in order of asking
                if g >= groups:
                    return
                single(K.runs_rows(runs, g * lanes, min(n, (g + 1) * lanes)), base.cfg, base.shared)

        ts = [threading.Thread(target=worker) for _ in range(nthreads)]
        for th in ts:
            th.start()
        for th in ts:
            th.join()

    r_thr = fresh()
    threaded(r_thr)
    same = all(np.array_equal(x, y) for x, y in zip(r_batch, r_thr))

    def go_batch():
        with numba.parallel_chunksize(1):
            batch(lanes, fresh(), base.cfg, base.shared)

    def go_thr():
        threaded(fresh())

    tb, tt = [], []
    for _ in range(a.rounds):
        for fn, out in ((go_batch, tb), (go_thr, tt)):
            t = time.perf_counter()
            for _ in range(a.calls):
                fn()
            out.append((time.perf_counter() - t) / a.calls)
    print(
        json.dumps(
            {
                "case": a.case,
                "seeds": n,
                "threads": nthreads,
                "bits_equal": same,
                "first_call_batch_s": first_batch,
                "first_call_single_nogil_s": first_single,
                "batch_median_s": statistics.median(tb),
                "threads_median_s": statistics.median(tt),
                "ratio_threads_over_batch": statistics.median(tt) / statistics.median(tb),
                "batch_rounds": tb,
                "threads_rounds": tt,
                "load": os.getloadavg()[0],
            }
        )
    )


if __name__ == "__main__":
    main()
