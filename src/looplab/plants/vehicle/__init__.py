"""The 14-DOF vehicle of book ch. 3 (Hudha, Ahmad, Kadir, Jamaluddin: PID with roll-moment
rejection for a pneumatically actuated active roll control) in the registry:
``looplab simulate vehicle --scenario step-steer --controller pid-rmr``.

Inputs: the four actuator force commands ``u_fl, u_fr, u_rl, u_rr`` (N, up on the body,
limited to the SDA80 cylinder's force at the assumed supply pressure); disturbance: the
steering-wheel angle ``delta_sw`` (rad, > 0 left), the scenario's recorded signal
(:mod:`.manoeuvres`); the speed is the scenario's initial state ``v_x`` (m/s; ``--set
scenario.x0.v_x=20`` runs a manoeuvre at 72 km/h); outputs heave ``Z_s``, roll ``phi``,
pitch ``theta``, the accelerometer's ``a_y``, the body's vertical acceleration ``Z_s_ddot``,
yaw rate ``r`` and roll rate ``phi_dot``. Time in s. Model: :mod:`.model`; tyre: :mod:`.tyre`;
parameters and their sources: :mod:`.params`; controllers: :mod:`.arc`.

Controllers bound to it: ``passive`` (no actuator force), ``pid-arc`` (heave and roll PIDs
through the decoupling of Eq. 41) and ``pid-rmr`` (the same with the roll-moment rejection of
Eqs. 42-48). The control period 0.01 s is the chapter's step; RK4 with two inner steps (the
engine has no Heun: ``looplab reproduce ch03`` runs the chapter's Heun at 0.01 s beside it, and
the engine's convergence check).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar

from ...registry import ControllerModel, PlantModel, Scenario, register_plant
from .arc import ARCParams, ARCRMRParams, arc_controller
from .manoeuvres import DT, DURATION, signal, speed
from .model import vehicle_plant
from .params import VehicleParams

__all__ = ["SUBSTEPS", "TS", "Vehicle", "VehicleParams", "vehicle_plant"]

TS = 0.01
#: RK4 steps per period: 5 ms (the wheel-spin modes, ~ -220 1/s at 50 km/h, and the
#: accelerometer's lag make one 10 ms step inaccurate: a_y off by 1.4 m/s^2; at two the
#: four plotted signals change by < 1e-4 of their peaks from 2 to 8 steps)
SUBSTEPS = 2


@dataclass(frozen=True)
class PassiveParams:
    """No settings: every actuator force 0 (the passive suspension)."""


class Passive(ControllerModel):
    name = "passive"
    summary = "the passive vehicle: no actuator force"
    Params = PassiveParams
    plants = ("vehicle",)

    def build(self, params, plant, Ts):
        from ...controllers.mimo_pi import constant_command

        return constant_command([0.0] * len(plant.inputs), len(plant.outputs), Ts, name="passive")


class PIDARC(ControllerModel):
    name = "pid-arc"
    summary = "heave and roll PIDs through the decoupling of Eq. 41 (book ch. 3 gains)"
    Params = ARCParams
    plants = ("vehicle",)

    def build(self, params, plant, Ts):
        return arc_controller(params, plant, Ts)


class PIDRMR(ControllerModel):
    name = "pid-rmr"
    summary = "PID ARC with the roll-moment rejection on a_y (Eqs. 42-48; rmr=literal: 2 M_r as printed)"
    Params = ARCRMRParams
    plants = ("vehicle",)

    def build(self, params, plant, Ts):
        return arc_controller(params, plant, Ts)


@register_plant
class Vehicle(PlantModel):
    name = "vehicle"
    summary = "14-DOF ride + handling vehicle, Calspan tyre, 4 pneumatic actuators (book ch. 3); s, N, rad"
    source = (
        "Hudha, Ahmad, Kadir & Jamaluddin, 'PID controller with roll moment rejection for pneumatically actuated "
        "active roll control suspension system', ch. 3 of PID Control, Implementation and Tuning (InTech 2011)"
    )
    Params = VehicleParams
    controllers: ClassVar[dict] = {"passive": Passive(), "pid-arc": PIDARC(), "pid-rmr": PIDRMR()}
    default_controller = "pid-rmr"

    def system(self, params: VehicleParams):
        return vehicle_plant(params)

    def scenario(self) -> Scenario:
        """The step steer (the chapter's first manoeuvre)."""
        return self._manoeuvre("step-steer")

    def scenarios(self) -> dict:
        return {"step-steer": lambda: self._manoeuvre("step-steer"), "dlc": lambda: self._manoeuvre("dlc")}

    @staticmethod
    def _manoeuvre(kind: str) -> Scenario:
        return Scenario(
            Ts=TS,
            duration=DURATION,
            reference={"Z_s": 0.0, "phi": 0.0},
            substeps=SUBSTEPS,
            integrator="rk4",
            signal=signal(kind),
            signal_dt=DT,
            x0={"v_x": speed(kind)},
        )


def with_manoeuvre(scenario: Scenario, kind: str, duration: float | None = None) -> Scenario:
    """``scenario`` driven by manoeuvre ``kind`` over ``duration`` s, at its speed."""
    d = scenario.duration if duration is None else duration
    return replace(scenario, duration=d, signal=signal(kind, d), signal_dt=DT, x0={**scenario.x0, "v_x": speed(kind)})
