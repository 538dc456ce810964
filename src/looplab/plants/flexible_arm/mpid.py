"""The chapter's modified PID (MPID, Eq. 10), bound to the flexible arm::

    u(t) = K_p e_j(t) + K_d e_j'(t) + K_vc g(t) sgn(e_j'(t)) int_0^t g dtau

* ``e_j = L (theta_ref - theta)``: the joint part of the tip error, m (``L`` the plant's);
* ``e_j' = L (theta_ref' - theta')``, with ``theta'`` the frame's rate (the difference of two
  hub-angle readings over the period);
* ``g``: the vibration signal, the tip deflection (``"deflection"``, m; the default reading)
  or the root strain (``"strain"``); its integral by the backward rectangle rule,
  ``I_k = I_{k-1} + Ts g_k``;
* ``sgn``: the sign as printed (``"sign"``; sgn(0) = 0), or ``"tanh"``: ``tanh(e_j' / eps)``,
  a smoothed sign for a loop where the sign would chatter (an option, not a reading of the
  text).

The chapter's units of the gains (Kp in "V rad/m", Kd in "V s rad/m", K_vc in "V s/m^2") are
printed garbled; here ``u`` is in the chapter's volts (the plant's ``k_a`` maps them to the
motor), e_j in m, g in m (or 1) and its integral in m s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core.kernel import kernel
from ...core.layout import entries, layout, pack
from ...core.params import param, validate
from ...engine.frame import F_R, F_RD, F_V, F_Y
from ...engine.system import SystemController, SystemPlant
from ...registry import ControllerModel
from .model import P as ARM

#: the packed parameters: the period, the gains, the plant's link length (e_j = L theta), the
#: output index of g, the smoothed sign's switch and its width
P = layout("MPIDVector", "Ts kp kd kvc length g_out smooth eps")
#: the state: the integral of g
S = layout("MPIDState", "integral_g")
SIGNALS = {"deflection": 1, "strain": 2}  # the plant's output index of g
SIGNS = ("sign", "tanh")


@kernel
def mpid_step(s, p, frame, u):
    """One period of Eq. 10 (module docstring)."""
    g = frame[F_Y, int(p[P.g_out])]
    s[S.integral_g] += p[P.Ts] * g
    e = p[P.length] * (frame[F_R, 0] - frame[F_Y, 0])
    ed = p[P.length] * (frame[F_RD, 0] - frame[F_V, 0])
    if p[P.smooth] > 0.0:
        sg = math.tanh(ed / p[P.eps])
    elif ed > 0.0:
        sg = 1.0
    elif ed < 0.0:
        sg = -1.0
    else:
        sg = 0.0
    u[0] = p[P.kp] * e + p[P.kd] * ed + p[P.kvc] * g * sg * s[S.integral_g]


@dataclass(frozen=True)
class MPIDParams:
    """Eq. 10's settings. Defaults: the chapter's final run (Sect. 6, Figs. 17-19): Kp 600,
    Kd 400 (text), K_vc 17600 (text: the network's optimum there; on our arm the study
    finds its own).

    Attributes
    ----------
    kp : float
        K_p, V per m of e_j.
    kd : float
        K_d, V s per m (>= 0: the chapter's stability condition).
    kvc : float
        K_vc, V per (m of g times m s of its integral).
    signal : str
        ``"deflection"`` or ``"strain"`` (g of Eq. 10).
    sign : str
        ``"sign"`` (as printed) or ``"tanh"`` (smoothed).
    eps : float
        The smoothed sign's width, m/s of e_j'.
    """

    kp: float = param(600.0, "V/m")
    kd: float = param(400.0, "V s/m", ge=0)
    kvc: float = param(17600.0, "V/(m^2 s)", ge=0)
    signal: str = param("deflection", choices=tuple(SIGNALS))
    sign: str = param("sign", choices=SIGNS)
    eps: float = param(1e-3, "m/s", gt=0)

    def __post_init__(self):
        validate(self)


def mpid_controller(params: MPIDParams, plant: SystemPlant, Ts: float) -> SystemController:
    if plant.name != "flexible-arm" or plant.outputs[:3] != ("theta", "delta_tip", "strain"):
        raise ValueError(f"mpid: bound to the flexible-arm plant, got {plant.name!r}")
    p = pack(
        P,
        params,
        Ts=Ts,
        length=plant.params[ARM.L],
        g_out=SIGNALS[params.signal],
        smooth=params.sign == "tanh",
    )
    return SystemController(mpid_step, p, np.zeros(len(S)), Ts, name="mpid", traced=entries(S))


class MPID(ControllerModel):
    name = "mpid"
    summary = "the chapter's modified PID (Eq. 10): Kp e_j + Kd e_j' + K_vc g sgn(e_j') int g"
    Params = MPIDParams
    plants = ("flexible-arm",)

    def build(self, params: MPIDParams, plant: SystemPlant, Ts: float) -> SystemController:
        return mpid_controller(params, plant, Ts)
