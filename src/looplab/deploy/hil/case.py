"""What a HIL run needs of a plant and its controller: the general engine's records.

A :class:`RigCase` is the records of one run (:mod:`looplab.engine.system`: the plant, whose
command limits and output limit the host enforces, the controller, the reference, the run,
the sensors and the disturbances) and the :class:`Actuator`: how the one command splits
into the two actuator values a COMMAND frame carries (docs/hil-protocol.md). Any registered
or user plant with one output and one input gives one (:func:`case_for`); the birotor's
split is its Fig. 4 distribution onto two rotors, any other plant's the command itself.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from ...engine.system import Disturbances, Run, Sensors, SystemController, SystemPlant, SystemReference


def single(u: float, u_lowest: float, u_max: float) -> tuple[float, float]:
    """One actuator: the first value is the command, the second 0."""
    return u, 0.0


@dataclass(frozen=True)
class Actuator:
    """``split(u, u_lowest, u_max) -> (u1, u2)``: the two values a COMMAND carries beside
    ``u`` (the rig checks them against its own split); ``u_lowest``: the actuator's floor
    that PARAMS announces (0 where there is none)."""

    split: Callable = single
    u_lowest: float = 0.0


@dataclass(frozen=True)
class RigCase:
    """The records of one HIL run (the general engine's) and how its command is applied.

    ``describe`` and ``parameters`` go to the run's record (``meta["scenario"]`` and
    ``meta["parameters"]``); ``output_word`` names the output in the metrics (``iae_on``)."""

    plant: SystemPlant
    ctrl: SystemController
    ref: SystemReference
    run: Run
    sensors: Sensors = field(default_factory=Sensors)
    dist: Disturbances = field(default_factory=Disturbances)
    actuator: Actuator = field(default_factory=Actuator)
    describe: dict = field(default_factory=dict)
    parameters: dict = field(default_factory=dict)
    output_word: str = "output"

    def __post_init__(self):
        p = self.plant
        if len(p.outputs) != 1 or len(p.inputs) != 1:
            raise ValueError(
                f"plant {p.name}: {len(p.outputs)} output(s) and {len(p.inputs)} input(s); the HIL link "
                "(docs/hil-protocol.md) carries one measurement and one command per period"
            )

    @property
    def records(self) -> tuple:
        return self.plant, self.ctrl, self.ref, self.run, self.sensors, self.dist


def case_for(plant, controller: str | None = None, settings: dict | None = None, scenario: str | None = None):
    """The :class:`RigCase` of a registered plant's name (or a ``PlantModel``, or a plant
    object) under ``controller`` with ``settings`` (``name=value``, as ``looplab simulate``
    takes them) on its scenario ``scenario`` (None: the default one)."""
    from ... import registry as R

    pm = R.as_model(plant)
    cm = R.controller(controller or pm.default_controller, pm)
    p, c, s = R.split_settings(dict(settings or {}), pm, cm, pm.scenario_named(scenario))
    return RigCase(
        *pm.records(p, cm, c, s),
        describe={"plant": pm.name, "controller": cm.name, **R.describe(s)},
        parameters=R.describe(p),
    )
