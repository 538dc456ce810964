"""BSM1 as one stiff ODE on the general engine: five ASM1 reactors in series, the 10-layer
Takacs settler, internal and external recycle and wastage (Alex et al. 2008).

State layout (145 states): reactor ``r`` (1..5) component ``c`` (the 13 of
:data:`~.params.COMPONENTS`) at ``13 (r - 1) + c``, named ``r<r>.<c>``; then the settler,
component ``k`` (the 8 of :data:`~.params.SETTLER_COMPONENTS`) in layer ``i`` (1 = top,
10 = bottom) at ``65 + 10 k + (i - 1)``, named ``settler.<k>[<i>]``.

Inputs (commands): ``KLa1`` .. ``KLa5`` (1/d), ``Q_intr``, ``Q_r``, ``Q_w`` (m3/d).
Disturbance inputs: the influent, ``in.<c>`` for the 13 components (g/m3) and ``Q_in``
(m3/d): a recorded signal of the engine (:class:`~looplab.engine.system.Disturbances`).

The equations are those of the BSM1 definition as ``bsm2_python`` (0.0.16) writes them
(``asm1_bsm2.asm1equations``, ``settler1d_bsm2.settlerequations``), with one difference
that matters only where a concentration is negative (never at a steady state): the
guards (a negative concentration read as 0 by the ASM1 rates, as 1e-5 by the settling
flux) act on the nonlinear terms only, not on the linear transport (dilution, up- and
downflow). bsm2-python guards every term; with its adaptive ``odeint`` that is harmless,
but under a fixed-step linearly implicit method (ROS2) a guarded transport term has no
self-damping once an overshoot turns a state negative, and the run diverged (measured:
from bsm2-python's own initial state, at 1.4 min steps). ``bsm2_python`` integrates the units one after the other per time step
with the others' outputs held (operator splitting); here the plant is one ODE, so the two
agree exactly at a steady state and to the splitting error in a dynamic run.

Written by hand as a kernel (no library carries ASM1 inside a compiled loop): it
allocates nothing, because the engine's compiled loop runs without reference counting.
"""

from __future__ import annotations

import math

import numpy as np

from ...core.kernel import kernel
from ...core.layout import entries, layout, layout_of, pack
from ...engine.system import SystemPlant
from .params import (
    ASM1_15C,
    BSM1_LAYOUT,
    COMPONENTS,
    SETTLER_COMPONENTS,
    TAKACS_BSM1,
    ASM1Params,
    PlantLayout,
    SettlerParams,
)

NR, NC, NL, NK = 5, 13, 10, 8
N_REACTOR_STATES = NR * NC
SETTLER0 = N_REACTOR_STATES
NX = N_REACTOR_STATES + NL * NK
# component indices
I_SI, I_SS, I_XI, I_XS, I_XBH, I_XBA, I_XP, I_SO, I_SNO, I_SNH, I_SND, I_XND, I_SALK = range(13)
INPUTS = ("KLa1", "KLa2", "KLa3", "KLa4", "KLa5", "Q_intr", "Q_r", "Q_w")
DISTURBANCES = (*tuple(f"in.{c}" for c in COMPONENTS), "Q_in")
STATES = tuple(f"r{r + 1}.{c}" for r in range(NR) for c in COMPONENTS) + tuple(
    f"settler.{k}[{i + 1}]" for k in SETTLER_COMPONENTS for i in range(NL)
)
#: outputs (each a state): dissolved oxygen and nitrate of every reactor, ammonia of the
#: last, and the top settler layer (the effluent's solubles and TSS)
OUTPUTS = (
    tuple(f"r{r + 1}.S_O" for r in range(NR))
    + tuple(f"r{r + 1}.S_NO" for r in range(NR))
    + ("r5.S_NH", "settler.S_NH[1]", "settler.S_NO[1]", "settler.TSS[1]")
)
#: the settler's entries of :data:`P` (its record's fields)
_SETTLER_ENTRIES = entries(layout_of(SettlerParams, skip=("source",)))
#: the packed parameters: ASM1's 20 (the fields of :class:`~.params.ASM1Params`), the
#: reactor volumes ``vol1`` .. ``vol5``, ``so_sat``, the settler's 9 (the fields of
#: :class:`~.params.SettlerParams`), then the state index of each output, ``out0`` ..
#: (a kernel reads reactor ``r``'s volume as ``p[P.vol1 + r]``, output ``i`` as ``p[P.out0 + i]``)
P = layout(
    "BSM1Vector",
    [
        *entries(layout_of(ASM1Params, skip=("source",))),
        *(f"vol{r + 1}" for r in range(NR)),
        "so_sat",
        *_SETTLER_ENTRIES,
        *(f"out{i}" for i in range(len(OUTPUTS))),
    ],
)


def state_index(name: str) -> int:
    """Index of a named state (``r5.S_O``, ``settler.TSS[10]``)."""
    try:
        return STATES.index(name)
    except ValueError:
        raise ValueError(f"state {name!r}: not a BSM1 state (e.g. r5.S_O, settler.TSS[1])") from None


@kernel
def settler_slot(c):
    """Settler component index of ASM1 component ``c`` (-1: a particulate)."""
    if c == 0 or c == 1:
        return c
    if c == 7 or c == 8 or c == 9 or c == 10:
        return c - 5
    if c == 12:
        return 6
    return -1


@kernel
def settling_flux(xl, xmin, v0, v0max, rh, rp):
    """Takacs' settling flux ``v_s(X) X`` of a layer of concentration ``xl``."""
    vs = v0 * (math.exp(-rh * (xl - xmin)) - math.exp(-rp * (xl - xmin)))
    if vs > v0max:
        vs = v0max
    if vs < 0.0:
        vs = 0.0
    return vs * xl


@kernel
def settler_clip(v):
    """The settler's guard on a negative concentration (bsm2_python's ``ys[ys < 0] = 1e-5``)."""
    return v if v >= 0.0 else 0.00001


@kernel
def asm1_reactor(x, b, kla, so_sat, p, dx):
    """Add the ASM1 conversion rates and the aeration of the reactor whose states start at
    ``b`` to ``dx`` (which holds its dilution terms)."""
    mu_h = p[P.mu_H]
    k_s = p[P.K_S]
    k_oh = p[P.K_OH]
    k_no = p[P.K_NO]
    b_h = p[P.b_H]
    mu_a = p[P.mu_A]
    k_nh = p[P.K_NH]
    k_oa = p[P.K_OA]
    b_a = p[P.b_A]
    ny_g = p[P.eta_g]
    k_a = p[P.k_a]
    k_h = p[P.k_h]
    k_x = p[P.K_X]
    ny_h = p[P.eta_h]
    y_h = p[P.Y_H]
    y_a = p[P.Y_A]
    f_p = p[P.f_P]
    i_xb = p[P.i_XB]
    i_xp = p[P.i_XP]
    ss = max(x[b + 1], 0.0)
    xs = max(x[b + 3], 0.0)
    xbh = max(x[b + 4], 0.0)
    xba = max(x[b + 5], 0.0)
    so = max(x[b + 7], 0.0)
    sno = max(x[b + 8], 0.0)
    snh = max(x[b + 9], 0.0)
    snd = max(x[b + 10], 0.0)
    xnd = max(x[b + 11], 0.0)
    mo_h = so / (k_oh + so)
    inh_h = k_oh / (k_oh + so)
    mno = sno / (k_no + sno)
    proc1 = mu_h * (ss / (k_s + ss)) * mo_h * xbh
    proc2 = mu_h * (ss / (k_s + ss)) * inh_h * mno * ny_g * xbh
    proc3 = mu_a * (snh / (k_nh + snh)) * (so / (k_oa + so)) * xba
    proc4 = b_h * xbh
    proc5 = b_a * xba
    proc6 = k_a * snd * xbh
    proc7 = 0.0
    if xbh > 0.0:
        rx = xs / xbh
        proc7 = k_h * (rx / (k_x + rx)) * (mo_h + ny_h * inh_h * mno) * xbh
    proc8 = proc7 * (xnd / xs) if xs > 0.0 else 0.0
    dx[b + 1] += (-proc1 - proc2) / y_h + proc7
    dx[b + 3] += (1.0 - f_p) * (proc4 + proc5) - proc7
    dx[b + 4] += proc1 + proc2 - proc4
    dx[b + 5] += proc3 - proc5
    dx[b + 6] += f_p * (proc4 + proc5)
    dx[b + 7] += -(1.0 - y_h) / y_h * proc1 - (4.57 - y_a) / y_a * proc3 + kla * (so_sat - so)
    dx[b + 8] += -((1.0 - y_h) / (2.86 * y_h)) * proc2 + proc3 / y_a
    dx[b + 9] += -i_xb * (proc1 + proc2) - (i_xb + (1.0 / y_a)) * proc3 + proc6
    dx[b + 10] += -proc6 + proc8
    dx[b + 11] += (i_xb - f_p * i_xp) * (proc4 + proc5) - proc8
    dx[b + 12] += (
        -i_xb / 14.0 * proc1
        + ((1.0 - y_h) / (14.0 * 2.86 * y_h) - (i_xb / 14.0)) * proc2
        - ((i_xb / 14.0) + 1.0 / (7.0 * y_a)) * proc3
        + proc6 / 14.0
    )


@kernel
def reactor5_tss(x, p):
    """TSS of reactor 5 (the settler's feed), g SS/m3."""
    b = 4 * 13
    return p[P.cod_to_tss] * (x[b + 2] + x[b + 3] + x[b + 4] + x[b + 5] + x[b + 6])


@kernel
def bsm1_deriv(x, uc, w, p, dx):
    """The BSM1 state derivative (layout in the module docstring)."""
    qin = w[13]
    qintr = uc[5]
    qr = uc[6]
    qw = uc[7]
    q = qin + qr + qintr
    tss5 = reactor5_tss(x, p)
    b5 = 4 * 13
    s0 = 65
    xb = x[s0 + 7 * 10 + 9]  # bottom-layer TSS
    ratio = xb / tss5 if tss5 != 0.0 else 0.0
    # reactor 1: influent + return sludge + internal recycle
    for c in range(13):
        k = settler_slot(c)
        ret = x[s0 + 10 * k + 9] if k >= 0 else ratio * x[b5 + c]
        cin = (qin * w[c] + qr * ret + qintr * x[b5 + c]) / q
        dx[c] = q / p[P.vol1] * (cin - x[c])
    asm1_reactor(x, 0, uc[0], p[P.so_sat], p, dx)
    for r in range(1, 5):
        b = 13 * r
        vol = p[P.vol1 + r]
        for c in range(13):
            dx[b + c] = q / vol * (x[b - 13 + c] - x[b + c])
        asm1_reactor(x, b, uc[r], p[P.so_sat], p, dx)
    # settler
    v0max = p[P.v0_max]
    v0 = p[P.v0]
    rh = p[P.r_h]
    rp = p[P.r_p]
    fns = p[P.f_ns]
    xt = p[P.X_t]
    area = p[P.area]
    h = p[P.height] / 10.0
    f0 = int(p[P.feed_layer]) - 1
    qf = q - qintr
    if qf < 0.0:
        qf = 0.0
    qu = qr + qw
    v_in = qf / area
    v_up = (qf - qu) / area
    v_dn = qu / area
    for k in range(7):
        c = k if k < 2 else (k + 5 if k < 6 else 12)
        base = s0 + 10 * k
        for i in range(10):
            xi = x[base + i]
            if i < f0:
                d = v_up * (x[base + i + 1] - xi)
            elif i == f0:
                d = v_in * x[b5 + c] - (v_up + v_dn) * xi
            else:
                d = v_dn * (x[base + i - 1] - xi)
            dx[base + i] = d / h
    base = s0 + 70
    xmin = fns * tss5
    js_in = 0.0
    jt_cur = settling_flux(settler_clip(x[base]), xmin, v0, v0max, rh, rp)
    for i in range(10):
        js_out = 0.0
        jt_next = 0.0
        x_cur = x[base + i]
        if i < 9:
            x_next = settler_clip(x[base + i + 1])
            jt_next = settling_flux(x_next, xmin, v0, v0max, rh, rp)
            if (i < f0 and x_next <= xt) or jt_cur < jt_next:
                js_out = jt_cur
            else:
                js_out = jt_next
        if i < f0:
            d = v_up * (x[base + i + 1] - x_cur)
        elif i == f0:
            d = v_in * tss5 - (v_up + v_dn) * x_cur
        else:
            d = v_dn * (x[base + i - 1] - x_cur)
        dx[base + i] = (d + js_in - js_out) / h
        js_in = js_out
        jt_cur = jt_next


@kernel
def bsm1_output(x, uc, p, y):
    """Each output is a state (:data:`OUTPUTS`)."""
    for i in range(y.shape[0]):
        y[i] = x[int(p[P.out0 + i])]


def pack_params(asm1: ASM1Params, layout: PlantLayout, settler: SettlerParams) -> np.ndarray:
    """The packed parameter vector of :func:`bsm1_deriv` (layout :data:`P`)."""
    return pack(
        P,
        asm1,
        **{f"vol{r + 1}": v for r, v in enumerate(layout.volumes)},
        so_sat=layout.so_sat,
        **{n: getattr(settler, n) for n in _SETTLER_ENTRIES},
        **{f"out{i}": float(STATES.index(o)) for i, o in enumerate(OUTPUTS)},
    )


def bsm2_python_initial_state() -> np.ndarray:
    """The initial state ``bsm2_python`` starts BSM1 from (``asm1init_bsm1.YINIT*``: every
    reactor concentration 1; ``settler1dinit_bsm2.settlerinit``), so that a 200-day run of
    both starts from the same point."""
    x = np.ones(NX)
    sol = (28.0643, 0.6734, 1.3748, 9.1948, 0.1585, 0.5594, 4.5646)
    for k, v in enumerate(sol):
        x[SETTLER0 + 10 * k : SETTLER0 + 10 * (k + 1)] = v
    x[SETTLER0 + 70 : SETTLER0 + 80] = (
        14.3255,
        20.8756,
        34.2948,
        81.0276,
        423.2035,
        423.2035,
        423.2035,
        423.2035,
        3.7106e03,
        7.3483e03,
    )
    return x


UNITS = {
    "time": "d",
    **{n: "1/d" for n in INPUTS[:5]},
    **{n: "m3/d" for n in INPUTS[5:]},
    **{f"{n}_applied": ("1/d" if n.startswith("KLa") else "m3/d") for n in INPUTS},
    **{s: ("g SS/m3" if "TSS" in s else "g/m3") for s in STATES},
    **{d: "g/m3" for d in DISTURBANCES[:-1]},
    "Q_in": "m3/d",
}


# -- the Jacobian's structural pattern (why and how it is probed: .pattern's docstring); here,
# beside the kernel it probes, so that bsm1_system sets it without importing a module above

#: random states the pattern is probed at
PROBES = 8
#: relative perturbations of each probe's columns
PROBE_STEPS = (1e-6, 0.3)

_CACHE: dict[bytes, np.ndarray] = {}


def _probe_point(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    x = 10.0 ** rng.uniform(-2.0, 3.0, NX)
    x[SETTLER0 + 70 : SETTLER0 + 80] = 10.0 ** rng.uniform(0.0, 4.0, 10)  # the settler's TSS layers
    kla = rng.uniform(1.0, 360.0, 5)
    u = np.array([*kla, rng.uniform(1e3, 1e5), rng.uniform(1e3, 4e4), rng.uniform(10.0, 1e3)])
    w = np.array([*(10.0 ** rng.uniform(-1.0, 3.0, 13)), rng.uniform(1e4, 1e5)])
    return x, u, w


def jacobian_pattern(params: np.ndarray, probes: int = PROBES, seed: int = 0) -> np.ndarray:
    """The structural pattern (NX, NX) bool of :func:`bsm1_deriv` on the packed
    ``params``: ``[i, j]`` where ``f_i`` may depend on ``x_j`` (probed as :mod:`.pattern` says;
    the diagonal always). Cached per ``params``; about 0.3 s interpreted the first time."""
    params = np.ascontiguousarray(params, dtype=float)
    key = params.tobytes() + bytes([probes % 256]) + seed.to_bytes(8, "little", signed=True)
    hit = _CACHE.get(key)
    if hit is not None:
        return hit.copy()
    rng = np.random.default_rng(seed)
    pat = np.eye(NX, dtype=bool)
    f0, f = np.zeros(NX), np.zeros(NX)
    for _ in range(probes):
        x, u, w = _probe_point(rng)
        bsm1_deriv(x.copy(), u, w, params, f0)
        for rel in PROBE_STEPS:
            for j in range(NX):
                xp = x.copy()
                xp[j] += rel * max(1.0, abs(x[j]))
                bsm1_deriv(xp, u, w, params, f)
                pat[:, j] |= f != f0  # NaN counts as a dependence
    _CACHE[key] = pat
    return pat.copy()


def bsm1_system(
    asm1: ASM1Params = ASM1_15C,
    layout: PlantLayout = BSM1_LAYOUT,
    settler: SettlerParams = TAKACS_BSM1,
    x0=None,
    kla_max: float = 360.0,
    q_intr_max: float = 5 * 18446.0,
    output_delay=None,
    name: str = "bsm1",
) -> SystemPlant:
    """BSM1 as a :class:`~looplab.engine.system.SystemPlant` (continuous, time in days).

    Parameters
    ----------
    x0 : array of 145, optional
        Initial state; default :func:`bsm2_python_initial_state`.
    kla_max, q_intr_max : float
        Actuator ranges (Alex et al. 2008: K_La <= 360 1/d, Q_intr <= 5 Q_in0 = 92230 m3/d).
    output_delay : sequence of float, optional
        Dead time per output, d (whole controller periods).
    """
    x0 = bsm2_python_initial_state() if x0 is None else np.asarray(x0, dtype=float)
    if x0.shape != (NX,):
        raise ValueError(f"x0: need {NX} values (the BSM1 state), got shape {x0.shape}")
    big = math.inf
    params = pack_params(asm1, layout, settler)
    return SystemPlant(
        bsm1_deriv,
        bsm1_output,
        params,
        x0,
        states=STATES,
        inputs=INPUTS,
        outputs=OUTPUTS,
        disturbances=DISTURBANCES,
        u_min=(0.0,) * 8,
        u_max=(kla_max,) * 5 + (q_intr_max, big, big),
        output_delay=tuple(output_delay) if output_delay is not None else (),
        name=name,
        units=UNITS,
        # the Jacobian's structural pattern: ROS2 forms J from 14 slopes, not 145 (.pattern)
        jacobian_pattern=jacobian_pattern(params),
    )


def effluent(x: np.ndarray, asm1: ASM1Params = ASM1_15C) -> dict:
    """Effluent concentrations of state(s) ``x`` (last axis the 145 states): the top
    layer's solubles and TSS; particulates in reactor 5's proportions scaled by the top
    layer's TSS (as the BSM1 settler defines them)."""
    x = np.asarray(x, dtype=float)
    tss5 = asm1.cod_to_tss * x[..., 52 + I_XI : 52 + I_XP + 1].sum(axis=-1)
    top = x[..., SETTLER0 + 70]
    ratio = np.where(tss5 != 0, top / np.where(tss5 != 0, tss5, 1.0), 0.0)
    out = {}
    for c, name in enumerate(COMPONENTS):
        k = settler_slot(c)
        out[name] = x[..., SETTLER0 + 10 * k] if k >= 0 else ratio * x[..., 52 + c]
    out["TSS"] = top
    return out


def reactor(x: np.ndarray, r: int, asm1: ASM1Params = ASM1_15C) -> dict:
    """Concentrations of reactor ``r`` (1..5) in state(s) ``x``, with its TSS."""
    x = np.asarray(x, dtype=float)
    b = 13 * (r - 1)
    out = {name: x[..., b + c] for c, name in enumerate(COMPONENTS)}
    out["TSS"] = asm1.cod_to_tss * x[..., b + I_XI : b + I_XP + 1].sum(axis=-1)
    return out


def settler_tss(x: np.ndarray) -> np.ndarray:
    """TSS of the 10 layers, top first, g SS/m3."""
    return np.asarray(x, dtype=float)[..., SETTLER0 + 70 : SETTLER0 + 80]
