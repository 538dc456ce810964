"""The turbulent orifice: ``Q = C a sqrt(dp)``, signed, and its smooth form near ``dp = 0``.

The square root's slope is infinite at zero pressure drop, which makes a chamber's pressure
rate infinitely stiff there (and its Jacobian undefined). Below ``dp_lin`` the smooth form
replaces it with the odd cubic ``x (3 - |x|/dp_lin) / (2 sqrt(dp_lin))``: equal to the root and to
its slope at ``|dp| = dp_lin`` (so C1 everywhere), linear through 0 with slope
``1.5 / sqrt(dp_lin)`` (laminar flow at small drops). At and above ``dp_lin`` it is the root
exactly.
"""

from __future__ import annotations

import math

from ...core.kernel import kernel


@kernel
def sqrt_signed(dp):
    """``sign(dp) sqrt(|dp|)``."""
    if dp >= 0.0:
        return math.sqrt(dp)
    return -math.sqrt(-dp)


@kernel
def sqrt_signed_smooth(dp, dp_lin):
    """:func:`sqrt_signed` with the cubic below ``dp_lin`` (module docstring); ``dp_lin <= 0``:
    the plain root."""
    a = abs(dp)
    if dp_lin <= 0.0 or a >= dp_lin:
        return sqrt_signed(dp)
    return dp * (3.0 - a / dp_lin) / (2.0 * math.sqrt(dp_lin))
