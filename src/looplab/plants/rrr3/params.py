"""Parameters of the chapter-2 3-RRR robot, its camera and its actuators.

Each value is tagged: **text** (printed in the chapter), **derived** (computed here from
other values), **adopted** (a public set: ``nopour/3RRR-mechanism`` RIGID/Run.m lines 14-29,
MIT, per ../shared/notes/book-ch02-03-05-08-10-11-sources.md; its 0.40 m links and 0.90 m
base scaled by 0.375 to the text's L = 0.15 m, keeping the bars' cross-sections, so masses
scale by 0.375 and centroidal inertias by 0.375^3) or **assumed** (nothing public; chosen as
said). docs/ch02.md lists them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...core.params import param, validate

#: the public set's scale to the text's link length (0.15 / 0.40)
SCALE = 0.375
_L_PUBLIC = 0.40
# adopted bars: aluminium 23 x 6 mm (2740 kg/m^3) proximal, steel 23 x 2 mm (7801 kg/m^3) distal
_M1 = 2740.0 * 0.023 * 0.006 * _L_PUBLIC * SCALE
_M2 = 7801.0 * 0.023 * 0.002 * _L_PUBLIC * SCALE
_L = 0.15


@dataclass(frozen=True)
class Rrr3Params:
    """The robot (m, kg, s, rad), the camera (px) and the actuators (V).

    Attributes
    ----------
    L : float
        text: every link 0.15 m (a_i = b_i = L).
    d : float
        adopted: base triangle side 0.90 m x 0.375 = 0.3375 m (satisfies the text's
        a_i + b_i < d).
    m1, m2 : float
        adopted/derived: proximal (aluminium) and distal (steel) link masses, kg.
    r1, r2 : float
        derived: centres of mass at mid-link (uniform bars), m.
    I1, I2 : float
        derived: centroidal inertias m L^2 / 12 of the uniform bars, kg m^2.
    rotor_inertia : float
        assumed: 5e-5 kg m^2 per motor (a NEMA-34 brushed servo's order; the Moog
        C34L80W40's is not in the text), reflected through the text's 3.6:1 belts
        (``belt_ratio``) onto theta_i, where it adds to lambda_i.
    belt_ratio : float
        text: 3.6.
    torque_per_volt : float
        assumed: joint torque per volt of command, N m/V (amplifier in current mode x motor
        torque constant x belt ratio), 6 N m/V (e.g. 1 A/V x 1.67 N m/A x 3.6). The chapter's
        gains are in controller units (volts), so some such factor must be assumed; this one
        gives a 16 px step 37 % overshoot and a 23 ms rise under the text's gains
        (docs/ch02.md).
    viscous : float
        assumed: viscous friction on each active joint, N m s/rad (0.005).
    n_bar : tuple
        assumed: Eq. 25's "constant disturbance vector" N_bar on (theta_1..3, alpha_1..3),
        N m: (0.3, -0.25, 0.2) on the active joints (the order of a brushed motor's dry
        friction, 0.07-0.08 N m, through the 3.6:1 belts, held constant as the text's N_bar
        is), none on the passive joints. It leaves a 1-3 px image error without integral
        action.
    end_mass : float
        assumed: a point mass at the end effector, kg (0: Eq. 28's model has none).
    pixel_pitch : float
        assumed: 16 um pixels (a 128 x 128 Dalsa CA-D1 class sensor), m/px; eta = -1/pitch.
    focal : float
        assumed: focal distance lambda 8 mm (Eq. 31).
    z_cam : float
        assumed: camera 1.0 m from the plane (Eq. 31), so eta h = 504 px/m.
    beta_cam : float
        text (Fig. 11, image frame parallel to the robot frame): beta = 0 rad.
    ox, oy : float
        assumed: the optical axis meets the plane at the base centroid, m.
    cx, cy : float
        assumed: image centre (64, 64) px of a 128 x 128 image.
    pixel_quantum : float
        assumed: the measured image coordinates are rounded to 1 px (0: not quantised).
    encoder_step : float
        assumed: the incremental encoders' step at the joint, rad: 2000 lines x 4 per motor
        turn through the 3.6:1 belts, 2 pi / 28800 (0: not quantised).
    abs_encoder_step : float
        text: the absolute encoders' 4096 pulses per turn, 2 pi / 4096 rad.
    branch : int
        text ("configurations a and e are preferable"): working branch, index into
        kinematics.BRANCHES (0 = a).
    x0, y0 : float
        assumed: start offset from the base centroid in m (none).
    """

    L: float = param(_L, "m", gt=0, what="the link length")
    d: float = param(0.90 * SCALE, "m", gt=0)
    m1: float = param(_M1, "kg", gt=0)
    m2: float = param(_M2, "kg", gt=0)
    r1: float = param(_L / 2.0, "m", ge=0)
    r2: float = param(_L / 2.0, "m", ge=0)
    I1: float = param(_M1 * _L**2 / 12.0, "kg m^2", ge=0)
    I2: float = param(_M2 * _L**2 / 12.0, "kg m^2", ge=0)
    rotor_inertia: float = param(5e-5, "kg m^2", ge=0)
    belt_ratio: float = param(3.6, "1", gt=0)
    torque_per_volt: float = param(6.0, "N m/V", gt=0)
    viscous: float = param(0.005, "N m s/rad", ge=0)
    n_bar: tuple = param((0.3, -0.25, 0.2, 0.0, 0.0, 0.0), "N m")
    end_mass: float = param(0.0, "kg", ge=0)
    pixel_pitch: float = param(16e-6, "m/px", gt=0)
    focal: float = param(0.008, "m", gt=0)
    z_cam: float = param(1.0, "m", gt=0)
    beta_cam: float = param(0.0, "rad")
    ox: float = param(0.0, "m")
    oy: float = param(0.0, "m")
    cx: float = param(64.0, "px")
    cy: float = param(64.0, "px")
    pixel_quantum: float = param(1.0, "px", ge=0)
    encoder_step: float = param(2.0 * math.pi / 28800.0, "rad", ge=0)
    abs_encoder_step: float = param(2.0 * math.pi / 4096.0, "rad", ge=0)
    branch: int = param(0, "1", ge=0, le=7)
    x0: float = param(0.0, "m")
    y0: float = param(0.0, "m")

    def __post_init__(self):
        validate(self)
        if not self.d > 2.0 * self.L:
            raise ValueError(f"d={self.d!r}: must be > 2 L = {2 * self.L!r} m (the text's a_i + b_i < d)")
        if not self.z_cam > self.focal:
            raise ValueError(f"z_cam={self.z_cam!r}: must be > focal={self.focal!r} m (h < 0, Eq. 31)")
        if len(self.n_bar) != 6:
            raise ValueError(f"n_bar={self.n_bar!r}: 6 values (theta_1..3, alpha_1..3) are needed")
        if int(self.branch) != self.branch:
            raise ValueError(f"branch={self.branch!r}: a whole number 0..7 is allowed")

    # -- Eq. 24's lumped constants, derived ------------------------------------------------
    @property
    def lam(self) -> float:
        """lambda_i = m1 r1^2 + I1 + m2 (a^2 + r2^2) + I2, plus the reflected rotor inertia."""
        return (
            self.m1 * self.r1**2
            + self.I1
            + self.m2 * (self.L**2 + self.r2**2)
            + self.I2
            + self.rotor_inertia * self.belt_ratio**2
        )

    @property
    def beta(self) -> float:
        """beta_i = m2 a r2."""
        return self.m2 * self.L * self.r2

    @property
    def gam(self) -> float:
        """gamma_i = m2 r2^2 + I2."""
        return self.m2 * self.r2**2 + self.I2

    @property
    def eta(self) -> float:
        """eta, px/m (negative, Eq. 30)."""
        return -1.0 / self.pixel_pitch

    @property
    def h(self) -> float:
        """h = lambda / (lambda - z) (< 0, Eq. 31)."""
        return self.focal / (self.focal - self.z_cam)

    @property
    def eta_h(self) -> float:
        """eta h, px/m (> 0)."""
        return self.eta * self.h

    @property
    def origin(self) -> tuple[float, float]:
        """O: where the optical axis meets the plane, m (the base centroid plus (ox, oy))."""
        c = 0.5 * self.d, 0.5 * self.d / math.sqrt(3.0)
        return c[0] + self.ox, c[1] + self.oy
