"""How much a second core adds on this machine, independent of looplab's threading.

Runs the same single-threaded workload (a 400-run flagship batch on the general engine, the
birotor's general records, ``looplab.plants.birotor.monte_carlo.monte_carlo``, 16 lanes,
one numba thread) in one process alone, then in two processes at once (both compile first, then
start together). If the machine's two vCPUs were independent cores, each of the two
processes would run as fast as the one alone; on two hyperthreads of one physical core
they share the core's execution units and slow each other down. Prints and writes
``benchmarks/results/two_cores.json``: seconds per run alone and together, and the
throughput of two processes over one. Usage: ``python benchmarks/two_cores.py``.
"""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys
import time

OUT = pathlib.Path(__file__).parent / "results" / "two_cores.json"


def child(start_at: float) -> None:
    from looplab.plants.birotor.monte_carlo import monte_carlo
    from looplab.plants.birotor.setup import BirotorScenario

    s = BirotorScenario()
    seeds = list(range(400))
    monte_carlo([s], seeds[:16])  # compile or load
    while time.time() < start_at:
        time.sleep(0.01)
    best = float("inf")
    for _ in range(3):
        t = time.perf_counter()
        monte_carlo([s], seeds)
        best = min(best, time.perf_counter() - t)
    print(json.dumps({"s_per_run": best / len(seeds)}))


def run(n: int) -> list[float]:
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    start = time.time() + 60.0  # after every child has compiled
    procs = [
        subprocess.Popen([sys.executable, __file__, "--child", str(start)], env=env, stdout=subprocess.PIPE, text=True)
        for _ in range(n)
    ]
    return [json.loads(p.communicate()[0].strip().splitlines()[-1])["s_per_run"] for p in procs]


def main() -> None:
    alone = run(1)[0]
    together = run(2)
    out = {
        "s_per_run_alone": alone,
        "s_per_run_two_processes": together,
        "slowdown_each": [t / alone for t in together],
        "throughput_two_over_one": sum(alone / t for t in together),
        "load_avg": os.getloadavg()[0],
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(out, indent=2) + "\n")
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    if "--child" in sys.argv:
        child(float(sys.argv[sys.argv.index("--child") + 1]))
    else:
        main()
