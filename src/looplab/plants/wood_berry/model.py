"""The Wood-Berry column as a python-control transfer matrix with its dead times."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from ...engine.system import SystemPlant
from ..lti import from_lti


@dataclass(frozen=True)
class WoodBerryParams:
    """Gains (mol % per lb/min), time constants and dead times (min) of the four elements
    ``G_ij`` (output i = xD, xB; input j = R, S). Defaults: Wood and Berry (1973).

    Attributes
    ----------
    k11, k12, k21, k22 : float
        Gains of G_ij, mol % per lb/min.
    T11, T12, T21, T22 : float
        Time constants of G_ij, min (> 0).
    theta11, theta12, theta21, theta22 : float
        Dead times of G_ij, min (>= 0).
    source : str
        Where the numbers come from.
    """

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


#: Saeki and Kishi's Section-5 plant (book chapter 7, Eq. 53): Wood-Berry with the signs of
#: the (1,2) and (2,2) elements changed "so that the plant may be stabilized by positive
#: K_I(1) and K_I(2)". The printed P21 is garbled by OCR ("6/0.1 e^-7s"); read here as
#: Wood and Berry's 6.6 e^-7s/(10.9 s + 1). The defaults above stay the original column.
CH07_EQ53 = WoodBerryParams(
    k12=18.9, k22=19.4, source="book ch. 7 Eq. 53 (Wood-Berry, signs of P12, P22 changed; P21 = 6.6e^-7s/(10.9s+1))"
)


def wood_berry(p: WoodBerryParams = WoodBerryParams()) -> SystemPlant:
    import control

    num = [[[p.k11], [p.k12]], [[p.k21], [p.k22]]]
    den = [[[p.T11, 1.0], [p.T12, 1.0]], [[p.T21, 1.0], [p.T22, 1.0]]]
    G = control.tf(num, den, inputs=["R", "S"], outputs=["xD", "xB"], name="wood-berry")
    units = {"time": "min", "xD": "mol %", "xB": "mol %", "R": "lb/min", "S": "lb/min"}
    return from_lti(G, io_delay=[[p.theta11, p.theta12], [p.theta21, p.theta22]], name="wood-berry", units=units)
