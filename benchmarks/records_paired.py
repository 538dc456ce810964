"""One round of the warm loop timings that issue 24's records change must keep (paired rounds).

    PYTHONPATH=<checkout>/src python benchmarks/records_paired.py CASE [--calls N] [--rounds R]

CASE: ``single`` (the flagship's bound single-run kernel, ``benchmarks/single_run_kernel.py``'s
"kernel" row; ``single-driven`` with a driven torque input, ``single-fractional`` with a dead
time of 5.625 periods, ``single-euler`` under the paper's explicit Euler at 16 ms; each with ``+shared`` appended: bound inside ``shared_bindings``; ``+together``: and
the flagship study's one loop, ``plants.birotor.one_loop.together``), ``simulate`` (its public ``simulate``), ``batch`` (the flagship's bound batch
kernel over 64 seeds, ``benchmarks/packed_batch.py``, as ``benchmarks/run.py``'s kernel-only
batch row), ``batch-wb`` (Wood-Berry under PI, 2048 seeds: short runs, where a call's fixed
cost shows). Prints one JSON line: the median and best of ``--rounds`` rounds (each the mean of
``--calls`` calls, seconds) and the load. Runs on sources before and after the change, so that
a driver can alternate the two checkouts in separate processes.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from dataclasses import replace

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))


def _case(name: str):
    """The case's call; a name ending in ``+shared`` binds its loop inside
    ``engine.mimo.shared_bindings`` where the checkout has it (else as plain); ``+together``
    inside it and ``plants.birotor.one_loop.together`` (the flagship study's one loop; else
    as ``+shared``)."""
    if name.endswith("+together"):
        from looplab.engine import mimo as M
        from looplab.plants.birotor import one_loop

        ctx = getattr(one_loop, "together", None)
        if ctx is None:
            return _case(name[: -len("+together")] + "+shared")
        with M.shared_bindings(), ctx():
            return _plain_case(name[: -len("+together")])
    if name.endswith("+shared"):
        from looplab.engine import mimo as M

        ctx = getattr(M, "shared_bindings", None)
        if ctx is None:
            return _plain_case(name[: -len("+shared")])
        with ctx():
            return _plain_case(name[: -len("+shared")])
    return _plain_case(name)


def _plain_case(name: str):
    from looplab.engine import mimo as M
    from looplab.plants.birotor.setup import BirotorScenario, simulate
    from looplab.plants.birotor.system import general_engine_records

    s = BirotorScenario()
    if name == "simulate":
        return lambda: simulate(s, seed=1, backend="numba", record=False)
    if name in ("single", "single-driven", "single-fractional", "single-euler"):
        if name == "single-fractional":  # 90 ms = 5.625 controller periods: a fractional channel
            s = s.replace(plant=s.plant.replace(tau=0.09))
        if name == "single-euler":  # the paper's script: explicit Euler, one step per 16 ms period
            s = s.replace(integrator="euler", inner_step=0.016)
        plant, ctrl, ref, run, sensors, dist = general_engine_records(s)
        if name == "single-driven":  # Fig. 12's torque input, two windows and white noise
            from looplab.engine.system import Disturbances

            dist = Disturbances(
                windows=((20.0, 30.0, 0.02, "torque"), (60.0, 65.0, -0.01, "torque")), noise={"torque": 1e-4}
            )
        pk = M.pack(plant, ctrl, ref, replace(run, record=False), sensors, dist, seed=1)
        fn = M._loop("numba", plant, ctrl, ref, pk.cfg[M.K.C_METHOD], False, M.sizes(pk))
        per = tuple(np.ascontiguousarray(x)[None] for x in pk.per_run)
        trace, met = np.zeros((1, pk.nrec, pk.ncol)), np.zeros((1, pk.nmet))
        if hasattr(M.K, "R_MET"):
            return lambda: fn(
                (per[0], per[1], per[2].copy(), per[3], per[4].copy(), per[5].copy(), *per[6:], trace, met),
                pk.cfg,
                pk.shared,
            )
        return lambda: fn(
            per[0], per[1], per[2].copy(), per[3], per[4].copy(), per[5].copy(), pk.cfg, pk.shared, *per[6:], trace, met
        )
    import packed_batch

    if name == "batch":
        rec = general_engine_records(s)
        return packed_batch.packed([(*rec, seed) for seed in range(64)], M.LANES)[0]
    if name == "batch-wb":
        from looplab import registry as R

        pm = R.plant("wood-berry")
        cm = R.get_controller("pi", pm)
        p, c, sc = R.split_settings({"sigma": "0.01"}, pm, cm, pm.scenario())
        rec = pm.records(p, cm, c, sc)
        return packed_batch.packed([(*rec, seed) for seed in range(2048)], M.LANES)[0]
    raise SystemExit(
        f"case={name!r}: allowed single, single-driven, single-fractional, single-euler, simulate, batch, batch-wb"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case")
    ap.add_argument("--calls", type=int, default=20)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument(
        "--serve",
        action="store_true",
        help="one round per line read from stdin, its wall and CPU seconds per call printed (a driver "
        "alternates two checkouts' servers round by round: benchmarks/records_paired_driver.py)",
    )
    a = ap.parse_args()
    fn = _case(a.case)
    fn()
    fn()
    if a.serve:
        print("ready", flush=True)
        for _ in sys.stdin:
            t, c = time.perf_counter(), time.process_time()
            for _ in range(a.calls):
                fn()
            print(f"{(time.perf_counter() - t) / a.calls} {(time.process_time() - c) / a.calls}", flush=True)
        return
    out, cpu = [], []
    for _ in range(a.rounds):
        t, c = time.perf_counter(), time.process_time()
        for _ in range(a.calls):
            fn()
        out.append((time.perf_counter() - t) / a.calls)
        cpu.append((time.process_time() - c) / a.calls)
    print(
        json.dumps(
            {
                "case": a.case,
                "median_s": statistics.median(out),
                "best_s": min(out),
                "rounds": out,
                # CPU seconds of the process per call (all its threads): on a shared machine less
                # disturbed by other processes than the wall clock
                "cpu_median_s": statistics.median(cpu),
                "cpu_best_s": min(cpu),
                "load": os.getloadavg()[0],
            }
        )
    )


if __name__ == "__main__":
    main()
