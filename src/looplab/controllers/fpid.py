"""Fuzzy self-tuning PID (FPID; the book's chapter 4, Eq. 18): ``K = K_0 + Delta-K(e, ec)``.

One loop (output ``out`` -> input 0) at period ``Ts``, error ``e = r - y``::

    D_k  = (Tf D_{k-1} + e_k - e_{k-1}) / (Tf + Ts)      derivative of e (Tf = 0: backward difference)
    ec_k = D_k                                            the FLC's second input
    [dKp, dKi, dKd] = FLC(e_k, ec_k)                      Mamdani, max-min, centroid (controllers.fuzzy)
    Kp = Kp0 + dKp,  Ki = Ki0 + dKi,  Kd = Kd0 + dKd
    integral "integrated-gain":    I_k = I_{k-1} + Ki Ts e_k,   u = Kp e + I_k + Kd D_k
    integral "gain-times-integral": I_k = I_{k-1} + Ts e_k,     u = Kp e + Ki I_k + Kd D_k  (Eq. 3 with K(t))

The first period starts the derivative at 0 (``e_{-1} = e_0``: no kick) unless ``kick``.
The integral is not advanced in a period whose command saturates in the direction the
error pushes (conditional integration). With ``fuzzy = False`` the same kernel is the
chapter's conventional PID (C-PID, Eq. 3) with the gains ``K_0``: the two differ in the
FLC alone.

The gains of the last period are kept in the state (``S.kp``, ``S.ki``, ``S.kd``), so a
replay of a recorded run gives Fig. 17's gain traces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.kernel import kernel
from ..core.layout import layout, pack
from ..core.params import param, validate
from ..engine.frame import F_R, F_Y
from ..engine.system import SystemController, SystemPlant
from ..registry import ControllerModel, register_controller
from .fuzzy import engine as FE
from .fuzzy.engine import fuzzy_eval
from .fuzzy.system import FuzzySystem, evenly_spaced, table_rules
from .fuzzy.tables import LABELS7, LIU_DKD, LIU_DKI, LIU_DKP, TABLE1_DKP, ZERO

#: the packed parameters: the period, the initial gains K_0, the derivative filter, the command
#: limits, the integral's form, the two switches, the loop's output and the number of inputs;
#: the FLC's block (controllers.fuzzy) follows
P = layout("FPIDVector", "Ts kp0 ki0 kd0 Tf u_min u_max integral kick fuzzy output nu")
N_P = len(P)
MODE_INTEGRATED_GAIN, MODE_GAIN_TIMES_INTEGRAL = 0, 1
#: the state: integral, derivative, previous error, started, the three gains; the FLC's work follows
S = layout("FPIDState", "i d ep on kp ki kd")
N_S = len(S)

#: rule-table readings: (Delta-Kp, Delta-Ki, Delta-Kd)
TABLES = {
    "table1+liu": (TABLE1_DKP, LIU_DKI, LIU_DKD),
    "table1+zero": (TABLE1_DKP, ZERO, ZERO),
    "liu": (LIU_DKP, LIU_DKI, LIU_DKD),
}
INTEGRAL = {"integrated-gain": MODE_INTEGRATED_GAIN, "gain-times-integral": MODE_GAIN_TIMES_INTEGRAL}


@kernel
def fpid_step(s, p, frame, u):
    """One period of the FPID (module docstring); ``p[P.fuzzy] == 0``: the C-PID."""
    ts = p[P.Ts]
    nu = int(p[P.nu])
    o = int(p[P.output])
    for j in range(nu):
        u[j] = 0.0
    e = frame[F_R, o] - frame[F_Y, o]
    if s[S.on] == 0.0:
        s[S.ep] = 0.0 if p[P.kick] != 0.0 else e
        s[S.on] = 1.0
    tf = p[P.Tf]
    d = (tf * s[S.d] + (e - s[S.ep])) / (tf + ts)
    s[S.d] = d
    s[S.ep] = e
    kp = p[P.kp0]
    ki = p[P.ki0]
    kd = p[P.kd0]
    if p[P.fuzzy] != 0.0:
        s[N_S] = e
        s[N_S + 1] = d
        fuzzy_eval(p, N_P, s, N_S)
        kp += s[N_S + 2]
        ki += s[N_S + 3]
        kd += s[N_S + 4]
    s[S.kp] = kp
    s[S.ki] = ki
    s[S.kd] = kd
    gti = int(p[P.integral]) == MODE_GAIN_TIMES_INTEGRAL
    i_old = s[S.i]
    if gti:
        i_new = i_old + ts * e
        v = kp * e + ki * i_new + kd * d
    else:
        i_new = i_old + ki * ts * e
        v = kp * e + i_new + kd * d
    lo = p[P.u_min]
    hi = p[P.u_max]
    push = ki * e
    if (v > hi and push > 0.0) or (v < lo and push < 0.0):
        i_new = i_old  # conditional integration
        v = kp * e + (ki * i_new if gti else i_new) + kd * d
    s[S.i] = i_new
    u[0] = min(max(v, lo), hi)


@dataclass(frozen=True)
class FPIDParams:
    """Settings of the fuzzy self-tuning PID. Defaults: the chapter's Sect. 5 and 6.1 where it
    gives them; every other default is a named reading (docs/ch04.md).

    Attributes
    ----------
    kp0, ki0, kd0 : float
        Initial gains K_0 (Sect. 6.1: 5, 7, 2), command units per error unit (times 1/s, s).
    ke : float
        Scaling of e into the universe [-3, 3], 1/error unit (not printed; default 0.03:
        the 100 rad/s step to the universe's edge).
    kec : float
        Scaling of ec = de/dt into [-3, 3], s/error unit (not printed; default 0.03).
    ku : float
        Scaling of the FLC's outputs (universe [-0.6, 0.6]) into gain changes (not
        printed; default 1: the universe is in gain units).
    tables : str
        Rule tables (Delta-Kp, Delta-Ki, Delta-Kd): ``"table1+liu"`` (Table 1 and the classic
        Delta-Ki, Delta-Kd tables of Liu 2004), ``"table1+zero"`` (Table 1 only; Ki, Kd fixed)
        or ``"liu"`` (all three of Liu 2004).
    mf : str
        Membership functions of all variables (Figs. 12-13 are missing): ``"tri"``,
        ``"trap"`` or ``"gauss"``, seven evenly spaced terms NB..PB.
    grid_step : float
        Step of the discretised output universe, gain units (centroid on it).
    integral : str
        ``"integrated-gain"`` or ``"gain-times-integral"`` (module docstring).
    Tf : float
        Derivative filter time constant, s (0: backward difference).
    kick : bool
        Start the derivative from e = 0 (a kick at a reference step) instead of from e_0.
    fuzzy : bool
        False: the C-PID with the gains K_0.
    output : int
        Index of the plant output the loop regulates (it drives input 0).
    """

    kp0: float = param(5.0)
    ki0: float = param(7.0)
    kd0: float = param(2.0)
    ke: float = param(0.03)
    kec: float = param(0.03)
    ku: float = param(1.0)
    tables: str = param("table1+liu", choices=tuple(TABLES))
    mf: str = param("tri", choices=("tri", "trap", "gauss"))
    grid_step: float = param(0.01, gt=0, le=0.6)
    integral: str = param("integrated-gain", choices=tuple(INTEGRAL))
    Tf: float = param(0.0, "s", ge=0)
    kick: bool = False
    fuzzy: bool = True
    output: int = 0

    def __post_init__(self):
        validate(self)

    def flc(self) -> FuzzySystem:
        """The FLC: inputs e, ec on [-3, 3]; outputs dKp, dKi, dKd on [-0.6, 0.6]; 49 rules."""
        e = evenly_spaced("e", LABELS7, -3.0, 3.0, shape=self.mf, grid_step=0.05, scale=self.ke)
        ec = evenly_spaced("ec", LABELS7, -3.0, 3.0, shape=self.mf, grid_step=0.05, scale=self.kec)
        outs = tuple(
            evenly_spaced(n, LABELS7, -0.6, 0.6, shape=self.mf, grid_step=self.grid_step, scale=self.ku)
            for n in ("dKp", "dKi", "dKd")
        )
        tp, ti, td = TABLES[self.tables]
        rules = table_rules({"dKp": tp, "dKi": ti, "dKd": td}, "e", "ec", LABELS7, LABELS7)
        return FuzzySystem((e, ec), outs, tuple(rules))


def fpid(params: FPIDParams, Ts: float, plant: SystemPlant, name: str = "fpid") -> SystemController:
    """The engine controller of ``params`` on ``plant`` (loop: output ``params.output`` -> input 0)."""
    if not (isinstance(Ts, (int, float)) and math.isfinite(Ts) and Ts > 0):
        raise ValueError(f"Ts={Ts!r}: must be > 0 s")
    if not 0 <= params.output < len(plant.outputs):
        raise ValueError(f"output={params.output!r}: allowed 0..{len(plant.outputs) - 1} ({', '.join(plant.outputs)})")
    # kp0, ki0, kd0, Tf, kick, fuzzy and output are the record's fields by name
    head = pack(
        P,
        params,
        Ts=Ts,
        u_min=max(plant.u_min[0], -1e300),
        u_max=min(plant.u_max[0], 1e300),
        integral=INTEGRAL[params.integral],
        nu=len(plant.inputs),
    )
    block = params.flc().pack()
    p = np.concatenate([head, block])
    s0 = np.zeros(N_S + int(block[FE.H.work]))
    s0[S.kp], s0[S.ki], s0[S.kd] = params.kp0, params.ki0, params.kd0
    info = {
        "loop": f"{plant.outputs[params.output]} -> {plant.inputs[0]}",
        "kp0": params.kp0,
        "ki0": params.ki0,
        "kd0": params.kd0,
        "fuzzy": params.fuzzy,
        "tables": params.tables,
        "mf": params.mf,
        "ke": params.ke,
        "kec": params.kec,
        "ku": params.ku,
        "integral": params.integral,
    }
    return SystemController(fpid_step, p, s0, Ts, name=name, info=info)


@register_controller
class FPID(ControllerModel):
    name = "fpid"
    summary = "fuzzy self-tuning PID (book ch. 4, Eq. 18): K = K0 + Delta-K(e, ec), Mamdani max-min, centroid"
    Params = FPIDParams

    def build(self, params: FPIDParams, plant: SystemPlant, Ts: float) -> SystemController:
        return fpid(params, Ts, plant, name=self.name)


@register_controller
class CPID(FPID):
    name = "cpid"
    summary = "the chapter's conventional PID on the error (Eq. 3; the FPID kernel with the FLC off)"

    def build(self, params: FPIDParams, plant: SystemPlant, Ts: float) -> SystemController:
        from dataclasses import replace

        return fpid(replace(params, fuzzy=False), Ts, plant, name=self.name)
