"""The chapter's solver: Heun's method at the 0.01 s step (Sect. 4), around the same plant and
controller kernels as the engine's loop (the engine has Euler, RK4 and ROS2, no Heun). One inner
step per control period; the controller sees each period's outputs, their rates by difference
(0 at the first period), zero references, and its commands are held over the period and
saturated to the plant's limits, as in the engine's frame."""

from __future__ import annotations

import numpy as np

from ...engine.frame import F_V, F_Y, N_FRAME


def heun_run(plant, ctrl, signal, signal_dt, duration, h=0.01):
    """``(t, y, ok)``: the outputs at each period (rows) and whether the run stayed finite."""
    n = int(round(duration / h))
    nx, ny, nu = plant.nx, len(plant.outputs), len(plant.inputs)
    x = plant.x0.copy()
    s = ctrl.state0.copy()
    fr = np.zeros((N_FRAME, ny))
    y = np.zeros(ny)
    y_prev = None
    u = np.zeros(nu)
    umin, umax = np.array(plant.u_min), np.array(plant.u_max)
    d1, d2 = np.zeros(nx), np.zeros(nx)
    ys = np.full((n + 1, ny), np.nan)
    ok = True
    for k in range(n + 1):
        plant.output(x, u, plant.params, y)
        ys[k] = y
        if not np.all(np.isfinite(y)) or np.max(np.abs(x)) > 1e6:
            ok = False
            break
        if k == n:
            break
        fr[F_Y] = y
        fr[F_V] = 0.0 if y_prev is None else (y - y_prev) / h
        y_prev = y.copy()
        ctrl.step(s, ctrl.params, fr, u)
        np.clip(u, umin, umax, out=u)
        t = k * h
        w = signal[min(int(np.floor(t / signal_dt + 1e-9)), len(signal) - 1)]  # held over the step
        plant.deriv(x, u, w, plant.params, d1)
        plant.deriv(x + h * d1, u, w, plant.params, d2)
        x = x + 0.5 * h * (d1 + d2)
    return np.arange(n + 1) * h, ys, ok
