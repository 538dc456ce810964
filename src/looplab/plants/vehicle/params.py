"""The parameters of the chapter-3 vehicle, each tagged by where it comes from.

Tags (in each field's ``doc``):

* **text**: printed in the chapter's appendix [B:1590-1620 of the seed text];
* **derived**: computed from printed values (the formula is in the doc);
* **adopted**: taken from a public data set, named; the chapter does not give it. The vehicle
  values are CommonRoad's vehicle 1 (Ford Escort, US DOT data: ``commonroad-vehicle-models``
  ``parameters_vehicle1.py``), the tyre's K_mu from the 155SR13 Calspan data set that the
  chapter's tyre values equal (tungminhphan/traffic-intersection ``tire_data.py``/``car.py``);
* **assumed**: nothing gives it; the value is ours, with the reason.

The chapter's I_z of 3190 kg m^2 is about twice the adopted car's (1539 kg m^2 for a 1226 kg
Ford Escort) for a lighter car (920 kg): kept as printed, a reading the Monte Carlo of
``looplab reproduce ch03`` does not vary (it is text).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core.layout import pack
from ...core.params import param, validate
from .tyre import T

G = 9.81
LB_S2_FT_KG = 14.593902937  # 1 lb s^2/ft (slug) in kg
LB_FT_N_M = 14.593902937  # 1 lb/ft in N/m (the same number: lbf/ft = slug/s^2)
LB_FT_S2_KG_M2 = 1.3558179483  # 1 lb ft s^2 in kg m^2


def _p(default, unit, tag, doc, **bounds):
    return param(default, unit, doc=f"{tag}: {doc}", **bounds)


@dataclass(frozen=True)
class VehicleParams:
    """The 14-DOF vehicle with the 155SR13 Calspan tyre and four pneumatic actuators
    (book ch. 3). SI units unless a field says otherwise (the tyre's own are imperial, as the
    model defines them)."""

    # -- vehicle (appendix) -------------------------------------------------------------
    M: float = _p(920.0, "kg", "text", "total vehicle mass M", gt=0)
    l_f: float = _p(1.34, "m", "text", "CG to front axle", gt=0)
    l_r: float = _p(1.04, "m", "text", "CG to rear axle", gt=0)
    w: float = _p(1.34, "m", "text", "track width (front and rear)", gt=0)
    h_cg: float = _p(0.5, "m", "text", "CG height above ground (c of Eqs. 25-26)", gt=0)
    I_z: float = _p(3190.0, "kg m^2", "text", "yaw inertia (printed 'kg/m^2'; about twice the adopted car's)", gt=0)
    J_w: float = _p(1.2825, "kg m^2", "text", "wheel spin inertia", gt=0)
    I_xx: float = _p(400.0, "kg m^2", "text", "sprung-mass roll inertia: the appendix's 'Ir' read as roll", gt=0)
    K_sf: float = _p(30000.0, "N/m", "text", "suspension spring per front corner", gt=0)
    K_sr: float = _p(30000.0, "N/m", "text", "suspension spring per rear corner", gt=0)
    C_sf: float = _p(750.0, "N s/m", "text", "suspension damper per front corner", ge=0)
    C_sr: float = _p(750.0, "N s/m", "text", "suspension damper per rear corner", ge=0)
    # -- the 155SR13 tyre (appendix, 'RWD radial'), imperial as the model defines them ----
    T_w: float = _p(6.0, "in", "text", "tread width", gt=0)
    T_p: float = _p(24.0, "psi", "text", "inflation pressure", gt=-5)
    F_ZT: float = _p(810.0, "lb", "text", "contact-patch constant of Eq. 28", gt=0)
    C1: float = _p(1.0, "1", "text", "saturation coefficient", gt=0)
    C2: float = _p(0.34, "1", "text", "saturation coefficient", ge=0)
    C3: float = _p(0.57, "1", "text", "saturation coefficient (the sigma^2 term Eq. 27's print drops)", ge=0)
    C4: float = _p(0.32, "1", "text", "saturation coefficient", ge=0)
    A0: float = _p(914.02, "lb/rad", "text", "lateral stiffness constant", ge=0)
    A1: float = _p(12.9, "1/rad", "text", "lateral stiffness constant")
    A2: float = _p(2028.24, "lb", "text", "lateral stiffness constant", gt=0)
    K_a: float = _p(0.05, "1", "text", "contact-patch constant of Eq. 29", ge=0)
    CS_FZ: float = _p(18.7, "1", "text", "longitudinal stiffness per load CS/FZ", gt=0)
    mu0: float = _p(0.85, "1", "text", "nominal friction (0.85 dry, 0.3 wet, 0.1 ice)", gt=0)
    K_mu: float = _p(0.124, "1", "adopted", "friction fall-off of Eq. 36 (155SR13 Calspan set, car.py)", ge=0, lt=1)
    y_gamma: float = _p(0.0, "1/rad", "assumed", "camber gain Y_gamma of Eq. 33 (0: the option off)")
    gamma: float = _p(0.0, "rad", "assumed", "static camber of every wheel")
    # -- what the chapter leaves out -----------------------------------------------------
    m_u: float = _p(
        4.5 * LB_S2_FT_KG / 2.0, "kg", "adopted", "unsprung mass per corner (CommonRoad v1: 4.5 slug per axle)", gt=0
    )
    K_t: float = _p(13000.0 * LB_FT_N_M, "N/m", "adopted", "tyre vertical stiffness (CommonRoad v1: 13000 lb/ft)", gt=0)
    I_yy: float = _p(990.0 * LB_FT_S2_KG_M2, "kg m^2", "adopted", "sprung-mass pitch inertia (CommonRoad v1)", gt=0)
    h_rc: float = _p(
        0.0, "m", "adopted", "roll (= pitch) centre height (CommonRoad v1: 0; Eq. 25's arm is c = h_cg)", ge=0
    )
    R_w: float = _p(
        13 * 0.0254 / 2 + 0.155 * 0.80, "m", "derived", "wheel radius of a 155SR13 (80 series implied): 0.289 m", gt=0
    )
    steering_ratio: float = _p(18.0, "1", "assumed", "steering-wheel to road-wheel ratio (a typical 1990s car)", gt=0)
    tau_p: float = _p(0.05, "s", "assumed", "pneumatic actuator force lag per corner (0: ideal)", ge=0)
    bore: float = _p(0.080, "m", "text", "SDA80x75 cylinder bore (Sect. 5)", gt=0)
    p_supply: float = _p(6e5, "Pa", "assumed", "supply pressure, gauge (the chapter names a 2.5 HP compressor)", gt=0)
    tau_acc: float = _p(0.01, "s", "assumed", "lateral accelerometer's low-pass, 16 Hz (the RMR's a_y)", gt=0)

    def __post_init__(self):
        validate(self)
        if not 4.0 * self.m_u < self.M:
            raise ValueError(f"m_u={self.m_u!r}: four unsprung masses must weigh less than M={self.M!r} kg")
        if not self.h_rc < self.h_cg:
            raise ValueError(f"h_rc={self.h_rc!r}: the roll centre must lie below the CG (h_cg={self.h_cg!r} m)")

    # -- derived values ------------------------------------------------------------------
    @property
    def m_s(self) -> float:
        """Sprung mass, M - 4 m_u (derived)."""
        return self.M - 4.0 * self.m_u

    @property
    def L(self) -> float:
        return self.l_f + self.l_r

    @property
    def b(self) -> float:
        """CG to roll centre, the arm of Eqs. 25 and 42 (h_cg - h_rc)."""
        return self.h_cg - self.h_rc

    @property
    def f_max(self) -> float:
        """Actuator force limit: bore area x supply pressure (SDA80: 5.03e-3 m^2)."""
        return math.pi / 4.0 * self.bore**2 * self.p_supply

    @property
    def static_loads(self) -> tuple:
        """Static normal load per corner (fl, fr, rl, rr), N: M g split by the axle distances."""
        front = self.M * G * self.l_r / (2.0 * self.L)
        rear = self.M * G * self.l_f / (2.0 * self.L)
        return (front, front, rear, rear)

    @property
    def roll_stiffness(self) -> float:
        """Suspension roll stiffness 0.5 w^2 (K_sf + K_sr) per side pair, N m/rad (53.9 kN m/rad)."""
        return 0.5 * self.w**2 * (self.K_sf + self.K_sr)

    def roll_gradient(self) -> float:
        """Steady body roll per lateral acceleration, rad per m/s^2: ``m_s b / (K_eff - m_s g b)``
        with ``K_eff`` each axle's suspension roll stiffness ``0.5 w^2 K_s`` in series with its
        tyres' ``0.5 w^2 K_t``, the axles in parallel."""
        h = 0.5 * self.w**2
        k_eff = sum(1.0 / (1.0 / (h * ks) + 1.0 / (h * self.K_t)) for ks in (self.K_sf, self.K_sr))
        return self.m_s * self.b / (k_eff - self.m_s * G * self.b)

    def tyre_vector(self) -> np.ndarray:
        """The tyre's packed coefficients (:data:`.tyre.T`), each this record's field of that name."""
        return pack(T, self)


def tags() -> dict:
    """``{field: (tag, doc, unit, default)}`` of :class:`VehicleParams`."""
    from dataclasses import fields

    from ...core.params import spec_of

    out = {}
    for f in fields(VehicleParams):
        s = spec_of(f)
        assert s is not None  # every field is declared with param
        tag, _, doc = s.doc.partition(": ")
        out[f.name] = (tag, doc, s.unit, f.default)
    return out
