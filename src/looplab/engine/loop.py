"""The sampled-data loop: a continuous plant under a discrete controller.

Per controller period ``Ts``: the sensor samples the plant output (Gaussian noise,
N-sample average, quantisation), a velocity estimate is formed, the reference is
advanced, the controller computes a command, the command is saturated and enters the
dead-time line; then the plant is integrated over the period in ``n_sub`` fixed inner
steps (explicit Euler or RK4) with the delayed, zero-order-held command. A dead time
that is not a whole number of inner steps is exact: an inner step that contains a
switching instant of the delayed command is split there.

Disturbances enter the plant as a vector ``w`` (one entry per channel): channel 0 gets
the sum of the active torque windows ``(t_on, t_off, value)``; every channel gets the
sampled signal ``wsig[floor(t / wdt), channel]`` (e.g. a zero-order-held white noise
for a stochastic disturbance), held over each inner step.

Everything here is a kernel (see :mod:`looplab._kernel`): plain functions of numbers
and arrays that run interpreted or compiled. The model and controller are passed in
as functions with the signatures

``deriv(x, u, du, w, p, dx)``, ``output(x, p) -> y`` and
``ctrl(state, params, y, v, r, rd, rdd) -> u``, and the integrator ``step`` is one of
:data:`INTEGRATORS`.
"""
from __future__ import annotations

import math

import numpy as np

from .._kernel import kernel
from ..signals.disturbance import disturbance_at
from ..signals.reference import chirp, smoother_advance, smoother_outputs

# configuration vector
(E_TS, E_NSUB, E_METHOD, E_NCTRL, E_KSTART, E_TAU, E_UMIN, E_UMAX, E_SIGMA, E_NOVER,
 E_QUANT, E_REFKIND, E_SMT, E_F0, E_F1, E_CDUR, E_CAMP, E_M0, E_M1, E_YLIM, E_DECIM,
 E_VEL, E_XLIM, E_WDT) = range(24)
N_CFG = 24
METHODS = ("euler", "rk4")
REF_SMOOTHED, REF_CHIRP, REF_DIRECT = 0.0, 1.0, 2.0

# trace columns (then the plant state)
(TR_T, TR_R, TR_RD, TR_RDD, TR_Y, TR_YM, TR_V, TR_U, TR_UA, TR_DIST) = range(10)
N_TR = 10
TRACE_NAMES = ("t", "ref", "ref_d", "ref_dd", "y", "y_meas", "v_est", "u", "u_applied", "disturbance")

# metrics vector
(M_IAE, M_ISE, M_ITAE, M_MAXE, M_SATFRAC, M_TV, M_STATUS, M_TSTOP, M_NREC, M_IAE_ALL) = range(10)
N_MET = 10
STATUS_OK, STATUS_DIVERGED = 0.0, 1.0


@kernel
def disturbance_vector(t, win, wsig, wdt, w):
    """Fill ``w`` with the disturbance channels at time ``t``."""
    nw = wsig.shape[0]
    for c in range(w.shape[0]):
        w[c] = 0.0
        if nw > 0:
            i = int(math.floor(t / wdt + 1e-9))
            if i > nw - 1:
                i = nw - 1
            w[c] = wsig[i, c]
    w[0] += disturbance_at(t, win)


@kernel
def euler(deriv, x, u, du, dist, p, dt, k1, k2, k3, k4, xt):
    """Advance ``x`` by ``dt`` with explicit Euler (``k2..k4, xt`` unused)."""
    deriv(x, u, du, dist, p, k1)
    for i in range(x.shape[0]):
        x[i] += dt * k1[i]


@kernel
def rk4(deriv, x, u, du, dist, p, dt, k1, k2, k3, k4, xt):
    """Advance ``x`` by ``dt`` with the classical fourth-order Runge-Kutta method."""
    n = x.shape[0]
    deriv(x, u, du, dist, p, k1)
    for i in range(n):
        xt[i] = x[i] + 0.5 * dt * k1[i]
    deriv(xt, u, du, dist, p, k2)
    for i in range(n):
        xt[i] = x[i] + 0.5 * dt * k2[i]
    deriv(xt, u, du, dist, p, k3)
    for i in range(n):
        xt[i] = x[i] + dt * k3[i]
    deriv(xt, u, du, dist, p, k4)
    for i in range(n):
        x[i] += dt * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0


#: the integrators, in the order of ``METHODS`` (``cfg[E_METHOD]`` indexes it)
INTEGRATORS = (euler, rk4)


@kernel
def integrate(deriv, x, u, du, dist, p, dt, method, k1, k2, k3, k4, xt):
    """Advance ``x`` by ``dt`` with explicit Euler (method 0) or classical RK4 (1); for
    callers outside the loop (the loop binds its integrator, see :func:`run_loop`)."""
    if method == 0.0:
        euler(deriv, x, u, du, dist, p, dt, k1, k2, k3, k4, xt)
    else:
        rk4(deriv, x, u, du, dist, p, dt, k1, k2, k3, k4, xt)


@kernel
def held_command(hist, m, ts):
    """(u, du) of command ``m`` of the ring buffer ``hist`` (0 before the first one);
    ``du`` is the backward difference per period, /Ts."""
    if m < 0:
        return 0.0, 0.0
    h = hist.shape[0]
    u = hist[m % h]
    up = hist[(m - 1) % h] if m >= 1 else 0.0
    return u, (u - up) / ts


@kernel
def delayed_command(hist, t, tau, ts):
    """(u, du) of the command history seen at time ``t`` through the dead time ``tau``.

    ``hist`` is a ring buffer of past commands, one per period; before the first
    command the line holds 0. ``du`` is the backward difference per period, /Ts.
    """
    return held_command(hist, int(math.floor((t - tau) / ts + 1e-9)), ts)


@kernel
def sense(y, noise, k, sigma, n_over, quant):
    """Sensor: mean of ``n_over`` readings ``y + sigma n``, each quantised to ``quant``."""
    if sigma == 0.0 and quant == 0.0:
        return y
    acc = 0.0
    for j in range(n_over):
        yr = y
        if sigma != 0.0:
            yr += sigma * noise[k, j]
        if quant > 0.0:
            yr = quant * math.floor(yr / quant + 0.5)
        acc += yr
    return acc / n_over


@kernel
def plant_period(deriv, step, x, pp, hist, k, ts, nsub, tau, dist, wsig, wdt, w, k1, k2, k3, k4, xt):
    """Integrate the plant over period ``k``, ``[k Ts, (k + 1) Ts)``, in ``nsub`` inner steps.

    ``hist`` is the command ring buffer of :func:`delayed_command` (entry ``k`` already
    written); an inner step containing a switch of the delayed command is split there.
    ``step`` is the integrator (:data:`INTEGRATORS`); ``w`` receives the disturbance
    channels; ``k1..k4, xt`` are work arrays of len(x). Shared by :func:`run_loop` and the hardware-in-the-loop virtual rig.
    """
    h = ts / nsub
    # With tau = q Ts + r the delayed command switches once per period, at t_sw = k Ts + r,
    # from command m - 1 to command m = k - q. Worked out once here rather than per inner
    # step: the division and ring-buffer modulo of delayed_command at every inner step
    # cost ~20 % of the flagship loop. Same decisions as delayed_command (1e-9 Ts slack).
    m = k - int(math.floor(tau / ts + 1e-9))
    tsw = m * ts + tau
    u0, du0 = held_command(hist, m - 1, ts)
    u1, du1 = held_command(hist, m, ts)
    slack = 1e-9 * ts
    for j in range(nsub):
        ta = (k * nsub + j) * h
        tb = ta + h
        # two call sites of the integrator, neither inside a three-way branch: numba
        # then prunes the reference counting of the inlined calls (a call per branch
        # left ~20 increfs per inner step in the compiled loop)
        if ta >= tsw - slack:
            ua, dua, tc, dt = u1, du1, ta, h
        elif tsw > ta + 1e-12 and tsw < tb - 1e-12:
            disturbance_vector(ta, dist, wsig, wdt, w)
            step(deriv, x, u0, du0, w, pp, tsw - ta, k1, k2, k3, k4, xt)
            ua, dua, tc, dt = u1, du1, tsw, tb - tsw
        else:
            ua, dua, tc, dt = u0, du0, ta, h
        disturbance_vector(tc, dist, wsig, wdt, w)
        step(deriv, x, ua, dua, w, pp, dt, k1, k2, k3, k4, xt)


@kernel
def run_loop(deriv, step, output, ctrl, pp, cp, cs, x, cfg, ref, phi, gam, dist, wsig, noise, trace, met):
    """Run the closed loop in place: ``x`` plant state, ``cs`` controller state.

    ``step`` is the plant integrator, ``INTEGRATORS[cfg[E_METHOD]]``; the entries
    :data:`LOOPS` bind it (a branch on the method inside the compiled loop would keep
    numba from pruning the reference counting of the arrays around it: ~20 % of a run).

    ``trace`` (rows, N_TR + nx) receives every ``E_DECIM``-th period (rows may be 0);
    ``met`` (N_MET) receives the streaming metrics. Stops at the first period whose
    state is not finite or leaves the limits, and marks the run diverged.
    """
    ts = cfg[E_TS]
    nsub = int(cfg[E_NSUB])
    nctrl = int(cfg[E_NCTRL])
    kstart = int(cfg[E_KSTART])
    tau = cfg[E_TAU]
    umin = cfg[E_UMIN]
    umax = cfg[E_UMAX]
    sigma = cfg[E_SIGMA]
    nover = int(cfg[E_NOVER])
    quant = cfg[E_QUANT]
    refkind = cfg[E_REFKIND]
    smt = cfg[E_SMT]
    m0 = cfg[E_M0]
    m1 = cfg[E_M1]
    ylim = cfg[E_YLIM]
    xlim = cfg[E_XLIM]
    decim = int(cfg[E_DECIM])
    vel = int(cfg[E_VEL])
    wdt = cfg[E_WDT]
    w = np.zeros(max(1, wsig.shape[1]))
    h = ts / nsub
    nx = x.shape[0]
    k1 = np.zeros(nx)
    k2 = np.zeros(nx)
    k3 = np.zeros(nx)
    k4 = np.zeros(nx)
    xt = np.zeros(nx)
    s = np.zeros(4)
    stmp = np.zeros(4)
    hist = np.zeros(int(math.floor(tau / ts)) + 3)
    for i in range(N_MET):
        met[i] = 0.0
    nrec = 0
    nsat = 0
    nact = 0
    u_prev = 0.0
    y_prev = 0.0
    phase0 = 0.0
    status = STATUS_OK
    t_stop = nctrl * ts
    for k in range(nctrl):
        t = k * ts
        y = output(x, pp)
        ym = sense(y, noise, k, sigma, nover, quant)
        if k == 0:
            y_prev = ym
            for i in range(4):
                s[i] = ym
        if vel < 0:
            v = (ym - y_prev) / ts
        else:
            v = x[vel]
        y_prev = ym
        active = k >= kstart
        # reference and its derivatives at t
        if refkind == REF_SMOOTHED or not active:
            r, rd, rdd = smoother_outputs(s, smt)
            r_in = ref[k, 0] if active else ym
            smoother_advance(s, r_in, phi, gam, stmp)
        elif refkind == REF_CHIRP:
            if k == kstart:
                q = min(max(s[3] / cfg[E_CAMP], -1.0), 1.0)
                phase0 = math.asin(q)
            r, rd, rdd = chirp(t - kstart * ts, cfg[E_F0], cfg[E_F1], cfg[E_CDUR], cfg[E_CAMP], phase0)
        else:
            r = ref[k, 0]
            rd = ref[k, 1]
            rdd = ref[k, 2]
        if active:
            u = ctrl(cs, cp, ym, v, r, rd, rdd)
        else:
            u = 0.0
        if not math.isfinite(u):
            status = STATUS_DIVERGED
            t_stop = t
            break
        uc = min(max(u, umin), umax)
        if active:
            nact += 1
            if uc != u:
                nsat += 1
            if k > kstart:
                met[M_TV] += abs(uc - u_prev)
        u_prev = uc
        hist[k % hist.shape[0]] = uc
        # errors on the true output, rectangle rule at the ticks
        if active:
            e = r - y
            ae = abs(e)
            met[M_IAE_ALL] += ae * ts
            if t >= m0 - 1e-9 and t < m1 - 1e-9:
                met[M_IAE] += ae * ts
                met[M_ISE] += e * e * ts
                met[M_ITAE] += (t - m0) * ae * ts
                if ae > met[M_MAXE]:
                    met[M_MAXE] = ae
        if trace.shape[0] > 0 and k % decim == 0 and nrec < trace.shape[0]:
            ua, dua = delayed_command(hist, t, tau, ts)
            disturbance_vector(t, dist, wsig, wdt, w)
            d0 = w[0]
            trace[nrec, TR_T] = t
            trace[nrec, TR_R] = r
            trace[nrec, TR_RD] = rd
            trace[nrec, TR_RDD] = rdd
            trace[nrec, TR_Y] = y
            trace[nrec, TR_YM] = ym
            trace[nrec, TR_V] = v
            trace[nrec, TR_U] = uc
            trace[nrec, TR_UA] = ua
            trace[nrec, TR_DIST] = d0
            for i in range(nx):
                trace[nrec, N_TR + i] = x[i]
            nrec += 1
        # plant over [t, t + Ts): inner steps, split at switches of the delayed command
        plant_period(deriv, step, x, pp, hist, k, ts, nsub, tau, dist, wsig, wdt, w, k1, k2, k3, k4, xt)
        bad = False
        for i in range(nx):
            if not math.isfinite(x[i]) or abs(x[i]) > xlim:
                bad = True
        if bad or abs(output(x, pp)) > ylim:
            status = STATUS_DIVERGED
            t_stop = t + ts
            break
    met[M_SATFRAC] = nsat / nact if nact > 0 else 0.0
    met[M_STATUS] = status
    met[M_TSTOP] = t_stop
    met[M_NREC] = nrec



# The loop specialised to each integrator. Called by name, the integrator is inlined
# into the compiled loop; passed as an argument it would stay a call with seven array
# arguments per inner step (flagship run: 1.9 ms with these entries, 2.2 ms without).
@kernel
def run_loop_euler(deriv, output, ctrl, pp, cp, cs, x, cfg, ref, phi, gam, dist, wsig, noise, trace, met):
    """:func:`run_loop` with explicit Euler."""
    run_loop(deriv, euler, output, ctrl, pp, cp, cs, x, cfg, ref, phi, gam, dist, wsig, noise, trace, met)


@kernel
def run_loop_rk4(deriv, output, ctrl, pp, cp, cs, x, cfg, ref, phi, gam, dist, wsig, noise, trace, met):
    """:func:`run_loop` with classical RK4."""
    run_loop(deriv, rk4, output, ctrl, pp, cp, cs, x, cfg, ref, phi, gam, dist, wsig, noise, trace, met)


#: loop entries in the order of ``METHODS``
LOOPS = (run_loop_euler, run_loop_rk4)
