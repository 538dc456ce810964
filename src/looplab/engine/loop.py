"""The sampled-data loop: a continuous plant under a discrete controller.

Per controller period ``Ts``: the sensor samples the plant output (Gaussian noise,
N-sample average, quantisation); the controller frame (:mod:`looplab.engine.frame`,
the same kernel the HIL host and the board program run) forms the velocity estimate,
advances the reference, checks the measurement against the limit, calls the controller
and saturates the command, which enters the dead-time line; then the plant is
integrated over the period in ``n_sub`` fixed inner steps (explicit Euler or RK4) with
the delayed, zero-order-held command. A dead time that is not a whole number of inner
steps is exact: an inner step that contains a switching instant of the delayed command
is split there.

Disturbances enter the plant as a vector ``w`` (one entry per channel): channel 0 gets
the sum of the active torque windows ``(t_on, t_off, value)``; every channel gets the
sampled signal ``wsig[floor(t / wdt), channel]`` (e.g. a zero-order-held white noise
for a stochastic disturbance), held over each inner step.

The loop runs several independent closed loops ("lanes") in lock-step: every per-run
array has a leading lane axis, and the lanes share the configuration (period, dead
time, inner steps, run length). A single run is one lane. Why lanes: one run is a single
chain of dependent floating-point operations (each RK4 stage waits for the previous
stage's slope), so a core runs it at the latency of that chain; interleaving the stages
of a few runs lets the core overlap their chains (measured: an RK4 step of the flagship
plant costs 74 ns alone, 19 ns per run with 4 lanes, 17 ns with 8;
``benchmarks/profile_loop.py``). Each lane computes exactly what it would alone, so the
results do not depend on how runs are grouped into lanes.

Everything here is a kernel (see :mod:`looplab.core.kernel`): plain functions of numbers
and arrays that run interpreted or compiled. The model and controller are passed in
as functions with the signatures

``deriv(x, u, du, w, p, dx)``, ``output(x, p) -> y`` and
``ctrl(state, params, y, v, r, rd, rdd) -> u``

(one lane's arrays each).
"""

from __future__ import annotations

import math

import numpy as np

from ..core.kernel import kernel
from ..signals.disturbance import disturbance_at
from ..core.pcg64 import standard_normal
from ..signals.reference import chirp
from .frame_siso import FAULT_NONE, N_FRAME, controller_frame, frame_reset

# configuration vector
(
    E_TS,
    E_NSUB,
    E_METHOD,
    E_NCTRL,
    E_KSTART,
    E_TAU,
    E_UMIN,
    E_UMAX,
    E_SIGMA,
    E_NOVER,
    E_QUANT,
    E_REFKIND,
    E_SMT,
    E_F0,
    E_F1,
    E_CDUR,
    E_CAMP,
    E_M0,
    E_M1,
    E_YLIM,
    E_DECIM,
    E_VEL,
    E_XLIM,
    E_WDT,
) = range(24)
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

# per-lane numbers (a row per lane): the controller frame's state, then the loop's own
LF_UPREV, LF_PHASE = N_FRAME, N_FRAME + 1  # previous applied command, chirp phase
N_LANEF = N_FRAME + 2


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
def euler(deriv, x, u, du, w, p, dt, k1, k2, k3, k4, xt):
    """Advance every lane of ``x`` by ``dt`` with explicit Euler.

    ``x`` and the work arrays ``k1..k4, xt`` hold the lanes' states one after the other
    (lane ``l`` at ``[l n, (l + 1) n)``); ``u, du, w, p`` have a row per lane;
    ``k2..k4, xt`` are unused here."""
    nl = u.shape[0]
    n = x.shape[0] // nl
    for l in range(nl):
        deriv(x[l * n : (l + 1) * n], u[l], du[l], w[l], p[l], k1[l * n : (l + 1) * n])
    for i in range(x.shape[0]):
        x[i] += dt * k1[i]


@kernel
def rk4(deriv, x, u, du, w, p, dt, k1, k2, k3, k4, xt):
    """Advance every lane of ``x`` by ``dt`` with classical RK4 (layout as :func:`euler`).

    Stage by stage across the lanes, so that the lanes' independent slopes overlap; the
    stage updates run over all lanes' states at once, one flat loop each, which the
    compiler vectorises. Lanes that have stopped are integrated too (nothing reads them)."""
    nl = u.shape[0]
    n = x.shape[0] // nl
    for l in range(nl):
        deriv(x[l * n : (l + 1) * n], u[l], du[l], w[l], p[l], k1[l * n : (l + 1) * n])
    for i in range(x.shape[0]):
        xt[i] = x[i] + 0.5 * dt * k1[i]
    for l in range(nl):
        deriv(xt[l * n : (l + 1) * n], u[l], du[l], w[l], p[l], k2[l * n : (l + 1) * n])
    for i in range(x.shape[0]):
        xt[i] = x[i] + 0.5 * dt * k2[i]
    for l in range(nl):
        deriv(xt[l * n : (l + 1) * n], u[l], du[l], w[l], p[l], k3[l * n : (l + 1) * n])
    for i in range(x.shape[0]):
        xt[i] = x[i] + dt * k3[i]
    for l in range(nl):
        deriv(xt[l * n : (l + 1) * n], u[l], du[l], w[l], p[l], k4[l * n : (l + 1) * n])
    c = dt / 6.0  # a product, not a division, on the chain from one step to the next
    for i in range(x.shape[0]):
        x[i] += c * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@kernel
def integrate(deriv, x, u, du, w, p, dt, method, k1, k2, k3, k4, xt):
    """Advance every lane of ``x`` by ``dt`` with explicit Euler (``method`` 0) or RK4 (1)."""
    if method == 0.0:
        euler(deriv, x, u, du, w, p, dt, k1, k2, k3, k4, xt)
    else:
        rk4(deriv, x, u, du, w, p, dt, k1, k2, k3, k4, xt)


@kernel
def disturbance_lanes(t, dist, wsig, widx, wdt, w):
    """:func:`disturbance_vector` for every lane: ``dist[l]`` windows, ``wsig[widx[l]]``."""
    for l in range(w.shape[0]):
        disturbance_vector(t, dist[l], wsig[widx[l]], wdt, w[l])


@kernel
def ring_index(m, h):
    """``m mod h`` for ``m >= 0``; a bit mask when ``h`` is a power of two (the loop's
    buffers are): an integer division is slow, and the loop needs five per lane and period."""
    if h & (h - 1) == 0:
        return m & (h - 1)
    return m % h


@kernel
def held_command(hist, m, ts):
    """(u, du) of command ``m`` of the ring buffer ``hist`` (0 before the first one);
    ``du`` is the backward difference per period, /Ts."""
    if m < 0:
        return 0.0, 0.0
    h = hist.shape[0]
    u = hist[ring_index(m, h)]
    up = hist[ring_index(m - 1, h)] if m >= 1 else 0.0
    return u, (u - up) / ts


@kernel
def delayed_command(hist, t, tau, ts):
    """(u, du) of the command history seen at time ``t`` through the dead time ``tau``.

    ``hist`` is a ring buffer of past commands, one per period; before the first
    command the line holds 0. ``du`` is the backward difference per period, /Ts.
    """
    return held_command(hist, int(math.floor((t - tau) / ts + 1e-9)), ts)


@kernel
def sense(y, rng, sigma, n_over, quant):
    """Sensor: mean of ``n_over`` readings ``y + sigma n``, each quantised to ``quant``;
    the ``n`` are the next standard normals of the stream ``rng`` (see
    :mod:`looplab.core.pcg64`), drawn only when ``sigma`` is not 0."""
    if sigma == 0.0 and quant == 0.0:
        return y
    acc = 0.0
    for j in range(n_over):
        yr = y
        if sigma != 0.0:
            yr += sigma * standard_normal(rng)
        if quant > 0.0:
            yr = quant * math.floor(yr / quant + 0.5)
        acc += yr
    return acc / n_over


@kernel
def plant_period(deriv, x, pp, hist, k, ts, nsub, tau, method, dist, wsig, widx, wdt, w, cmd, k1, k2, k3, k4, xt):
    """Integrate the lanes over period ``k``, ``[k Ts, (k + 1) Ts)``, in ``nsub`` inner steps.

    ``hist`` (lanes, length) holds each lane's command ring buffer of
    :func:`delayed_command` (entry ``k`` already written); an inner step containing a
    switch of the delayed command is split there. ``method`` selects the integrator
    (index into ``METHODS``); ``x`` holds the lanes' states one after the other (see
    :func:`euler`), ``pp`` a row of plant parameters per lane; ``w`` (lanes, channels)
    receives the disturbance channels; ``cmd`` (4, lanes) and ``k1..k4, xt`` (laid out
    as ``x``) are work arrays. Shared by
    :func:`run_loop` and the hardware-in-the-loop virtual rig.
    """
    h = ts / nsub
    nl = pp.shape[0]
    # With tau = q Ts + r the delayed command switches once per period, at t_sw = k Ts + r,
    # from command m - 1 to command m = k - q. Worked out once here rather than per inner
    # step; the same decisions as delayed_command (1e-9 Ts slack).
    m = k - int(math.floor(tau / ts + 1e-9))
    tsw = m * ts + tau
    for l in range(nl):
        cmd[0, l], cmd[1, l] = held_command(hist[l], m - 1, ts)
        cmd[2, l], cmd[3, l] = held_command(hist[l], m, ts)
    windows = dist.shape[1] > 0 or wsig.shape[1] > 0  # else w stays 0
    slack = 1e-9 * ts
    for j in range(nsub):
        ta = (k * nsub + j) * h
        tb = ta + h
        # a step that contains the switch is integrated in two segments, before and after;
        # one call site of the integrator keeps the compiled loop half the size
        split = ta < tsw - slack and tsw > ta + 1e-12 and tsw < tb - 1e-12
        for g in range(2 if split else 1):
            if split:
                src = 2 * g
                tc = ta if g == 0 else tsw
                dt = tsw - ta if g == 0 else tb - tsw
            else:
                src = 2 if ta >= tsw - slack else 0
                tc = ta
                dt = h
            if windows:
                disturbance_lanes(tc, dist, wsig, widx, wdt, w)
            integrate(deriv, x, cmd[src], cmd[src + 1], w, pp, dt, method, k1, k2, k3, k4, xt)


@kernel
def stop_lane(met, t_stop, nsat, nact):
    """Mark a lane's metrics ``met`` diverged at ``t_stop``, with its saturated fraction
    over the ``nact`` active periods that applied a command."""
    met[M_STATUS] = STATUS_DIVERGED
    met[M_TSTOP] = t_stop
    met[M_SATFRAC] = nsat / nact if nact > 0 else 0.0


@kernel(_nrt=False, inline="never")
def loop_core(
    deriv,
    output,
    ctrl,
    pp,
    cp,
    cs,
    x,
    cfg,
    ref,
    ridx,
    phi,
    gam,
    dist,
    wsig,
    widx,
    rng,
    trace,
    met,
    work,
    cmd,
    smo,
    hist,
    w,
    lanef,
    lanei,
    live,
):
    """Run the lanes' closed loops in place: ``x`` the plant states, lane after lane (see
    :func:`euler`), ``cs`` (lanes, n) the controller states.

    Per lane ``l``: ``pp[l], cp[l]`` plant and controller parameters, ``ref[ridx[l]]`` its
    reference table and ``wsig[widx[l]]`` its sampled disturbance (shared tables),
    ``dist[l]`` its torque windows, ``rng[l]`` its sensor noise stream (the state of
    :mod:`looplab.core.pcg64`, advanced in place: numpy's ``default_rng(seed)``
    stream, ``n_over`` draws per period from period 0); ``trace[l]`` (rows,
    N_TR + nx) receives every ``E_DECIM``-th period (rows may be 0) and ``met[l]`` (N_MET)
    the streaming metrics. All lanes share ``cfg``, ``phi`` and ``gam``. The controller
    side of each period is :func:`looplab.engine.frame.controller_frame` (the HIL host's
    and the board program's too). A lane stops, marked diverged, at the first period
    whose frame faults (the MEASUREMENT beyond ``E_YLIM``, or a command that is not
    finite: checked before the command is applied, as a rig can) or whose plant state is
    not finite or leaves ``E_XLIM`` after the integration (the simulator's numerical
    guard); the others go on.

    The work arrays are :func:`run_loop`'s.

    Compiled with numba's reference counting off: with it, the calls of the inlined
    kernels on lane rows keep atomic increments and decrements per inner step that numba
    cannot prune, and they dominated the loop in a ``perf`` profile. Safe because the
    core allocates nothing: :func:`run_loop` owns every array for the duration of the call.
    """
    ts = cfg[E_TS]
    nsub = int(cfg[E_NSUB])
    method = cfg[E_METHOD]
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
    nl = pp.shape[0]
    nx = x.shape[0] // nl
    k1, k2, k3, k4, xt = work[0], work[1], work[2], work[3], work[4]
    nrec, nsat = lanei[0], lanei[1]
    smooth = refkind == REF_SMOOTHED
    vstate = vel >= 0
    nact = 0
    for l in range(nl):
        for i in range(N_MET):
            met[l, i] = 0.0
        met[l, M_STATUS] = STATUS_OK
        met[l, M_TSTOP] = nctrl * ts
        frame_reset(lanef[l])
    nlive = nl
    for k in range(nctrl):
        t = k * ts
        active = k >= kstart
        if active:
            nact += 1
        for l in range(nl):
            if not live[l]:
                continue
            xl = x[l * nx : (l + 1) * nx]
            y = output(xl, pp[l])
            ym = sense(y, rng[l], sigma, nover, quant)
            sl = smo[l]
            fl = lanef[l]
            # a reference other than the smoother's, once controlled (the frame smooths
            # the measurement during the spin-up either way)
            rx, rdx, rddx = 0.0, 0.0, 0.0
            if active and refkind == REF_CHIRP:
                if k == kstart:
                    q = min(max(sl[3] / cfg[E_CAMP], -1.0), 1.0)
                    fl[LF_PHASE] = math.asin(q)
                rx, rdx, rddx = chirp(t - kstart * ts, cfg[E_F0], cfg[E_F1], cfg[E_CDUR], cfg[E_CAMP], fl[LF_PHASE])
            elif active and refkind == REF_DIRECT:
                rx = ref[ridx[l], k, 0]
                rdx = ref[ridx[l], k, 1]
                rddx = ref[ridx[l], k, 2]
            vx = xl[vel] if vstate else 0.0
            # the controller side of the period: velocity, reference, limit check on the
            # measurement, controller, saturation (looplab.engine.frame, shared with the
            # HIL host and the board program)
            uc, u, v, r, rd, rdd, fault = controller_frame(
                ctrl,
                cs[l],
                cp[l],
                fl,
                sl,
                smo[nl + l],
                k,
                ym,
                vstate,
                vx,
                ref[ridx[l], k, 0],
                smooth,
                rx,
                rdx,
                rddx,
                kstart,
                ts,
                smt,
                phi,
                gam,
                umin,
                umax,
                ylim,
            )
            if fault != FAULT_NONE:
                # measurement beyond the limit or command not finite: this period's
                # command is never applied
                stop_lane(met[l], t, nsat[l], nact - 1 if active else nact)
                live[l] = False
                nlive -= 1
                continue
            if active:
                if uc != u:
                    nsat[l] += 1
                if k > kstart:
                    met[l, M_TV] += abs(uc - fl[LF_UPREV])
            fl[LF_UPREV] = uc
            hl = hist[l]
            hl[ring_index(k, hl.shape[0])] = uc
            # errors on the true output, rectangle rule at the ticks
            if active:
                e = r - y
                ae = abs(e)
                met[l, M_IAE_ALL] += ae * ts
                if t >= m0 - 1e-9 and t < m1 - 1e-9:
                    met[l, M_IAE] += ae * ts
                    met[l, M_ISE] += e * e * ts
                    met[l, M_ITAE] += (t - m0) * ae * ts
                    if ae > met[l, M_MAXE]:
                        met[l, M_MAXE] = ae
            tr = trace[l]
            if tr.shape[0] > 0 and k % decim == 0 and nrec[l] < tr.shape[0]:
                ua, dua = delayed_command(hl, t, tau, ts)
                wl = w[l]
                disturbance_vector(t, dist[l], wsig[widx[l]], wdt, wl)
                row = nrec[l]
                tr[row, TR_T] = t
                tr[row, TR_R] = r
                tr[row, TR_RD] = rd
                tr[row, TR_RDD] = rdd
                tr[row, TR_Y] = y
                tr[row, TR_YM] = ym
                tr[row, TR_V] = v
                tr[row, TR_U] = uc
                tr[row, TR_UA] = ua
                tr[row, TR_DIST] = wl[0]
                for i in range(nx):
                    tr[row, N_TR + i] = xl[i]
                nrec[l] = row + 1
        if nlive == 0:
            break
        # plant over [t, t + Ts): inner steps, split at switches of the delayed command
        plant_period(deriv, x, pp, hist, k, ts, nsub, tau, method, dist, wsig, widx, wdt, w, cmd, k1, k2, k3, k4, xt)
        for l in range(nl):
            if not live[l]:
                continue
            # the simulator's numerical guard (no rig has one): a plant state that is not
            # finite or leaves x_limit; the angle limit is the frame's, on the measurement
            bad = False
            for i in range(nx):
                if not math.isfinite(x[l * nx + i]) or abs(x[l * nx + i]) > xlim:
                    bad = True
            if bad:
                stop_lane(met[l], t + ts, nsat[l], nact)
                live[l] = False
                nlive -= 1
        if nlive == 0:
            break
    for l in range(nl):
        if live[l]:
            met[l, M_SATFRAC] = nsat[l] / nact if nact > 0 else 0.0
        met[l, M_NREC] = nrec[l]


@kernel
def run_loop(deriv, output, ctrl, pp, cp, cs, x, cfg, ref, ridx, phi, gam, dist, wsig, widx, rng, trace, met):
    """Run the lanes' closed loops in place (see :func:`loop_core` for the arrays).

    Allocates the work arrays, so that the compiled core allocates nothing.
    """
    nl, nx = x.shape
    xs = np.empty(nl * nx)  # the states lane after lane: the integrators' layout
    for l in range(nl):
        for i in range(nx):
            xs[l * nx + i] = x[l, i]
    work = np.zeros((5, nl * nx))  # RK4 slopes k1..k4 and the stage state, laid out as xs
    cmd = np.zeros((4, nl))  # delayed command and its rate before and after the period's switch
    smo = np.zeros((2 * nl, 4))  # each lane's smoother state, then a scratch row per lane
    # command ring buffers, a power of two long (see ring_index)
    ring = 1
    while ring < int(math.floor(cfg[E_TAU] / cfg[E_TS])) + 3:
        ring *= 2
    hist = np.zeros((nl, ring))
    w = np.zeros((nl, max(1, wsig.shape[2])))  # disturbance channels
    lanef = np.zeros((nl, N_LANEF))  # per lane: the frame state (looplab.engine.frame), u_prev, chirp phase
    lanei = np.zeros((2, nl), dtype=np.int64)  # trace rows written, saturated periods
    live = np.ones(nl, dtype=np.bool_)
    loop_core(
        deriv,
        output,
        ctrl,
        pp,
        cp,
        cs,
        xs,
        cfg,
        ref,
        ridx,
        phi,
        gam,
        dist,
        wsig,
        widx,
        rng,
        trace,
        met,
        work,
        cmd,
        smo,
        hist,
        w,
        lanef,
        lanei,
        live,
    )
    for l in range(nl):
        for i in range(nx):
            x[l, i] = xs[l * nx + i]
