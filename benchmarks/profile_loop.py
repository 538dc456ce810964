"""Where the compiled loop's time goes: one flagship run, one thread, CPU seconds.

Times the compiled kernels themselves (no Python around them):

* ``run_loop``: the whole closed loop (5312 periods, 21 248 RK4 steps);
* ``rk4`` alone over the same 21 248 RK4 steps (the plant: 4 ``deriv`` calls each),
  called by name so that it is inlined as it is in ``run_loop``;
* ``deriv`` alone, 84 992 calls on the same state (throughput: no dependency between calls);
* ``deriv`` chained, 84 992 calls where each call's input is the previous call's output
  (latency: what RK4 imposes, since each stage needs the previous stage's slope).

The ratio of the last two shows whether the loop is bound by the latency of one
dependency chain (one run) or by arithmetic throughput. Usage:
``python benchmarks/profile_loop.py``.
"""
from __future__ import annotations

import json
import time

import numba
import numpy as np

from looplab._kernel import compiled
from looplab.engine import loop as L
from looplab.engine.simulate import kernels_for, noise_for, pack_config, reference_array
from looplab.setups.birotor import BirotorScenario, build
from looplab.signals.reference import smoother_matrices


RK4 = compiled(L.rk4)  # called by name below, so inlined as run_loop inlines its integrator


@numba.njit
def _integrate_only(deriv, x0, pp, n, h):
    x = x0.copy()
    k1, k2, k3, k4, xt = np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(4)
    w = np.zeros(1)
    for i in range(n):
        RK4(deriv, x, 1e-4 * ((i // 500) % 3 - 1), 0.0, w, pp, h, k1, k2, k3, k4, xt)
    return x[0]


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
    refarr = reference_array(ref, n)
    phi, gam = smoother_matrices(ctrl.Ts, ref.T)
    noise = noise_for(1, n, sensor)
    run, deriv, output, step = kernels_for("numba", plant, ctrl, loop)
    pp = np.asarray(plant.params, float)
    x0 = np.array([10.0, 5.0, 2e-4, 1.3e-4])

    def full():
        met = np.zeros(L.N_MET)
        run(deriv, output, step, pp, np.asarray(ctrl.params, float), ctrl.state0.copy(), plant.x0.copy(), cfg,
            refarr, phi, gam, dist, np.zeros((0, 1)), noise, np.zeros((0, L.N_TR + 4)), met)

    steps = n * nsub
    h = ctrl.Ts / nsub
    full()
    _integrate_only(deriv, x0, pp, 10, h)
    _deriv_independent(deriv, x0, pp, 10)
    _deriv_chained(deriv, x0, pp, 10, h)
    t_full = cpu(full)
    t_int = cpu(lambda: _integrate_only(deriv, x0, pp, steps, h))
    t_ind = cpu(lambda: _deriv_independent(deriv, x0, pp, 4 * steps))
    t_chain = cpu(lambda: _deriv_chained(deriv, x0, pp, 4 * steps, h))
    out = {
        "periods": n, "rk4_steps": steps, "deriv_calls": 4 * steps,
        "run_loop_s": t_full, "run_loop_periods_per_s_one_core": n / t_full,
        "integrate_only_s": t_int, "plant_share": t_int / t_full,
        "deriv_independent_ns": 1e9 * t_ind / (4 * steps), "deriv_chained_ns": 1e9 * t_chain / (4 * steps),
    }
    out["latency_over_throughput"] = out["deriv_chained_ns"] / out["deriv_independent_ns"]
    out["periods_per_s_if_throughput_bound_one_core"] = n / (t_full - t_int + t_ind)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
