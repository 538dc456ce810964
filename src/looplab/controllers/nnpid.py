"""PID tuned online by a back-propagation network (NN-PID; the book's chapter 4, Eqs. 19-24).

A 3-5-3 network (inputs r, y, e, and a constant 1 when ``bias``) gives the gains each
period; its weights follow gradient descent on ``J = e^2 / 2`` with momentum::

    hidden   O_j = tanh(sum_i w_ji x_i)                          (Eq. 19, f = tanh, Eq. 21)
    output   K_l = s_l (1 + tanh(N_l)) / 2,  N_l = sum_j v_lj O_j   (Eqs. 20-22, g; s_l = gain_scale)
    PID      incremental: u_k = u_{k-1} + Kp (e_k - e_{k-1}) + Ki e_k + Kd (e_k - 2 e_{k-1} + e_{k-2})
             positional:  u_k = Kp e_k + Ki Ts sum e + Kd (e_k - e_{k-1}) / Ts
    learning d3_l = e_k J_k (du/dK_l) g'_l,   dv_lj(k) = eta d3_l O_j + alpha dv_lj(k-1)   (Eq. 24)
             d2_j = (1 - O_j^2) sum_l d3_l v_lj,  dw_ji(k) = eta d2_j x_i + alpha dw_ji(k-1)

with ``J_k`` the plant Jacobian estimate dy/du (``jacobian``): ``"sign"`` =
sign((y_k - y_{k-1}) / (u_{k-1} - u_{k-2} + 1e-7)), ``"liu"`` = the sign of Liu's script
(``(y_k - y_{k-1}) / (du_k - du_{k-1} + 1e-7)``, du the increments), ``"one"`` = +1 (the
plant's gain sign). ``g'`` is ``s_l (1 - tanh(N_l)^2) / 2`` (``dg = "exact"``) or Liu's
``2 / (e^K + e^-K)^2`` evaluated at the gain K (``dg = "liu"``). The update follows each
period's command, as in Liu (2003), the chapter's cited source. The chapter gives
eta = 0.001, alpha = 0.05 and the 3-5-3 shape; everything else is an option (docs/ch04.md).

Weights live in the controller state, so a run is reproducible from its seed; the gains of
the last period are at ``S.kp``, ``S.ki``, ``S.kd`` (a replay gives Fig. 19).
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

#: the packed parameters: the period, the learning rate and momentum, the choices (PID form,
#: Jacobian, g's derivative: each the index of its word), the network's inputs and hidden
#: nodes, the command's limits, the loop (output, inputs), then the gain scales s_l
P = layout("NNPIDVector", "Ts eta alpha form jacobian dg nin nh u_min u_max output nu s0 s1 s2")
N_P = len(P)
FORM_INC, FORM_POS = 0, 1
JAC_SIGN, JAC_LIU, JAC_ONE = 0, 1, 2
DG_EXACT, DG_LIU = 0, 1
#: the state's head: e(k-1), e(k-2), u(k-1), u(k-2), y(k-1), du(k-1), started, the gains, the
#: sum of e; the arrays follow it (:func:`nn_offsets`)
S = layout("NNPIDState", "e1 e2 u1 u2 y1 du1 on kp ki kd sum")
N_S = len(S)
FORMS = {"incremental": FORM_INC, "positional": FORM_POS}
JACOBIANS = {"sign": JAC_SIGN, "liu": JAC_LIU, "one": JAC_ONE}
DGS = {"exact": DG_EXACT, "liu": DG_LIU}


@kernel
def nn_offsets(nin, nh):
    """Offsets in the state of: w (nh x nin), dw, v (3 x nh), dv, then scratch x (nin), O (nh),
    N (3), d3 (3)."""
    w = N_S
    dw = w + nh * nin
    v = dw + nh * nin
    dv = v + 3 * nh
    xo = dv + 3 * nh
    oo = xo + nin
    no = oo + nh
    d3 = no + 3
    return w, dw, v, dv, xo, oo, no, d3


@kernel
def nnpid_step(s, p, frame, u):
    """One period of the NN-PID (module docstring)."""
    ts = p[P.Ts]
    nin = int(p[P.nin])
    nh = int(p[P.nh])
    nu = int(p[P.nu])
    o = int(p[P.output])
    for j in range(nu):
        u[j] = 0.0
    w, dw, v, dv, xo, oo, no, d3 = nn_offsets(nin, nh)
    r = frame[F_R, o]
    y = frame[F_Y, o]
    e = r - y
    if s[S.on] == 0.0:
        s[S.y1] = y
        s[S.on] = 1.0
    s[xo] = r
    s[xo + 1] = y
    s[xo + 2] = e
    if nin > 3:
        s[xo + 3] = 1.0
    for j in range(nh):
        acc = 0.0
        for i in range(nin):
            acc += s[w + nin * j + i] * s[xo + i]
        s[oo + j] = math.tanh(acc)
    for k in range(3):
        acc = 0.0
        for j in range(nh):
            acc += s[v + nh * k + j] * s[oo + j]
        s[no + k] = acc
    kp = p[P.s0] * (1.0 + math.tanh(s[no])) / 2.0
    ki = p[P.s1] * (1.0 + math.tanh(s[no + 1])) / 2.0
    kd = p[P.s2] * (1.0 + math.tanh(s[no + 2])) / 2.0
    s[S.kp] = kp
    s[S.ki] = ki
    s[S.kd] = kd
    e1 = s[S.e1]
    e2 = s[S.e2]
    if int(p[P.form]) == FORM_INC:
        x0 = e - e1
        x1 = e
        x2 = e - 2.0 * e1 + e2
        un = s[S.u1] + kp * x0 + ki * x1 + kd * x2
    else:
        s[S.sum] += e
        x0 = e
        x1 = s[S.sum] * ts
        x2 = (e - e1) / ts
        un = kp * x0 + ki * x1 + kd * x2
    un = min(max(un, p[P.u_min]), p[P.u_max])
    du = un - s[S.u1]
    # the plant Jacobian's estimate
    mode = int(p[P.jacobian])
    if mode == JAC_ONE:
        jac = 1.0
    else:
        if mode == JAC_SIGN:
            q = (y - s[S.y1]) / (s[S.u1] - s[S.u2] + 1e-7)
        else:
            q = (y - s[S.y1]) / (du - s[S.du1] + 1e-7)
        jac = 1.0 if q > 0.0 else (-1.0 if q < 0.0 else 0.0)
    eta = p[P.eta]
    alpha = p[P.alpha]
    liu = int(p[P.dg]) == DG_LIU
    for k in range(3):
        nk = s[no + k]
        if liu:
            gk = kp if k == 0 else (ki if k == 1 else kd)
            c = math.exp(gk) + math.exp(-gk)
            dg = 2.0 / (c * c)
        else:
            th = math.tanh(nk)
            dg = p[P.s0 + k] * (1.0 - th * th) / 2.0
        dk = x0 if k == 0 else (x1 if k == 1 else x2)
        s[d3 + k] = e * jac * dk * dg
    # hidden deltas with the output weights before their update
    for j in range(nh):
        acc = 0.0
        for k in range(3):
            acc += s[d3 + k] * s[v + nh * k + j]
        oj = s[oo + j]
        d2 = (1.0 - oj * oj) * acc
        for i in range(nin):
            c = w + nin * j + i
            step = eta * d2 * s[xo + i] + alpha * s[dw + nin * j + i]
            s[c] += step
            s[dw + nin * j + i] = step
    for k in range(3):
        for j in range(nh):
            c = nh * k + j
            step = eta * s[d3 + k] * s[oo + j] + alpha * s[dv + c]
            s[v + c] += step
            s[dv + c] = step
    s[S.e2] = e1
    s[S.e1] = e
    s[S.u2] = s[S.u1]
    s[S.u1] = un
    s[S.y1] = y
    s[S.du1] = du
    u[0] = un


@dataclass(frozen=True)
class NNPIDParams:
    """Settings of the NN-PID (the chapter gives eta, alpha and the 3-5-3 shape; the rest are
    readings, docs/ch04.md).

    Attributes
    ----------
    eta : float
        Learning rate (0.001).
    alpha : float
        Momentum (inertia) coefficient (0.05).
    hidden : int
        Hidden nodes (5).
    bias : bool
        A fourth, constant input 1 (Liu 2003's network; the chapter's has three inputs).
    form : str
        ``"incremental"`` (Liu's) or ``"positional"`` (Eq. 3).
    jacobian : str
        ``"sign"``, ``"liu"`` or ``"one"`` (module docstring).
    dg : str
        Derivative of g: ``"exact"`` or ``"liu"``.
    init : str
        Initial weights: ``"uniform"``, each uniform on [-w0, w0] from ``seed``.
    w0 : float
        Amplitude of the initial weights (Liu: 0.5).
    seed : int
        Seed of the initial weights.
    gain_scale : tuple of float
        s_l: the gains lie in (0, s_l) (the chapter's g gives (0, 1): (1, 1, 1)).
    output : int
        Index of the plant output the loop regulates (it drives input 0).
    """

    eta: float = param(0.001, ge=0)
    alpha: float = param(0.05, ge=0)
    hidden: int = param(5, ge=1)  # a whole number: checked below
    bias: bool = False
    form: str = param("incremental", choices=tuple(FORMS))
    jacobian: str = param("sign", choices=tuple(JACOBIANS))
    dg: str = param("exact", choices=tuple(DGS))
    init: str = param("uniform", choices=("uniform",))
    w0: float = param(0.5, ge=0)
    seed: int = 0
    gain_scale: tuple = param((1.0, 1.0, 1.0), gt=0)  # three of them: checked below
    output: int = 0

    def __post_init__(self):
        if not (isinstance(self.hidden, int) and self.hidden >= 1):
            raise ValueError(f"hidden={self.hidden!r}: must be a whole number >= 1")
        validate(self)
        gs = tuple(float(x) for x in self.gain_scale)
        if len(gs) != 3 or not all(math.isfinite(x) and x > 0 for x in gs):
            raise ValueError(f"gain_scale={self.gain_scale!r}: need three numbers > 0 (Kp, Ki, Kd)")
        object.__setattr__(self, "gain_scale", gs)

    def initial_weights(self) -> tuple[np.ndarray, np.ndarray]:
        """(w: hidden x inputs, v: 3 x hidden), uniform on [-w0, w0] (numpy's default_rng(seed))."""
        nin = 4 if self.bias else 3
        rng = np.random.default_rng(self.seed)
        w = rng.uniform(-self.w0, self.w0, size=(self.hidden, nin))
        v = rng.uniform(-self.w0, self.w0, size=(3, self.hidden))
        return w, v


def nnpid(params: NNPIDParams, Ts: float, plant: SystemPlant, name: str = "nnpid") -> SystemController:
    """The engine controller of ``params`` on ``plant`` (loop: output ``params.output`` -> input 0)."""
    if not (isinstance(Ts, (int, float)) and math.isfinite(Ts) and Ts > 0):
        raise ValueError(f"Ts={Ts!r}: must be > 0 s")
    if not 0 <= params.output < len(plant.outputs):
        raise ValueError(f"output={params.output!r}: allowed 0..{len(plant.outputs) - 1} ({', '.join(plant.outputs)})")
    nin = 4 if params.bias else 3
    nh = params.hidden
    scale = params.gain_scale
    # eta, alpha and output from the record; a word as its kernel constant
    p = pack(
        P,
        params,
        Ts=Ts,
        form=FORMS[params.form],
        jacobian=JACOBIANS[params.jacobian],
        dg=DGS[params.dg],
        nin=nin,
        nh=nh,
        u_min=max(plant.u_min[0], -1e300),
        u_max=min(plant.u_max[0], 1e300),
        nu=len(plant.inputs),
        s0=scale[0],
        s1=scale[1],
        s2=scale[2],
    )
    w, v = params.initial_weights()
    s0 = np.zeros(N_S + 2 * nh * nin + 6 * nh + nin + nh + 6)
    ow, _, ov, *_ = nn_offsets(nin, nh)
    s0[ow : ow + nh * nin] = w.ravel()
    s0[ov : ov + 3 * nh] = v.ravel()
    info = {
        "loop": f"{plant.outputs[params.output]} -> {plant.inputs[0]}",
        "eta": params.eta,
        "alpha": params.alpha,
        "shape": f"{nin}-{nh}-3",
        "form": params.form,
        "jacobian": params.jacobian,
        "dg": params.dg,
        "w0": params.w0,
        "seed": params.seed,
        "gain_scale": list(params.gain_scale),
    }
    return SystemController(nnpid_step, p, s0, Ts, name=name, info=info)


@register_controller
class NNPID(ControllerModel):
    name = "nnpid"
    summary = "PID tuned online by a 3-5-3 back-propagation network with momentum (book ch. 4, Eqs. 19-24)"
    Params = NNPIDParams

    def build(self, params: NNPIDParams, plant: SystemPlant, Ts: float) -> SystemController:
        return nnpid(params, Ts, plant, name=self.name)
