"""The Wood-Berry column as a python-control transfer matrix with its dead times."""

from __future__ import annotations

from dataclasses import dataclass

from ...core.params import param, validate
from ...engine.system import SystemPlant
from ..lti import from_lti

_GAIN = "mol % per lb/min"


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

    k11: float = param(12.8, _GAIN)
    k12: float = param(-18.9, _GAIN)
    k21: float = param(6.6, _GAIN)
    k22: float = param(-19.4, _GAIN)
    T11: float = param(16.7, "min", gt=0, what="a time constant")
    T12: float = param(21.0, "min", gt=0, what="a time constant")
    T21: float = param(10.9, "min", gt=0, what="a time constant")
    T22: float = param(14.4, "min", gt=0, what="a time constant")
    theta11: float = param(1.0, "min", ge=0, what="a dead time")
    theta12: float = param(3.0, "min", ge=0, what="a dead time")
    theta21: float = param(7.0, "min", ge=0, what="a dead time")
    theta22: float = param(3.0, "min", ge=0, what="a dead time")
    source: str = "Wood and Berry 1973"

    def __post_init__(self):
        validate(self)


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
