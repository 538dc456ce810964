"""The DC motor of docs/rig.md ("Any plant: the DC motor"): armature voltage V in, shaft
speed omega out, a 20 ms input delay (the drive's PWM and its filter). A plant defined
outside the package, registered from this file with ``--plugin tests/plugins/dc_motor.py``;
``tests/test_rig_any_plant.py`` runs the whole rig workflow on it."""

import math
from dataclasses import dataclass

from looplab.plants.function import from_function
from looplab.registry import PlantModel, Scenario, register_plant


def motor(x, u, J=0.001, b=0.01, K=0.05, R=1.0, L=0.01):
    """Speed omega (rad/s) and current i (A) under the armature voltage u[0] (V): J the
    inertia (kg m^2), b the viscous friction (N m s), K the torque and back-emf constant
    (N m/A = V s), R and L the armature's resistance (ohm) and inductance (H)."""
    omega, i = x[0], x[1]
    return ((K * i - b * omega) / J, (u[0] - R * i - K * omega) / L)


@dataclass(frozen=True)
class MotorParams:
    """J (kg m^2), b (N m s), K (V s), R (ohm), L (H); delay, the input's dead time (s)."""

    J: float = 0.001
    b: float = 0.01
    K: float = 0.05
    R: float = 1.0
    L: float = 0.01
    delay: float = 0.02

    def __post_init__(self):
        for name in ("J", "K", "R", "L"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name}={v!r}: must be a finite number > 0")


@register_plant
class DCMotor(PlantModel):
    name = "dc-motor"
    summary = "a DC motor's speed under its armature voltage, 20 ms input delay (the rig docs' example)"
    Params = MotorParams

    def system(self, p):
        return from_function(
            motor,
            states=("omega", "i"),
            inputs=("V",),
            outputs=("omega",),
            u_min=(-12.0,),
            u_max=(12.0,),
            input_delay=(p.delay,),
            J=p.J,
            b=p.b,
            K=p.K,
            R=p.R,
            L=p.L,
            name="dc-motor",
            units={"time": "s", "omega": "rad/s", "i": "A", "V": "V"},
        )

    def scenario(self):
        return Scenario(Ts=0.01, duration=1.5, reference={"omega": 10.0}, substeps=5)

    def controller_defaults(self, controller):
        # tuned gains of the generic PI/PID only: other controllers keep their own defaults
        return {"kp": (0.4,), "ki": (5.0,)} if controller in ("pi", "pid") else {}
