"""Instructions per controller period of the general engine, the flagship in its general
records, counted by callgrind (wall-clock time on a shared, loaded machine is noise; an
instruction count is not).

The cases, each warm (a first, native process compiles into a private numba cache; the
counted process, under callgrind, loads from it):

* ``general``: the flagship scenario (``BirotorScenario()``) in its general records
  (``general_engine_run``);
* ``woodberry``: the compiled Wood-Berry batch (BLT PI, sensor noise 0.01, 64 runs in lanes
  of 8, one worker thread), packed once and the bound batch kernel called directly.
* ``batch-general`` / ``batch-mc``: the flagship's batch of 64 seeds, metrics only, as a
  sweep runs it (``run_system_batch`` on records built once / ``monte_carlo``, which names
  the metrics in single-output dicts), Python included (not in the default cases).

One counted process builds and runs every case once, then runs each ``reps`` times between
two callgrind dumps (``--dump-before=getppid``; ``os.getppid()`` marks them), so import,
cache loading and the first call fall outside. Per case it reports the instructions of the
dump per controller period (everything: the Python around each run and the batch's worker
thread too) and the inclusive count of the dispatcher's native calls (``call_cfunc``: the
compiled code alone; 0 for the batch, whose work runs on the worker thread).

Both processes compile for ``NUMBA_CPU_NAME=haswell`` (numba keys its cache by the CPU, and
valgrind's virtual CPU lacks the host's AVX-512), so the counts are of AVX2 code.

Usage: ``python benchmarks/general_engine_instructions.py [--reps 2] [--cases general,woodberry]
[--inner-step 0.016] [--lanes 16] [--out FILE]`` (``--inner-step``: the flagship's inner step, default the scenario's 4 ms;
counts at two steps split a period into its inner steps and the rest; ``--lanes``: the general
batch's lanes, default ``engine.mimo.LANES``)
(needs ``valgrind``; takes minutes: callgrind runs ~50x slower than native). Prints a table and
the JSON of the counts. ``LOOPLAB_CACHE_DIR`` / ``NUMBA_CACHE_DIR`` are set to a private
temporary folder unless given.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import subprocess
import sys
import tempfile

CASES = ("general", "woodberry", "batch-general", "batch-mc")
N_BATCH = 64


def _woodberry_call():
    """The bound batch kernel of Wood-Berry's PI batch and its packed arguments."""
    import numpy as np

    from looplab import registry as R
    from looplab.engine import mimo as M
    from looplab.engine.mimo import K

    pm = R.plant("wood-berry")
    cm = R.get_controller("pi", pm)
    p, c, sc = R.split_settings({"sigma": "0.01"}, pm, cm, pm.scenario())
    plant, ctrl, ref, run, sensors, dist = pm.records(p, cm, c, sc)
    from dataclasses import replace

    packed = [M.pack(plant, ctrl, ref, replace(run, record=False), sensors, dist, s) for s in range(N_BATCH)]
    p0 = packed[0]
    per = [np.ascontiguousarray(np.stack([q.per_run[a] for q in packed])) for a in range(len(p0.per_run))]
    fn = M._loop("numba", plant, ctrl, ref, p0.cfg[K.C_METHOD], True, M.sizes(p0, per))
    periods = N_BATCH * int(p0.cfg[K.C_NCTRL])

    def call():
        x, cs, rs = per[5].copy(), per[2].copy(), per[4].copy()
        trace = np.zeros((N_BATCH, 0, p0.ncol))
        met = np.zeros((N_BATCH, p0.nmet))
        if hasattr(K, "R_MET"):  # the loop's arguments as records (issue 24)
            fn(M.LANES, (per[0], per[1], cs, per[3], rs, x, *per[6:], trace, met), p0.cfg, p0.shared)
        else:  # sources before it: one argument per array
            fn(M.LANES, per[0], per[1], cs, per[3], rs, x, p0.cfg, p0.shared, *per[6:], trace, met)
        return met

    return call, periods


def _flagship_batch(case: str):
    """The flagship's batch (``BirotorScenario()``, ``N_BATCH`` seeds, metrics only) as a sweep
    runs it: ``monte_carlo`` (its single-output metrics dicts), or ``run_system_batch``
    on the records of ``general_engine_records`` (built once, as a sweep does)."""
    import dataclasses

    from looplab.engine import mimo as M
    from looplab.plants.birotor import system as BS
    from looplab.plants.birotor.monte_carlo import monte_carlo
    from looplab.plants.birotor.setup import BirotorScenario

    s = BirotorScenario()
    seeds = list(range(N_BATCH))
    periods = N_BATCH * int(round(s.total_time / s.Ts))
    if case == "batch-mc":
        return (lambda: monte_carlo([s], seeds, backend="numba")), periods
    plant, ctrl, ref, run, sensors, dist = BS.general_engine_records(s)
    run = dataclasses.replace(run, record=False)
    jobs = [(plant, ctrl, ref, run, sensors, dist, sd) for sd in seeds]
    lanes = int(os.environ.get("LOOPLAB_BENCH_LANES", M.LANES))
    return (lambda: M.run_system_batch(jobs, backend="numba", lanes=lanes)), periods


def _single(case: str):
    from looplab.plants.birotor.setup import BirotorScenario
    from looplab.plants.birotor.system import general_engine_run

    inner = os.environ.get("LOOPLAB_BENCH_INNER_STEP")
    s = BirotorScenario(inner_step=float(inner)) if inner else BirotorScenario()
    return (lambda: general_engine_run(s, seed=1, backend="numba")), int(round(s.total_time / s.Ts))


def child(cases: list, n: int) -> None:
    """Build (or load) and run every case once, uncounted; then run each ``n`` times, a
    callgrind dump (``os.getppid``, see :func:`main`) before and after each."""
    calls = {
        c: (_woodberry_call() if c == "woodberry" else _flagship_batch(c) if c.startswith("batch") else _single(c))
        for c in cases
    }
    for f, _ in calls.values():
        f()
    periods = {}
    for c in cases:
        f, periods[c] = calls[c]
        os.getppid()  # dump: what came before is not this case's
        for _ in range(n):
            f()
        os.getppid()  # dump: this case's count
    print(json.dumps(periods))


def _dump_totals(out: str) -> list:
    """Each dump's count of instructions, in the order of the dumps."""
    files = sorted(
        glob.glob(out + ".*"), key=lambda f: int(f.rsplit(".", 1)[1]) if f.rsplit(".", 1)[1].isdigit() else -1
    )
    totals = []
    for f in files:
        total = None
        with open(f) as fh:
            for line in fh:
                if line.startswith("totals:") or line.startswith("summary:"):
                    total = int(line.split()[1])
        native = 0
        if total:
            # inclusive cost of the dispatcher's native calls: the compiled code alone
            a = subprocess.run(["callgrind_annotate", "--inclusive=yes", f], capture_output=True, text=True).stdout
            for line in a.splitlines():
                if "call_cfunc" in line:
                    native = max(native, int(line.split()[0].replace(",", "")))
        totals.append((total or 0, native))
    return totals


def counting_env(tmp: str) -> dict:
    """The environment of a counted child process: its own numba cache under ``tmp`` (unless
    one is given) and one compile target for the native and the counted run."""
    cache = os.environ.get("LOOPLAB_CACHE_DIR") or os.path.join(tmp, "cache")
    return {
        **os.environ,
        "LOOPLAB_CACHE_DIR": cache,
        "NUMBA_CACHE_DIR": os.environ.get("NUMBA_CACHE_DIR") or os.path.join(cache, "numba"),
        # one target for the native compile and the counted run: numba keys its cache by the
        # CPU's name and features, and valgrind's virtual CPU has no AVX-512 (the host may)
        "NUMBA_CPU_NAME": "haswell",
        "NUMBA_CPU_FEATURES": "",
        "NUMBA_NUM_THREADS": "1",
        "NUMBA_THREADING_LAYER": "workqueue",
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=2)
    ap.add_argument("--cases", default=",".join(CASES[:2]))
    ap.add_argument("--inner-step", type=float, default=None, help="the flagship's inner step, s (default 0.004)")
    ap.add_argument("--lanes", type=int, default=None, help="lanes of the batch-general case (default mimo.LANES)")
    ap.add_argument("--out", default=None, help="also write the JSON of the counts to this file")
    args = ap.parse_args(argv)
    if args.inner_step is not None:
        os.environ["LOOPLAB_BENCH_INNER_STEP"] = repr(args.inner_step)
    if args.lanes is not None:
        os.environ["LOOPLAB_BENCH_LANES"] = str(args.lanes)
    tmp = tempfile.mkdtemp(prefix="looplab-instr-")
    env = counting_env(tmp)
    cases = [c for c in args.cases.split(",") if c]
    for c in cases:
        if c not in CASES:
            raise SystemExit(f"--cases: {c!r} is not one of {', '.join(CASES)}")
    me = [sys.executable, os.path.abspath(__file__), "--child", ",".join(cases)]
    # compile (or load) natively first, so the counted process reads the cache
    subprocess.run([*me, "1"], env=env, check=True, capture_output=True)
    out = os.path.join(tmp, "cg.out")
    cmd = [
        "valgrind",
        "--tool=callgrind",
        f"--callgrind-out-file={out}",
        "--cache-sim=no",
        "--branch-sim=no",
        "--dump-before=getppid",
        "--separate-threads=no",
    ]
    p = subprocess.run([*cmd, *me, str(args.reps)], env=env, capture_output=True, text=True, check=True)
    periods = json.loads(p.stdout.strip().splitlines()[-1])
    totals = _dump_totals(out)
    # dumps: [before case 1] [case 1] [between] [case 2] ... [the rest]
    res = {}
    for i, c in enumerate(cases):
        ir, native = totals[2 * i + 1]
        n = args.reps * periods[c]
        res[c] = {"per_period": ir / n, "native_per_period": native / n, "periods_per_call": periods[c]}
        print(
            f"{c:10s} {ir / n:10.1f} instructions per controller period "
            f"(native call {native / n:.1f}; the rest is Python around it and worker threads)",
            flush=True,
        )
    print(json.dumps(res, indent=2))
    if args.out:
        os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
        with open(args.out, "w") as fh:
            json.dump({"cases": cases, "reps": args.reps, "lanes": args.lanes, "counts": res}, fh, indent=2)
    return 0


if __name__ == "__main__":
    if "--child" in sys.argv:
        i = sys.argv.index("--child")
        child(sys.argv[i + 1].split(","), int(sys.argv[i + 2]))
    else:
        raise SystemExit(main())
