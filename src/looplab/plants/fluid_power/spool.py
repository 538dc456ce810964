"""The spool's motion: a first- or second-order lag whose speed a data sheet gives as the
"setting time of a 0-100 % signal jump" ``t_s``.

**Reading of ``t_s``**: the time after which the spool's step response stays within ``band``
(5 %) of its final value. First order ``1 / (tau s + 1)``: ``tau = t_s / ln(1 / band)``
(``t_s / 3`` is the rounder reading of the same data: 95.0 % at ``t_s``). Second order
``omega_n^2 / (s^2 + 2 zeta omega_n s + omega_n^2)``: its step response is a function of
``omega_n t`` alone, so ``omega_n = T_1(zeta) / t_s`` with ``T_1`` the settling time at
``omega_n = 1`` (:func:`settling_time_unit`; a data sheet gives no damping: ``zeta`` is assumed).

The kernels are the lags' right-hand sides on the normalised spool ``x`` (and its velocity
``xd``) towards the command ``c``.
"""

from __future__ import annotations

import math

import numpy as np

from ...core.kernel import kernel


@kernel
def spool_rate_first(x, c, tau):
    """``dx/dt`` of ``1 / (tau s + 1)``."""
    return (c - x) / tau


@kernel
def spool_accel_second(x, xd, c, wn, zeta):
    """``d^2x/dt^2`` of ``wn^2 / (s^2 + 2 zeta wn s + wn^2)``."""
    return wn * wn * (c - x) - 2.0 * zeta * wn * xd


def _unit_step(t: np.ndarray, zeta: float) -> np.ndarray:
    """The step response of the second-order lag at ``omega_n = 1``, closed form."""
    if zeta < 1.0:
        wd = math.sqrt(1.0 - zeta * zeta)
        return 1.0 - np.exp(-zeta * t) * (np.cos(wd * t) + zeta / wd * np.sin(wd * t))
    if zeta == 1.0:
        return 1.0 - np.exp(-t) * (1.0 + t)
    r = math.sqrt(zeta * zeta - 1.0)
    s1, s2 = -zeta + r, -zeta - r  # the two real poles, s1 the slow one
    return 1.0 + (s2 * np.exp(s1 * t) - s1 * np.exp(s2 * t)) / (s1 - s2)


def settling_time_unit(zeta: float, band: float = 0.05) -> float:
    """The time (at ``omega_n = 1``) after which the second-order step response stays within
    ``band`` of 1: the last crossing of the band, found on a fine grid and refined by bisection."""
    if not (zeta > 0 and 0 < band < 1):
        raise ValueError(f"spool: zeta={zeta!r} must be > 0 and band={band!r} in (0, 1)")
    # the envelope exp(-zeta t) / sqrt(1 - zeta^2) (or the slow pole) is inside the band after t_end
    slow = zeta if zeta <= 1.0 else zeta - math.sqrt(zeta * zeta - 1.0)
    t_end = (math.log(1.0 / band) + math.log(1.0 + 1.0 / max(1e-6, math.sqrt(abs(1.0 - zeta * zeta))) + 1.0)) / slow
    t = np.linspace(0.0, t_end, 200001)
    out = np.abs(_unit_step(t, zeta) - 1.0) > band
    k = int(np.nonzero(out)[0][-1])  # the last grid point outside the band
    lo, hi = t[k], t[k + 1]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if abs(_unit_step(np.array([mid]), zeta)[0] - 1.0) > band:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def first_order_tau(t_s: float, band: float = 0.05) -> float:
    """``tau`` of the first-order lag that settles within ``band`` at ``t_s`` (module docstring)."""
    if not (t_s > 0 and 0 < band < 1):
        raise ValueError(f"spool: t_s={t_s!r} must be > 0 and band={band!r} in (0, 1)")
    return t_s / math.log(1.0 / band)


def second_order_wn(t_s: float, zeta: float, band: float = 0.05) -> float:
    """``omega_n`` (rad/s) of the second-order lag that settles within ``band`` at ``t_s``."""
    if not t_s > 0:
        raise ValueError(f"spool: t_s={t_s!r} must be > 0 s")
    return settling_time_unit(zeta, band) / t_s
