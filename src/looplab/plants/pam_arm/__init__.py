"""The pneumatic-muscle arm of the book's chapter 11 (Anh & Nam) in the registry:
``looplab simulate pam-arm`` (a surrogate: the chapter gives no plant model; model.SOURCES
tags every number).

The default run: a 10 deg set point from rest with the 0.5 kg payload, 10 ms control period
(Fig. 7's step size 0.01), RK4 with 10 inner steps, the encoder's 0.1 deg quantisation, under
the DNN-PID-HYP with dy/du taken as +1 (the study's default reading). ``looplab reproduce ch11`` runs the chapter's references and payloads.
"""

from __future__ import annotations

from ...registry import PlantModel, Scenario, register_plant
from .model import MUSCLE_SCALE, SOURCES, PamArmParams, pam_arm_plant

__all__ = ["ENCODER", "MUSCLE_SCALE", "SOURCES", "TS", "PamArm", "PamArmParams", "pam_arm_plant"]

#: the control period, s (text: Fig. 7's step size 0.01)
TS = 0.01
#: the encoder's resolution, deg (text: METRONIX H40-8-3600ZO, 0.1 deg)
ENCODER = 0.1
#: the DNN-PID's guard on this plant where the ratio is asked for (``--set jacobian=ratio``; assumed,
#: docs/ch11.md): a one-period ratio dy/du clipped to +-DELTA_MAX deg/V (the static gain is ~12 deg/V
#: at 0.5 kg; one 10 ms period sees a small part of it)
DELTA_MAX = 1.0


@register_plant
class PamArm(PlantModel):
    name = "pam-arm"
    summary = "antagonistic pneumatic-muscle joint, Serres three-element muscles, 0.5-2 kg payload (book ch. 11 surrogate); s, deg, V"
    source = (
        "Anh & Nam, 'A new approach of the online tuning gain scheduling nonlinear PID controller using "
        "neural network', ch. 11 of PID Control, Implementation and Tuning (InTech 2011); muscle fits: "
        "Serres et al. 2009"
    )
    Params = PamArmParams
    default_controller = "dnn-pid"

    def system(self, params: PamArmParams):
        return pam_arm_plant(params)

    def scenario(self) -> Scenario:
        return Scenario(
            Ts=TS, duration=10.0, reference={"theta": 10.0}, substeps=10, integrator="rk4", quantization=ENCODER
        )

    def controller_defaults(self, controller: str) -> dict:
        # the valve's 5 V centre (text) is the DNN-PID's operating point here; dy/du as the gain's
        # sign, +1 (ch11's default reading: one period's ratio answers the arm's motion, docs/ch11.md)
        if controller == "dnn-pid":
            return {"u0": 5.0, "jacobian": "one", "delta_max": DELTA_MAX}
        return {}
