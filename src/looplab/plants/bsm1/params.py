"""BSM1 parameters as named, frozen presets.

Sources
-------
* ``ASM1_15C`` (:class:`ASM1Params`): Alex et al. (2008), *Benchmark Simulation Model no. 1
  (BSM1)*, IWA Taskgroup report, Table 2 (ASM1 kinetic and stoichiometric parameters at
  15 degC); identical to Copp (2002), *The COST Simulation Benchmark*, Table 2.2, and to
  ``bsm2_python.bsm2.init.asm1init_bsm1`` (version 0.0.16).
* ``BSM1_LAYOUT`` (:class:`PlantLayout`): Alex et al. (2008) Sect. 2 (volumes 2 x 1000 m3
  anoxic, 3 x 1333 m3 aerobic; open-loop KLa 0, 0, 240, 240, 84 1/d; S_O,sat 8 g/m3;
  Q_intr = 3 Q_in0 = 55338 m3/d, Q_r = Q_in0 = 18446 m3/d, Q_w = 385 m3/d).
* ``TAKACS_BSM1`` (:class:`SettlerParams`): Alex et al. (2008) Table 5 (Takacs et al. 1991
  double-exponential settling velocity; 10 layers, feed at layer 5 from the top, area
  1500 m2, height 4 m).
* ``CONSTANT_INFLUENT`` (:class:`ConstantInfluent`): Alex et al. (2008) Table 6 (flow
  weighted average dry-weather influent).

Units: concentrations g/m3 (= mg/l; COD, N or O2 as named), flows m3/d, time d.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from ...core.params import param, validate

#: the 13 ASM1 components in the order of Henze et al. (1987) / BSM1
COMPONENTS = ("S_I", "S_S", "X_I", "X_S", "X_BH", "X_BA", "X_P", "S_O", "S_NO", "S_NH", "S_ND", "X_ND", "S_ALK")
#: the particulate components (they settle; the solubles do not)
PARTICULATES = ("X_I", "X_S", "X_BH", "X_BA", "X_P", "X_ND")
#: the components the settler carries per layer (the solubles, then TSS)
SETTLER_COMPONENTS = ("S_I", "S_S", "S_O", "S_NO", "S_NH", "S_ND", "S_ALK", "TSS")


def _check_finite(obj, positive: tuple = (), nonneg: tuple = ()):
    for f in fields(obj):
        v = getattr(obj, f.name)
        if isinstance(v, str):
            continue
        if isinstance(v, tuple):
            vals = v
        else:
            vals = (v,)
        for x in vals:
            if not (isinstance(x, (int, float)) and math.isfinite(x)):
                raise ValueError(f"{f.name}={v!r}: must be a finite number")
            if f.name in positive and not x > 0:
                raise ValueError(f"{f.name}={v!r}: must be > 0")
            if f.name in nonneg and x < 0:
                raise ValueError(f"{f.name}={v!r}: must be >= 0")


@dataclass(frozen=True)
class ASM1Params:
    """ASM1 kinetic and stoichiometric parameters (Henze et al. 1987) at 15 degC.

    Attributes
    ----------
    mu_H : float
        Maximum heterotrophic growth rate, 1/d.
    K_S : float
        Substrate half-saturation coefficient, g COD/m3.
    K_OH : float
        Oxygen half-saturation coefficient of heterotrophs, g O2/m3.
    K_NO : float
        Nitrate half-saturation coefficient of denitrifying heterotrophs, g N/m3.
    b_H : float
        Heterotrophic decay rate, 1/d.
    mu_A : float
        Maximum autotrophic growth rate, 1/d.
    K_NH : float
        Ammonia half-saturation coefficient of autotrophs, g N/m3.
    K_OA : float
        Oxygen half-saturation coefficient of autotrophs, g O2/m3.
    b_A : float
        Autotrophic decay rate, 1/d.
    eta_g : float
        Anoxic growth correction factor, 1.
    k_a : float
        Ammonification rate, m3/(g COD d).
    k_h : float
        Maximum specific hydrolysis rate, g X_S/(g X_BH COD d).
    K_X : float
        Half-saturation coefficient of hydrolysis, g X_S/(g X_BH COD).
    eta_h : float
        Anoxic hydrolysis correction factor, 1.
    Y_H : float
        Heterotrophic yield, g X_BH COD/(g COD oxidised).
    Y_A : float
        Autotrophic yield, g X_BA COD/(g N oxidised).
    f_P : float
        Fraction of biomass yielding particulate products, 1.
    i_XB : float
        Mass N per mass COD in biomass, g N/g COD.
    i_XP : float
        Mass N per mass COD in products from biomass, g N/g COD.
    cod_to_tss : float
        TSS per particulate COD (X_I, X_S, X_BH, X_BA, X_P), g SS/g COD.
    """

    mu_H: float = param(4.0, "1/d", ge=0)
    K_S: float = param(10.0, "g COD/m3", gt=0)
    K_OH: float = param(0.2, "g O2/m3", gt=0)
    K_NO: float = param(0.5, "g N/m3", gt=0)
    b_H: float = param(0.3, "1/d", ge=0)
    mu_A: float = param(0.5, "1/d", ge=0)
    K_NH: float = param(1.0, "g N/m3", gt=0)
    K_OA: float = param(0.4, "g O2/m3", gt=0)
    b_A: float = param(0.05, "1/d", ge=0)
    eta_g: float = param(0.8, "1", ge=0)
    k_a: float = param(0.05, "m3/(g COD d)", ge=0)
    k_h: float = param(3.0, "g X_S/(g X_BH COD d)", ge=0)
    K_X: float = param(0.1, "g X_S/(g X_BH COD)", gt=0)
    eta_h: float = param(0.8, "1", ge=0)
    Y_H: float = param(0.67, "g X_BH COD/(g COD)", gt=0)
    Y_A: float = param(0.24, "g X_BA COD/(g N)", gt=0)
    f_P: float = param(0.08, "1", ge=0, le=1)
    i_XB: float = param(0.08, "g N/g COD", ge=0)
    i_XP: float = param(0.06, "g N/g COD", ge=0)
    cod_to_tss: float = param(0.75, "g SS/g COD", gt=0)
    source: str = "Alex et al. 2008 (BSM1) Table 2, 15 degC"

    def __post_init__(self):
        validate(self)

    def vector(self) -> tuple:
        return tuple(float(getattr(self, f.name)) for f in fields(self) if f.name != "source")


@dataclass(frozen=True)
class PlantLayout:
    """Reactor volumes, oxygen transfer and the fixed flows of BSM1.

    Attributes
    ----------
    volumes : tuple of 5 float
        Reactor volumes, m3 (two anoxic, three aerobic).
    kla : tuple of 5 float
        Open-loop oxygen transfer coefficients K_La, 1/d.
    so_sat : float
        Oxygen saturation concentration, g O2/m3 (15 degC).
    q_intr : float
        Internal recycle flow (reactor 5 to reactor 1), m3/d.
    q_r : float
        External (return sludge) recycle flow, m3/d.
    q_w : float
        Wastage flow from the settler underflow, m3/d.
    """

    volumes: tuple = param((1000.0, 1000.0, 1333.0, 1333.0, 1333.0), "m3", gt=0)
    kla: tuple = param((0.0, 0.0, 240.0, 240.0, 84.0), "1/d", ge=0)
    so_sat: float = param(8.0, "g O2/m3", gt=0)
    q_intr: float = param(55338.0, "m3/d", ge=0)
    q_r: float = param(18446.0, "m3/d", ge=0)
    q_w: float = param(385.0, "m3/d", ge=0)
    source: str = "Alex et al. 2008 (BSM1) Sect. 2"

    def __post_init__(self):
        validate(self)
        if len(self.volumes) != 5 or len(self.kla) != 5:
            raise ValueError(f"volumes={self.volumes!r}, kla={self.kla!r}: need 5 values each (one per reactor)")


@dataclass(frozen=True)
class SettlerParams:
    """The 10-layer secondary settler (Takacs et al. 1991).

    Attributes
    ----------
    v0_max : float
        Maximum settling velocity, m/d.
    v0 : float
        Maximum Vesilind settling velocity, m/d.
    r_h : float
        Hindered-zone settling parameter, m3/g SS.
    r_p : float
        Flocculant-zone settling parameter, m3/g SS.
    f_ns : float
        Non-settleable fraction, 1.
    X_t : float
        Threshold concentration, g SS/m3.
    area : float
        Surface area, m2.
    height : float
        Height, m.
    feed_layer : int
        Feed layer counted from the top (1..10).
    """

    v0_max: float = param(250.0, "m/d", gt=0)
    v0: float = param(474.0, "m/d", gt=0)
    r_h: float = param(0.000576, "m3/g SS", gt=0)
    r_p: float = param(0.00286, "m3/g SS", gt=0)
    f_ns: float = param(0.00228, "1", ge=0)
    X_t: float = param(3000.0, "g SS/m3", gt=0)
    area: float = param(1500.0, "m2", gt=0)
    height: float = param(4.0, "m", gt=0)
    feed_layer: int = param(5, ge=1, le=10)
    source: str = "Alex et al. 2008 (BSM1) Table 5; Takacs et al. 1991"

    def __post_init__(self):
        validate(self)
        if not (isinstance(self.feed_layer, int) and 1 <= self.feed_layer <= 10):
            raise ValueError(f"feed_layer={self.feed_layer!r}: must be a whole number from 1 to 10")


@dataclass(frozen=True)
class ConstantInfluent:
    """The BSM1 constant influent (g/m3 and m3/d), Alex et al. (2008) Table 6."""

    S_I: float = 30.0
    S_S: float = 69.5
    X_I: float = 51.2
    X_S: float = 202.32
    X_BH: float = 28.17
    X_BA: float = 0.0
    X_P: float = 0.0
    S_O: float = 0.0
    S_NO: float = 0.0
    S_NH: float = 31.56
    S_ND: float = 6.95
    X_ND: float = 10.59
    S_ALK: float = 7.0
    Q: float = 18446.0
    source: str = "Alex et al. 2008 (BSM1) Table 6"

    def __post_init__(self):
        _check_finite(self, nonneg=tuple(f.name for f in fields(self)))
        if not self.Q > 0:
            raise ValueError(f"Q={self.Q!r}: the influent flow must be > 0 m3/d")

    def row(self) -> tuple:
        return tuple(float(getattr(self, c)) for c in (*COMPONENTS, "Q"))


ASM1_15C = ASM1Params()
BSM1_LAYOUT = PlantLayout()
TAKACS_BSM1 = SettlerParams()
CONSTANT_INFLUENT = ConstantInfluent()
