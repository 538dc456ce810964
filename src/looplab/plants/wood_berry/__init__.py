"""The Wood-Berry binary distillation column (Wood and Berry 1973), a 2x2 plant with four
first-order lags and four dead times: the classic multi-loop PID benchmark.

Time is in minutes. Outputs: overhead and bottoms compositions ``xD``, ``xB`` (mol %);
inputs: reflux and steam flows ``R``, ``S`` (lb/min)::

    [xD]   [ 12.8 e^-s /(16.7 s + 1)   -18.9 e^-3s/(21 s + 1)  ] [R]
    [xB] = [ 6.6 e^-7s /(10.9 s + 1)   -19.4 e^-3s/(14.4 s + 1)] [S]

The default controller is the diagonal PI tuned by Luyben's biggest-log-modulus method
(Luyben 1986, "Simple method for tuning SISO controllers in multivariable systems"):
``kc = (0.375, -0.075)``, ``tau_I = (8.29, 23.6) min``, so ``ki = kc / tau_I``.
"""

from __future__ import annotations

from dataclasses import dataclass

from ...core.params import like
from ...registry import PlantModel, Scenario, register_plant
from .model import CH07_EQ53, WoodBerryParams, wood_berry

__all__ = ["BLT_PI", "CH07_EQ53", "WoodBerry", "WoodBerryCh07", "WoodBerryCh07Params", "WoodBerryParams", "wood_berry"]

#: Luyben's BLT settings (kc, tau_I in min) for the column
BLT_PI = {"kc": (0.375, -0.075), "tau_i": (8.29, 23.6)}


@register_plant
class WoodBerry(PlantModel):
    name = "wood-berry"
    summary = "Wood-Berry distillation column: 2x2, four lags, dead times 1, 3, 7, 3 min (minutes)"
    source = "Wood and Berry 1973; BLT PI settings from Luyben 1986"
    Params = WoodBerryParams

    def system(self, params: WoodBerryParams):
        return wood_berry(params)

    def scenario(self) -> Scenario:
        return Scenario(Ts=1.0, duration=100.0, reference={"xD": 1.0}, substeps=10)

    def controller_defaults(self, controller: str) -> dict:
        if controller in ("pi", "pid"):
            kc, ti = BLT_PI["kc"], BLT_PI["tau_i"]
            return {"kp": kc, "ki": tuple(k / t for k, t in zip(kc, ti))}
        return {}


@dataclass(frozen=True)
class WoodBerryCh07Params(WoodBerryParams):
    """:class:`WoodBerryParams` with the defaults of the book's chapter 7, Eq. 53
    (:data:`CH07_EQ53`): the signs of P12 and P22 changed, k12 = 18.9, k22 = 19.4."""

    k12: float = like(WoodBerryParams, "k12", CH07_EQ53.k12)
    k22: float = like(WoodBerryParams, "k22", CH07_EQ53.k22)
    source: str = CH07_EQ53.source


@register_plant
class WoodBerryCh07(WoodBerry):
    """The chapter-7 column (``tune multiloop --plant wood-berry-ch07``) as a plant of its own:
    its second column is Wood-Berry's times -1 (G_ch07 = G diag(1, -1)), so the BLT PI with
    the second loop's sign changed, K diag(1, -1), closes the same loop as the BLT PI on
    the original column."""

    name = "wood-berry-ch07"
    summary = "Wood-Berry with the signs of P12, P22 changed (book ch. 7, Eq. 53; minutes)"
    source = CH07_EQ53.source
    Params = WoodBerryCh07Params

    def controller_defaults(self, controller: str) -> dict:
        return {k: (v[0], -v[1]) for k, v in super().controller_defaults(controller).items()}
