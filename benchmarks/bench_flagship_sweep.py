"""The flagship's Monte Carlo in its two forms of records, on the one (general) engine: the
single-output records (``engine="tuned"``: ``looplab.plants.birotor.setup.build`` run by
``looplab.engine.batch`` through bound adapter kernels) against the birotor's own general
records (``engine="general"``: ``plants/birotor/system.py: general_engine_records``;
``"auto"``, the default, picks them for the CTC and the PID-FF), in one process, alternating
rounds after a warm-up of each. (Before issue 10 ``"tuned"`` was a second, tuned loop; that loop
is gone, so the ratio is now the price of the adapters.)

Cases: the sweep of ``looplab birotor sweep --lambdas 1.75,2,2.25,2.5,2.75,3 --seeds 1000``
(6 x 1000 CTC runs) and the PID-FF of Table 3, with and without a torque window (2 x 200).
Each round checks that both forms return the same metrics dicts, bit for bit.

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
    print(f"{'case':22s} {'tuned min s':>12s} {'general min s':>14s} {'ratio':>7s}  same metrics")
    for name, (scen, seeds) in cases.items():
        seeds = list(seeds)
        ref = {eng: monte_carlo(scen, seeds, engine=eng) for eng in ("tuned", "general")}  # warm-up (compiles)
        same = ref["tuned"] == ref["general"]
        times: dict = {"tuned": [], "general": []}
        for _ in range(a.rounds):
            for eng in ("tuned", "general"):
                t0 = time.perf_counter()
                r = monte_carlo(scen, seeds, engine=eng)
                times[eng].append(time.perf_counter() - t0)
                same = same and r == ref["tuned"]
        tt, tg = min(times["tuned"]), min(times["general"])
        out["cases"][name] = {"tuned_s": times["tuned"], "general_s": times["general"], "ratio": tg / tt, "same": same}
        print(f"{name:22s} {tt:12.3f} {tg:14.3f} {tg / tt:7.3f}  {same}")
    os.makedirs(os.path.join(HERE, "results"), exist_ok=True)
    with open(os.path.join(HERE, "results", "flagship_sweep.json"), "w") as f:
        json.dump(out, f, indent=1)
    return 0 if all(c["same"] for c in out["cases"].values()) else 1


if __name__ == "__main__":
    sys.exit(main())
