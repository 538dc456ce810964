"""The flagship's single run split in two: the compiled loop alone (its bound kernel called on
arrays packed once) and the public ``simulate`` (records, packing, result), in a warm process.

    .venv/bin/python benchmarks/single_run_kernel.py [--calls 40] [--rounds 5]

Prints the best and the median of the rounds, each the mean of ``--calls`` calls, with the load
average; docs/performance.md ("The one engine") quotes it. Written so that it runs on older
sources as well (``PYTHONPATH=<old checkout>/src``), to compare two versions in the same minutes.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from dataclasses import replace

import numpy as np

try:
    from looplab.plants.birotor.setup import BirotorScenario, simulate
except ImportError:  # sources before the move to plants/birotor
    from looplab.setups.birotor import BirotorScenario, simulate  # type: ignore[no-redef]
from looplab.engine import mimo as M
from looplab.plants.birotor.system import general_engine_records


def rounds_of(fn, calls: int, rounds: int) -> list[float]:
    fn()
    out = []
    for _ in range(rounds):
        t = time.perf_counter()
        for _ in range(calls):
            fn()
        out.append((time.perf_counter() - t) / calls * 1e3)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=40)
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args()
    s = BirotorScenario()
    plant, ctrl, ref, run, sensors, dist = general_engine_records(s)
    run = replace(run, record=False)
    pk = M.pack(plant, ctrl, ref, run, sensors, dist, seed=1)
    fn = M._loop("numba", plant, ctrl, ref, pk.cfg[M.K.C_METHOD], False, M.sizes(pk))
    per = tuple(np.ascontiguousarray(x)[None] for x in pk.per_run)
    trace, met = np.zeros((1, pk.nrec, pk.ncol)), np.zeros((1, pk.nmet))

    if hasattr(M.K, "R_MET"):  # the loop's arguments as records (issue 24)

        def kernel():
            runs = (per[0], per[1], per[2].copy(), per[3], per[4].copy(), per[5].copy(), *per[6:], trace, met)
            fn(runs, pk.cfg, pk.shared)

    else:  # sources before it: one argument per array

        def kernel():
            fn(
                per[0],
                per[1],
                per[2].copy(),
                per[3],
                per[4].copy(),
                per[5].copy(),
                pk.cfg,
                pk.shared,
                *per[6:],
                trace,
                met,
            )

    for name, f in (
        ("kernel", kernel),
        ("simulate", lambda: simulate(s, seed=1, backend="numba", record=False)),
    ):
        r = rounds_of(f, a.calls, a.rounds)
        print(f"{name:8s} best {min(r):.3f} ms, median {statistics.median(r):.3f} ms (load {os.getloadavg()[0]:.2f})")
    print(f"Eq. 24 of seed 1: {simulate(s, seed=1, backend='numba').metrics['iae']!r}")


if __name__ == "__main__":
    main()
