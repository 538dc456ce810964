"""BSM1, the IWA / COST activated-sludge benchmark (Copp 2002; Alex et al. 2008): five ASM1
reactors (two anoxic, three aerobic), a 10-layer Takacs settler, internal and external
recycle and wastage, under constant, dry, rain or storm influent. Time in days.

``looplab bsm1 steady-state`` prints the open-loop steady state after 200 days of the
constant influent; ``looplab bsm1 simulate --influent dry --control default`` runs the
benchmark's default strategy (PI on S_O,5 by K_La5, PI on S_NO,2 by Q_intr) over the
14-day file from the closed-loop steady state and prints the days 7-14 evaluation.
Cross-checked against ``bsm2-python`` (tests/test_bsm1_reference.py).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from ...controllers.mimo_pi import constant_command, mimo_pi
from ...registry import ControllerModel, PlantModel, Scenario, register_plant
from .model import DISTURBANCES, INPUTS, OUTPUTS, STATES, bsm1_system, effluent, reactor, settler_tss
from .params import (
    ASM1_15C,
    BSM1_LAYOUT,
    CONSTANT_INFLUENT,
    TAKACS_BSM1,
    ASM1Params,
    ConstantInfluent,
    PlantLayout,
    SettlerParams,
)
from .simulate import DefaultControl, open_loop_commands

__all__ = [
    "BSM1",
    "DISTURBANCES",
    "INPUTS",
    "OUTPUTS",
    "STATES",
    "ASM1Params",
    "BSM1Params",
    "ConstantInfluent",
    "DefaultControl",
    "PlantLayout",
    "SettlerParams",
    "bsm1_system",
    "effluent",
    "reactor",
    "settler_tss",
]


@dataclass(frozen=True)
class BSM1Params:
    """The plant's presets (see :mod:`.params` for each one's source and units).

    Attributes
    ----------
    asm1 : ASM1Params
        ASM1 at 15 degC (Alex et al. 2008 Table 2).
    layout : PlantLayout
        Volumes, open-loop K_La, S_O,sat and flows (Alex et al. 2008 Sect. 2).
    settler : SettlerParams
        Takacs settler (Alex et al. 2008 Table 5).
    """

    asm1: ASM1Params = ASM1_15C
    layout: PlantLayout = BSM1_LAYOUT
    settler: SettlerParams = TAKACS_BSM1


@dataclass(frozen=True)
class OpenLoopParams:
    """No settings: the open-loop commands of the plant's layout (K_La 0, 0, 240, 240, 84
    1/d; Q_intr, Q_r, Q_w in m3/d)."""


class OpenLoop(ControllerModel):
    name = "open-loop"
    summary = "BSM1 open loop: the layout's constant K_La and flows"
    Params = OpenLoopParams
    plants = ("bsm1",)

    def build(self, params, plant, Ts):
        return constant_command(open_loop_commands(), len(plant.outputs), Ts)


class Default(ControllerModel):
    name = "default"
    summary = "BSM1 default strategy: PI S_O,5 -> K_La5 (2 g/m3), PI S_NO,2 -> Q_intr (1 g N/m3), anti-windup"
    Params = DefaultControl
    plants = ("bsm1",)

    def build(self, params: DefaultControl, plant, Ts):
        i0 = np.zeros(len(INPUTS))
        i0[4], i0[5] = BSM1_LAYOUT.kla[4], BSM1_LAYOUT.q_intr
        return mimo_pi(params.gains(), Ts, plant.outputs, plant.inputs, integral0=i0, name="default")


@register_plant
class BSM1(PlantModel):
    name = "bsm1"
    summary = "BSM1 activated-sludge benchmark: 5 ASM1 reactors + 10-layer Takacs settler, 145 states (days)"
    source = "Copp 2002; Alex et al. 2008 (IWA BSM1); cross-checked against bsm2-python 0.0.16"
    Params = BSM1Params
    controllers: ClassVar[dict] = {"open-loop": OpenLoop(), "default": Default()}
    default_controller = "open-loop"

    def system(self, params: BSM1Params):
        # start from the open-loop steady state (bsm2-python's initial state needs a
        # 2e-4 d step for its first half day: see simulate.steady_state)
        from .benchmark import open_loop_steady_state

        x0 = open_loop_steady_state() if params == BSM1Params() else None
        return bsm1_system(params.asm1, params.layout, params.settler, x0=x0)

    def scenario(self) -> Scenario:
        """One day of the constant influent (as windows on the disturbance inputs), the
        default strategy's set points, ROS2 at the 30-s period."""
        windows = tuple((0.0, 1e9, v, n) for v, n in zip(CONSTANT_INFLUENT.row(), DISTURBANCES))
        return Scenario(
            Ts=1.0 / 2880.0,
            duration=1.0,
            reference={"r5.S_O": 2.0, "r2.S_NO": 1.0},
            substeps=1,
            integrator="rosenbrock",
            disturbances=windows,
        )

    def scenarios(self) -> dict:
        """The benchmark's 14-day dry and rain files as recorded signals (``looplab simulate
        bsm1 --scenario dry --controller default``; the evaluation of days 7-14 is
        ``looplab bsm1 simulate``'s). From the open-loop steady state."""
        from .influent import influent

        def file_run(kind):
            def make():
                sig, dt = influent(kind)
                return replace(self.scenario(), duration=14.0, disturbances=(), signal=sig, signal_dt=dt)

            return make

        return {"dry": file_run("dry"), "rain": file_run("rain")}
