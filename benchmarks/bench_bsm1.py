"""BSM1, 14 days of the dry influent: looplab (general engine, compiled ROS2) against
bsm2-python 0.0.16 on this machine in the same process, like for like.

* open loop: the same plant and commands in both, from the same open-loop equilibrium;
* closed loop: the same loop in both, looplab's default strategy (COST 2002: PI on S_O,5 = 2
  by K_La5, PI on S_NO,2 = 1 by Q_intr, K = 500 / 15000, T_i = 0.001 / 0.05 d, T_t =
  0.0002 / 0.03 d, limits 360 1/d and 92230 m3/d, ideal sensors, K_La3,4 = 240) from its
  closed-loop equilibrium: on bsm2-python's plant it runs through
  :func:`looplab.plants.bsm1.peer.bsm2_python_default_control` (the same discrete PI each
  bsm2-python step). bsm2-python's own ``BSM1CL`` is not that loop (and its PID does not
  integrate: see that function), so it is not timed here (``--bsm1cl`` runs it).

Rows: looplab with a Jacobian every step (``k = 1``) and every ``--jacobian-every`` steps
(the W-method, the speed row: the median of ``--repeat`` runs, each listed), each at 30 s;
bsm2-python at 30 s (the controller period of looplab's loop: the like-for-like pair) and
at its default 1 min (PI every minute). The speedups are bsm2-python's wall time over
looplab's ``k`` row; the differences are the max relative differences of the flow-weighted
effluent averages (S_NH, S_NO, S_S, TSS) over days 7-14 (the last file row, 13.99 d,
bsm2-python's end). ``jacobian`` says how ROS2 formed its Jacobian: from BSM1's 14 column
groups (:mod:`looplab.plants.bsm1.pattern`, where the engine takes a plant's pattern:
``SystemPlant.jacobian_pattern``) or column by column (146 slopes); the LU is on its
nonzero pattern either way, and both give the same bits. Where the engine takes the
pattern, a ``looplab_k<k>_columns`` row runs the same loop without it.

Measured 2026-12-16 (this 2-core machine, shared; closed loop, 14 d, k = 5; each row's
bsm2-python at 30 s in the same process):

=============================================  ======  ===========  =======  ===========
looplab's ROS2                                 wall s  bsm2-py 30s  speedup  averages
=============================================  ======  ===========  =======  ===========
dense LU, 146 slopes a Jacobian (18:37)         2.78    23.7 s       8.5x     within 0.23 %
LU on its nonzero pattern, 146 slopes (20:35)   1.08    17.3 s       16.0x    within 0.23 %
+ 15 slopes (14 groups), LU on the pattern's    0.46    17.9 s       38.8x    within 0.23 %
  factors: the engine change of issue 11
  (20:33, measured on a copy of the tree)
=============================================  ======  ===========  =======  ===========

The three give the same bits (the averages are equal to the last digit); against
bsm2-python's default 1-min step the last row is 22.9x.

``--convergence``: bsm2-python at 1, 0.5 and 0.25 min (its operator splitting converges
to looplab's solution). ``--readings``: the readings of the chapter's Benchmark row
(:mod:`looplab.plants.bsm1.readings`).

Writes benchmarks/results/bsm1.json and prints a table. Run: ``.venv/bin/python
benchmarks/bench_bsm1.py [--days 14] [--jacobian-every 10] [--repeat 3] [--convergence] [--readings]``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "src"))

TS = 1 / 2880  # the ROS2 step (and PI period) the step-convergence check asks for: 30 s
#: Jacobian reuse chosen by the convergence check (docs/ch01.md "The engine and the step")
K_DEFAULT = 5
KEYS = ("S_NH", "S_NO", "S_S", "TSS")


def _rel(a: dict, b: dict) -> float:
    return max(abs(a[k] - b[k]) / abs(b[k]) for k in KEYS)


def _timed(fn, *a, **kw):
    t0 = time.perf_counter()
    r = fn(*a, **kw)
    return r, time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--days", type=float, default=14.0)
    ap.add_argument("--jacobian-every", type=int, default=K_DEFAULT)
    ap.add_argument("--repeat", type=int, default=3, help="runs of looplab's k row (the median is timed)")
    ap.add_argument("--convergence", action="store_true", help="bsm2-python at 1, 0.5, 0.25 min too")
    ap.add_argument("--readings", action="store_true", help="the readings of the chapter's Benchmark row")
    ap.add_argument("--bsm1cl", action="store_true", help="bsm2-python's own BSM1CL too (slow: ~6 min)")
    a = ap.parse_args()
    import numpy as np

    from looplab.plants.bsm1.benchmark import open_loop_steady_state
    from looplab.plants.bsm1.peer import (
        bsm2_python_default_control,
        bsm2_python_run,
        effluent_averages,
        looplab_averages,
    )
    from looplab.plants.bsm1.simulate import (
        DefaultControl,
        closed_loop_steady_state,
        run_default_control,
        run_open_loop,
    )

    k = a.jacobian_every
    window = (a.days / 2, min(a.days, 14.0 - 1.0 / 96.0))  # bsm2-python stops at the file's last row
    x_ol = open_loop_steady_state()
    x_cl, kla5, q_intr = closed_loop_steady_state(x_ol, DefaultControl())
    # warm the compiled loops (disk cache) so the timings are the runs, not the compiles;
    # bsm2-python's units are numba-jitted too (its first run compiles them: ~10 s)
    run_open_loop(x_ol, 0.01, TS, "dry", jacobian_every=k)
    run_default_control(x_cl, kla5, q_intr, "dry", 0.01, TS, jacobian_every=k)
    bsm2_python_run(x_ol, "dry", False, 0.01)
    bsm2_python_default_control(x_cl, kla5, q_intr, "dry", 0.01)

    def peer_avg(p):
        return effluent_averages(p["time_after"], p["effluent"], window)

    from looplab.engine.system import SystemPlant

    grouped = "jacobian_pattern" in SystemPlant.__dataclass_fields__
    jacobian = "14 column groups (plants/bsm1/pattern.py)" if grouped else "column by column (146 slopes)"

    def timed_k(fn, *args, kk):
        """``fn`` at Jacobian reuse ``kk``: one run, or for the speed row the median of
        ``--repeat`` (each wall time kept)."""
        walls = []
        for _ in range(a.repeat if kk == k else 1):
            r, w = _timed(fn, *args, jacobian_every=kk)
            walls.append(w)
        row = {"wall_s": float(np.median(walls)), "avg": looplab_averages(r, window)}
        if len(walls) > 1:
            row["walls_s"] = walls
        return row

    def without_pattern(fn):
        """``fn`` with BSM1's plant built without its Jacobian pattern (column by column)."""
        import dataclasses

        import looplab.plants.bsm1.simulate as S

        def run(*args, **kw):
            orig = S.bsm1_system
            S.bsm1_system = lambda *p, **q: dataclasses.replace(orig(*p, **q), jacobian_pattern=None)
            try:
                return fn(*args, **kw)
            finally:
                S.bsm1_system = orig

        return run

    rows: dict = {}
    # open loop
    ol = {}
    for kk in (1, k):
        ol[f"looplab_k{kk}"] = timed_k(run_open_loop, x_ol, a.days - TS, TS, "dry", kk=kk)
    if grouped:
        ol[f"looplab_k{k}_columns"] = timed_k(without_pattern(run_open_loop), x_ol, a.days - TS, TS, "dry", kk=k)
    for h in (1 / 1440, 1 / 2880):
        p = bsm2_python_run(x_ol, "dry", False, a.days, timestep=h)
        ol[f"bsm2_python_{h * 86400:g}s"] = {"wall_s": p["wall_s"], "avg": peer_avg(p)}
    rows["open_loop"] = ol
    # closed loop, the same loop in both
    cl = {}
    for kk in (1, k):
        cl[f"looplab_k{kk}"] = timed_k(run_default_control, x_cl, kla5, q_intr, "dry", a.days, TS, kk=kk)
    if grouped:
        cl[f"looplab_k{k}_columns"] = timed_k(
            without_pattern(run_default_control), x_cl, kla5, q_intr, "dry", a.days, TS, kk=k
        )
    for h in (1 / 2880, 1 / 1440):
        p = bsm2_python_default_control(x_cl, kla5, q_intr, "dry", a.days, timestep=h)
        cl[f"bsm2_python_{h * 86400:g}s"] = {
            "wall_s": p["wall_s"],
            "avg": peer_avg(p),
            "kla5_avg": float(np.mean(p["kla5"])),
            "q_intr_avg": float(np.mean(p["q_intr"])),
        }
    rows["closed_loop"] = cl
    for _name, grp in rows.items():
        ref = grp["looplab_k1"]["avg"]
        fast = grp[f"looplab_k{k}"]
        for key, v in grp.items():
            v["max_rel_diff_vs_looplab_k1"] = _rel(v["avg"], ref)
            if key.startswith("bsm2_python"):
                v["speedup_of_looplab_k"] = v["wall_s"] / fast["wall_s"]
                v["max_rel_diff_vs_looplab_k"] = _rel(fast["avg"], v["avg"])
    if a.convergence:
        conv = {"open_loop": {}, "closed_loop": {}}
        for h in (1 / 1440, 1 / 2880, 1 / 5760):
            p = bsm2_python_run(x_ol, "dry", False, a.days, timestep=h)
            conv["open_loop"][f"{h * 86400:g}s"] = peer_avg(p)
            p = bsm2_python_default_control(x_cl, kla5, q_intr, "dry", a.days, timestep=h)
            conv["closed_loop"][f"{h * 86400:g}s"] = peer_avg(p)
        for grp, d in conv.items():
            ref = rows[grp]["looplab_k1"]["avg"]
            for v in d.values():
                v["rel_diff_vs_looplab"] = {kk: (v[kk] - ref[kk]) / ref[kk] for kk in KEYS}
        rows["bsm2_python_step_convergence"] = conv
    if a.bsm1cl:
        p = bsm2_python_run(x_ol, "dry", True, a.days)
        m, sel = p["m"], (p["time_after"] >= window[0]) & (p["time_after"] < window[1])
        rows["bsm2_python_BSM1CL"] = {
            "wall_s": p["wall_s"],
            "avg": peer_avg(p),
            "so5_avg": float(np.mean(m.y_out5_all[sel, 7])),
            "sno2_avg": float(np.mean(m.y_out2_all[sel, 8])),
        }
    if a.readings:
        from looplab.plants.bsm1.readings import PRINTED, benchmark_readings

        rows["benchmark_row_readings"] = {"printed": PRINTED, **benchmark_readings(x_ol, days=a.days)}
    stamp = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    optional = ("bsm2_python_step_convergence", "bsm2_python_BSM1CL", "benchmark_row_readings")
    for key in optional:
        if key in rows:
            rows[key]["computed_at"] = stamp
    path = os.path.join(HERE, "results", "bsm1.json")
    out = {
        "days": a.days,
        "window": window,
        "step_s": TS * 86400,
        "jacobian_every": k,
        "jacobian": jacobian,
        "lu": "on its nonzero pattern",
        "repeat": a.repeat,
        "computed_at": stamp,
        **rows,
    }
    # the optional sections not rerun are kept from the last run that computed them (each
    # carries its computed_at), so a plain run does not drop them
    try:
        with open(path) as f:
            old = json.load(f)
    except (OSError, ValueError):
        old = {}
    for key in optional:
        if key not in out and key in old and old.get("days") == a.days:
            out[key] = old[key]
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        json.dump(out, f, indent=1)
    print(f"BSM1 {a.days:g} d dry influent, flow-weighted averages over days {window[0]:g}-{window[1]:.3f}")
    print(f"looplab: ROS2 at {TS * 86400:g} s, Jacobian {jacobian}, LU on its nonzero pattern")
    print(f"{'run':12s} {'who':22s} {'wall s':>8s} {'speedup':>8s} {'vs looplab k':>13s}  averages")
    for name in ("open_loop", "closed_loop"):
        for key, v in rows[name].items():
            sp = f"{v['speedup_of_looplab_k']:8.2f}" if "speedup_of_looplab_k" in v else " " * 8
            dd = f"{v['max_rel_diff_vs_looplab_k']:13.4%}" if "max_rel_diff_vs_looplab_k" in v else " " * 13
            av = {kk: round(x, 4) for kk, x in v["avg"].items()}
            print(f"{name:12s} {key:22s} {v['wall_s']:8.2f} {sp} {dd}  {av}")
    for key in ("bsm2_python_step_convergence", "bsm2_python_BSM1CL", "benchmark_row_readings"):
        if key in rows:
            print(key, json.dumps(rows[key], indent=1))


if __name__ == "__main__":
    main()
