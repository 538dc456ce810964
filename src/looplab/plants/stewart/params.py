"""The Gough-Stewart platform of the book's chapter 5 (Yang, Han, Peter & Huang, HIT): its
parameters, each tagged by where it comes from.

Tags (the ``doc`` of each field starts with one):

- **text**: printed in the chapter (Table 1, Sect. 4);
- **adopted**: taken from a named public source (the legs: the MathWorks SimMechanics Stewart
  platform case study, steel legs whose radii are kept and whose lengths are scaled to
  ``l0``; the numbers only);
- **assumed**: the chapter gives nothing and no source was found; a plausible value, said so;
- **derived**: computed from the others (properties, not fields).

**Joint layout (assumed; the chapter's Fig. 1 is lost).** The usual paired layout: the lower
joints in three pairs centred at 0, 120 and 240 deg on the circle of radius ``R_d``, the two
joints of a pair ``d_d`` apart (a chord); the upper joints in three pairs centred at 60, 180
and 300 deg on ``R_u``, ``d_u`` apart. Each lower joint is tied to the nearer upper joint of
the neighbouring upper pair. The base frame {L} has its origin at the platform's reference
point at home (the centre of the upper joints' circle), so that {B} and {L} coincide at
``q = 0`` as the chapter says; the lower joints then lie at ``z = -h0``, ``h0`` the neutral
height that makes every leg ``l0`` long (1.6388 m). ``z`` is up; gravity is ``(0, 0, -g)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...core.params import param, validate


@dataclass(frozen=True)
class StewartParams:
    """Table 1 of the chapter, the assumed joint layout, and the legs (module docstring).

    The platform's centre of mass is at the reference point (assumed: Table 1 gives the
    inertia about the platform's "symmetrical axis system"). ``mass_scale`` multiplies the
    platform's mass and inertia (1.12: the +12 % payload test of Fig. 8; the controllers keep
    the nominal model)."""

    l0: float = param(1.830, "m", gt=0, doc="text (Table 1): initial (home) leg length")
    stroke: float = param(0.37, "m", gt=0, doc="text (Table 1): stroke +-0.37 m about l0")
    d_u: float = param(0.260, "m", gt=0, doc="text (Table 1): upper joint spacing (chord of a pair)")
    d_d: float = param(0.450, "m", gt=0, doc="text (Table 1): lower joint spacing (chord of a pair)")
    R_u: float = param(0.560, "m", gt=0, doc="text (Table 1): upper joint radius")
    R_d: float = param(1.200, "m", gt=0, doc="text (Table 1): lower joint radius")
    m_p: float = param(2940.0, "kg", gt=0, doc="text (Table 1): mass of upper platform and payload")
    I_xx: float = param(217.37, "kg m^2", gt=0, doc="text (Table 1): platform and payload inertia about x")
    I_yy: float = param(217.37, "kg m^2", gt=0, doc="text (Table 1): platform and payload inertia about y")
    I_zz: float = param(266.75, "kg m^2", gt=0, doc="text (Table 1): platform and payload inertia about z")
    mass_scale: float = param(1.0, "1", gt=0, doc="assumed: payload factor on m_p and I_p (1.12 in Fig. 8)")
    lower_centre_deg: float = param(0.0, "deg", doc="assumed: angle of the first lower pair's centre")
    upper_centre_deg: float = param(60.0, "deg", doc="assumed: angle of the first upper pair's centre")
    g: float = param(9.81, "m/s^2", ge=0, doc="assumed: gravity")
    leg_density: float = param(7747.0, "kg/m^3", ge=0, doc="adopted (MathWorks Stewart case study): steel")
    tube_r_out: float = param(0.05, "m", gt=0, doc="adopted (MathWorks): cylinder tube outer radius")
    tube_r_in: float = param(0.03, "m", ge=0, doc="adopted (MathWorks): cylinder tube inner radius")
    rod_r: float = param(0.03, "m", gt=0, doc="adopted (MathWorks): piston rod radius")
    leg_fraction: float = param(0.75, "1", gt=0, le=1, doc="adopted (MathWorks): tube and rod each 0.75 of l0")

    def __post_init__(self):
        validate(self)
        if not self.tube_r_in < self.tube_r_out:
            raise ValueError(f"tube_r_in={self.tube_r_in!r}: must be < tube_r_out={self.tube_r_out!r} m")
        if not self.d_u < 2 * self.R_u:
            raise ValueError(f"d_u={self.d_u!r}: must be < 2 R_u = {2 * self.R_u!r} m")
        if not self.d_d < 2 * self.R_d:
            raise ValueError(f"d_d={self.d_d!r}: must be < 2 R_d = {2 * self.R_d!r} m")
        if not self.stroke < self.l0:
            raise ValueError(f"stroke={self.stroke!r}: must be < l0={self.l0!r} m")

    # -- derived -----------------------------------------------------------------------------
    @property
    def mass(self) -> float:
        """derived: the platform's mass with the payload factor, kg."""
        return self.m_p * self.mass_scale

    @property
    def inertia(self) -> tuple[float, float, float]:
        """derived: the platform's principal inertias with the payload factor, kg m^2."""
        s = self.mass_scale
        return (self.I_xx * s, self.I_yy * s, self.I_zz * s)

    @property
    def part_length(self) -> float:
        """derived: the length of the tube and of the rod, m."""
        return self.leg_fraction * self.l0

    @property
    def m_t(self) -> float:
        """derived: the cylinder tube's mass, kg (53.4 kg at the defaults)."""
        return self.leg_density * math.pi * (self.tube_r_out**2 - self.tube_r_in**2) * self.part_length

    @property
    def m_u(self) -> float:
        """derived: the piston rod's mass, kg (30.1 kg at the defaults)."""
        return self.leg_density * math.pi * self.rod_r**2 * self.part_length

    @property
    def e_t(self) -> float:
        """derived: the tube's centre of mass from the lower joint, m (half its length)."""
        return 0.5 * self.part_length

    @property
    def e_u(self) -> float:
        """derived: the rod's centre of mass from the upper joint, m (half its length)."""
        return 0.5 * self.part_length

    @property
    def I_t(self) -> float:
        """derived: the tube's transverse inertia about its centre of mass, kg m^2."""
        L = self.part_length
        return self.m_t * (3.0 * (self.tube_r_out**2 + self.tube_r_in**2) + L * L) / 12.0

    @property
    def I_u(self) -> float:
        """derived: the rod's transverse inertia about its centre of mass, kg m^2."""
        L = self.part_length
        return self.m_u * (3.0 * self.rod_r**2 + L * L) / 12.0

    @property
    def l_min(self) -> float:
        return self.l0 - self.stroke

    @property
    def l_max(self) -> float:
        return self.l0 + self.stroke
