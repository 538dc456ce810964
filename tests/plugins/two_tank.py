"""A plant defined outside the package: two coupled tanks (Torricelli outflows), registered
from this file with ``looplab --plugin tests/plugins/two_tank.py`` or LOOPLAB_PLUGINS."""

import math
from dataclasses import dataclass

from looplab.plants.function import from_function
from looplab.registry import PlantModel, Scenario, register_plant


def tanks(x, u, a1=0.5, a2=0.4, area=15.0, g=981.0):
    """Levels h1, h2 (cm) of two tanks in series fed by the pump flow u (cm^3/s)."""
    q1 = a1 * math.sqrt(2.0 * g * max(x[0], 0.0))
    q2 = a2 * math.sqrt(2.0 * g * max(x[1], 0.0))
    return ((u[0] - q1) / area, (q1 - q2) / area)


@dataclass(frozen=True)
class TankParams:
    """Outlet areas a1, a2 (cm^2), tank area (cm^2), g (cm/s^2)."""

    a1: float = 0.5
    a2: float = 0.4
    area: float = 15.0
    g: float = 981.0


@register_plant
class TwoTank(PlantModel):
    name = "two-tank"
    summary = "two tanks in series (a test plugin)"
    Params = TankParams

    def system(self, p):
        return from_function(
            tanks,
            states=("h1", "h2"),
            inputs=("q",),
            outputs=("h2",),
            x0=(10.0, 10.0),
            u_min=(0.0,),
            u_max=(200.0,),
            input_delay=0.3,
            a1=p.a1,
            a2=p.a2,
            area=p.area,
            g=p.g,
            units={"h1": "cm", "h2": "cm", "q": "cm^3/s"},
        )

    def scenario(self):
        return Scenario(Ts=0.5, duration=200.0, reference={"h2": 15.0}, substeps=5)

    def controller_defaults(self, controller):
        return {"kp": (5.0,), "ki": (0.5,)}
