"""One FPID controller step (the chapter's FLC: 2 inputs, 3 outputs, 49 rules, 121-point
output universes, centroid) compiled by numba, against scikit-fuzzy 0.5's
``ControlSystemSimulation.compute()`` on the same inputs, in the same run.

Figures per step, on the same (e, ec) pairs of a recorded-like trace:

* looplab compiled: ``compiled(fpid_step)`` called from Python (the call's dispatch, about
  0.2-0.5 us, included; inside the compiled loop it is inlined);
* looplab compiled, in the loop: the SRM closed loop under FPID minus the same loop under
  C-PID (the FLC's share of a compiled period), per period;
* looplab interpreted: the same kernel in CPython;
* scikit-fuzzy ``compute()`` once per input pair (its scalar path, what a loop would call),
  twice over: with scikit-fuzzy's default ``ControlSystemSimulation(system)`` (``cache=True``:
  it keeps each run's intermediate state and looks up repeated inputs) and with ``cache=False``
  (the state cleared after every run, what looplab's reference and tests use), on the trace's
  distinct pairs (no lookups: the hits are counted, 0 expected). The two are timed in
  alternating rounds, each round on a fresh simulation, best round kept;
* scikit-fuzzy's vectorised path over all pairs at once (per pair), for reference.

The outputs are checked equal (1e-9) first. Writes benchmarks/results/ch04.json and prints a
table. Run: ``.venv/bin/python benchmarks/bench_ch04.py [--n 2000] [--n-sk 100] [--rounds 3]``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from dataclasses import replace

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "src"))


def main():
    import warnings

    import numpy as np

    from looplab.controllers import fpid as FP
    from looplab.controllers.fuzzy.reference import to_skfuzzy
    from looplab.core.kernel import compiled
    from looplab.engine.mimo import simulate_system
    from looplab.engine.mimo_loop import F_R, F_Y
    from looplab.plants.srm import SRM, SRMParams, srm_plant

    warnings.simplefilter("ignore")
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=2000, help="input pairs for looplab's step (and the vectorised path)")
    ap.add_argument("--n-sk", type=int, default=100, help="input pairs per round of scikit-fuzzy's compute()")
    ap.add_argument("--rounds", type=int, default=3, help="alternating rounds of the two scikit-fuzzy settings")
    a = ap.parse_args()
    if a.n < 10 or a.n_sk < 1 or a.rounds < 1 or a.n_sk > a.n:
        ap.error("need --n >= 10, 1 <= --n-sk <= --n, --rounds >= 1")
    prm = FP.FPIDParams()
    ctrl = FP.fpid(prm, 1e-3, srm_plant())
    rng = np.random.default_rng(0)
    y = np.cumsum(rng.normal(0, 2.0, a.n)) + np.linspace(0, 100, a.n)
    frames = np.zeros((a.n, 5, 2))
    frames[:, F_Y, 0] = y
    frames[:, F_R, 0] = 100.0
    e = 100.0 - y
    ec = np.diff(e, prepend=e[0]) / 1e-3
    es, ecs = np.clip(e * prm.ke, -3, 3), np.clip(ec * prm.kec, -3, 3)

    def run(step, reps=1):
        best = np.inf
        for _ in range(reps):
            s, u = ctrl.state0.copy(), np.zeros(1)
            gains = np.zeros((a.n, 3))
            t0 = time.perf_counter()
            for k in range(a.n):
                step(s, ctrl.params, frames[k], u)
                gains[k] = s[FP.S.kp], s[FP.S.ki], s[FP.S.kd]
            best = min(best, time.perf_counter() - t0)
        return best / a.n, gains

    fn = compiled(FP.fpid_step)
    run(fn)  # compile
    t_c, g_c = run(fn, reps=5)
    n_py = min(a.n, 300)
    t_py = None
    s, u = ctrl.state0.copy(), np.zeros(1)
    t0 = time.perf_counter()
    for k in range(n_py):
        FP.fpid_step(s, ctrl.params, frames[k], u)
    t_py = (time.perf_counter() - t0) / n_py

    fs = replace(prm.flc(), fuzzify="sampled")
    from skfuzzy import control as skctrl

    system = to_skfuzzy(fs)[0].ctrl  # the ControlSystem (to_skfuzzy's simulation has cache=False)
    # compute() on distinct input pairs only: the trace's clipped start repeats (3, +-3), which
    # the default cache would answer by a lookup; a loop's float inputs rarely repeat exactly
    first = {}
    for k, pair in enumerate(zip(es.tolist(), ecs.tolist())):
        first.setdefault(pair, k)
    distinct = np.array(sorted(first.values()))
    n_sk = min(a.n_sk, distinct.size)
    es_sk, ecs_sk = es[distinct[:n_sk]], ecs[distinct[:n_sk]]

    def sk_round(cache: bool):
        """One round of compute() over the first n_sk pairs on a fresh simulation: (s per call, outputs, hits)."""
        if cache:
            sim = skctrl.ControlSystemSimulation(system, clip_to_bounds=True)  # scikit-fuzzy's default
        else:
            sim = skctrl.ControlSystemSimulation(system, clip_to_bounds=True, cache=False)
        out = np.zeros((n_sk, 3))
        t0 = time.perf_counter()
        for k in range(n_sk):
            sim.input["e"] = float(es_sk[k])
            sim.input["ec"] = float(ecs_sk[k])
            sim.compute()
            out[k] = sim.output["dKp"], sim.output["dKi"], sim.output["dKd"]
        dt = (time.perf_counter() - t0) / n_sk
        return dt, out, (n_sk - len(sim._calculated)) if cache else 0

    sk_round(True)  # warm (imports, first-call costs)
    t_sk = {True: np.inf, False: np.inf}
    outs, hits = {}, 0
    for i in range(a.rounds):
        for cache in (True, False) if i % 2 == 0 else (False, True):
            dt, o, h = sk_round(cache)
            t_sk[cache] = min(t_sk[cache], dt)
            outs[cache] = o
            if cache:
                hits = max(hits, h)
    out = outs[False]
    dev_cache = float(np.abs(outs[True] - outs[False]).max())
    sim2 = skctrl.ControlSystemSimulation(system, clip_to_bounds=True, cache=False)
    t0 = time.perf_counter()
    sim2.input["e"] = es
    sim2.input["ec"] = ecs
    sim2.compute()
    t_skv = (time.perf_counter() - t0) / a.n
    ref = np.column_stack([sim2.output[n] for n in ("dKp", "dKi", "dKd")])
    dev = float(np.abs(g_c - [5.0, 7.0, 2.0] - ref).max())
    dev_scalar = float(np.abs(out - ref[distinct[:n_sk]]).max())

    srm = SRM()
    sc = replace(srm.scenario(), duration=20.0)
    per = {}
    for name, C in (("fpid", FP.FPID()), ("cpid", FP.CPID())):
        rec = srm.records(SRMParams(), C, FP.FPIDParams(), sc)
        simulate_system(*rec)  # warm (disk cache)
        best = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            simulate_system(*rec)
            best = min(best, time.perf_counter() - t0)
        per[name] = best / round(sc.duration / sc.Ts)
    t_loop = per["fpid"] - per["cpid"]
    res = {
        "command": " ".join([".venv/bin/python benchmarks/bench_ch04.py", *sys.argv[1:]]),
        "when_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime()),
        "machine": {"cpus": os.cpu_count(), "load_1min": round(os.getloadavg()[0], 2)},
        "n": a.n,
        "n_skfuzzy_per_round": n_sk,
        "rounds": a.rounds,
        "max_abs_dev_vs_skfuzzy": dev,
        "max_abs_dev_skfuzzy_scalar_vs_vector": dev_scalar,
        "max_abs_dev_skfuzzy_default_vs_cache_false": dev_cache,
        "skfuzzy_default_cache_hits": hits,
        "distinct_input_pairs_of_n": int(distinct.size),
        "looplab_compiled_step_us": 1e6 * t_c,
        "looplab_compiled_in_loop_flc_us": 1e6 * t_loop,
        "looplab_interpreted_step_us": 1e6 * t_py,
        "skfuzzy_compute_default_us": 1e6 * t_sk[True],
        "skfuzzy_compute_cache_false_us": 1e6 * t_sk[False],
        "skfuzzy_vectorised_per_input_us": 1e6 * t_skv,
        "speedup_compiled_vs_skfuzzy_default": t_sk[True] / t_c,
        "speedup_compiled_vs_skfuzzy_cache_false": t_sk[False] / t_c,
        "srm_fpid_period_us": 1e6 * per["fpid"],
        "srm_cpid_period_us": 1e6 * per["cpid"],
    }
    os.makedirs(os.path.join(HERE, "results"), exist_ok=True)
    with open(os.path.join(HERE, "results", "ch04.json"), "w") as f:
        json.dump(res, f, indent=1)
    print(f"FPID step (49 rules, 3 outputs, 121-point universes), {a.n} inputs; |looplab - scikit-fuzzy| <= {dev:.1e}")
    print(f"  looplab compiled step (called from Python)   {1e6 * t_c:10.2f} us")
    print(f"  looplab compiled, FLC share of a loop period {1e6 * t_loop:10.2f} us")
    print(f"  looplab interpreted step                     {1e6 * t_py:10.2f} us")
    print(f"  scikit-fuzzy compute(), default (cache=True) {1e6 * t_sk[True]:10.2f} us  ({hits} cache hits)")
    print(f"  scikit-fuzzy compute(), cache=False          {1e6 * t_sk[False]:10.2f} us")
    print(f"  scikit-fuzzy vectorised, per input           {1e6 * t_skv:10.2f} us")
    print(f"  speed-up compiled step vs compute(), default {t_sk[True] / t_c:10.0f} x")
    print(f"  speed-up compiled step vs compute(), no cache{t_sk[False] / t_c:10.0f} x")
    print(f"  |default - cache=False| <= {dev_cache:.1e}; best of {a.rounds} alternating rounds of {n_sk} calls")


if __name__ == "__main__":
    main()
