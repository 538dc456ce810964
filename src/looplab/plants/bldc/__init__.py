"""The brushless DC motor of the book's chapter 4 (Song & Liu) in the registry: ``bldc``,
the discrete ARX model the chapter simulates (Eq. 25), ``bldc-ss``, the phase model
of Eq. 10 with a documented parameter set (the Control Tutorials motor), and ``bldc-eq10``,
Eq. 10 with the chapter's own motor: the parameters whose semi-implicit Euler form is Eq. 25
(:mod:`.model`).

``looplab simulate bldc --controller nnpid`` runs Fig. 18's case: a 10 rad/s step under
the BP-network PID (its gains scaled as the study's default reading, :data:`NNPID_GAIN_SCALE`); ``looplab reproduce ch04`` compares it with the C-PID.
"""

from __future__ import annotations

from dataclasses import dataclass

from ...controllers import fpid as _fpid  # noqa: F401  (registers fpid, cpid)
from ...controllers import nnpid as _nnpid  # noqa: F401  (registers nnpid)
from ...core.params import like
from ...registry import PlantModel, Scenario, register_plant
from .model import ARXParams, StateSpaceParams, arx_plant, chapter_motor, semi_implicit_euler, state_space_plant

__all__ = [
    "BLDC",
    "FIG18",
    "NNPID_GAIN_SCALE",
    "ARXParams",
    "BLDCChapterMotor",
    "BLDCStateSpace",
    "ChapterMotorParams",
    "StateSpaceParams",
    "arx_plant",
    "chapter_motor",
    "semi_implicit_euler",
    "state_space_plant",
]

_CH = chapter_motor()

#: Fig. 18's run: a 10 rad/s step, no load; 300 samples
FIG18 = {"omega_ref": 10.0, "samples": 300}
#: the NN-PID's output gains scaled by (Kp, Ki, Kd) factors: the ch04 study's default reading
#: ("scaled gains"). The literal gains in (0, 1) start near 0.5, and on Eq. 25 a P controller
#: alone is stable only for Kp < 0.43, so the literal reading diverges in a few samples (it
#: stays a reading of the study and a setting: ``--set controller.gain_scale=1,1,1``)
NNPID_GAIN_SCALE = (0.2, 0.05, 0.1)


def _nnpid_defaults(controller: str) -> dict:
    return {"gain_scale": NNPID_GAIN_SCALE} if controller == "nnpid" else {}


@register_plant
class BLDC(PlantModel):
    name = "bldc"
    summary = "brushless DC motor, the chapter's discrete ARX model (book ch. 4, Eq. 25); rad/s, 1 ms samples"
    source = "Song & Liu, ch. 4 of PID Control, Implementation and Tuning (InTech 2011), Eq. 25"
    Params = ARXParams
    default_controller = "nnpid"

    def system(self, params: ARXParams):
        return arx_plant(params)

    def scenario(self) -> Scenario:
        ts = ARXParams().sample_time
        return Scenario(Ts=ts, duration=FIG18["samples"] * ts, reference={"omega": FIG18["omega_ref"]}, substeps=1)

    def controller_defaults(self, controller: str) -> dict:
        return _nnpid_defaults(controller)


@register_plant
class BLDCStateSpace(PlantModel):
    name = "bldc-ss"
    summary = "brushless DC motor phase model (book ch. 4, Eq. 10; Control Tutorials motor values); s, rad/s"
    source = "Eq. 10 of ch. 4; values: Control Tutorials for MATLAB and Simulink, DC Motor Speed"
    Params = StateSpaceParams
    default_controller = "cpid"

    def system(self, params: StateSpaceParams):
        return state_space_plant(params)

    def scenario(self) -> Scenario:
        return Scenario(Ts=0.01, duration=5.0, reference={"omega": 1.0}, substeps=10)

    def controller_defaults(self, controller: str) -> dict:
        if controller == "cpid":
            return {"kp0": 100.0, "ki0": 200.0, "kd0": 10.0}  # the tutorial's PID
        return {}


@dataclass(frozen=True)
class ChapterMotorParams(StateSpaceParams):
    """Eq. 10's parameters with the chapter's motor as defaults (:func:`.model.chapter_motor`:
    Eq. 25 is their semi-implicit Euler form at 1 ms; k_v = k_t, B/J = 10 1/s and L = 1 mH
    assumed). Units as :class:`StateSpaceParams`."""

    R: float = like(StateSpaceParams, "R", _CH.R)
    L: float = like(StateSpaceParams, "L", _CH.L)
    kv: float = like(StateSpaceParams, "kv", _CH.kv)
    kt: float = like(StateSpaceParams, "kt", _CH.kt)
    J: float = like(StateSpaceParams, "J", _CH.J)
    B: float = like(StateSpaceParams, "B", _CH.B)


@register_plant
class BLDCChapterMotor(PlantModel):
    name = "bldc-eq10"
    summary = "brushless DC motor phase model (book ch. 4, Eq. 10) with the chapter's motor (Eq. 25 its Euler form)"
    source = "Eq. 10 of ch. 4; values: the parameters whose semi-implicit Euler form at 1 ms is Eq. 25"
    Params = ChapterMotorParams
    default_controller = "nnpid"

    def system(self, params: ChapterMotorParams):
        return state_space_plant(params)

    def scenario(self) -> Scenario:
        ts = ARXParams().sample_time
        return Scenario(Ts=ts, duration=FIG18["samples"] * ts, reference={"omega": FIG18["omega_ref"]}, substeps=10)

    def controller_defaults(self, controller: str) -> dict:
        return _nnpid_defaults(controller)
