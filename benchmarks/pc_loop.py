"""The flagship closed loop as a discrete python-control ``nlsys`` (the benchmark's contestant c).

python-control cannot interconnect a continuous plant with a discrete controller, has no
dead time, and re-evaluates update functions (so no stateful noise inside them; see
``shared/notes/python-anchors.md``). Its own recommended workaround (the
``simulating_discrete_nonlinear`` example) discretises *everything* at one small
simulation step and keeps the controller, the delay line and the plant in the state of
one discrete system. That is what this does, at looplab's inner step ``h = Ts / 4``:

* state: plant (alpha, alpha', a1, a2), the CTC integral, the four smoother states, the
  previous measurement and the ring buffer of past commands (the dead-time line);
* inputs: the sensor noise sample of the period and the rough reference (the same
  numbers looplab draws from the seed);
* update at step ``i`` (``k = i // 4`` the controller period): on ``i % 4 == 0`` the
  sensor, smoother, CTC law and saturation run and the command enters the line; then one
  classical RK4 step of the plant with the command delayed by ``tau``.

The model, controller and smoother arithmetic are looplab's own kernels run as plain
Python (one source of truth), so the two simulators compute the same closed loop and
their Eq. 24 agrees to rounding; what differs is the machinery around it.
``input_output_response`` then loops over the 21 250 steps in Python.
"""

from __future__ import annotations

import math

import numpy as np

from looplab.plants.birotor import model as bm
from looplab.plants.birotor.ctc import N_STATE as CTC_NSTATE
from looplab.plants.birotor.ctc import ctc_params, ctc_step
from looplab.signals.reference import PAPER_SCHEDULE, schedule, smoother_matrices, smoother_read, smoother_step

SMOOTHER_T = 0.2  # s, the paper's reference smoother (the engine's smoothed_steps default)


def delayed_command(hist, t, tau, ts):
    """(u, du) of the ring buffer of past commands ``hist`` (one per period, 0 before the
    first) seen at ``t`` through the dead time ``tau``; ``du`` the backward difference per
    period, /Ts. The contestant's own delay line, as a python-control user writes it."""
    m = int(math.floor((t - tau) / ts + 1e-9))
    if m < 0:
        return 0.0, 0.0
    u = hist[m % hist.shape[0]]
    up = hist[(m - 1) % hist.shape[0]] if m >= 1 else 0.0
    return u, (u - up) / ts


def closed_loop_nlsys(scenario):
    """(sys, timepts, inputs, x0, info) of ``scenario`` (no disturbance windows, a dead time
    that is a whole number of inner steps: the engine's step splitting is not needed)."""
    import control as ct

    s = scenario
    if s.disturbance:
        raise ValueError("the python-control contestant has no disturbance windows")
    if s.reference == "chirp":
        raise ValueError("reference='chirp': the python-control contestant takes the rough schedule")
    # the loop's constants from the scenario, as the engine's records derive them
    # (plants/birotor/system.py: general_engine_records)
    ts = s.period
    nsub = max(1, int(round(ts / s.inner_step)))
    n = int(math.floor(s.total_time / ts + 1e-9))
    h = ts / nsub
    tau = s.plant.tau
    if abs(tau / h - round(tau / h)) > 1e-9:
        raise ValueError(f"tau={tau!r}: must be a whole number of inner steps h={h!r} here")
    kstart = int(math.ceil(s.t_control / ts - 1e-9))
    umin, umax, sigma = -s.plant.u_max, s.plant.u_max, s.sigma
    if s.integrator not in ("euler", "rk4"):
        raise ValueError(f"integrator={s.integrator!r}: the python-control contestant has euler and rk4")
    method = 0.0 if s.integrator == "euler" else 1.0
    phi, gam = smoother_matrices(ts, SMOOTHER_T)
    m = np.concatenate([phi.ravel(), gam])  # the smoother kernels' flat layout: Phi by rows, Gam
    steps = PAPER_SCHEDULE if s.reference == "paper" else s.steps
    rough = schedule(np.arange(n) * ts, steps)
    hlen = int(math.floor(tau / ts)) + 3
    x_init = bm.initial_state(s.plant, s.alpha0)
    nx = len(x_init)
    IE, IS, IY, IH = nx, nx + 1, nx + 5, nx + 6  # state offsets
    pp = s.plant.pack()
    if s.controller != "ctc" or CTC_NSTATE != 1:
        raise ValueError(f"controller={s.controller!r}: the python-control contestant runs the CTC (one state)")
    cp, step, deriv = ctc_params(s.lam, s.controller_model, ts, s.inverse_gain), ctc_step, bm.deriv
    w = np.zeros(1)
    k1, k2, k3, k4 = (np.zeros(nx) for _ in range(4))

    def update(t, x, u, params):
        x = np.array(x, dtype=float)
        i = int(round(t / h))
        k, j = divmod(i, nsub)
        s = x[IS : IS + 4]
        hist = x[IH : IH + hlen]
        if j == 0:  # controller tick
            ym = x[0] + sigma * u[0] if sigma != 0.0 else x[0]
            if k == 0:
                x[IY] = ym
                s[:] = ym
            v = (ym - x[IY]) / ts
            x[IY] = ym
            active = k >= kstart
            r, rd, rdd = smoother_read(s, 0, SMOOTHER_T)
            smoother_step(s, 0, u[1] if active else ym, m, 0)
            uk = step(x[IE : IE + 1], cp, ym, v, r, rd, rdd) if active else 0.0
            hist[k % hlen] = min(max(uk, umin), umax)
        ua, dua = delayed_command(hist, i * h, tau, ts)
        xp = x[:nx]
        # the plant step as a python-control user writes it: looplab's own integrators
        # run lanes of runs, whose extra indexing would slow this contestant down
        deriv(xp, ua, dua, w, pp, k1)
        if method == 0.0:
            xp += h * k1
        else:
            deriv(xp + 0.5 * h * k1, ua, dua, w, pp, k2)
            deriv(xp + 0.5 * h * k2, ua, dua, w, pp, k3)
            deriv(xp + h * k3, ua, dua, w, pp, k4)
            xp += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x

    def output(t, x, u, params):
        return np.array([x[0], x[IS + 3]])  # true angle, smoothed reference of this tick

    nstate = IH + hlen
    sys = ct.nlsys(
        update, output, inputs=["noise", "r_rough"], outputs=["alpha", "ref"], states=nstate, dt=h, name="birotor_ctc"
    )
    timepts = np.arange(n * nsub) * h
    x0 = np.zeros(nstate)
    x0[:nx] = x_init
    info = {
        "ts": ts,
        "nsub": nsub,
        "n": n,
        "kstart": kstart,
        "oversample": s.oversample,
        "rough": rough,
        "window": s.metric_window,
    }
    return sys, timepts, x0, info


def run(scenario, seed):
    """Simulate with ``input_output_response``; returns (Eq. 24 IAE, response)."""
    import control as ct

    sys, timepts, x0, info = closed_loop_nlsys(scenario)
    n, nsub, ts = info["n"], info["nsub"], info["ts"]
    # the engine's sensor noise: numpy's default_rng(seed), one row of `oversample` per period
    noise = np.random.default_rng(seed).standard_normal((n, info["oversample"]))[:, 0]
    u = np.vstack([np.repeat(noise, nsub), np.repeat(info["rough"], nsub)])
    resp = ct.input_output_response(sys, timepts, u, x0)
    y, r = resp.outputs[0, ::nsub], resp.outputs[1, ::nsub]
    t = np.arange(n) * ts
    t0, t1 = info["window"]
    m = (t >= t0 - 1e-9) & (t < t1 - 1e-9)
    return float(np.sum(np.abs(r[m] - y[m])) * ts), resp
