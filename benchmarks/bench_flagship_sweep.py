"""The flagship's Monte Carlo (``looplab.plants.birotor.monte_carlo``: the general engine's batch
on ``plants/birotor/system.py: general_engine_records``), warm, in rounds after a warm-up.

Cases: the sweep of ``looplab birotor sweep --lambdas 1.75,2,2.25,2.5,2.75,3 --seeds 1000``
(6 x 1000 CTC runs) and the PID-FF of Table 3, with and without a torque window (2 x 200).
Each round checks that it returns the warm-up's metrics dicts, bit for bit.

Writes benchmarks/results/flagship_sweep.json and prints a table. Run:
``.venv/bin/python benchmarks/bench_flagship_sweep.py [--rounds 3]``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "src"))

LAMBDAS = (1.75, 2.0, 2.25, 2.5, 2.75, 3.0)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    from looplab.plants.birotor.monte_carlo import monte_carlo
    from looplab.plants.birotor.setup import BirotorScenario

    cases = {
        "ctc sweep 6 x 1000": ([BirotorScenario(controller="ctc", lam=lam) for lam in LAMBDAS], range(1000)),
        "pid-ff 2 x 200": (
            [
                BirotorScenario(controller="pid-ff"),
                BirotorScenario(controller="pid-ff", disturbance=((12.0, 13.0, 0.05),)),
            ],
            range(200),
        ),
    }
    out = {"computed_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "load": os.getloadavg()[0], "cases": {}}
    print(f"{'case':22s} {'min s':>8s} {'runs/s':>9s}  same metrics")
    for name, (scen, seeds) in cases.items():
        seeds = list(seeds)
        ref = monte_carlo(scen, seeds)  # warm-up (compiles)
        same, times = True, []
        for _ in range(a.rounds):
            t0 = time.perf_counter()
            r = monte_carlo(scen, seeds)
            times.append(time.perf_counter() - t0)
            same = same and r == ref
        runs = len(scen) * len(seeds)
        out["cases"][name] = {"seconds": times, "runs": runs, "runs_per_s": runs / min(times), "same": same}
        print(f"{name:22s} {min(times):8.3f} {runs / min(times):9.0f}  {same}")
    os.makedirs(os.path.join(HERE, "results"), exist_ok=True)
    with open(os.path.join(HERE, "results", "flagship_sweep.json"), "w") as f:
        json.dump(out, f, indent=1)
    return 0 if all(c["same"] for c in out["cases"].values()) else 1


if __name__ == "__main__":
    sys.exit(main())
