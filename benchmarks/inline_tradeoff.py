"""Compile time against run time of IR inlining (``LOOPLAB_INLINE=1``, the default, or 0).

For each setting, a fresh process compiles the CTC and PID-FF loops (single run and
batch) on the flagship scenario, then runs a 200-run batch (100 of each) three times.
Prints CPU seconds of the compile and CPU milliseconds per run (the best of three), and
checks that both settings give the same Eq. 24 for every run, bit for bit.
Usage: ``python benchmarks/inline_tradeoff.py``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time


def child():
    from looplab.engine.batch import run_metrics
    from looplab.setups.birotor import BirotorScenario, build, simulate

    s = BirotorScenario()
    sp = s.replace(controller="pid-ff")
    c0 = time.process_time()
    simulate(s, backend="numba", record=False)
    rec = build(s)
    run_metrics([(*rec, 0)])
    simulate(sp, backend="numba", record=False)
    recp = build(sp)
    run_metrics([(*recp, 0)])
    compile_s = time.process_time() - c0
    jobs = [(*rec, i) for i in range(100)] + [(*recp, i) for i in range(100)]
    best = float("inf")
    for _ in range(3):
        c = time.process_time()
        mets = run_metrics(jobs)
        best = min(best, time.process_time() - c)
    print(
        json.dumps(
            {
                "compile_cpu_s": compile_s,
                "cpu_ms_per_run": 1e3 * best / len(jobs),
                "iae": [m["iae"] for m in mets],
                "load": os.getloadavg()[0],
            }
        )
    )


def main():
    out = {}
    for mode in ("1", "0"):
        env = {**os.environ, "LOOPLAB_INLINE": mode}
        p = subprocess.run(
            [sys.executable, os.path.abspath(__file__), "--child"], env=env, check=True, capture_output=True, text=True
        )
        out[mode] = json.loads(p.stdout.strip().splitlines()[-1])
    same = out["1"].pop("iae") == out["0"].pop("iae")
    print(json.dumps({"inline": out["1"], "no_inline": out["0"], "identical_iae": same}, indent=2))


if __name__ == "__main__":
    child() if "--child" in sys.argv else main()
