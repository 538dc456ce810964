"""The Wood-Berry column as a python-control transfer matrix with its dead times."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from ...engine.system import SystemPlant
from ..lti import from_lti


@dataclass(frozen=True)
class WoodBerryParams:
    """Gains (mol % per lb/min), time constants and dead times (min) of the four elements
    ``G_ij`` (output i = xD, xB; input j = R, S). Defaults: Wood and Berry (1973)."""

    k11: float = 12.8
    k12: float = -18.9
    k21: float = 6.6
    k22: float = -19.4
    T11: float = 16.7
    T12: float = 21.0
    T21: float = 10.9
    T22: float = 14.4
    theta11: float = 1.0
    theta12: float = 3.0
    theta21: float = 7.0
    theta22: float = 3.0
    source: str = "Wood and Berry 1973"

    def __post_init__(self):
        for f in fields(self):
            if f.name == "source":
                continue
            v = getattr(self, f.name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ValueError(f"{f.name}={v!r}: must be a finite number")
            if f.name[0] == "T" and v <= 0:
                raise ValueError(f"{f.name}={v!r}: a time constant must be > 0 min")
            if f.name.startswith("theta") and v < 0:
                raise ValueError(f"{f.name}={v!r}: a dead time must be >= 0 min")


def wood_berry(p: WoodBerryParams = WoodBerryParams()) -> SystemPlant:
    import control

    num = [[[p.k11], [p.k12]], [[p.k21], [p.k22]]]
    den = [[[p.T11, 1.0], [p.T12, 1.0]], [[p.T21, 1.0], [p.T22, 1.0]]]
    G = control.tf(num, den, inputs=["R", "S"], outputs=["xD", "xB"], name="wood-berry")
    units = {"time": "min", "xD": "mol %", "xB": "mol %", "R": "lb/min", "S": "lb/min"}
    return from_lti(G, io_delay=[[p.theta11, p.theta12], [p.theta21, p.theta22]], name="wood-berry", units=units)
