"""Start-up time of the command line: wall-clock seconds of CLI commands in new processes.

Each command runs first with an empty numba cache (``LOOPLAB_CACHE_DIR`` a fresh folder:
"cold", what the first call ever on a machine pays, compilation included), then again in
new processes with that cache filled ("warm": the median of ``--repeat`` calls). The
compiled loop and batch are loaded from numba's on-disk cache then (``looplab.core.kernel.bound``).

Targets (issue 10, on the project's 2-core machine, warm): ``birotor simulate --controller
ctc --json`` <= 1.0 s, ``birotor sweep --lambdas 1.75,...,3 --seeds 1000 --json`` <= 3 s.

Usage: ``python benchmarks/startup.py [--repeat 3] [--out benchmarks/results/startup.json]``
(``make bench`` runs it after ``benchmarks/run.py``).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
EXE = os.path.join(os.path.dirname(sys.executable), "looplab")

COMMANDS = {
    "help": (["--help"], None),
    "simulate_ctc": (["birotor", "simulate", "--controller", "ctc", "--json"], 1.0),
    "sweep_6x1000": (["birotor", "sweep", "--lambdas", "1.75,2,2.25,2.5,2.75,3", "--seeds", "1000", "--json"], 3.0),
    # the general engine, a MIMO plant with four dead times
    "simulate_wood_berry": (["simulate", "wood-berry", "--controller", "pi", "--json"], None),
    "sweep_wood_berry_2x500": (
        [
            "sweep",
            "wood-berry",
            "--vary",
            "kp=0.375,-0.075;0.3,-0.06",
            "--seeds",
            "500",
            "--set",
            "sigma=0.01",
            "--json",
        ],
        None,
    ),
}


def load() -> float:
    return os.getloadavg()[0]


def wall(args, cache: str) -> float:
    t0 = time.perf_counter()
    p = subprocess.run([EXE, *args], capture_output=True, text=True, env={**os.environ, "LOOPLAB_CACHE_DIR": cache})
    t = time.perf_counter() - t0
    if p.returncode != 0 or "NumbaWarning" in p.stderr:
        raise SystemExit(f"looplab {' '.join(args)} failed (rc {p.returncode}):\n{p.stderr[-2000:]}")
    return t


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="warm calls per command (the median is reported)")
    ap.add_argument("--out", default=os.path.join(HERE, "results", "startup.json"))
    args = ap.parse_args(argv)
    res = {
        "when": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "commands": {},
    }
    for name, (cmd, target) in COMMANDS.items():
        with tempfile.TemporaryDirectory() as cache:  # each command cold on its own
            l0 = load()
            cold = wall(cmd, cache)
            warm = [wall(cmd, cache) for _ in range(args.repeat)]
            row = {
                "command": "looplab " + " ".join(cmd),
                "cold_s": round(cold, 3),
                "warm_median_s": round(statistics.median(warm), 3),
                "warm_s": [round(w, 3) for w in warm],
                "target_warm_s": target,
                "load_before": round(l0, 2),
                "load_after": round(load(), 2),
            }
            if target is not None:
                row["met"] = row["warm_median_s"] <= target
            res["commands"][name] = row
            print(
                f"  {row['command']}: cold {cold:.2f} s, warm {row['warm_median_s']:.2f} s "
                f"(target {target}), load {l0:.2f}",
                flush=True,
            )
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as fh:
        json.dump(res, fh, indent=2)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
