"""The hydraulic 6-DOF Gough-Stewart platform of the book's chapter 5 (Yang, Han, Peter &
Huang): Table 1's geometry and masses, IK (Eq. 1), the leg Jacobian, Newton-Raphson FK (Eq. 3),
the 13-body dynamics (Eq. 8, Appendices A-B), the hydraulic legs (Eqs. 9-15), the classical PID
and the PDGC (Eqs. 16-22). ``looplab reproduce ch05`` is the study; docs/ch05.md the record.

In the registry as ``stewart``: the platform with **ideal force legs** (inputs the six leg
forces, N; outputs the six leg lengths, m), so that ``looplab simulate stewart`` runs the
generic multi-loop PID on the legs. The default run: a 20 mm heave step of the legs' set points
from rest at home (the legs start pushing nothing: the PID catches the platform), 1 ms period
(Sect. 4), RK4 with 2 inner steps.
"""

from __future__ import annotations

import math

from ...registry import PlantModel, Scenario, register_plant
from .control import PDGC, JointPID, JointPIDParams, PDGCParams
from .dynamics import Dynamics
from .engine_plant import LEGS, force_leg_plant
from .hydraulics import HydraulicLegParams
from .kinematics import Geometry
from .params import StewartParams
from .simulate import simulate

__all__ = [
    "PDGC",
    "Dynamics",
    "Geometry",
    "HydraulicLegParams",
    "JointPID",
    "JointPIDParams",
    "PDGCParams",
    "Stewart",
    "StewartParams",
    "force_leg_plant",
    "heave_lengths",
    "simulate",
]

#: the force legs' PID gains (assumed: a ~3 Hz heave mode, well damped, the integral at 0.5 s
#: so that the default run recovers the gravity sag within it), per leg
FORCE_KP, FORCE_KI, FORCE_KD = 2.5e5, 5e5, 5e4


def heave_lengths(heave: float, p: StewartParams = StewartParams()) -> float:
    """Every leg's length at a pure heave ``heave`` m (the legs alike)."""
    g = Geometry(p)
    return math.sqrt(g.horizontal**2 + (g.h0 + heave) ** 2)


@register_plant
class Stewart(PlantModel):
    name = "stewart"
    summary = "6-DOF Gough-Stewart platform, 13 bodies, ideal force legs (book ch. 5, Table 1); s, m, N"
    source = (
        "Yang, Han, Peter & Huang, 'PID control with gravity compensation for hydraulic 6-DOF parallel "
        "manipulator', ch. 5 of PID Control, Implementation and Tuning (InTech 2011)"
    )
    Params = StewartParams
    default_controller = "pid"

    def system(self, params: StewartParams):
        return force_leg_plant(params)

    def scenario(self) -> Scenario:
        level = heave_lengths(0.02)
        return Scenario(Ts=1e-3, duration=3.0, reference={n: level for n in LEGS}, substeps=2, integrator="rk4")

    def controller_defaults(self, controller: str) -> dict:
        if controller == "pid":
            return {"kp": (FORCE_KP,) * 6, "ki": (FORCE_KI,) * 6, "kd": (FORCE_KD,) * 6}
        if controller == "pi":
            return {"kp": (FORCE_KP,) * 6, "ki": (FORCE_KI,) * 6}
        return {}
