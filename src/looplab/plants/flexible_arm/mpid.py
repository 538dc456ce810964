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
from ...core.params import param, validate
from ...engine.frame import F_R, F_RD, F_V, F_Y
from ...engine.system import SystemController, SystemPlant
from ...registry import ControllerModel
from .model import P_L

P_TS, P_KP, P_KD, P_KVC, P_LEN, P_G, P_SMOOTH, P_EPS = range(8)
S_INT = 0
SIGNALS = {"deflection": 1, "strain": 2}  # the plant's output index of g
SIGNS = ("sign", "tanh")


@kernel
def mpid_step(s, p, frame, u):
    """One period of Eq. 10 (module docstring)."""
    g = frame[F_Y, int(p[P_G])]
    s[S_INT] += p[P_TS] * g
    e = p[P_LEN] * (frame[F_R, 0] - frame[F_Y, 0])
    ed = p[P_LEN] * (frame[F_RD, 0] - frame[F_V, 0])
    if p[P_SMOOTH] > 0.0:
        sg = math.tanh(ed / p[P_EPS])
    elif ed > 0.0:
        sg = 1.0
    elif ed < 0.0:
        sg = -1.0
    else:
        sg = 0.0
    u[0] = p[P_KP] * e + p[P_KD] * ed + p[P_KVC] * g * sg * s[S_INT]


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
    p = np.zeros(8)
    p[P_TS], p[P_KP], p[P_KD], p[P_KVC] = Ts, params.kp, params.kd, params.kvc
    p[P_LEN] = plant.params[P_L]
    p[P_G] = SIGNALS[params.signal]
    p[P_SMOOTH] = 1.0 if params.sign == "tanh" else 0.0
    p[P_EPS] = params.eps
    return SystemController(mpid_step, p, np.zeros(1), Ts, name="mpid", traced=("integral_g",))


class MPID(ControllerModel):
    name = "mpid"
    summary = "the chapter's modified PID (Eq. 10): Kp e_j + Kd e_j' + K_vc g sgn(e_j') int g"
    Params = MPIDParams
    plants = ("flexible-arm",)

    def build(self, params: MPIDParams, plant: SystemPlant, Ts: float) -> SystemController:
        return mpid_controller(params, plant, Ts)
