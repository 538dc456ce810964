"""The proportional hydraulic system of the book's chapter 10 (Pratumsuwan &
Thongchaisuratkrul, Table 3) in the registry: ``looplab simulate hydraulic-cylinder``.

The default run: the potentiometer's set point stepped from 3 V to 7 V (60 -> 140 mm), 5 ms
control period (assumed: the chapter does not give its LabVIEW loop's), RK4 with 20 inner
steps (0.25 ms). The oil spring's lightly damped mode (omega_h ~ 1.6e3 rad/s) is what sets the
step; the engine's convergence check passes at it for both models (error ~1e-6 V, order 4 on
the linear model), while ROS2 (``integrator="rosenbrock"``), whose L-stable damping of that
mode converges slowly, needs far more steps for the same error
(tests/test_ch10_plant.py). ``looplab reproduce ch10`` compares the chapter's controllers.
"""

from __future__ import annotations

from ...registry import PlantModel, Scenario, register_plant
from .model import MODELS, HydraulicCylinderParams, hydraulic_cylinder_plant

__all__ = ["MODELS", "TS", "HydraulicCylinder", "HydraulicCylinderParams", "hydraulic_cylinder_plant"]

#: the control period, s (assumed)
TS = 0.005
#: the chapter's reported gains (Sect. 4): K_P (V/V); K_I and K_D are not printed (assumed below)
KP = 5.6


@register_plant
class HydraulicCylinder(PlantModel):
    name = "hydraulic-cylinder"
    summary = "proportional valve and 16/10 mm cylinder with a dead zone (book ch. 10, Eqs. 1-7, Table 3); s, V"
    source = (
        "Pratumsuwan & Thongchaisuratkrul, 'Pre-compensation for a hybrid fuzzy PID control of a "
        "proportional hydraulic system', ch. 10 of PID Control, Implementation and Tuning (InTech 2011)"
    )
    Params = HydraulicCylinderParams
    default_controller = "pid"

    def system(self, params: HydraulicCylinderParams):
        return hydraulic_cylinder_plant(params)

    def scenario(self) -> Scenario:
        return Scenario(Ts=TS, duration=3.0, reference={"y_pot": 7.0}, substeps=20, integrator="rk4")

    def controller_defaults(self, controller: str) -> dict:
        # the generic PID in its per-second gains: the chapter's K_P, an assumed small K_I
        if controller in ("pi", "pid"):
            return {"kp": (KP,), "ki": (1.0,)}
        return {}
