"""Online gain-scheduling PID by a one-neuron network (DNN-PID; the book's chapter 11, Eqs. 1-15).

A 3-1-1 network whose input weights are the PID gains and whose output weight is the
scheduling gain ``K`` (the text's ``G``)::

    e_p(k) = r(k) - y(k)                                           Eq. 4
    e_i(k) = e_i(k-1) + e_p(k) Ts  ("sum"; printed: e_p(k) Ts)     Eq. 4, reading
    e_d(k) = (e_p(k) - e_p(k-1)) / Ts                              Eq. 4
    x(k)   = K_p e_p + K_i e_i + K_d e_d + B_i                     Eq. 3
    u(k)   = u0 + K f(x) + B_h                                     Eqs. 1, 3 (u0: the valve's centre)

with ``f`` the bipolar sigmoid of Eq. 2, (1 - e^-x)/(1 + e^-x) = tanh(x/2) (``"hyp"``, the
text's "hyperbolic tangent"), or the logistic 1/(1 + e^-x) (``"sig"``; the text names it only).
After the command the weights follow gradient descent on E = e_p^2/2 (Eqs. 5-15)::

    dE/dK   = -e_p D O          dE/dK_p = -D K f'(x) e_p^2      dE/dK_i = -D K f'(x) e_p e_i
    dE/dK_d = -D K f'(x) e_p e_d  (Eq. 14 prints e_p e_i: reading "corrected", the default)
    dE/dB_i = -D K f'(x) e_p    dE/dB_h = -D e_p  (Eq. 15 prints e_n: read as e_p)
    w(k+1)  = w(k) - eta_w dE/dw

``f'`` is Eq. 13, 2 e^-x/(1 + e^-x)^2 = (1 - f^2)/2, for ``"hyp"`` and f (1 - f) for
``"sig"`` (the text gives no derivative for it). ``D`` estimates dy/du (Eq. 10):
``"ratio"`` = (y(k) - y(k-1)) / du, ``"sign"`` = its sign, ``"one"`` = +1; ``du`` is
u(k-1) - u(k-2), the change the measured ``y(k)`` answers (``pairing="causal"``, the default
reading), or the printed u(k) - u(k-1) (``pairing="printed"``). **The guard** (the text gives
none): where |du| < ``du_eps`` the previous estimate is held (``delta0`` before the first),
and a ratio is clipped to +-``delta_max``. With learning off (``learning=False`` or every rate
0) the structure is the conventional PID of the chapter's comparison, K f(PID) + B_h.

The command is clipped to the plant's limits here, so that ``du`` is the change applied.
The weights live in the controller state (``S.k`` ... ``S.bh``): a run's last gains are there.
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

#: the packed parameters: the period, the choices (activation, integral, K_d's law, dy/du, its
#: pairing: each the index of its word), the guard, the command's limits, the loop (output,
#: inputs), the operating point, then the six rates of :data:`WEIGHTS`
P = layout(
    "DNNPIDVector",
    "Ts activation integral kd_law jacobian pairing du_eps delta_max delta0 u_min u_max output nu u0"
    " eta_k eta_kp eta_ki eta_kd eta_bi eta_bh",
)
N_P = len(P)
ACT_HYP, ACT_SIG = 0, 1
INTEG_SUM, INTEG_PRINTED = 0, 1
KD_CORRECTED, KD_PRINTED = 0, 1
JAC_RATIO, JAC_SIGN, JAC_ONE = 0, 1, 2
PAIR_CAUSAL, PAIR_PRINTED = 0, 1
#: the state: periods seen, e_i, e_p(k-1), y(k-1), u(k-1), u(k-2), the held dy/du, x, O, then
#: the weights in :data:`WEIGHTS`' order
S = layout("DNNPIDState", "n ei e1 y1 u1 u2 delta x o k kp ki kd bi bh")
N_S = len(S)
#: the weights' order in the state, the rates and the gradients
WEIGHTS = ("K", "Kp", "Ki", "Kd", "Bi", "Bh")
ACTIVATIONS = {"hyp": ACT_HYP, "sig": ACT_SIG}
INTEGRALS = {"sum": INTEG_SUM, "printed": INTEG_PRINTED}
KD_LAWS = {"corrected": KD_CORRECTED, "printed": KD_PRINTED}
JACOBIANS = {"ratio": JAC_RATIO, "sign": JAC_SIGN, "one": JAC_ONE}
PAIRINGS = {"causal": PAIR_CAUSAL, "printed": PAIR_PRINTED}


@kernel
def bipolar_sigmoid(x):
    """Eq. 2, (1 - e^-x) / (1 + e^-x), written so that no exponential overflows."""
    if x >= 0.0:
        a = math.exp(-x)
        return (1.0 - a) / (1.0 + a)
    a = math.exp(x)
    return (a - 1.0) / (a + 1.0)


@kernel
def bipolar_sigmoid_slope(x):
    """Eq. 13, 2 e^-x / (1 + e^-x)^2 (even in x: evaluated at -|x|, no overflow)."""
    a = math.exp(-abs(x))
    return 2.0 * a / ((1.0 + a) * (1.0 + a))


@kernel
def logistic(x):
    if x >= 0.0:
        return 1.0 / (1.0 + math.exp(-x))
    a = math.exp(x)
    return a / (1.0 + a)


@kernel
def activation(x, kind):
    """f(x) and f'(x) of the hidden neuron (``ACT_HYP``: Eqs. 2, 13; ``ACT_SIG``: logistic)."""
    if kind == ACT_SIG:
        f = logistic(x)
        return f, f * (1.0 - f)
    return bipolar_sigmoid(x), bipolar_sigmoid_slope(x)


@kernel
def dnn_pid_gradients(k, kp, ki, kd, bi, bh, ep, ei, ed, delta, kind, kd_law):
    """dE/dw of Eqs. 10-12 for w = (K, K_p, K_i, K_d, B_i, B_h) at the inputs (e_p, e_i, e_d)
    and the estimate ``delta`` of dy/du; also x and O = f(x)."""
    x = kp * ep + ki * ei + kd * ed + bi
    o, fp = activation(x, kind)
    c = -delta * k * fp * ep  # dE/dy dy/du du/dO dO/dx, times e_p = dE/dx for x's linear weights
    ekd = ei if kd_law == KD_PRINTED else ed
    return (-ep * delta * o, c * ep, c * ei, c * ekd, c, -delta * ep, x, o)


@kernel
def dnn_pid_step(s, p, frame, u):
    """One period of the DNN-PID (module docstring)."""
    ts = p[P.Ts]
    nu = int(p[P.nu])
    o = int(p[P.output])
    for j in range(nu):
        u[j] = 0.0
    y = frame[F_Y, o]
    ep = frame[F_R, o] - y
    n = s[S.n]
    if n == 0.0:
        s[S.y1] = y
        s[S.e1] = ep
    if int(p[P.integral]) == INTEG_PRINTED:
        ei = ep * ts
    else:
        ei = s[S.ei] + ep * ts
    s[S.ei] = ei
    ed = (ep - s[S.e1]) / ts
    kind = int(p[P.activation])
    x = s[S.kp] * ep + s[S.ki] * ei + s[S.kd] * ed + s[S.bi]
    f, _ = activation(x, kind)
    un = p[P.u0] + s[S.k] * f + s[S.bh]
    un = min(max(un, p[P.u_min]), p[P.u_max])
    # dy/du (Eq. 10) with the guard
    if int(p[P.pairing]) == PAIR_PRINTED:
        du = un - s[S.u1]
        valid = n >= 1.0
    else:
        du = s[S.u1] - s[S.u2]
        valid = n >= 2.0
    delta = s[S.delta]
    mode = int(p[P.jacobian])
    if mode == JAC_ONE:
        delta = 1.0
    elif valid and abs(du) >= p[P.du_eps]:
        dy = y - s[S.y1]
        if mode == JAC_SIGN:
            q = dy * du
            delta = 1.0 if q > 0.0 else (-1.0 if q < 0.0 else 0.0)
        else:
            dmax = p[P.delta_max]
            delta = min(max(dy / du, -dmax), dmax)
    g0, g1, g2, g3, g4, g5, x, f = dnn_pid_gradients(
        s[S.k], s[S.kp], s[S.ki], s[S.kd], s[S.bi], s[S.bh], ep, ei, ed, delta, kind, int(p[P.kd_law])
    )
    s[S.k] -= p[P.eta_k] * g0
    s[S.kp] -= p[P.eta_kp] * g1
    s[S.ki] -= p[P.eta_ki] * g2
    s[S.kd] -= p[P.eta_kd] * g3
    s[S.bi] -= p[P.eta_bi] * g4
    s[S.bh] -= p[P.eta_bh] * g5
    s[S.x] = x
    s[S.o] = f
    s[S.delta] = delta
    s[S.e1] = ep
    s[S.y1] = y
    s[S.u2] = s[S.u1]
    s[S.u1] = un
    s[S.n] = n + 1.0
    u[0] = un


@dataclass(frozen=True)
class DNNPIDParams:
    """Settings of the DNN-PID. **text**: printed in the chapter; **reading**: one way of an
    ambiguous or misprinted passage (docs/ch11.md); **assumed**: not in the text.

    Attributes
    ----------
    activation : str
        ``"hyp"`` (Eq. 2, the bipolar sigmoid; text: DNN-PID-HYP, Fig. 7's "tanh (0)") or
        ``"sig"`` (the logistic: DNN-PID-SIG; reading, the text gives no formula).
    learning : bool
        False: the weights stay at their initial values (the conventional PID).
    eta : float
        Learning rate of every weight (text: Fig. 7's 0.0005, one value for all: reading).
    etas : tuple
        Empty, or six per-weight rates (K, K_p, K_i, K_d, B_i, B_h) instead of ``eta``.
    K0, kp0, ki0, kd0, bi0, bh0 : float
        Initial weights (text, the prose stated twice: G = 0.8, K_p = 0.089, K_i = 0.09,
        K_d = 0.07, B_i = B_h = 0; Fig. 7's vector and the first paragraph differ: readings).
        Gains per output unit (the chapter's degrees).
    integral : str
        ``"sum"`` (e_i accumulates: reading) or ``"printed"`` (Eq. 4 as printed, e_p Ts).
    kd_law : str
        ``"corrected"`` (dE/dK_d with e_d, from Eq. 11) or ``"printed"`` (Eq. 14's e_i).
    jacobian : str
        dy/du estimate: ``"ratio"`` (Eq. 10), ``"sign"`` or ``"one"`` (module docstring).
    pairing : str
        ``"causal"`` (y(k)'s change over u(k-1) - u(k-2): reading) or ``"printed"``.
    du_eps : float
        Assumed: the guard, |du| below it holds the previous estimate.
    delta_max : float
        Assumed: a ratio is clipped to +-delta_max (output units per command unit).
    delta0 : float
        Assumed: the estimate before the first valid ratio (+1: the plant's gain sign).
    u0 : float
        The command's operating point added to K f + B_h (the chapter's 5 V valve centre is
        the pam-arm plant's default; 0 elsewhere).
    output : int
        Index of the plant output the loop regulates (it drives input 0).
    """

    activation: str = param("hyp", choices=tuple(ACTIVATIONS))
    learning: bool = True
    eta: float = param(0.0005, ge=0)
    etas: tuple = param((), ge=0)
    K0: float = param(0.8, "command unit")
    kp0: float = param(0.089)
    ki0: float = param(0.09)
    kd0: float = param(0.07)
    bi0: float = param(0.0)
    bh0: float = param(0.0, "command unit")
    integral: str = param("sum", choices=tuple(INTEGRALS))
    kd_law: str = param("corrected", choices=tuple(KD_LAWS))
    jacobian: str = param("ratio", choices=tuple(JACOBIANS))
    pairing: str = param("causal", choices=tuple(PAIRINGS))
    du_eps: float = param(1e-6, "command unit", gt=0)
    delta_max: float = param(1.0, "output unit per command unit", gt=0)
    delta0: float = param(1.0)
    u0: float = param(0.0, "command unit")
    output: int = param(0, ge=0)

    def __post_init__(self):
        validate(self)
        etas = tuple(float(x) for x in self.etas)
        if len(etas) not in (0, 6):
            raise ValueError(f"etas={self.etas!r}: give none or six rates ({', '.join(WEIGHTS)})")
        object.__setattr__(self, "etas", etas)

    def rates(self) -> tuple:
        """The six learning rates in :data:`WEIGHTS`' order (zeros with learning off)."""
        if not self.learning:
            return (0.0,) * 6
        return self.etas if self.etas else (float(self.eta),) * 6

    def initial_weights(self) -> tuple:
        return (self.K0, self.kp0, self.ki0, self.kd0, self.bi0, self.bh0)


def dnn_pid(params: DNNPIDParams, Ts: float, plant: SystemPlant, name: str = "dnn-pid") -> SystemController:
    """The engine controller of ``params`` on ``plant`` (loop: output ``params.output`` -> input 0)."""
    if not (isinstance(Ts, (int, float)) and math.isfinite(Ts) and Ts > 0):
        raise ValueError(f"Ts={Ts!r}: must be > 0 s")
    if not 0 <= params.output < len(plant.outputs):
        raise ValueError(f"output={params.output!r}: allowed 0..{len(plant.outputs) - 1} ({', '.join(plant.outputs)})")
    rates = dict(zip(("eta_k", "eta_kp", "eta_ki", "eta_kd", "eta_bi", "eta_bh"), params.rates(), strict=True))
    # du_eps, delta_max, delta0, u0 and output from the record; a word as its kernel constant
    p = pack(
        P,
        params,
        Ts=Ts,
        activation=ACTIVATIONS[params.activation],
        integral=INTEGRALS[params.integral],
        kd_law=KD_LAWS[params.kd_law],
        jacobian=JACOBIANS[params.jacobian],
        pairing=PAIRINGS[params.pairing],
        u_min=max(plant.u_min[0], -1e300) if plant.u_min else -1e300,
        u_max=min(plant.u_max[0], 1e300) if plant.u_max else 1e300,
        nu=len(plant.inputs),
        **rates,
    )
    s0 = np.zeros(N_S)
    s0[S.k : S.k + 6] = params.initial_weights()
    s0[S.delta] = params.delta0
    s0[S.u1] = s0[S.u2] = params.u0
    info = {
        "loop": f"{plant.outputs[params.output]} -> {plant.inputs[0]}",
        "activation": params.activation,
        "learning": bool(params.learning),
        "rates": list(params.rates()),
        "initial": dict(zip(WEIGHTS, params.initial_weights())),
        "integral": params.integral,
        "kd_law": params.kd_law,
        "jacobian": params.jacobian,
        "pairing": params.pairing,
        "guard": {"du_eps": params.du_eps, "delta_max": params.delta_max, "delta0": params.delta0},
        "u0": params.u0,
    }
    return SystemController(dnn_pid_step, p, s0, Ts, name=name, info=info)


@register_controller
class DNNPID(ControllerModel):
    name = "dnn-pid"
    summary = (
        "PID whose gains are the weights of a 3-1-1 network tuned online by gradient descent (book ch. 11, Eqs. 1-15)"
    )
    Params = DNNPIDParams

    def build(self, params: DNNPIDParams, plant: SystemPlant, Ts: float) -> SystemController:
        return dnn_pid(params, Ts, plant, name=self.name)
