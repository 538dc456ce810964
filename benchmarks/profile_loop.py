"""Where the compiled loop's time goes, and what interleaving runs ("lanes") buys.

One thread, CPU seconds, the compiled kernels themselves (no Python around them), on the
flagship scenario (5312 periods, 21 248 RK4 steps per run) in its general records
(``plants/birotor/system.py: general_engine_records``) on the general engine, the one loop
since issue 10 (``engine/mimo_loop.py``; before it this script profiled the tuned
single-output loop, now deleted):

* the bound ``run_lanes`` (one call on this thread, arrays packed beforehand by
  ``benchmarks/packed_batch.py``) with 1, 2, 4, 8, 12, 16 and 32 lanes: seconds per run;
* ``rk4_lanes`` alone over 21 000 steps, with 1, 4 and 8 lanes (the plant: 4
  ``deriv`` calls per step and lane), called by name so that it is inlined as in
  the loop;
* the plant's general ``deriv`` (``birotor_deriv``) alone, 84 000 calls on the same state
  (throughput: no dependency between calls) and chained (each call's input is the previous
  call's output: the latency that RK4 imposes on one run, since each stage needs the
  previous stage's slope).

The ratio of the last two is why lanes help: one run is bound by the latency of one
dependency chain, and independent chains overlap. Also:

* ``run_lanes`` with 1 and 16 lanes at 1, 2, 4 and 8 inner steps per period (the slope is
  the cost of an RK4 step, the intercept the rest of a period), and with the sensor
  noise off or negligible (sigma 1e-300: every draw made, the dynamics of no noise);
* the same RK4 step written on scalars (a measuring stick: the arithmetic alone, no
  arrays; checked against the library's step);
* one normal of the loop's generator (``looplab.core.pcg64``) against numpy's
  ``Generator.standard_normal``, in a tight loop;
* the 2000-run flagship batch (both cores, wall clock, ``engine.mimo.run_system_metrics`` on
  the general records) with 8, 12 and 16 lanes, median of 5 interleaved rounds.

Usage:
``python benchmarks/profile_loop.py [--out FILE]`` (default
``benchmarks/results/profile_loop.json``). ``NUMBA_LOOP_VECTORIZE=0`` in the environment
shows what the compiler's loop vectoriser does for one lane and for sixteen.
"""

from __future__ import annotations

import json
import os
import pathlib
import platform
import statistics
import sys
import time
from dataclasses import replace

import numba
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import packed_batch
from looplab.core import pcg64 as R
from looplab.core.kernel import compiled
from looplab.core.pcg64 import pcg64_state
from looplab.engine import integrators as I
from looplab.plants.birotor import model as BM
from looplab.plants.birotor.setup import BirotorScenario
from looplab.plants.birotor.system import birotor_deriv, general_engine_records

RK4 = compiled(I.rk4_lanes)  # called by name below, so inlined as the loop inlines its integrator
DERIV = compiled(birotor_deriv)
OUT = pathlib.Path(__file__).parent / "results" / "profile_loop.json"


@numba.njit(_nrt=False)  # as the loop core: no reference counting
def _integrate_core(deriv, x, uc, w, pp, n, h, live, ws, jac, piv):
    nl = pp.shape[0]
    for b in range(n // 500):
        for l in range(nl):
            uc[l, 0] = 1e-4 * (b % 3 - 1)  # the command steps every 500 steps, as a loop's would
        for _i in range(500):
            RK4(deriv, x, uc, w, pp, h, live, ws, jac, piv, I.M_RK4)
    return x[0, 0]


def _scratch(nl, nx):
    ws, jac, piv = I.integrator_scratch_grouped(nl, nx, 1, np.zeros(0, dtype=np.int64))
    return np.zeros((nl, 2)), np.zeros((nl, 1)), np.ones(nl, dtype=np.bool_), ws, jac, piv


def _integrate_only(deriv, x0, pp, n, h):
    nl, nx = x0.shape
    uc, w, live, ws, jac, piv = _scratch(nl, nx)
    return _integrate_core(deriv, x0.copy(), uc, w, pp, n, h, live, ws, jac, piv)


@numba.njit
def _deriv_independent(deriv, x0, pp, n):
    dx = np.zeros(4)
    w = np.zeros(1)
    uc = np.array([1e-4, 0.0])
    acc = 0.0
    for _i in range(n):
        deriv(x0, uc, w, pp, dx)  # same input every call: calls can overlap
        acc += dx[1]
    return acc


@numba.njit
def _deriv_chained(deriv, x0, pp, n, h):
    x = x0.copy()
    dx = np.zeros(4)
    w = np.zeros(1)
    uc = np.array([1e-4, 0.0])
    for _i in range(n):
        deriv(x, uc, w, pp, dx)
        for j in range(4):
            x[j] += h * dx[j]  # the next call waits for this one
    return x[0]


DISTRIBUTE = compiled(BM.distribute)
STATIC = compiled(BM.static_curve)
NORMAL = compiled(R.standard_normal)


@numba.njit
def _rk4_scalars(p, a, w, u, n, h):
    """``n`` RK4 steps of the plant's (alpha, omega) in the "delay" reading on scalars,
    with the model's own distribute and static curve; the actuator states are constant."""
    u1, u2 = DISTRIBUTE(u, p[BM.P.u_lowest], 1e300)
    mc = p[BM.P.gain] * (u1 - u2)
    for _ in range(n):
        k10 = w
        k11 = (
            mc - p[BM.P.d] * w - p[BM.P.gain] * STATIC(a, p[BM.P.c0], p[BM.P.c1], p[BM.P.c2], p[BM.P.c3], p[BM.P.c4])
        ) * p[BM.P.kacc]
        a2, w2 = a + 0.5 * h * k10, w + 0.5 * h * k11
        k20 = w2
        k21 = (
            mc - p[BM.P.d] * w2 - p[BM.P.gain] * STATIC(a2, p[BM.P.c0], p[BM.P.c1], p[BM.P.c2], p[BM.P.c3], p[BM.P.c4])
        ) * p[BM.P.kacc]
        a3, w3 = a + 0.5 * h * k20, w + 0.5 * h * k21
        k30 = w3
        k31 = (
            mc - p[BM.P.d] * w3 - p[BM.P.gain] * STATIC(a3, p[BM.P.c0], p[BM.P.c1], p[BM.P.c2], p[BM.P.c3], p[BM.P.c4])
        ) * p[BM.P.kacc]
        a4, w4 = a + h * k30, w + h * k31
        k40 = w4
        k41 = (
            mc - p[BM.P.d] * w4 - p[BM.P.gain] * STATIC(a4, p[BM.P.c0], p[BM.P.c1], p[BM.P.c2], p[BM.P.c3], p[BM.P.c4])
        ) * p[BM.P.kacc]
        c = h / 6.0
        a += c * (k10 + 2.0 * k20 + 2.0 * k30 + k40)
        w += c * (k11 + 2.0 * k21 + 2.0 * k31 + k41)
    return a, w


@numba.njit(_nrt=False)
def _rk4_arrays(deriv, x, uc, w, pp, n, h, live, ws, jac, piv):
    for _ in range(n):
        RK4(deriv, x, uc, w, pp, h, live, ws, jac, piv, I.M_RK4)
    return x[0, 0]


@numba.njit
def _normals(st, out):
    for i in range(out.shape[0]):
        out[i] = NORMAL(st)


def cpu(fn, repeat=15):
    best = float("inf")
    for _ in range(repeat):
        t = time.thread_time()
        fn()
        best = min(best, time.thread_time() - t)
    return best


def batch_lanes(s, rounds=5):
    """Median periods/s of the 2000-run flagship batch on all cores, per lane count."""
    from looplab.engine.mimo import run_system_metrics

    rec = general_engine_records(s)
    jobs = [(*rec, seed) for seed in range(2000)]
    counts = (8, 12, 16)
    for nl in counts:
        run_system_metrics(jobs[:32], lanes=nl)
    times = {nl: [] for nl in counts}
    for _ in range(rounds):
        for nl in counts:
            t = time.perf_counter()
            run_system_metrics(jobs, lanes=nl)
            times[nl].append(time.perf_counter() - t)
    n = int(round(s.duration / s.Ts))
    return {str(nl): len(jobs) * n / statistics.median(ts) for nl, ts in times.items()}


def main():
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(OUT), help="JSON file to write (default: %(default)s)")
    out_path = pathlib.Path(ap.parse_args().out)
    s = BirotorScenario()
    plant, ctrl, ref, run, sensors, dist = general_engine_records(s)
    run = replace(run, record=False)
    n = int(round(s.duration / s.Ts))
    nsub = run.substeps
    pp = np.asarray(plant.params, float)
    x0 = np.array([10.0, 5.0, 2e-4, 1.3e-4])
    deriv = DERIV

    def full(nl, substeps=None, sigma=None):
        r = run if substeps is None else replace(run, substeps=substeps)
        sn = sensors if sigma is None else replace(sensors, sigma=sigma)
        rec = (plant, ctrl, ref, r, sn, dist)
        return packed_batch.packed([(*rec, seed) for seed in range(nl)], nl, batch=False)[0]

    steps = n * nsub // 500 * 500
    h = ctrl.Ts / nsub
    out = {
        "machine": f"{platform.processor() or platform.machine()}, numba {numba.__version__}",
        "periods": n,
        "rk4_steps": steps,
        "deriv_calls": 4 * steps,
        "note": "best of 7 rounds; each round times every configuration once, so that the machine's "
        "drifting speed affects all alike",
    }
    lanes = (1, 2, 4, 8, 12, 16, 32)
    runs = {nl: full(nl) for nl in lanes}
    plants = {}
    for nl in (1, 4, 8):
        xs, ps = np.tile(x0, (nl, 1)), np.tile(pp, (nl, 1))
        plants[nl] = lambda xs=xs, ps=ps: _integrate_only(deriv, xs, ps, steps, h)
    for go in list(runs.values()) + list(plants.values()):
        go()  # compile, warm
    _deriv_independent(deriv, x0, pp, 10)
    _deriv_chained(deriv, x0, pp, 10, h)
    best = {}
    tests = {
        **{("run", nl): go for nl, go in runs.items()},
        **{("rk4", nl): go for nl, go in plants.items()},
        ("ind", 0): lambda: _deriv_independent(deriv, x0, pp, 4 * steps),
        ("chain", 0): lambda: _deriv_chained(deriv, x0, pp, 4 * steps, h),
    }
    split = {}
    for nl in (1, 16):
        for k in (1, 2, 4, 8):
            split[nl, f"nsub{k}"] = full(nl, substeps=k)
        split[nl, "sigma0"] = full(nl, sigma=0.0)
        split[nl, "sigma_tiny"] = full(nl, sigma=1e-300)
    assert pp[BM.P.actuator] == 0.0, "the scalar measuring stick is written for the delay reading"
    xa = x0[None].copy()
    one = _scratch(1, 4)
    one[0][0, 0] = 1e-4
    _rk4_arrays(deriv, xa, *one[:2], pp[None], steps, h, *one[2:])
    xa = xa[0]
    a, w = _rk4_scalars(pp, x0[0], x0[1], 1e-4, steps, h)
    assert abs(a - xa[0]) <= 1e-9 * abs(xa[0]) and abs(w - xa[1]) <= 1e-9 * max(1.0, abs(xa[1])), (a, w, xa)
    draws = np.empty(2_000_000)
    for go in split.values():
        go()
    tests.update({("split", key): go for key, go in split.items()})
    tests[("scalar", 0)] = lambda: _rk4_scalars(pp, x0[0], x0[1], 1e-4, steps, h)
    tests[("arrays", 0)] = lambda: _rk4_arrays(deriv, x0[None].copy(), *one[:2], pp[None], steps, h, *one[2:])
    tests[("ours", 0)] = lambda: _normals(pcg64_state(1), draws)
    tests[("numpy", 0)] = lambda: np.random.default_rng(1).standard_normal(out=draws)
    _normals(pcg64_state(1), draws[:10])
    for _ in range(7):
        for key, fn in tests.items():
            best[key] = min(best.get(key, float("inf")), cpu(fn, 1))
    for nl in lanes:
        out[f"run_loop_{nl}_lanes_s_per_run"] = best["run", nl] / nl
        out[f"run_loop_{nl}_lanes_periods_per_s_one_core"] = n * nl / best["run", nl]
    for nl in plants:
        out[f"rk4_{nl}_lanes_ns_per_step_and_lane"] = 1e9 * best["rk4", nl] / (steps * nl)
    out["deriv_independent_ns"] = 1e9 * best["ind", 0] / (4 * steps)
    out["deriv_chained_ns"] = 1e9 * best["chain", 0] / (4 * steps)
    out["latency_over_throughput"] = out["deriv_chained_ns"] / out["deriv_independent_ns"]
    for nl, name in split:
        out[f"run_loop_{nl}_lanes_{name}_ns_per_lane_period"] = 1e9 * best["split", (nl, name)] / (n * nl)
    for nl in (1, 16):
        t = [out[f"run_loop_{nl}_lanes_nsub{k}_ns_per_lane_period"] for k in (1, 2, 4, 8)]
        slope, icpt = np.polyfit([1, 2, 4, 8], t, 1)
        out[f"run_loop_{nl}_lanes_ns_per_rk4_step"] = slope
        out[f"run_loop_{nl}_lanes_ns_per_period_besides_the_plant"] = icpt
    out["rk4_scalars_ns_per_step"] = 1e9 * best["scalar", 0] / steps
    out["rk4_arrays_one_lane_ns_per_step"] = 1e9 * best["arrays", 0] / steps
    out["normal_ours_compiled_ns"] = 1e9 * best["ours", 0] / draws.shape[0]
    out["normal_numpy_ns"] = 1e9 * best["numpy", 0] / draws.shape[0]
    out["batch_2000_runs_periods_per_s_by_lanes"] = batch_lanes(s)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    out_path.write_text(json.dumps(out, indent=2) + "\n")
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
