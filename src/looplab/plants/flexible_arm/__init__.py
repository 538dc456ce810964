"""The single-link flexible arm of the book's chapter 8 (Mansour et al.) in the registry:
``looplab simulate flexible-arm`` (controller ``mpid``, Eq. 10).

The default run is the chapter's final one (Sect. 6): theta_ref = 24 deg from rest, M_t =
0.5 kg, Kp 600, Kd 400, K_vc 17600, over t_s = 10 s. Control period 1 ms (assumed; the
chapter's Simulink model is continuous, ode45), RK4 with 4 inner steps (the fourth mode with the
hub free is near 81 Hz: h omega ~ 0.13). ``looplab reproduce ch08`` is the study.
"""

from __future__ import annotations

import math
from typing import ClassVar

from ...registry import PlantModel, Scenario, register_plant
from .model import TAGS, FlexibleArmParams, flexible_arm_plant
from .mpid import MPID, MPIDParams, mpid_controller

__all__ = ["TAGS", "TS", "FlexibleArm", "FlexibleArmParams", "MPIDParams", "flexible_arm_plant", "mpid_controller"]

#: the control period, s (assumed)
TS = 0.001
SUBSTEPS = 4
#: the final run's set point, rad (text: 24 deg)
THETA_REF = math.radians(24.0)


@register_plant
class FlexibleArm(PlantModel):
    name = "flexible-arm"
    summary = "single flexible link, hub and tip mass by assumed modes, DC motor (book ch. 8, Eqs. 3-9); s, rad, m, V"
    source = (
        "Mansour, Konno & Uchiyama, 'Neural Network Based Tuning Algorithm for MPID Control' "
        "(ch. 8 of PID Control, Implementation and Tuning, InTech 2011)"
    )
    Params = FlexibleArmParams
    controllers: ClassVar[dict] = {"mpid": MPID()}
    default_controller = "mpid"

    def system(self, params: FlexibleArmParams):
        return flexible_arm_plant(params)

    def scenario(self) -> Scenario:
        return Scenario(Ts=TS, duration=10.0, reference={"theta": THETA_REF}, substeps=SUBSTEPS, integrator="rk4")

    def controller_defaults(self, controller: str) -> dict:
        # the generic PID on theta: the chapter's Kp, Kd per rad (times L = 1 m), no integral
        if controller == "pid":
            return {"kp": (600.0,), "kd": (400.0,)}
        return {}
