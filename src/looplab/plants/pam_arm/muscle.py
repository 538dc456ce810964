"""The three-element pneumatic-muscle model (contractile element, spring, damper) with the
pressure fits of Serres et al. (2009, Comput. Methods Biomech. Biomed. Eng. 12(4):423-430;
the family of Reynolds et al. 2003, which the book's chapter 11 cites)::

    F = F_ce(P) - K(P) x - B(P, sign xdot) xdot,   F >= 0 (a muscle only pulls)

with x the contraction (mm) from the resting length, xdot its rate (mm/s, > 0 contracting),
P the gauge pressure (kPa), and the fits (their validity in kPa)::

    K    = 32.7 - 0.0321 P   (150-314)     17 + 0.0179 P   (314-550)      N/mm
    B    = 2.90 contracting  (150-550)                                    N s/mm
    B    = 1.57 relaxing     (150-372)     0.311 + 0.00338 P (372-550)    N s/mm
    F_ce = 2.91 P + 44.6     (150-550)                                    N

each multiplied by ``scale`` (the 10 mm muscle's 630 N at 400 kPa against the fit's 1208.6 N,
pam_arm.model.MUSCLE_SCALE). Outside 150-550 kPa the nearest piece is extrapolated (the
chapter's valve swings each muscle around its 4-bar supply's half; a stated reading).
"""

from __future__ import annotations

from ...core.kernel import kernel

#: the fits' coefficients, as the sources note types them from Serres et al. 2009
K_LOW_0, K_LOW_1 = 32.7, -0.0321  # N/mm and N/mm per kPa, below P_K_BREAK
K_HIGH_0, K_HIGH_1 = 17.0, 0.0179  # N/mm and N/mm per kPa, above P_K_BREAK
P_K_BREAK = 314.0  # kPa
B_CONTRACT = 2.90  # N s/mm
B_RELAX_LOW = 1.57  # N s/mm below P_B_BREAK
B_RELAX_HIGH_0, B_RELAX_HIGH_1 = 0.311, 0.00338  # N s/mm and N s/mm per kPa above P_B_BREAK
P_B_BREAK = 372.0  # kPa
F_CE_0, F_CE_1 = 44.6, 2.91  # N and N/kPa


@kernel
def muscle_stiffness(P):
    """K(P) of the fit, N/mm (unscaled)."""
    if P < P_K_BREAK:
        return K_LOW_0 + K_LOW_1 * P
    return K_HIGH_0 + K_HIGH_1 * P


@kernel
def muscle_damping(P, xdot):
    """B(P) of the fit, N s/mm (unscaled): contracting (xdot >= 0) or relaxing."""
    if xdot >= 0.0:
        return B_CONTRACT
    if P < P_B_BREAK:
        return B_RELAX_LOW
    return B_RELAX_HIGH_0 + B_RELAX_HIGH_1 * P


@kernel
def muscle_contractile(P):
    """F_ce(P) of the fit, N (unscaled)."""
    return F_CE_0 + F_CE_1 * P


@kernel
def muscle_force(P, x, xdot, scale):
    """Pull of one muscle, N: the three-element model at pressure P (kPa), contraction x (mm)
    and its rate xdot (mm/s), every coefficient times ``scale``; never negative."""
    f = scale * (muscle_contractile(P) - muscle_stiffness(P) * x - muscle_damping(P, xdot) * xdot)
    return f if f > 0.0 else 0.0
