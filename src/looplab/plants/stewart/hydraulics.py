"""The hydraulic legs of chapter 5 (Eqs. 9-15): a symmetric servo valve on a symmetric
(double-rod) cylinder per leg, built from :mod:`looplab.plants.fluid_power` (chapter 10's
valve-cylinder kernels).

Per leg ``i`` the valve's spool ``x`` (normalised to [-1, 1]; the chapter's ``i = K_0 x_v``,
Eq. 19, so the command is the current over its rated value) feeds the two chambers through
four square-root edges (Eq. 9 edge by edge: ``C_d w / sqrt(rho) = C_v / sqrt(2)`` of
:func:`~looplab.plants.fluid_power.valve_flow_a`); the chambers' pressures follow the bulk
modulus with the piston's motion and the leakage ``C_te`` across the piston (Eq. 10 chamber
by chamber); the leg's force is ``A (p_A - p_B)`` less the friction (Eqs. 11-14: viscous
``B_c ldot``; Coulomb and static friction 0 by default, as the chapter's design assumes).
The piston sits at ``y = l - l_min`` in a travel of ``2 stroke``.

**Every value here is assumed** (the chapter prints none; docs/ch05.md): the supply and the
bulk modulus from the teaching set the sources note names (MF2007 ex6.m: 20 MPa, 2 GPa); the
area sized so that the home load pressure is about a quarter of the supply; the valve sized
by its no-load leg speed; the friction so that the legs' oil-spring modes are damped.

The linearised coefficients of Eqs. 16-20 (``K_q``, ``K_c``) are those of
:func:`~looplab.plants.fluid_power.critical_flow_coefficients` at the home load pressure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core.params import param, validate
from ..fluid_power import (
    chamber_rate_a,
    chamber_rate_b,
    critical_flow_coefficients,
    friction_force,
    natural_frequency,
    valve_flow_a,
    valve_flow_b,
)


@dataclass(frozen=True)
class HydraulicLegParams:
    """One leg's valve and cylinder (all six alike). Every value assumed (module docstring)."""

    ps: float = param(20e6, "Pa", gt=0, doc="adopted (MF2007 ex6.m): supply pressure 20 MPa")
    pt: float = param(0.0, "Pa", ge=0, doc="assumed: tank pressure")
    beta: float = param(2e9, "Pa", gt=0, doc="adopted (MF2007 ex6.m): bulk modulus E of Eq. 10")
    area: float = param(1.2e-3, "m^2", gt=0, doc="assumed: piston area A (home load pressure ~ ps/4)")
    v_max: float = param(0.3, "m/s", gt=0, doc="assumed: no-load leg speed at full spool (sizes C_v)")
    lap: float = param(0.0, "1", gt=-1, lt=1, doc="assumed: spool lap (0: critically lapped)")
    line_volume: float = param(1e-4, "m^3", gt=0, doc="assumed: oil between valve and each chamber")
    C_te: float = param(2e-12, "m^3/(s Pa)", ge=0, doc="assumed: leakage across the piston (Eq. 10)")
    B_c: float = param(3e4, "N s/m", ge=0, doc="assumed: viscous friction (Eq. 13)")
    f_c0: float = param(0.0, "N", ge=0, doc="assumed: Coulomb friction (Eq. 14; 0 as the design assumes)")
    f_s0: float = param(0.0, "N", ge=0, doc="assumed: breakaway force (Eq. 15; 0)")
    v_s: float = param(0.01, "m/s", gt=0, doc="assumed: Stribeck velocity (only with f_s0 > 0)")
    v_eps: float = param(1e-3, "m/s", gt=0, doc="assumed: smoothing of the friction's sign")
    dp_lin: float = param(1e4, "Pa", ge=0, doc="assumed: the orifice law's smoothing below 0.1 bar")

    def __post_init__(self):
        validate(self)
        if not self.pt < self.ps:
            raise ValueError(f"pt={self.pt!r}: must be < ps={self.ps!r} Pa")

    @property
    def cv(self) -> float:
        """derived: an edge's coefficient, m^3/s per sqrt(Pa): ``v_max A`` at no load (each edge
        dropping ``(ps - pt) / 2``) with the spool full open (``1 + lap``)."""
        return self.v_max * self.area / ((1.0 + self.lap) * math.sqrt((self.ps - self.pt) / 2.0))

    def coefficients(self, p_load: float, travel: float, mass: float) -> dict:
        """Eqs. 16-20's linear coefficients: ``K_q`` at load pressure ``p_load``, ``K_c`` of the
        spool at null (0 for a critically lapped valve, Merritt's ideal critical centre), the
        spool ``x_hold`` that holds ``p_load`` against the leakage, the total volume ``V_t`` of a
        centred piston, and ``omega_h`` for a leg mass ``mass``."""
        kq, _ = critical_flow_coefficients(self.cv, 1.0, self.ps - self.pt, p_load, self.lap)
        kc = 0.0
        if self.lap > 0:
            _, kc = critical_flow_coefficients(self.cv, 0.0, self.ps - self.pt, 0.0, self.lap)
        vt = self.area * travel + 2.0 * self.line_volume
        half = vt / 2.0
        return {
            "Kq": kq,
            "Kc": kc,
            "Ctp": self.C_te,
            "Vt": vt,
            "x_hold": self.C_te * p_load / kq,
            "omega_h": natural_frequency(self.beta, mass, self.area, self.area, half, half),
        }


def leg_rates(hp: HydraulicLegParams, spool, y, v, pa, pb, travel, dpa, dpb, force):
    """The six legs' pressure rates (into ``dpa``, ``dpb``) and forces (into ``force``): Eqs. 9-15
    through the fluid-power kernels. ``spool`` (6,) in [-1, 1]; ``y`` the pistons' positions in
    ``[0, travel]``; ``v`` the legs' speeds."""
    a = hp.area
    vol0 = hp.line_volume
    cv = hp.cv
    for i in range(6):
        qa = valve_flow_a(spool[i], hp.lap, cv, hp.ps, hp.pt, pa[i], hp.dp_lin)
        qb = valve_flow_b(spool[i], hp.lap, cv, hp.ps, hp.pt, pb[i], hp.dp_lin)
        dpa[i] = chamber_rate_a(y[i], v[i], pa[i], pb[i], qa, a, vol0, hp.beta, hp.C_te)
        dpb[i] = chamber_rate_b(y[i], v[i], pa[i], pb[i], qb, a, vol0, travel, hp.beta, hp.C_te)
        force[i] = a * (pa[i] - pb[i]) - friction_force(v[i], hp.B_c, hp.f_c0, hp.f_s0, hp.v_s, hp.v_eps)


def hold_pressures(hp: HydraulicLegParams, force) -> tuple[np.ndarray, np.ndarray]:
    """Chamber pressures that give the leg forces ``force`` at rest with the two edges'
    drops equal (a centred, critically lapped spool): ``p_A + p_B = ps + pt``."""
    pl = np.asarray(force, dtype=float) / hp.area
    mid = 0.5 * (hp.ps + hp.pt)
    return mid + 0.5 * pl, mid - 0.5 * pl
