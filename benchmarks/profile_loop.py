"""Where the compiled loop's time goes, and what interleaving runs ("lanes") buys.

One thread, CPU seconds, the compiled kernels themselves (no Python around them), on the
flagship scenario (5312 periods, 21 248 RK4 steps per run):

* ``run_loop`` with 1, 2, 4, 8, 12, 16 and 32 lanes: seconds per run;
* ``rk4`` alone over 21 000 steps, with 1, 4 and 8 lanes (the plant: 4
  ``deriv`` calls per step and lane), called by name so that it is inlined as in
  ``run_loop``;
* ``deriv`` alone, 84 992 calls on the same state (throughput: no dependency between
  calls) and chained (each call's input is the previous call's output: the latency that
  RK4 imposes on one run, since each stage needs the previous stage's slope).

The ratio of the last two is why lanes help: one run is bound by the latency of one
dependency chain, and independent chains overlap. Usage:
``python benchmarks/profile_loop.py`` (writes ``benchmarks/results/profile_loop.json``).
"""
from __future__ import annotations

import json
import pathlib
import platform
import time

import numba
import numpy as np

from looplab._kernel import compiled
from looplab.engine import loop as L
from looplab.engine.simulate import kernels_for, pack_config, reference_array
from looplab.setups.birotor import BirotorScenario, build
from looplab.signals.pcg64 import pcg64_state
from looplab.signals.reference import smoother_matrices

RK4 = compiled(L.rk4)  # called by name below, so inlined as run_loop inlines its integrator
OUT = pathlib.Path(__file__).parent / "results" / "profile_loop.json"


@numba.njit(_nrt=False)  # as the loop core: no reference counting
def _integrate_core(deriv, x, pp, n, h, k1, k2, k3, k4, xt, w, u, du):
    nl = pp.shape[0]
    for b in range(n // 500):
        for l in range(nl):
            u[l] = 1e-4 * (b % 3 - 1)  # the command steps every 500 steps, as a loop's would
        for i in range(500):
            RK4(deriv, x, u, du, w, pp, h, k1, k2, k3, k4, xt)
    return x[0]


def _integrate_only(deriv, x0, pp, n, h):
    nl, nx = x0.shape
    work = [np.zeros(nl * nx) for _ in range(5)]
    return _integrate_core(deriv, x0.ravel().copy(), pp, n, h, *work, np.zeros((nl, 1)), np.zeros(nl), np.zeros(nl))


@numba.njit
def _deriv_independent(deriv, x0, pp, n):
    dx = np.zeros(4)
    w = np.zeros(1)
    acc = 0.0
    for i in range(n):
        deriv(x0, 1e-4, 0.0, w, pp, dx)  # same input every call: calls can overlap
        acc += dx[1]
    return acc


@numba.njit
def _deriv_chained(deriv, x0, pp, n, h):
    x = x0.copy()
    dx = np.zeros(4)
    w = np.zeros(1)
    for i in range(n):
        deriv(x, 1e-4, 0.0, w, pp, dx)
        for j in range(4):
            x[j] += h * dx[j]  # the next call waits for this one
    return x[0]


def cpu(fn, repeat=15):
    best = float("inf")
    for _ in range(repeat):
        t = time.thread_time()
        fn()
        best = min(best, time.thread_time() - t)
    return best


def main():
    s = BirotorScenario()
    plant, ctrl, ref, loop, sensor, dist = build(s)
    cfg = pack_config(plant, ctrl, ref, loop, sensor)
    cfg[L.E_WDT] = 1.0
    n = int(cfg[L.E_NCTRL])
    nsub = int(cfg[L.E_NSUB])
    refarr = reference_array(ref, n)[None]
    phi, gam = smoother_matrices(ctrl.Ts, ref.T)
    run, deriv, output, step = kernels_for("numba", plant, ctrl)
    pp = np.asarray(plant.params, float)
    cp = np.asarray(ctrl.params, float)
    x0 = np.array([10.0, 5.0, 2e-4, 1.3e-4])

    def full(nl):
        rng = np.stack([pcg64_state(seed) for seed in range(nl)])
        zeros = np.zeros(nl, dtype=np.int64)

        def go():
            met = np.zeros((nl, L.N_MET))
            run(deriv, output, step, np.tile(pp, (nl, 1)), np.tile(cp, (nl, 1)), np.tile(ctrl.state0, (nl, 1)),
                np.tile(plant.x0, (nl, 1)), cfg, refarr, zeros, phi, gam, np.zeros((nl, 0, 3)), np.zeros((1, 0, 1)),
                zeros, rng.copy(), np.zeros((nl, 0, L.N_TR + 4)), met)
        return go

    steps = n * nsub // 500 * 500
    h = ctrl.Ts / nsub
    out = {"machine": f"{platform.processor() or platform.machine()}, numba {numba.__version__}",
           "periods": n, "rk4_steps": steps, "deriv_calls": 4 * steps,
           "note": "best of 7 rounds; each round times every configuration once, so that the machine's "
                   "drifting speed affects all alike"}
    lanes = (1, 2, 4, 8, 12, 16, 32)
    runs = {nl: full(nl) for nl in lanes}
    plants = {}
    for nl in (1, 4, 8):
        xs, ps = np.tile(x0, (nl, 1)), np.tile(pp, (nl, 1))
        plants[nl] = (lambda xs=xs, ps=ps: _integrate_only(deriv, xs, ps, steps, h))
    for go in list(runs.values()) + list(plants.values()):
        go()  # compile, warm
    _deriv_independent(deriv, x0, pp, 10)
    _deriv_chained(deriv, x0, pp, 10, h)
    best = {}
    tests = {**{("run", nl): go for nl, go in runs.items()}, **{("rk4", nl): go for nl, go in plants.items()},
             ("ind", 0): lambda: _deriv_independent(deriv, x0, pp, 4 * steps),
             ("chain", 0): lambda: _deriv_chained(deriv, x0, pp, 4 * steps, h)}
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
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(out, indent=2) + "\n")
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
