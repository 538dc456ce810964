"""The simplified Calspan tyre (Szostak et al. 1988; Singh et al. 2000), book ch. 3, Eqs. 27-36.

Imperial units inside, as the model defines them (forces in lb, the tread width in in, the
inflation pressure in psi: the constants 0.0768 and ``T_p + 5`` of Eq. 28 are the model's in
those units); SI at the boundary (:func:`calspan_forces` takes and returns N). Readings of the
print, each stated:

* Eq. 27 as printed has no ``C3`` although C3 = 0.57 is listed; the literature's form (and the
  155SR13 data set's source) puts ``C3 sigma^2`` in the denominator:
  ``f = (C1 s^3 + C2 s^2 + (4/pi) s) / (C1 s^3 + C3 s^2 + C4 s + 1)``;
* Eq. 29 printed without its factor: ``ap = ap0 (1 - K_a F_x / F_z)``, evaluated with the
  longitudinal force of ``ap = ap0`` (one fixed-point step: ``F_x`` depends on ``ap``);
* Eq. 36 with its bracket as in the literature: ``mu = mu0 (1 - K_mu sqrt(sin^2 a + S^2 cos^2 a))``;
* Eqs. 33-34 as printed: (33) with ``K_c'`` of Eq. 35, (34) with ``K_c``, and the composite
  slip of Eq. 32 with ``S / (1 - S)``;
* the camber term ``Y_gamma gamma`` of Eq. 33 as an option (``y_gamma = 0``: none).

``f(sigma) / sigma`` is evaluated as one rational function, so that the forces are finite and
exact at zero slip (no 0/0). Signs: ``alpha`` > 0 gives ``F_y`` > 0 and ``S`` > 0 (braking:
the wheel slower than the road) gives ``F_x`` > 0, as the print's (33)-(34); the caller turns
them into forces on the vehicle.

Check (derived, tests/test_ch03_tyre.py): at small slip ``F_y = C_alpha tan(alpha)`` with the
cornering stiffness ``C_alpha = A0 + A1 F_z - (A1 / A2) F_z^2`` (lb/rad, F_z in lb) whatever
``ap0`` and ``mu0`` are, and the longitudinal slip stiffness is ``(CS/FZ) F_z``.
"""

from __future__ import annotations

import math

from ...core.kernel import kernel
from ...core.layout import layout

#: newtons per pound-force
N_PER_LB = 4.4482216152605

#: the packed tyre coefficients, named as :class:`.params.VehicleParams`'s fields
#: (VehicleParams.tyre_vector packs them; the vehicle's vector carries them at its end)
T = layout("CalspanVector", "T_w T_p F_ZT C1 C2 C3 C4 A0 A1 A2 K_a CS_FZ mu0 K_mu y_gamma")
N_TYRE = len(T)


@kernel
def saturation(sigma, c1, c2, c3, c4):
    """Eq. 27 with the C3 term: ``f(sigma)`` (0 at 0, slope 4/pi, -> 1)."""
    s = abs(sigma)
    num = ((c1 * s + c2) * s + 4.0 / math.pi) * s
    den = ((c1 * s + c3) * s + c4) * s + 1.0
    return num / den


@kernel
def saturation_over_sigma(sigma, c1, c2, c3, c4):
    """``f(sigma) / sigma``, finite at 0 (4/pi)."""
    s = abs(sigma)
    num = (c1 * s + c2) * s + 4.0 / math.pi
    den = ((c1 * s + c3) * s + c4) * s + 1.0
    return num / den


@kernel
def cornering_stiffness_lb(fz_lb, a0, a1, a2):
    """``A0 + A1 F_z - (A1/A2) F_z^2``, lb/rad: ``(ap0^2 / 2) K_s`` of Eq. 30."""
    return a0 + a1 * fz_lb - a1 * fz_lb * fz_lb / a2


@kernel
def calspan_lb(fz, alpha, slip, gamma, t):
    """Eqs. 27-36 in lb: ``(F_x, F_y)`` for the load ``fz`` (lb, > 0), the slip angle ``alpha``
    (rad), the longitudinal slip ``slip`` (braking > 0) and the camber ``gamma`` (rad); ``t``
    the packed coefficients (layout :data:`T`)."""
    if fz <= 0.0:
        return 0.0, 0.0
    # plain floats: interpreted, numpy scalars' arithmetic is several times slower
    fz, alpha, slip, gamma = float(fz), float(alpha), float(slip), float(gamma)
    c1, c2, c3, c4 = float(t[T.C1]), float(t[T.C2]), float(t[T.C3]), float(t[T.C4])
    mu0, ka, yg = float(t[T.mu0]), float(t[T.K_a]), float(t[T.y_gamma])
    ap0 = 0.0768 * math.sqrt(fz * float(t[T.F_ZT])) / (float(t[T.T_w]) * (float(t[T.T_p]) + 5.0))  # Eq. 28
    ks = 2.0 / (ap0 * ap0) * cornering_stiffness_lb(fz, float(t[T.A0]), float(t[T.A1]), float(t[T.A2]))  # Eq. 30
    kc = 2.0 / (ap0 * ap0) * fz * float(t[T.CS_FZ])  # Eq. 31
    ta = math.tan(alpha)
    sa, ca = math.sin(alpha), math.cos(alpha)
    comb = math.sqrt(sa * sa + slip * slip * ca * ca)
    mu = mu0 * (1.0 - float(t[T.K_mu]) * comb)  # Eq. 36 (literature bracket)
    kcp = kc + (ks - kc) * comb  # Eq. 35
    sr = slip / (1.0 - slip)
    r_sigma = math.sqrt(ks * ks * ta * ta + kc * kc * sr * sr)
    r_y = math.sqrt(ks * ks * ta * ta + kcp * kcp * slip * slip)
    r_x = math.sqrt(ks * ks * ta * ta + kc * kc * slip * slip)
    fx = 0.0
    fy = 0.0
    # one fixed-point step on the contact length (Eq. 29): F_x at ap = ap0, then ap
    ap = ap0
    for _ in range(2):
        k = math.pi * ap * ap / (8.0 * mu0 * fz)
        sigma = k * r_sigma  # Eq. 32
        g = saturation_over_sigma(sigma, c1, c2, c3, c4)  # f(sigma) / sigma
        # Eq. 34: f K_c S / r_x = g sigma K_c S / r_x; sigma / r_x -> k where both slips vanish
        rx = k * r_sigma / r_x if r_x > 0.0 else k
        ry = k * r_sigma / r_y if r_y > 0.0 else k
        fx = mu * fz * g * rx * kc * slip
        fy = mu * fz * (g * ry * ks * ta + yg * gamma)  # Eq. 33
        ap = ap0 * (1.0 - ka * fx / fz)
    return fx, fy


@kernel
def calspan_forces(fz_n, alpha, slip, gamma, t):
    """:func:`calspan_lb` at the SI boundary: load in N, forces ``(F_x, F_y)`` in N."""
    fx, fy = calspan_lb(fz_n / N_PER_LB, alpha, slip, gamma, t)
    return fx * N_PER_LB, fy * N_PER_LB


def cornering_stiffness_n_per_rad(fz_n: float, a0: float = 914.02, a1: float = 12.9, a2: float = 2028.24) -> float:
    """``C_alpha`` (N/rad) at the load ``fz_n`` (N): the closed form in lb, converted."""
    return cornering_stiffness_lb(fz_n / N_PER_LB, a0, a1, a2) * N_PER_LB
