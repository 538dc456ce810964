"""Chapter 7's tools as a user meets them: one data-driven design, and ``looplab tune pid``.

* The data-driven loop-shaping design (Saeki and Kishi, book ch. 7) from Section 5's two
  records (Wood-Berry, Eq. 53, noise variance 1e-4, seed 0, T = 150 min at dt = 0.05):
  the records from the engine (interpreted, and compiled once warm), then the design
  from ready records: the PI of Eq. 54 (LP, scipy HiGHS), the PID + lowpass of Eq. 55
  (LP) and the PI with (18) at gamma2 = 0.9 (second-order cone, cvxpy/Clarabel); the
  filtered data sets (filter bank, Eqs. 42-47) timed apart from the whole design. Best
  and median of ``--repeats``; the first (cold) call separately.
* ``python -m looplab tune pid ...`` and ``tune multiloop`` in a new process each time
  (wall clock, interpreter start and imports included), beside ``python -c pass`` and
  ``python -c "import control"`` (python-control's import, which the margins need), and
  the same tuning in-process (parse, rule, margins) to show what the process start costs.

Writes benchmarks/results/ch07.json and prints a table. Run:
``.venv/bin/python benchmarks/bench_ch07.py [--repeats 5]``. Timings are wall-clock seconds
on a machine whose two cores other processes share (its load average is recorded).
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
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

TUNE_CASES = [
    ("tf 1/(s+1)^3, simc", ["tune", "pid", "--plant", "tf: 1/(s+1)^3", "--rule", "simc"]),
    ("tf 1/(s+1)^3, pidtune", ["tune", "pid", "--plant", "tf: 1/(s+1)^3", "--rule", "pidtune"]),
    ("wood-berry xB<-R (LTI), simc", ["tune", "pid", "--plant", "plant: wood-berry, xB, R", "--rule", "simc"]),
    (
        "birotor alpha<-u at 10 deg (nonlinear, linearised), pidtune PID",
        [
            "tune",
            "pid",
            "--plant",
            "plant: birotor, alpha, u",
            "--at",
            "alpha=10",
            "--rule",
            "pidtune",
            "--form",
            "PID",
            "--phase-margin",
            "45",
            "--ti-ratio",
            "10",
        ],
    ),
    ("wood-berry, tune multiloop blt", ["tune", "multiloop", "--plant", "wood-berry", "--method", "blt"]),
]


def _times(f, n):
    ts = []
    out = None
    for _ in range(n):
        t0 = time.perf_counter()
        out = f()
        ts.append(time.perf_counter() - t0)
    return {"best_s": min(ts), "median_s": statistics.median(ts), "n": n}, out


def _process(argv, n):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.path.join(ROOT, "src") + os.pathsep + env.get("PYTHONPATH", "")
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, *argv], capture_output=True, text=True, env=env, cwd=ROOT)
        ts.append(time.perf_counter() - t0)
        if r.returncode != 0:
            raise RuntimeError(f"{' '.join(argv)}: exit {r.returncode}: {r.stderr.strip()[-300:]}")
    return {"best_s": min(ts), "median_s": statistics.median(ts), "n": n, "last_stdout": r.stdout.strip()}


def design_timings(repeats: int) -> dict:
    from dataclasses import replace

    from looplab.studies.ch07 import experiment as X
    from looplab.tuning.ddls import design
    from looplab.tuning.ddls.procedure import data_sets

    base = X.DesignOptions()
    out = {"options": {"T": base.T, "dt": base.dt, "noise_var": base.noise_var, "seed": base.seed}}
    X._records.cache_clear()
    t0 = time.perf_counter()
    recs = X.experiments(base, "python")
    out["records_python_cold_s"] = time.perf_counter() - t0
    X.experiments(base, "numba")  # compile or load from the disk cache
    X._records.cache_clear()
    t0 = time.perf_counter()
    X.experiments(base, "numba")
    out["records_numba_warm_s"] = time.perf_counter() - t0
    cases = {
        "pi_lp": base,
        "pid_lowpass_lp": replace(base, variant="pid"),
        "pi_cone_gamma2_0.9": replace(base, noise_var=0.0, gamma2=0.9),
    }
    for name, o in cases.items():
        r = recs if o.noise_var == base.noise_var else X.experiments(o, "numba")
        opt, Ka = o.ddls(), o.K_a()
        t0 = time.perf_counter()
        res = design(r, opt, Ka)
        cold = time.perf_counter() - t0
        whole, res = _times(lambda r=r, opt=opt, Ka=Ka: design(r, opt, Ka), repeats)
        sets, _ = _times(lambda r=r, opt=opt: data_sets(r, opt), repeats)
        out[name] = {
            "first_call_s": cold,
            "design": whole,
            "data_sets": sets,
            "solver": res.solver,
            "n_constraints": res.n_constraints,
            "k_p": list(res.gains.kp),
            "k_i": list(res.gains.ki),
            "k_d": list(res.gains.kd),
        }
    return out


def tune_timings(repeats: int) -> dict:
    from looplab.tuning import pid_rules as R

    # the floor under every tune pid: the interpreter, and python-control's import (its margins)
    out = {"python -c pass": _process(["-c", "pass"], repeats)}
    out["python -c 'import control'"] = _process(["-c", "import control"], repeats)
    for k in list(out):
        out[k].pop("last_stdout")
    for label, argv in TUNE_CASES:
        row = _process(["-m", "looplab", *argv], repeats)
        if argv[1] == "pid":
            opts = dict(zip(argv[2::2], argv[3::2]))
            at = dict([opts["--at"].split("=")]) if "--at" in opts else None
            at = {k: float(v) for k, v in at.items()} if at else None

            def work(opts=opts, at=at):
                p = R.parse_plant(opts["--plant"], at=at)
                g = R.tune(
                    p,
                    opts["--rule"],
                    opts.get("--form"),
                    phase_margin=float(opts["--phase-margin"]) if "--phase-margin" in opts else None,
                    ti_ratio=float(opts["--ti-ratio"]) if "--ti-ratio" in opts else None,
                )
                return R.margins(p, g)

            work()  # imports and first-call caches outside the timing
            row["in_process"], _ = _times(work, repeats)
        out[label] = row
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out", default=os.path.join(HERE, "results", "ch07.json"))
    a = ap.parse_args(argv)
    sys.path.insert(0, os.path.join(ROOT, "src"))
    res = {
        "when": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "load_before": os.getloadavg()[0],
        "design": design_timings(a.repeats),
        "tune": tune_timings(a.repeats),
        "load_after": os.getloadavg()[0],
    }
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    with open(a.out, "w") as f:
        json.dump(res, f, indent=1)
    d = res["design"]
    print(
        f"ch07 benchmark, {res['when']}, {res['cpus']} CPUs, load {res['load_before']:.2f} -> {res['load_after']:.2f}"
    )
    print(f"Section 5 records (2 engine runs, T = {d['options']['T']:g} min at dt = {d['options']['dt']:g}):")
    print(f"  interpreted, cold {d['records_python_cold_s']:.3f} s; compiled, warm {d['records_numba_warm_s']:.3f} s")
    print(
        f"{'design from ready records':34s} {'solver':>14s} {'constr':>7s} {'first s':>8s} {'best s':>8s} "
        f"{'median s':>9s} {'data sets s':>12s}"
    )
    for k in ("pi_lp", "pid_lowpass_lp", "pi_cone_gamma2_0.9"):
        r = d[k]
        print(
            f"{k:34s} {r['solver']:>14s} {r['n_constraints']:7d} {r['first_call_s']:8.3f} {r['design']['best_s']:8.3f} "
            f"{r['design']['median_s']:9.3f} {r['data_sets']['best_s']:12.3f}"
        )
    print(f"{'looplab command (new process each)':64s} {'best s':>7s} {'median s':>9s} {'in-process s':>13s}")
    for k, r in res["tune"].items():
        ip = r.get("in_process", {}).get("best_s")
        print(f"{k:64s} {r['best_s']:7.2f} {r['median_s']:9.2f} {'' if ip is None else format(ip, '13.4f')}")
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
