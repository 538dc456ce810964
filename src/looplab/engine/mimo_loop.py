"""The general sampled-data loop: a multi-input multi-output plant under a discrete controller.

Per controller period ``Ts``, for every lane (an independent run, see below):

1. the plant's outputs ``y = output(x, uc)`` are evaluated (``uc`` the plant's input
   channels just before this period's command: a sample is taken before the actuator
   updates, so a feedthrough is no algebraic loop); an output dead time (whole periods)
   delays ``y``; each output's sensor adds ``sigma_i`` times a standard normal per reading,
   averages ``oversample`` readings, quantises each to ``quant_i``;
2. the controller frame (:func:`looplab.engine.frame.controller_frame`, the kernel the HIL
   host and the board programs run too) fills what the controller reads, one column per
   output: the measurement, its finite-difference rate ``(ym_k - ym_{k-1}) / Ts`` (or a
   state, ``Sensors(velocity=...)``), the reference channel with its first two derivatives
   from the reference kernel; checks the measurements against their limits; calls the
   controller, one command per input, and saturates each at its limits;
3. each applied command enters that input's command history;
4. the plant is integrated over the period in ``nsub`` inner steps. Its input *channels*
   are delayed copies of the commands: channel ``c`` is input ``src[c]`` seen through the
   dead time ``delay[c]`` (an input delay is one channel per input; an input-output
   delay, MATLAB's IODelay, one channel per input-output pair). An inner step that
   contains a switching instant of any channel is split there, so a fractional dead time
   is exact. Disturbance inputs get step windows, a sampled signal, and in-loop white
   noise (a held normal draw per inner step).

Kernel signatures (one lane's arrays each):

``integ(deriv, x, uc, w, p, dt, live, ws, jac, piv, method)``
    one integrator step of every lane: one of ``*_lanes`` below, called with the plant's
    ``deriv(x, uc, w, p, dx)``. Both are bound into the loop as kernels of their own (not
    the integrator with ``deriv`` bound into it, a separately compiled function): so the
    integrator and the plant are inlined into the loop core and compiled, as it is,
    without reference counting (the views of the lane rows in each stage otherwise cost
    atomic increments). ``deriv`` of continuous plants: fills
    ``dx = f(x, uc, w)``; of discrete plants: fills ``dx`` with the
    next state (one plant sample is one inner step);
``output(x, uc, p, y)``
    fills ``y``;
``ctrl(s, p, frame, u)``
    ``frame`` (N_FRAME, ny): rows F_Y, F_V, F_R, F_RD, F_RDD; writes ``u`` (nu);
``reference(s, p, t, active, frame)``
    writes the frame's rows F_R, F_RD, F_RDD: each reference channel and its two
    derivatives at ``t``; ``active`` is False during the uncontrolled start-up and row
    F_Y holds this period's measurements (a prefilter may follow the measurement until
    control starts).

Every kernel is passed in, and the whole loop is inlined into the wrapper that
:func:`looplab.core.kernel.bound` makes per plant, controller and reference, so a new process
loads it from numba's disk cache.

Lanes: every per-run array has a leading lane axis and each integrator stage is
evaluated for every lane before the next. Why: one run is a single chain of dependent
floating-point operations (each RK4 stage waits for the previous stage's slope), so a core
runs it at the latency of that chain; interleaving the stages of a few runs lets the core
overlap their chains. Each lane computes what it would alone, so the results do not depend
on how runs are grouped into lanes.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Final, TypeAlias

import numpy as np

from ..core.arrays import F64, I64, U64, Bools
from ..core.kernel import kernel, prange
from ..core.pcg64 import standard_normal
from .frame import (
    F_R,
    F_RD,
    F_RDD,
    F_V,
    F_Y,
    FAULT_COMMAND,
    FAULT_NONE,
    N_FRAME,
    N_FS,
    Ctrl,
    Reference,
    controller_frame,
    frame_reset,
)
from .integrators import M_DISCRETE, Deriv, Integrator, integrator_scratch_grouped

#: the plant's outputs ``output(x, uc, p, y)``, into ``y``
Output: TypeAlias = Callable[[F64, F64, F64, F64], None]
#: the per-run record: one run's arrays, each with a leading run (lane) axis (row ``i`` of
#: every member belongs to run ``i``): plant, controller and reference parameters ``pp, cp,
#: rp``, controller and reference states ``cs, rs``, the plant state ``x``, the disturbance
#: windows, sampled signal and white-noise intensities ``win, wsig, wq``, the sensor and
#: process noise streams ``rng, rng2``, and what the loop writes: ``trace``, ``met``. Its
#: members by name: the ``R_*`` indices below; :func:`runs_rows` takes rows of every member.
Runs: TypeAlias = tuple[F64, F64, F64, F64, F64, F64, F64, F64, F64, U64, U64, F64, F64]
# (Final literals, one per line: a type checker then knows each member's own type)
R_PP: Final = 0
R_CP: Final = 1
R_CS: Final = 2
R_RP: Final = 3
R_RS: Final = 4
R_X: Final = 5
R_WIN: Final = 6
R_WSIG: Final = 7
R_WQ: Final = 8
R_RNG: Final = 9
R_RNG2: Final = 10
R_TRACE: Final = 11
R_MET: Final = 12
N_RUNS = 13
#: what the lanes share: the channels ``src, dly``, their switch offsets ``brk``, the output
#: delays ``odl``, ``umin, umax, sig, quant, ylim`` per signal, the Jacobian's column groups
#: (:func:`looplab.engine.integrators.jacobian_groups`) and the velocity sources ``vsrc``
#: (the ``S_*`` indices)
Shared: TypeAlias = tuple[I64, F64, I64, F64, F64, F64, F64, F64, F64, I64, I64]
S_SRC: Final = 0
S_DLY: Final = 1
S_BRK: Final = 2
S_ODL: Final = 3
S_UMIN: Final = 4
S_UMAX: Final = 5
S_SIG: Final = 6
S_QUANT: Final = 7
S_YLIM: Final = 8
S_JG: Final = 9
S_VSRC: Final = 10
N_SHARED = 11
#: the scratch of :func:`run_lanes` (:func:`lane_work`): ``ws, jac, piv`` (the integrator's),
#: ``uc, w, noise, hist, yhist, frame, ybuf, ubuf, uraw, ymeas, vx, fsl``, ``live``, ``chv,
#: tsw_c`` (the ``W_*`` indices)
Work: TypeAlias = tuple[F64, F64, I64, F64, F64, F64, F64, F64, F64, F64, F64, F64, F64, F64, F64, Bools, F64, F64]
W_WS: Final = 0
W_JAC: Final = 1
W_PIV: Final = 2
W_UC: Final = 3
W_W: Final = 4
W_NOISE: Final = 5
W_HIST: Final = 6
W_YHIST: Final = 7
W_FRAME: Final = 8
W_YBUF: Final = 9
W_UBUF: Final = 10
W_URAW: Final = 11
W_YMEAS: Final = 12
W_VX: Final = 13
W_FSL: Final = 14
W_LIVE: Final = 15
W_CHV: Final = 16
W_TSWC: Final = 17
N_WORK = 18

# configuration vector
(C_TS, C_NSUB, C_METHOD, C_NCTRL, C_KSTART, C_NOVER, C_M0, C_M1, C_DECIM, C_XLIM, C_WDT, C_NRING, C_JEVERY, C_RATES) = (
    range(14)
)
N_CFG = 14


# metrics: a head, then 5 per output (the window's four, the IAE over all controlled periods), then 2 per input
MH_STATUS, MH_TSTOP, MH_NREC = range(3)
N_MHEAD = 3
MO_IAE, MO_ISE, MO_ITAE, MO_MAXE, MO_IAC = range(5)
N_MOUT = 5
MI_SAT, MI_TV = range(2)
N_MIN = 2
STATUS_OK, STATUS_DIVERGED, STATUS_BAD_COMMAND = 0.0, 1.0, 2.0


@kernel
def ring_index(m: int, h: int) -> int:
    """``m mod h`` for ``m >= 0``; a bit mask when ``h`` is a power of two (the loop's
    buffers are): an integer division is slow, and the loop needs several per lane and period."""
    if h & (h - 1) == 0:
        return m & (h - 1)
    return m % h


@kernel
def sense(y: float, rng: U64, sigma: float, n_over: int, quant: float) -> float:
    """Sensor: mean of ``n_over`` readings ``y + sigma n``, each quantised to ``quant``;
    the ``n`` are the next standard normals of the stream ``rng`` (see
    :mod:`looplab.core.pcg64`), drawn only when ``sigma`` is not 0."""
    if sigma == 0.0 and quant == 0.0:
        return y
    acc = 0.0
    for _j in range(n_over):
        yr = y
        if sigma != 0.0:
            yr += sigma * standard_normal(rng)
        if quant > 0.0:
            yr = quant * math.floor(yr / quant + 0.5)
        acc += yr
    return acc / n_over


@kernel
def channel_values(hist: F64, src: I64, dly: F64, t: float, ts: float, ucl: F64) -> None:
    """The plant's input channels at ``t``: channel ``c`` is command input ``src[c]`` of
    the period ``floor((t - dly[c]) / Ts)`` (0 before the first command)."""
    nring = hist.shape[1]
    for c in range(src.shape[0]):
        m = int(math.floor((t - dly[c]) / ts + 1e-9))
        if m < 0:
            ucl[c] = 0.0
        else:
            ucl[c] = hist[int(src[c]), ring_index(m, nring)]


@kernel
def disturbance_values(t: float, win: F64, wsig: F64, wdt: float, noise: F64, wl: F64) -> None:
    """Disturbance inputs at ``t``: the sampled signal ``wsig`` (held on a grid of ``wdt``),
    plus the active windows ``win`` rows ``(t_on, t_off, value, input)``, plus ``noise``."""
    nw = wl.shape[0]
    ns = wsig.shape[0]
    for c in range(nw):
        v = noise[c]
        if ns > 0:
            i = int(math.floor(t / wdt + 1e-9))
            if i > ns - 1:
                i = ns - 1
            v += wsig[i, c]
        wl[c] = v
    for i in range(win.shape[0]):
        if win[i, 0] <= t < win[i, 1]:
            wl[int(win[i, 3])] += win[i, 2]


@kernel
def is_driven(win: F64, wsig: F64, wq: F64) -> bool:
    """Whether something drives the disturbance inputs of these lanes: windows, a sampled
    signal, or a white-noise intensity above 0."""
    driven: bool = win.shape[1] > 0 or wsig.shape[1] > 0
    for l in range(wq.shape[0]):
        for c in range(wq.shape[1]):
            if wq[l, c] > 0.0:
                driven = True
    return driven


@kernel(inline="always")  # hands the bound deriv to the bound integ: only inlined can it bind them
def plant_period_mimo(
    integ: Integrator,
    deriv: Deriv,
    runs: Runs,
    cfg: F64,
    shared: Shared,
    work: Work,
    k: int,
    nc: int,
    nw: int,
    nb: int,
    driven: bool,
    rates: bool,
) -> None:
    """Integrate the live lanes over period ``k`` in ``cfg[C_NSUB]`` inner steps.

    Reads the lanes' ``pp, x, win, wsig, wq`` and draws from ``rng2`` (``runs``); reads
    the channels ``src, dly, brk`` (``shared``); works in ``work`` (the command history
    ``hist``, the inputs ``uc, w, noise`` it fills, the integrator's scratch, ``live``,
    ``chv, tsw_c``).

    ``brk`` lists the channels whose dead time is not a whole number of periods, in the
    order of their switching offset within a period; channel ``c`` switches at
    ``(k - q_c) Ts + dly[c]`` (``q_c`` whole periods of its dead time), and an inner step
    that contains a switching instant is split there. ``wq`` (lanes, nw): white-noise intensities; each
    inner step draws one normal per noisy input from the lane's stream ``rng2[l]`` and
    holds ``sqrt(q / h)`` times it. ``driven``: whether any disturbance input is driven
    (:func:`is_driven`); else they stay 0, as allocated. ``nc``, ``nw``, ``nb``: the number
    of channels, of disturbance inputs and of fractional channels (``brk``), constants of the
    binding (see :func:`mimo_loop`); ``rates``: whether ``uc`` carries the channels' rates
    after them (``SystemPlant.input_rates``; ``chv`` then holds ``2 nc`` values per lane)."""
    x = runs[R_X]
    pp = runs[R_PP]
    win = runs[R_WIN]
    wsig = runs[R_WSIG]
    wq = runs[R_WQ]
    rng2 = runs[R_RNG2]
    src = shared[S_SRC]
    dly = shared[S_DLY]
    brk = shared[S_BRK]
    hist = work[W_HIST]
    noise = work[W_NOISE]
    uc = work[W_UC]
    w = work[W_W]
    live = work[W_LIVE]
    ws = work[W_WS]
    jac = work[W_JAC]
    piv = work[W_PIV]
    chv = work[W_CHV]
    tsw_c = work[W_TSWC]
    ts = cfg[C_TS]
    nsub = int(cfg[C_NSUB])
    method = cfg[C_METHOD]
    wdt = cfg[C_WDT]
    h = ts / nsub
    nl = x.shape[0]
    nring = hist.shape[2]
    slack = 1e-9 * ts
    # each channel switches once per period, from command m - 1 to m = k - q_c, at
    # (k - q_c) Ts + dly[c]: its two values and the instant, worked out once per period
    # (``chv`` (2, lanes, nc), ``tsw_c`` (nc))
    for c in range(nc):
        m = k - int(math.floor(dly[c] / ts + 1e-9))
        tsw_c[c] = m * ts + dly[c]
        for l in range(nl):
            jj = int(src[c])
            a = hist[l, jj, ring_index(m - 1, nring)] if m >= 1 else 0.0
            b = hist[l, jj, ring_index(m, nring)] if m >= 0 else 0.0
            chv[0, l, c] = a
            chv[1, l, c] = b
            if rates:
                # the held command's backward difference per period (SystemPlant.input_rates)
                a2 = hist[l, jj, ring_index(m - 2, nring)] if m >= 2 else 0.0
                chv[0, l, nc + c] = (a - a2) / ts if m >= 1 else 0.0
                chv[1, l, nc + c] = (b - a) / ts if m >= 0 else 0.0
    if nb == 0:
        # no channel switches inside the period: every dead time is whole periods, so each
        # channel switches within 1e-9 Ts of the period's start (brk holds the others, see
        # looplab.engine.mimo.pack), and every inner step's midpoint (h / 2 later) lies after
        # it: the steps' rule below picks chv[1] in each, set here once for the period
        for l in range(nl):
            for c in range(nc * (2 if rates else 1)):
                uc[l, c] = chv[1, l, c]
    for j in range(nsub):
        ta = (k * nsub + j) * h
        tb = ta + h
        if driven:
            for l in range(nl):
                if live[l]:
                    for c in range(nw):
                        q = wq[l, c]
                        noise[l, c] = math.sqrt(q / h) * standard_normal(rng2[l]) if q > 0.0 else 0.0
        tc = ta
        ib = 0
        while tc < tb - 1e-12:
            te = tb
            # the next switching instant inside (tc, tb), if any; discrete plants hold
            # their input over the sample and are not split
            if method != M_DISCRETE:
                while ib < nb:
                    tsw = tsw_c[int(brk[ib])]  # (k - q_c) Ts + dly[c], formed above
                    if tsw > tc + 1e-12 and tsw > ta + slack:
                        if tsw < tb - 1e-12:
                            te = tsw
                        break
                    ib += 1
            tm = 0.5 * (tc + te)
            if nb > 0 or driven:
                for l in range(nl):
                    if live[l]:
                        if nb > 0:
                            for c in range(nc):
                                uc[l, c] = chv[1, l, c] if tm >= tsw_c[c] else chv[0, l, c]
                                if rates:
                                    uc[l, nc + c] = chv[1, l, nc + c] if tm >= tsw_c[c] else chv[0, l, nc + c]
                        if driven:
                            disturbance_values(tc, win[l], wsig[l], wdt, noise[l], w[l])
            # a step with no switch in it is h itself: (ta + h) - ta is not h to the last bit
            integ(deriv, x, uc, w, pp, h if (tc == ta and te == tb) else te - tc, live, ws, jac, piv, method)
            tc = te


@kernel
def stop_lane_mimo(met: F64, status: float, t_stop: float, nact: int, nu: int, mu: int) -> None:
    """Mark a lane's metrics ``met`` stopped (``status``) at ``t_stop``, its saturated
    fractions over the ``nact`` active periods that applied a command."""
    met[MH_STATUS] = status
    met[MH_TSTOP] = t_stop
    for j in range(nu):
        met[mu + N_MIN * j + MI_SAT] = met[mu + N_MIN * j + MI_SAT] / nact if nact > 0 else 0.0


@kernel(_nrt=False, inline="never")
def mimo_loop(
    integ: Integrator,
    deriv: Deriv,
    output: Output,
    ctrl: Ctrl,
    reference: Reference,
    nx: int,
    ny: int,
    nu: int,
    nc: int,
    nw: int,
    nb: int,
    driven: bool,
    odelay: bool,
    rates: bool,
    runs: Runs,
    cfg: F64,
    shared: Shared,
    work: Work,
) -> None:
    """Run the lanes' closed loops in place (the loop of this module's docstring).

    ``runs``, the per-run record (:data:`Runs`), per lane ``l``: ``pp[l], cp[l], rp[l]``
    plant, controller and reference parameters; ``cs[l], rs[l]`` controller and reference
    states; ``x[l]`` the plant state; ``win[l]`` disturbance windows; ``wsig[l]`` a sampled
    disturbance; ``wq[l]`` white noise intensities; ``rng[l]``, ``rng2[l]`` the sensor and
    process noise streams (:mod:`looplab.core.pcg64`); ``trace[l]`` receives every
    ``C_DECIM``-th period (columns: t, r, y, ym, r', r'', the measurement's rate, u, uc, w,
    x); ``met[l]`` the metrics (layout ``M*``). Shared: ``cfg``, and ``shared``
    (:data:`Shared`): the channels ``src, dly`` and their switch offsets ``brk``, the output
    delays ``odl`` (whole periods), the limits and sensor settings per signal ``umin, umax,
    sig, quant, ylim``. ``work`` is the record of scratch arrays of :func:`lane_work`.
    Records rather than one argument per array: numba compiles a call of more than 30
    arguments as a call with ``*args``, which it cannot inline, and the list is then written
    once, where the record is defined.

    ``nx, ny, nu, nc, nw``: the numbers of states, outputs, inputs, channels and disturbance
    inputs; ``nb`` of fractional channels; ``driven``: whether a disturbance input is driven
    (:func:`is_driven`); ``odelay``: whether an output has a dead time; ``rates``: whether the
    plant reads its channels' rates (``SystemPlant.input_rates``). The engine binds them
    as constants with the kernels (:func:`looplab.core.kernel.bound`), so the compiled loop
    knows its trip counts and drops the features a run does not use; inside
    ``engine.mimo.shared_bindings``, ``nb`` and ``driven`` are values read at run time
    (:func:`run_lanes_shared`).

    A lane stops at the first period whose measurement leaves ``ylim`` or is not finite
    (status 1, before that period's command: the controller frame's rule), whose command is
    not finite (status 2), or after whose integration a state is not finite or beyond
    ``C_XLIM`` (status 1, a guard of the simulator).

    Compiled without numba's reference counting, as the flagship loop's core is (its
    atomic increments per array view dominated that loop's profile): safe because it
    allocates nothing; :func:`run_lanes` owns every array for the call.
    """
    pp = runs[R_PP]
    cp = runs[R_CP]
    cs = runs[R_CS]
    rp = runs[R_RP]
    rs = runs[R_RS]
    x = runs[R_X]
    win = runs[R_WIN]
    wsig = runs[R_WSIG]
    rng = runs[R_RNG]
    trace = runs[R_TRACE]
    met = runs[R_MET]
    uc = work[W_UC]
    noise = work[W_NOISE]
    hist = work[W_HIST]
    yhist = work[W_YHIST]
    frame = work[W_FRAME]
    ybuf = work[W_YBUF]
    ubuf = work[W_UBUF]
    uraw = work[W_URAW]
    ymeas = work[W_YMEAS]
    vx = work[W_VX]
    fsl = work[W_FSL]
    live = work[W_LIVE]
    # never true (run_lanes' callers pack x with nx columns), but past it the compiler knows
    # x.shape[1] == nx, a constant of the binding: the integrator's loops over a lane's states
    # (``range(x.shape[1])``) get a known trip count and are unrolled (the flagship's batch
    # 2250 -> 1941 instructions per lane and period, benchmarks/general_engine_instructions.py)
    if x.shape[1] != nx:
        raise ValueError("mimo_loop: the plant states' width differs from the bound nx")
    src = shared[S_SRC]
    dly = shared[S_DLY]
    odl = shared[S_ODL]
    umin = shared[S_UMIN]
    umax = shared[S_UMAX]
    sig = shared[S_SIG]
    quant = shared[S_QUANT]
    ylim = shared[S_YLIM]
    vsrc = shared[S_VSRC]
    ts = cfg[C_TS]
    nctrl = int(cfg[C_NCTRL])
    kstart = int(cfg[C_KSTART])
    nover = int(cfg[C_NOVER])
    m0 = cfg[C_M0]
    m1 = cfg[C_M1]
    decim = int(cfg[C_DECIM])
    xlim = cfg[C_XLIM]
    nl = x.shape[0]
    nring = hist.shape[2]
    nyr = yhist.shape[2]
    o_r = 1
    o_y = o_r + ny
    o_ym = o_y + ny
    o_rd = o_ym + ny
    o_rdd = o_rd + ny
    o_v = o_rdd + ny
    o_u = o_v + ny
    o_uc = o_u + nu
    o_w = o_uc + nc
    o_x = o_w + nw
    for l in range(nl):
        for i in range(met.shape[1]):
            met[l, i] = 0.0
        met[l, MH_STATUS] = STATUS_OK
        met[l, MH_TSTOP] = nctrl * ts
        live[l] = True
        frame_reset(fsl[l])
    mu = N_MHEAD + N_MOUT * ny  # where the per-input metrics start
    nact = 0
    nlive = nl
    for k in range(nctrl):
        t = k * ts
        active = k >= kstart
        if active:
            nact += 1
        for l in range(nl):
            if not live[l]:
                continue
            output(x[l], uc[l], pp[l], ybuf[l])
            if odelay:
                for i in range(ny):
                    yhist[l, i, ring_index(k, nyr)] = ybuf[l, i]
            fr = frame[l]
            yml = ymeas[l]
            for i in range(ny):
                yd = ybuf[l, i]
                if odelay:
                    q = int(odl[i])
                    yd = yhist[l, i, ring_index(k - q, nyr)] if k >= q else yhist[l, i, 0]
                yml[i] = sense(yd, rng[l], sig[i], nover, quant[i])
                if vsrc[i] >= 0:
                    vx[l, i] = x[l, int(vsrc[i])]
            # the controller side of the period (looplab.engine.frame: shared with the HIL host
            # and the board programs): rates, references, the limit on the measurement before
            # the command, the controller, saturation
            ul = ubuf[l]
            fault = controller_frame(
                ctrl,
                reference,
                cs[l],
                cp[l],
                rs[l],
                rp[l],
                fsl[l],
                fr,
                yml,
                vx[l],
                vsrc,
                uraw[l],
                ul,
                k,
                ts,
                active,
                umin,
                umax,
                ylim,
                ny,
                nu,
            )
            if fault != FAULT_NONE:
                # this period's command is never applied
                status = STATUS_BAD_COMMAND if fault == FAULT_COMMAND else STATUS_DIVERGED
                stop_lane_mimo(met[l], status, t, nact - 1 if active else nact, nu, mu)
                live[l] = False
                nlive -= 1
                continue
            slot = ring_index(k, nring)
            for j in range(nu):
                v = ul[j]
                if active:
                    if v != uraw[l, j]:
                        met[l, mu + N_MIN * j + MI_SAT] += 1.0
                    if k > kstart:
                        met[l, mu + N_MIN * j + MI_TV] += abs(v - hist[l, j, ring_index(k - 1, nring)])
                hist[l, j, slot] = v
            if active:
                window = t >= m0 - 1e-9 and t < m1 - 1e-9
                for i in range(ny):
                    e = fr[F_R, i] - ybuf[l, i]
                    ae = abs(e)
                    b = N_MHEAD + N_MOUT * i
                    met[l, b + MO_IAC] += ae * ts
                    if window:
                        met[l, b + MO_IAE] += ae * ts
                        met[l, b + MO_ISE] += e * e * ts
                        met[l, b + MO_ITAE] += (t - m0) * ae * ts
                        if ae > met[l, b + MO_MAXE]:
                            met[l, b + MO_MAXE] = ae
            tr = trace[l]
            row = int(met[l, MH_NREC])
            if tr.shape[0] > 0 and k % decim == 0 and row < tr.shape[0]:
                tr[row, 0] = t
                for i in range(ny):
                    tr[row, o_r + i] = fr[F_R, i]
                    tr[row, o_y + i] = ybuf[l, i]
                    tr[row, o_ym + i] = fr[F_Y, i]
                    tr[row, o_rd + i] = fr[F_RD, i]
                    tr[row, o_rdd + i] = fr[F_RDD, i]
                    tr[row, o_v + i] = fr[F_V, i]
                for j in range(nu):
                    tr[row, o_u + j] = ul[j]
                # the channels as the plant sees them from t on (this period's command included)
                channel_values(hist[l], src, dly, t, ts, tr[row, o_uc : o_uc + nc])
                # the disturbance inputs at t: windows and signal at t, the in-loop noise as
                # last drawn (w itself holds the last inner step's values)
                if driven:
                    disturbance_values(t, win[l], wsig[l], cfg[C_WDT], noise[l], tr[row, o_w : o_w + nw])
                for i in range(nx):
                    tr[row, o_x + i] = x[l, i]
                for j in range(tr.shape[1] - o_x - nx):  # the controller's traced states
                    tr[row, o_x + nx + j] = cs[l, j]
                met[l, MH_NREC] = row + 1
        if nlive == 0:
            break
        plant_period_mimo(integ, deriv, runs, cfg, shared, work, k, nc, nw, nb, driven, rates)
        for l in range(nl):
            if not live[l]:
                continue
            # a guard of the simulator alone: a state not finite or beyond the state limit
            bad = False
            for i in range(nx):
                if not math.isfinite(x[l, i]) or abs(x[l, i]) > xlim:
                    bad = True
            if bad:
                stop_lane_mimo(met[l], STATUS_DIVERGED, t + ts, nact, nu, mu)
                live[l] = False
                nlive -= 1
        if nlive == 0:
            break
    for l in range(nl):
        if live[l]:
            for j in range(nu):
                met[l, mu + N_MIN * j + MI_SAT] = met[l, mu + N_MIN * j + MI_SAT] / nact if nact > 0 else 0.0


@kernel
def lane_work(nl: int, nx: int, ny: int, nu: int, nc: int, nw: int, rates: bool, cfg: F64, shared: Shared) -> Work:
    """The scratch record of :func:`mimo_loop` (:data:`Work`) for ``nl`` lanes, all zeros
    (``live`` all True); ``rates``: the channels' rates after them in ``uc`` and ``chv``."""
    odl = shared[S_ODL]
    nring = int(cfg[C_NRING])
    qmax = 0
    for i in range(ny):
        qmax = max(qmax, int(odl[i]))
    nyr = 1
    while nyr < qmax + 2:
        nyr *= 2
    ws, jac, piv = integrator_scratch_grouped(nl, nx, int(cfg[C_JEVERY]), shared[S_JG])
    ncr = nc * (2 if rates else 1)  # the channels, then their rates
    return (
        ws,
        jac,
        piv,
        np.zeros((nl, ncr)),  # uc
        np.zeros((nl, nw)),  # w
        np.zeros((nl, nw)),  # noise
        np.zeros((nl, nu, nring)),  # hist
        np.zeros((nl, ny, nyr)),  # yhist
        np.zeros((nl, N_FRAME, ny)),  # frame
        np.zeros((nl, ny)),  # ybuf
        np.zeros((nl, nu)),  # ubuf
        np.zeros((nl, nu)),  # uraw
        np.zeros((nl, ny)),  # ymeas
        np.zeros((nl, ny)),  # vx
        np.zeros((nl, N_FS + ny)),  # fsl
        np.ones(nl, dtype=np.bool_),  # live
        np.zeros((2, nl, ncr)),  # chv
        np.zeros(nc),  # tsw_c
    )


@kernel
def runs_rows(runs: Runs, a: int, b: int) -> Runs:
    """Rows ``a:b`` of every member of the per-run record (views: the loop advances them in place)."""
    return (
        runs[0][a:b],
        runs[1][a:b],
        runs[2][a:b],
        runs[3][a:b],
        runs[4][a:b],
        runs[5][a:b],
        runs[6][a:b],
        runs[7][a:b],
        runs[8][a:b],
        runs[9][a:b],
        runs[10][a:b],
        runs[11][a:b],
        runs[12][a:b],
    )


@kernel(inline="never")
def run_lanes(
    integ: Integrator,
    deriv: Deriv,
    output: Output,
    ctrl: Ctrl,
    reference: Reference,
    nx: int,
    ny: int,
    nu: int,
    nc: int,
    nw: int,
    nb: int,
    driven: bool,
    odelay: bool,
    rates: bool,
    runs: Runs,
    cfg: F64,
    shared: Shared,
) -> None:
    """Allocate the scratch arrays (:func:`lane_work`) and run :func:`mimo_loop` on the
    lanes of ``runs``.

    Not inlined into its callers: the batch (:func:`run_batch_over`) calls this compiled loop,
    the single run's, through its address, rather than compiling it again inside its
    parallel loop (measured on Wood-Berry: a batch's first compile 63 s inlined)."""
    work = lane_work(runs[R_X].shape[0], nx, ny, nu, nc, nw, rates, cfg, shared)
    mimo_loop(
        integ, deriv, output, ctrl, reference, nx, ny, nu, nc, nw, nb, driven, odelay, rates, runs, cfg, shared, work
    )


@kernel(inline="never")
def run_lanes_shared(
    integ: Integrator,
    deriv: Deriv,
    output: Output,
    ctrl: Ctrl,
    reference: Reference,
    nx: int,
    ny: int,
    nu: int,
    nc: int,
    nw: int,
    odelay: bool,
    rates: bool,
    runs: Runs,
    cfg: F64,
    shared: Shared,
) -> None:
    """:func:`run_lanes` with ``nb`` and ``driven`` read from the arrays at run time instead of
    bound as constants: one compiled loop serves runs with and without fractional dead times
    and driven disturbance inputs (``engine.mimo.shared_bindings``). Each loop then carries
    both features' code, so its first compile costs more (a single run's ~14 -> ~21 CPU s,
    docs/performance.md); a study that would otherwise compile a loop per feature set saves."""
    nb = shared[S_BRK].shape[0]
    driven = is_driven(runs[R_WIN], runs[R_WSIG], runs[R_WQ])
    # mimo_loop itself, not through run_lanes: a compiled function fewer per loop (~3 CPU s)
    work = lane_work(runs[R_X].shape[0], nx, ny, nu, nc, nw, rates, cfg, shared)
    mimo_loop(
        integ, deriv, output, ctrl, reference, nx, ny, nu, nc, nw, nb, driven, odelay, rates, runs, cfg, shared, work
    )


#: a bound single-run loop, ``loop(runs, cfg, shared)``: :func:`run_lanes` or
#: :func:`run_lanes_shared` with its kernels and constants bound (``core.kernel.bound``)
Loop: TypeAlias = Callable[[Runs, F64, Shared], None]


@kernel(parallel=True)
def run_batch_over(loop: Loop, lanes: int, runs: Runs, cfg: F64, shared: Shared) -> None:
    """The single-run ``loop`` over ``runs[R_MET].shape[0]`` runs, ``lanes`` at a time, the
    groups spread over the cores; row ``i`` of each member of ``runs`` belongs to run ``i``.

    ``loop`` is a run-time value, not a kernel bound in: compiled, this kernel takes it as
    numba's first-class function type and calls the single run's own compiled code through its
    address (``engine.mimo.BatchOver``). So one compiled batch serves every plant, controller
    and feature set with these record types, and a batch compiles no loop of its own: a bound
    batch kernel relinked the loop's code and ran LLVM over it again, 5-11 CPU s per binding
    (docs/performance.md). Each group runs exactly the single run's code, so a batch's runs
    are their single runs bit for bit."""
    n = runs[R_MET].shape[0]
    for g in prange((n + lanes - 1) // lanes):
        a = g * lanes
        b = min(a + lanes, n)
        loop(runs_rows(runs, a, b), cfg, shared)
