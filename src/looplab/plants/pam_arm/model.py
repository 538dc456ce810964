"""An antagonistic pair of pneumatic artificial muscles on one joint: the surrogate of the
book's chapter 11 rig (Anh & Nam; two Festo MAS-10-N-220 muscles, an MPYE-5-1/8HF-710B
proportional valve, 4 bar, a 0.1 deg encoder, 0.5-2 kg loads). The chapter gives no plant
model; every number here is tagged in :data:`SOURCES` (text / derived / adopted / assumed).

States ``theta`` (rad), ``omega`` (rad/s), ``P1``, ``P2`` (kPa, gauge)::

    dP = dp_per_volt (u - u_center)                   the valve's voltage around its 5 V centre
    P1* = clip(p0 + dP, 0, supply), P2* = clip(p0 - dP, 0, supply)
    dP_i/dt = (P_i* - P_i) / tau_p                    the valve and muscle volume as one lag (assumed)
    x1 = x0 + r theta, x2 = x0 - r theta              contractions, mm (muscle 1 pulls theta up)
    F_i = muscle_force(P_i, x_i, xdot_i, scale)       three-element model (pam_arm.muscle)
    J domega/dt = r (F1 - F2) - m_g g sin(theta) - b_v omega - tau_c tanh(omega / w_eps) - tau_L

with ``J = m_link l^2 / 3 + payload l^2`` and ``m_g = m_link / 2 + payload`` times ``l``: the link
hangs in the vertical plane at theta = 0 with the payload at its tip (assumed). The output is
the angle in degrees (the chapter's unit); the scenario quantises it to the encoder's 0.1 deg.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core.kernel import kernel
from ...core.layout import layout, pack
from ...core.params import param, validate
from ...engine.system import SystemPlant
from .muscle import F_CE_0, F_CE_1, muscle_force

#: the 10 mm Festo muscle's force at 400 kPa (adopted: Agile-and-Adaptive-Robotics/Bipedal_Robot
#: Code/Matlab/Functions/festo2.m, as the sources note reads it), N
F10_AT_400 = 630.0
#: derived: the Serres fit's F_ce at 400 kPa (1208.6 N) scaled down to it
MUSCLE_SCALE = F10_AT_400 / (F_CE_0 + F_CE_1 * 400.0)
RAD = math.pi / 180.0

#: the packed parameters: :class:`PamArmParams`'s fields by name, with the joint's inertia and
#: gravity arm (its properties) in place of the link and payload they come from
P = layout(
    "PamArmVector", "supply p0 u_center dp_per_volt tau_p muscle_scale x0 r inertia gravity_arm g b_v tau_c w_eps"
)
N_PAR = len(P)


@kernel
def pam_deriv(x, uc, w, p, dx):
    """The joint and both muscles (module docstring); x = [theta, omega, P1, P2]."""
    dp = p[P.dp_per_volt] * (uc[0] - p[P.u_center])
    p1c = min(max(p[P.p0] + dp, 0.0), p[P.supply])
    p2c = min(max(p[P.p0] - dp, 0.0), p[P.supply])
    dx[2] = (p1c - x[2]) / p[P.tau_p]
    dx[3] = (p2c - x[3]) / p[P.tau_p]
    r_mm = 1000.0 * p[P.r]
    x1 = p[P.x0] + r_mm * x[0]
    x2 = p[P.x0] - r_mm * x[0]
    v1 = r_mm * x[1]
    f1 = muscle_force(x[2], x1, v1, p[P.muscle_scale])
    f2 = muscle_force(x[3], x2, -v1, p[P.muscle_scale])
    tau = p[P.r] * (f1 - f2) - p[P.gravity_arm] * p[P.g] * math.sin(x[0])
    tau -= p[P.b_v] * x[1] + p[P.tau_c] * math.tanh(x[1] / p[P.w_eps]) + w[0]
    dx[0] = x[1]
    dx[1] = tau / p[P.inertia]


@kernel
def pam_output(x, uc, p, y):
    y[0] = x[0] * (180.0 / math.pi)


#: each parameter's origin: "text" (the chapter), "adopted" (a public source, named),
#: "derived" (computed from those), "assumed" (not in any source; docs/ch11.md says why)
SOURCES = {
    "supply": "text: operating pressure 4 bar",
    "p0": "assumed: u = 5 V inflates both muscles to P0 (text), read as half the supply",
    "u_center": "text: initial control voltage u_0 = 5 V",
    "u_max": "assumed: the MPYE valve's 0-10 V command",
    "dp_per_volt": "assumed: the full 0-10 V swing spans 0 to the supply on each muscle",
    "tau_p": "assumed: valve and muscle volume as one first-order lag",
    "muscle_scale": "derived: 630 N (adopted, festo2.m, 10 mm muscle) / F_ce(400 kPa) = 1208.6 N (Serres 2009)",
    "x0": "assumed: each muscle's contraction at theta = 0 (of the 10 mm, 220 mm muscle's ~37 mm stroke, adopted)",
    "r": "assumed: the joint's pulley radius",
    "link_length": "assumed",
    "link_mass": "assumed",
    "payload": "text: external load 0.5 kg to 2 kg",
    "g": "assumed: the joint moves in the vertical plane (0: horizontal)",
    "b_v": "assumed: the joint's viscous friction",
    "tau_c": "assumed: the joint's Coulomb friction",
    "w_eps": "assumed: the Coulomb sign's smoothing",
    "theta0": "assumed: the joint starts at rest at this angle",
}


@dataclass(frozen=True)
class PamArmParams:
    """The surrogate rig; each field's origin is in :data:`SOURCES` (and its ``doc``).

    The muscle's fits (K, B, F_ce of pressure) are Serres et al. 2009's, adopted in
    :mod:`looplab.plants.pam_arm.muscle`, all scaled by ``muscle_scale``.
    """

    supply: float = param(400.0, "kPa", gt=0, doc=SOURCES["supply"])
    p0: float = param(200.0, "kPa", ge=0, doc=SOURCES["p0"])
    u_center: float = param(5.0, "V", doc=SOURCES["u_center"])
    u_max: float = param(10.0, "V", gt=0, doc=SOURCES["u_max"])
    dp_per_volt: float = param(40.0, "kPa/V", gt=0, doc=SOURCES["dp_per_volt"])
    tau_p: float = param(0.05, "s", gt=0, doc=SOURCES["tau_p"])
    muscle_scale: float = param(MUSCLE_SCALE, "1", gt=0, doc=SOURCES["muscle_scale"])
    x0: float = param(15.0, "mm", ge=0, doc=SOURCES["x0"])
    r: float = param(0.02, "m", gt=0, doc=SOURCES["r"])
    link_length: float = param(0.3, "m", gt=0, doc=SOURCES["link_length"])
    link_mass: float = param(0.3, "kg", ge=0, doc=SOURCES["link_mass"])
    payload: float = param(0.5, "kg", ge=0, doc=SOURCES["payload"])
    g: float = param(9.81, "m/s^2", ge=0, doc=SOURCES["g"])
    b_v: float = param(0.05, "N m s/rad", ge=0, doc=SOURCES["b_v"])
    tau_c: float = param(0.1, "N m", ge=0, doc=SOURCES["tau_c"])
    w_eps: float = param(0.01, "rad/s", gt=0, doc=SOURCES["w_eps"])
    theta0: float = param(0.0, "deg", doc=SOURCES["theta0"])

    def __post_init__(self):
        validate(self)
        if not self.p0 <= self.supply:
            raise ValueError(f"p0={self.p0!r}: must be <= supply={self.supply!r} kPa")
        if self.link_mass + self.payload <= 0.0:
            raise ValueError(f"payload={self.payload!r}: the link and payload need a mass > 0 kg")

    @property
    def inertia(self) -> float:
        """J about the joint, kg m^2 (a uniform link and a point payload at its tip)."""
        L = self.link_length
        return self.link_mass * L * L / 3.0 + self.payload * L * L

    @property
    def gravity_arm(self) -> float:
        """m_g: the mass moment m_link l/2 + payload l, kg m."""
        return (self.link_mass / 2.0 + self.payload) * self.link_length

    def packed(self) -> np.ndarray:
        return pack(P, self, inertia=self.inertia, gravity_arm=self.gravity_arm)


def pam_arm_plant(params: PamArmParams = PamArmParams()) -> SystemPlant:
    """The engine plant: input ``u`` (valve voltage, V), output ``theta`` (deg), disturbance
    ``tau_L`` (a load torque against theta, N m)."""
    return SystemPlant(
        pam_deriv,
        pam_output,
        params.packed(),
        np.array([params.theta0 * RAD, 0.0, params.p0, params.p0]),
        states=("theta_rad", "omega", "P1", "P2"),
        inputs=("u",),
        outputs=("theta",),
        disturbances=("tau_L",),
        u_min=(0.0,),
        u_max=(params.u_max,),
        y_limit=(90.0,),
        units={"time": "s", "theta": "deg", "u": "V", "tau_L": "N m", "omega": "rad/s", "P1": "kPa", "P2": "kPa"},
        name="pam-arm",
    )
