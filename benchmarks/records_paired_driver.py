"""Paired rounds of two checkouts, alternated round by round (issue 24's 3 % warm-speed check).

    python benchmarks/records_paired_driver.py CASE OLD_SRC NEW_SRC [--rounds 40] [--calls 20]
        [--old-cache DIR] [--new-cache DIR] [--cpu N]

Starts ``benchmarks/records_paired.py CASE --serve`` once per checkout (``PYTHONPATH`` = each
``src``), both warm, then asks them for rounds in the order old, new, new, old, ... (each round
``--calls`` calls): two adjacent rounds are a pair, tens of milliseconds apart, so a shared
machine's slow drifts (another job starting, a core's sibling busy) fall on both alike. Prints
the median and quartiles of the paired ratios new / old, wall and CPU, and the load.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def server(case: str, src: str, cache: str | None, calls: int, cpu: str | None) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONPATH": src, "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    if cache:
        env["LOOPLAB_CACHE_DIR"] = cache
    # both servers on one CPU (``--cpu``): each pair's two rounds then share that core's other tenants
    pin = ["taskset", "-c", str(cpu)] if cpu is not None else []
    p = subprocess.Popen(
        [*pin, sys.executable, os.path.join(HERE, "records_paired.py"), case, "--serve", "--calls", str(calls)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        env=env,
    )
    assert p.stdout is not None and p.stdout.readline().strip() == "ready"
    return p


def one(p: subprocess.Popen[str]) -> tuple[float, float]:
    assert p.stdin is not None and p.stdout is not None
    p.stdin.write("go\n")
    p.stdin.flush()
    wall, cpu = p.stdout.readline().split()
    return float(wall), float(cpu)


def quart(xs: list[float]) -> str:
    q = statistics.quantiles(xs, n=4)
    return f"median {statistics.median(xs):.4f} (quartiles {q[0]:.4f}, {q[2]:.4f})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case")
    ap.add_argument("old_src")
    ap.add_argument("new_src")
    ap.add_argument("--rounds", type=int, default=40)
    ap.add_argument("--calls", type=int, default=20)
    ap.add_argument("--old-cache")
    ap.add_argument("--new-cache")
    ap.add_argument("--cpu", help="pin both servers to these CPUs (taskset -c: 0, or 0,1)")
    a = ap.parse_args()
    old = server(a.case, a.old_src, a.old_cache, a.calls, a.cpu)
    new = server(a.case, a.new_src, a.new_cache, a.calls, a.cpu)
    load0 = os.getloadavg()[0]
    ow, nw, oc, nc = [], [], [], []
    for i in range(a.rounds):
        order = ((old, ow, oc), (new, nw, nc)) if i % 2 == 0 else ((new, nw, nc), (old, ow, oc))
        for p, w, c in order:
            x, y = one(p)
            w.append(x)
            c.append(y)
    for p in (old, new):
        assert p.stdin is not None
        p.stdin.close()
        p.wait()
    rw = [n / o for n, o in zip(nw, ow)]
    rc = [n / o for n, o in zip(nc, oc)]
    out = {
        "case": a.case,
        "rounds": a.rounds,
        "calls": a.calls,
        "old_median_ms": 1e3 * statistics.median(ow),
        "new_median_ms": 1e3 * statistics.median(nw),
        "old_best_ms": 1e3 * min(ow),
        "new_best_ms": 1e3 * min(nw),
        "wall_ratio_median": statistics.median(rw),
        "cpu_ratio_median": statistics.median(rc),
        "best_ratio": min(nw) / min(ow),
        "load": [load0, os.getloadavg()[0]],
    }
    print(f"{a.case}: wall new/old {quart(rw)}; cpu new/old {quart(rc)}; best {out['best_ratio']:.4f}")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
