"""Compile time against run time of IR inlining (``LOOPLAB_INLINE=1``, the default, or 0).

For each setting, a fresh process (with an empty numba cache of its own) compiles the CTC
and PID-FF loops of the flagship on the general engine, the one loop since issue 10: the
single run (``looplab.plants.birotor.setup.simulate``) and the batch
(``looplab.plants.birotor.monte_carlo.monte_carlo``, what ``looplab birotor sweep``
runs), both on the birotor's general records. Then it runs a 200-run batch (100 of each)
three times. Prints CPU seconds of the compile and CPU milliseconds per run (the best of
three), and checks that both settings give the same Eq. 24 for every run, bit for bit.
Usage: ``python benchmarks/inline_tradeoff.py``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time


def compile_flagship():
    """``(ctc, pid_ff, cpu_s)``: the flagship's two scenarios after compiling their single runs
    and batches in this process (also benchmarks/inline_copies.py's compile)."""
    from looplab.plants.birotor.monte_carlo import monte_carlo
    from looplab.plants.birotor.setup import BirotorScenario, simulate

    s = BirotorScenario()
    sp = s.replace(controller="pid-ff")
    c0 = time.process_time()
    simulate(s, backend="numba", record=False)
    monte_carlo([s], [0])
    simulate(sp, backend="numba", record=False)
    monte_carlo([sp], [0])
    return s, sp, time.process_time() - c0


def child():
    from looplab.plants.birotor.monte_carlo import monte_carlo

    s, sp, compile_s = compile_flagship()
    best = float("inf")
    for _ in range(3):
        c = time.process_time()
        res = monte_carlo([s, sp], range(100))
        best = min(best, time.process_time() - c)
    mets = res[0] + res[1]
    print(
        json.dumps(
            {
                "compile_cpu_s": compile_s,
                "cpu_ms_per_run": 1e3 * best / len(mets),
                "iae": [m["iae"] for m in mets],
                "load": os.getloadavg()[0],
            }
        )
    )


def main():
    out = {}
    for mode in ("1", "0"):
        with tempfile.TemporaryDirectory() as cache:  # a cold compile in each setting
            env = {**os.environ, "LOOPLAB_INLINE": mode, "LOOPLAB_CACHE_DIR": cache}
            p = subprocess.run(
                [sys.executable, os.path.abspath(__file__), "--child"],
                env=env,
                check=True,
                capture_output=True,
                text=True,
            )
        out[mode] = json.loads(p.stdout.strip().splitlines()[-1])
    same = out["1"].pop("iae") == out["0"].pop("iae")
    print(json.dumps({"inline": out["1"], "no_inline": out["0"], "identical_iae": same}, indent=2))


if __name__ == "__main__":
    child() if "--child" in sys.argv else main()
