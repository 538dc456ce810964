"""The controllers of the book's chapter 10 (Pratumsuwan & Thongchaisuratkrul), one kernel.

One loop (output ``output`` -> input 0), period ``Ts``, gains per sample as the text writes them::

    e(k)   = y_m(k) - y_p(k),  De(k) = e(k) - e(k-1)                     Eqs. 9-10 / 18-19
    mu(k)  = G[e(k), De(k)]              (Table 2; 0 without the pre-compensator)  Eqs. 11 / 20
    y'_m   = y_m + mu,  e' = y'_m - y_p = e + mu,  De' = e'(k) - e'(k-1)  Eqs. 12-14 / 16-17, 21-23

then per controller:

* ``pid-eq8``: the positional PID of Eq. 8, ``u = K_P e + K_I sum e + K_D De``;
* ``precomp-pid``: Eq. 15, the incremental PID on the pre-compensated error,
  ``u(k) = u(k-1) + K_P De' + K_I e' + K_D (De'(k) - De'(k-1))``;
* ``hybrid-fuzzy-pid``: the chapter's proposed scheme (Sect. 3, Fig. 14): the pre-compensator
  (``precompensate``; off: the conventional hybrid of Fig. 9), then the switch: where
  ``|e'| > e_0`` the two-layer FLC of Eq. 24, ``u = K_1 y'_m + F[e', De']`` (Table 1; ``K_1``
  on the reference as printed, ``feedforward="none"`` drops it), else the PID of Eq. 15.

Readings (the text leaves them open; docs/ch10.md): both PIDs start from rest (``e(-1) = 0``,
``u(-1) = 0``), so Eq. 15 with ``mu = 0`` equals Eq. 8 to rounding while nothing saturates
(tests/test_ch10_controllers.py); the incremental PID keeps the *limited* command as its
``u(k-1)``; the switch reads ``|e'|`` (``switch_on``); in the hybrid the PID keeps its own ``u(k-1)``, held while
the FLC acts (``switch="own"``) or set to the FLC's command (``switch="bumpless"``). The fuzzy
sets are missing (Figs. 7, 11): evenly spaced triangles on [-1, 1] with the scales below
(assumed). Max-min inference and centre of gravity for both (the text states it for the
pre-compensator), on looplab's fuzzy engine (equal to scikit-fuzzy).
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
from .fuzzy.system import FuzzySystem, Rule, evenly_spaced, table_rules
from .hybrid_fuzzy_pid_tables import EMPTY_READINGS, LABELS5, LABELS7, TABLE1, table2

FORM_POSITIONAL, FORM_INCREMENTAL, FORM_HYBRID = 0, 1, 2
FORMS = {"pid-eq8": FORM_POSITIONAL, "precomp-pid": FORM_INCREMENTAL, "hybrid-fuzzy-pid": FORM_HYBRID}
#: the packed parameters: the form (``FORM_*``), the gains, the switch threshold, four switches
#: (pre-compensator on, feed-forward on, bumpless, the switch reads e), the command's limits,
#: the loop's output and the number of plant inputs, and where the pre-compensator's block,
#: the FLC's block (in ``p``) and the FLC's work (in the state) start; the two blocks follow
P = layout("HybridFuzzyPIDVector", "form kp ki kd k1 e0 pre ff bump u_min u_max output nu gb fb wf swe")
N_P = len(P)
#: the state: started, e(k-1), e'(k-1), De'(k-1), the sum of e, the PID's u(k-1), mu, branch
#: (1: FLC); the two fuzzy systems' work buffers follow
S = layout("HybridFuzzyPIDState", "on ep epp dep sum up mu flc")
N_S = len(S)


@kernel
def hfpid_step(s, p, frame, u):
    """One period (module docstring)."""
    nu = int(p[P.nu])
    o = int(p[P.output])
    for j in range(nu):
        u[j] = 0.0
    r = frame[F_R, o]
    e = r - frame[F_Y, o]
    if s[S.on] == 0.0:
        s[S.on] = 1.0  # from rest: e(-1) = e'(-1) = De'(-1) = 0, u(-1) = 0
    de = e - s[S.ep]
    s[S.ep] = e
    lo = p[P.u_min]
    hi = p[P.u_max]
    form = int(p[P.form])
    if form == FORM_POSITIONAL:
        s[S.sum] += e
        v = p[P.kp] * e + p[P.ki] * s[S.sum] + p[P.kd] * de
        u[0] = min(max(v, lo), hi)
        return
    mu = 0.0
    if p[P.pre] != 0.0:
        g = int(p[P.gb])
        s[N_S] = e
        s[N_S + 1] = de
        fuzzy_eval(p, g, s, N_S)
        mu = s[N_S + 2]
    s[S.mu] = mu
    ep = e + mu
    dep = ep - s[S.epp]
    ddep = dep - s[S.dep]
    s[S.epp] = ep
    s[S.dep] = dep
    big = abs(e) if p[P.swe] != 0.0 else abs(ep)
    if form == FORM_HYBRID and big > p[P.e0]:
        f = int(p[P.fb])
        wf = int(p[P.wf])
        s[wf] = ep
        s[wf + 1] = dep
        fuzzy_eval(p, f, s, wf)
        v = p[P.ff] * p[P.k1] * (r + mu) + s[wf + 2]
        v = min(max(v, lo), hi)
        s[S.flc] = 1.0
        if p[P.bump] != 0.0:
            s[S.up] = v
        u[0] = v
        return
    s[S.flc] = 0.0
    v = s[S.up] + p[P.kp] * dep + p[P.ki] * ep + p[P.kd] * ddep
    v = min(max(v, lo), hi)
    s[S.up] = v
    u[0] = v


@dataclass(frozen=True)
class HybridFuzzyPIDParams:
    """Settings of the chapter-10 controllers. *Text*: printed in Sect. 4 ("K_1 = 0.93,
    K_P = 5.6, e_0 = 0.92"); *assumed*: not printed (docs/ch10.md).

    Attributes
    ----------
    kp : float
        Text: K_P = 5.6, command units per error unit.
    ki, kd : float
        Assumed: K_I = 0.02 and K_D = 0 per sample (not printed; "Ziegler-Nichols and
        trial-error"; a K_D on the incremental form kicks the command end to end at each step).
    k1 : float
        Text: K_1 = 0.93, the feed-forward gain of Eq. 24.
    e0 : float
        Text: e_0 = 0.92, the switching threshold, error units (read as the potentiometer's volts).
    precompensate : bool
        The Table 2 pre-compensator (``pid-eq8``: unused).
    feedforward : str
        ``"reference"``: Eq. 24's ``K_1 y'_m`` as printed; ``"none"``: without it.
    switch : str
        ``"own"`` or ``"bumpless"`` (module docstring).
    switch_on : str
        The error the switch reads: ``"e'"`` (the pre-compensated one) or ``"e"``.
    empty : str
        Table 2's empty cells: ``"no-rule"`` or ``"zero"``.
    e_span, de_span : float
        Assumed: the error and its change per period at the edge of the universes, 4 V and
        0.01 V (a 4 V step; the rig's top speed, 1.5 V/s, moves 0.0075 V per 5 ms period).
    u_span : float
        Assumed: the FLC's output at its universe's edge, 10 V (the full command).
    mu_span : float
        Assumed: the pre-compensator's largest correction, 1 V.
    output : int
        Index of the plant output the loop regulates (it drives input 0).
    """

    kp: float = param(5.6)
    ki: float = param(0.02)
    kd: float = param(0.0)
    k1: float = param(0.93)
    e0: float = param(0.92, ge=0)
    precompensate: bool = True
    feedforward: str = param("reference", choices=("reference", "none"))
    switch: str = param("own", choices=("own", "bumpless"))
    switch_on: str = param("e'", choices=("e'", "e"))
    empty: str = param("no-rule", choices=EMPTY_READINGS)
    e_span: float = param(4.0, gt=0)
    de_span: float = param(0.01, gt=0)
    u_span: float = param(10.0, gt=0)
    mu_span: float = param(1.0, gt=0)
    output: int = 0

    def __post_init__(self):
        validate(self)

    def flc(self) -> FuzzySystem:
        """Table 1: e', De' -> u, five triangles on [-1, 1] each."""
        # the inputs are fuzzified exactly (FuzzySystem's default): their grids are read for
        # their ends only, so only the output's universe, where the centroid is taken, gets a step
        e = evenly_spaced("e", LABELS5, -1.0, 1.0, scale=1.0 / self.e_span)
        de = evenly_spaced("de", LABELS5, -1.0, 1.0, scale=1.0 / self.de_span)
        out = evenly_spaced("u", LABELS5, -1.0, 1.0, grid_step=0.01, scale=self.u_span)
        return FuzzySystem((e, de), (out,), tuple(table_rules({"u": TABLE1}, "e", "de", LABELS5, LABELS5)))

    def precompensator(self) -> FuzzySystem:
        """Table 2 (its empty cells under ``empty``): e, De -> mu, seven triangles on [-1, 1]."""
        e = evenly_spaced("e", LABELS7, -1.0, 1.0, scale=1.0 / self.e_span)  # exact inputs, as in flc()
        de = evenly_spaced("de", LABELS7, -1.0, 1.0, scale=1.0 / self.de_span)
        out = evenly_spaced("mu", LABELS7, -1.0, 1.0, grid_step=0.01, scale=self.mu_span)
        t = table2(self.empty)
        rules = tuple(
            Rule({"e": LABELS7[i], "de": LABELS7[j]}, {"mu": t[i][j]})
            for i in range(7)
            for j in range(7)
            if t[i][j] is not None
        )
        return FuzzySystem((e, de), (out,), rules)


def hybrid_fuzzy_pid(
    params: HybridFuzzyPIDParams, Ts: float, plant: SystemPlant, form: str = "hybrid-fuzzy-pid"
) -> SystemController:
    """The engine controller of ``form`` (a key of :data:`FORMS`) on ``plant``."""
    if not (isinstance(Ts, (int, float)) and math.isfinite(Ts) and Ts > 0):
        raise ValueError(f"Ts={Ts!r}: must be > 0 s")
    if not 0 <= params.output < len(plant.outputs):
        raise ValueError(f"output={params.output!r}: allowed 0..{len(plant.outputs) - 1} ({', '.join(plant.outputs)})")
    g = params.precompensator().pack()
    f = params.flc().pack()
    wg = int(g[FE.H.work])
    pre = bool(params.precompensate) and form != "pid-eq8"
    p = np.concatenate(
        [
            pack(
                P,
                params,
                form=FORMS[form],
                pre=pre,
                ff=params.feedforward == "reference",
                bump=params.switch == "bumpless",
                swe=params.switch_on == "e",
                u_min=max(plant.u_min[0], -1e300),
                u_max=min(plant.u_max[0], 1e300),
                nu=len(plant.inputs),
                gb=N_P,
                fb=N_P + g.size,
                wf=N_S + wg,
            ),
            g,
            f,
        ]
    )
    s0 = np.zeros(N_S + wg + int(f[FE.H.work]))
    info = {
        "loop": f"{plant.outputs[params.output]} -> {plant.inputs[0]}",
        "form": form,
        "kp": params.kp,
        "ki": params.ki,
        "kd": params.kd,
        "k1": params.k1,
        "e0": params.e0,
        "precompensate": pre,
        "feedforward": params.feedforward,
        "switch": params.switch,
        "empty": params.empty,
    }
    return SystemController(
        hfpid_step,
        p,
        s0,
        Ts,
        name=form,
        info=info,
        traced=("on", "e_prev", "e_pc_prev", "de_pc_prev", "sum_e", "u_pid_prev", "mu", "flc"),
    )


@register_controller
class HybridFuzzyPID(ControllerModel):
    name = "hybrid-fuzzy-pid"
    summary = (
        "pre-compensated hybrid fuzzy-PID (book ch. 10, Eqs. 16-24, Tables 1-2): FLC beyond |e'| > e0, "
        "incremental PID inside"
    )
    Params = HybridFuzzyPIDParams

    def build(self, params: HybridFuzzyPIDParams, plant: SystemPlant, Ts: float) -> SystemController:
        return hybrid_fuzzy_pid(params, Ts, plant, form=self.name)


@register_controller
class PrecompPID(HybridFuzzyPID):
    name = "precomp-pid"
    summary = "fuzzy pre-compensated incremental PID (book ch. 10, Eqs. 9-15, Table 2)"


@register_controller
class PIDEq8(HybridFuzzyPID):
    name = "pid-eq8"
    summary = "positional discrete PID of the book's ch. 10, Eq. 8 (gains per sample)"
