"""The flagship's warm batch in this process, for comparing two checkouts one process at a time.

    for i in 1 2 3 4; do
      PYTHONPATH=OLD/src python benchmarks/batch_sources.py old
      PYTHONPATH=NEW/src LOOPLAB_CACHE_DIR=/tmp/new-cache python benchmarks/batch_sources.py new
    done

2000 runs of Eq. 24's scenario (seeds 0..1999), 16 lanes, numba's threads: a warm-up, then the
median and best of 5 batches. One process per measurement and never two at once: a process
kept alive beside another (an OpenMP pool spinning after its region) takes the cores from it.
"""

from __future__ import annotations

import statistics
import sys
import time

import numba

import looplab
from looplab.engine.mimo import run_system_metrics
from looplab.plants.birotor.monte_carlo import GENERAL_LANES
from looplab.plants.birotor.setup import BirotorScenario
from looplab.plants.birotor.system import general_engine_records


def main() -> None:
    label = sys.argv[1] if len(sys.argv) > 1 else "this"
    jobs = [(*general_engine_records(BirotorScenario()), seed) for seed in range(2000)]
    run_system_metrics(jobs[:64], lanes=GENERAL_LANES)
    run_system_metrics(jobs, lanes=GENERAL_LANES)
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        met = run_system_metrics(jobs, lanes=GENERAL_LANES)
        times.append(time.perf_counter() - t0)
    print(
        f"{label}: median {statistics.median(times):.4f} s, best {min(times):.4f} s, "
        f"{numba.get_num_threads()} threads, Eq. 24 of seed 1 {met[1]['iae']!r} ({looplab.__file__})"
    )


if __name__ == "__main__":
    main()
