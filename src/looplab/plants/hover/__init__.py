"""Book chapter 7, Section 6: the two-rotor hovering system (Saeki and Kishi) as a registered
plant, a linear stand-in built from what the chapter says and tagged assumptions
(:mod:`looplab.plants.hover.model`: the chapter prints no model and no data).

Inputs ``e1``, ``e2`` (the commands of Eq. 57, V, limited to +-5 V); outputs yaw ``y1`` and
roll ``y2`` (rad); time in s. The pitch PD of Section 6 is inside the plant. The default
controller is the data controller of Eq. 58. ``looplab simulate hover`` runs a 0.2 rad yaw
step under it; ``looplab reproduce ch07`` runs Section 6's design on it.
"""

from __future__ import annotations

from ...registry import PlantModel, Scenario, register_plant
from .model import EQ58, EQ59, EQ60, EQ60_TEXT, HoverParams, frequency_response, is_stabilising, matrices, state_space

__all__ = [
    "EQ58",
    "EQ59",
    "EQ60",
    "EQ60_TEXT",
    "Hover",
    "HoverParams",
    "frequency_response",
    "hover",
    "is_stabilising",
    "matrices",
    "state_space",
]


def hover(p: HoverParams = HoverParams()):
    """The engine plant (:func:`looplab.plants.lti.from_lti`) of :func:`.model.state_space`."""
    from ..lti import from_lti

    return from_lti(
        state_space(p),
        name="hover",
        inputs=["e1", "e2"],
        outputs=["y1", "y2"],
        u_min=-p.v_limit,
        u_max=p.v_limit,
        units={"time": "s", "y1": "rad", "y2": "rad", "e1": "V", "e2": "V"},
    )


@register_plant
class Hover(PlantModel):
    name = "hover"
    summary = "two-rotor hovering system (book ch. 7, Sect. 6): yaw and roll, pitch PD inside; a linear stand-in, parameters assumed"
    source = "Saeki & Kishi, PID Control, Implementation and Tuning (InTech 2011), ch. 7, Section 6 (no model printed)"
    Params = HoverParams
    default_controller = "pid"

    def system(self, params: HoverParams):
        return hover(params)

    def scenario(self) -> Scenario:
        return Scenario(Ts=0.005, duration=40.0, reference={"y1": 0.2}, substeps=2)

    def controller_defaults(self, controller: str) -> dict:
        if controller == "pid":
            return {"kp": EQ58["k_p"], "ki": EQ58["k_i"], "kd": EQ58["k_d"], "Tf": (EQ58["tf"],) * 2}
        return {}
