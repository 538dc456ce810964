"""The PID family of the registry's generic controllers (they work on any registered plant).
Other generic controllers register themselves in their own modules of this package; the
registry finds them (:func:`looplab.registry.load_all`)."""

from __future__ import annotations

from dataclasses import dataclass

from ..core.params import param, validate
from ..engine.system import SystemController, SystemPlant
from ..registry import ControllerModel, register_controller
from .multiloop_pid import MultiLoopPID, multiloop_pid


@dataclass(frozen=True)
class PIDParams:
    """Multi-loop PID gains, one value per loop (a single value applies to every loop).

    Attributes
    ----------
    kp : tuple
        Proportional gains, command units per output unit.
    ki : tuple
        Integral gains, command units per output unit and time unit.
    kd : tuple
        Derivative gains, command units times time unit per output unit.
    Tf : tuple
        Derivative filter time constants, time unit.
    b : tuple
        Set-point weights of the proportional term.
    pairing : tuple
        Output index of each loop (loop i drives input i); empty: output i.
    """

    kp: tuple = param((1.0,))
    ki: tuple = param((0.0,))
    kd: tuple = param((0.0,))
    Tf: tuple = param((0.0,), "time unit", ge=0)
    b: tuple = param((1.0,))
    pairing: tuple = param(())  # output indices: checked against the plant in build

    def __post_init__(self):
        validate(self)


@register_controller
class PID(ControllerModel):
    name = "pid"
    summary = "multi-loop PID: one PID per output-input pair, filtered derivative on the measurement, anti-windup"
    Params = PIDParams

    def build(self, params: PIDParams, plant: SystemPlant, Ts: float) -> SystemController:
        g = MultiLoopPID(
            kp=params.kp, ki=params.ki, kd=params.kd, Tf=params.Tf, b=params.b, pairing=params.pairing or None
        )
        return multiloop_pid(g, Ts, plant.outputs, plant.inputs, plant.u_min, plant.u_max, name=self.name)


@register_controller
class PI(PID):
    name = "pi"
    summary = "multi-loop PI (the PID with kd = 0)"

    def build(self, params: PIDParams, plant: SystemPlant, Ts: float) -> SystemController:
        if any(v != 0.0 for v in params.kd):
            raise ValueError(f"kd={list(params.kd)!r}: the PI has no derivative term (use --controller pid)")
        return super().build(params, plant, Ts)
