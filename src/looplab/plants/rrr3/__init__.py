"""The redundant planar 3-RRR parallel robot of the book's chapter 2 (Trujano, Garrido &
Soria) under the saturated-integral visual PID: ``looplab simulate rrr3``.

- :mod:`.kinematics`: FK by the circumcentre, IK on 8 branches, S, H, W, Wdot (Eqs. 4-14);
- :mod:`.dynamics`: per-leg 2-link models projected through W (Eqs. 24-28);
- :mod:`.camera`: the pinhole camera (Eqs. 30-37);
- :mod:`.controller`: the visual PID (Eqs. 40-44) and its parameters, numpy;
- :mod:`.sim`: the rig's multirate loop in numpy (0.5 / 5 / 15 ms, 5 ms vision delay);
- :mod:`.engine`: the plant and the controller as engine kernels (this registration);
- :mod:`.stability`: workspace, singularities, conditions (47)-(48).

The default run: the text's square waves (16 px; 0.2 Hz in x, 0.4 Hz in y) about the image
of the base centroid, 0.5 ms master period, RK4, 1 px image and encoder-count quantisation.
``looplab reproduce ch02`` is the study.
"""

from __future__ import annotations

from typing import ClassVar

from ...registry import ControllerModel, PlantModel, Scenario, register_plant
from .controller import VisualPIDParams
from .engine import OUTPUTS, rrr3_plant, visual_pid
from .params import Rrr3Params

__all__ = ["OUTPUTS", "Rrr3", "Rrr3Params", "VisualPIDParams", "rrr3_plant", "square_schedule", "visual_pid"]

#: the master period, s (text)
TS = 0.0005


def square_schedule(centre: float, amp: float, freq: float, until: float) -> list:
    """A square wave ``centre +- amp`` of ``freq`` Hz (+ first) as ``[(t, level), ...]`` steps."""
    half = 0.5 / freq
    n = int(until / half) + 1
    return [(k * half, centre + (amp if k % 2 == 0 else -amp)) for k in range(n)]


class VisualPID(ControllerModel):
    name = "visual-pid"
    summary = "saturated-integral visual PID with pseudo-inverse allocation (book ch. 2, Eqs. 42-44), multirate"
    Params = VisualPIDParams
    plants = ("rrr3",)

    def build(self, params: VisualPIDParams, plant, Ts: float):
        return visual_pid(params, plant, Ts, name=self.name)


@register_plant
class Rrr3(PlantModel):
    name = "rrr3"
    summary = "redundant planar 3-RRR parallel robot, camera and encoders (book ch. 2, Eqs. 4-37); s, m, px, V"
    source = (
        "Trujano, Garrido & Soria, 'Stable visual PID control of redundant planar parallel robots', "
        "ch. 2 of PID Control, Implementation and Tuning (InTech 2011)"
    )
    Params = Rrr3Params
    controllers: ClassVar[dict] = {"visual-pid": VisualPID()}
    default_controller = "visual-pid"

    def analysis_controller(self, controller, cparams, scenario: Scenario):
        """For ``looplab analyze``: the visual PID reading the camera and S every period (its
        latches and period counter are no LTI model); the 5 ms output delay stays."""
        if controller.name == "visual-pid":
            return visual_pid(cparams, rrr3_plant(Rrr3Params()), scenario.Ts, name=controller.name, single_rate=True)
        return None

    def system(self, params: Rrr3Params):
        return rrr3_plant(params)

    def scenario(self) -> Scenario:
        p = Rrr3Params()
        enc = p.encoder_step
        return Scenario(
            Ts=TS,
            duration=10.0,
            reference={
                "xi": square_schedule(p.cx, 16.0, 0.2, 60.0),
                "yi": square_schedule(p.cy, 16.0, 0.4, 60.0),
            },
            substeps=1,
            integrator="rk4",
            quantization=(p.pixel_quantum, p.pixel_quantum, enc, enc, enc) + (0.0,) * 6,
        )
