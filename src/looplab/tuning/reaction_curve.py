"""The chapter-6 reaction-curve rule: a lag-delay fit by the two-point method and the
QDR (Ziegler-Nichols reaction-curve) PID settings with the ZOH delay correction.

Two-point fit (Eq. 20) of ``G_OL = k e^{-s tau}/(T s + 1)`` to the step response of the
control path with its filter: ``t1``, ``t2`` are where the response reaches 63.2 % and
28.3 % of its final value, ``T = 1.5 (t1 - t2)``, ``tau = t1 - T``. The sampler and hold
add ``h/2`` (Eq. 21): ``L = tau + h/2``. Settings (Table 1): P ``T/(kL)``; PI
``0.9 T/(kL), 3.33 L``; PID ``1.2 T/(kL), 2 L, 0.5 L``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from scipy.optimize import brentq

#: the printed levels (Eq. 20) and their exact values 1 - e^-1 and 1 - e^-1/3
LEVELS = {"printed": (0.632, 0.283), "exact": (1.0 - math.exp(-1.0), 1.0 - math.exp(-1.0 / 3.0))}
RULES = ("P", "PI", "PID")


@dataclass(frozen=True)
class LagDelayFit:
    """``k e^{-s tau}/(T s + 1)`` and the two instants it came from (s)."""

    k: float
    T: float
    tau: float
    t1: float
    t2: float


def step_response(A, b, c, t: float) -> float:
    """Unit-step response ``c' A^{-1} (e^{At} - I) b`` of a strictly proper stable LTI."""
    A = np.atleast_2d(np.asarray(A, float))
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A
    M[:n, n] = np.asarray(b, float).ravel()
    return float(np.asarray(c, float).ravel() @ sla.expm(M * t)[:n, n])


def _crossing(A, b, c, level: float, t_max: float) -> float:
    """First instant the step response reaches ``level``: bracketed on a grid (the exact
    ZOH recursion, one exponential), then refined by Brent's method on the exact response."""
    A = np.atleast_2d(np.asarray(A, float))
    n = A.shape[0]
    m = 2000
    dt = t_max / m
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A
    M[:n, n] = np.asarray(b, float).ravel()
    E = sla.expm(M * dt)
    F, g = E[:n, :n], E[:n, n]
    c = np.asarray(c, float).ravel()
    x = np.zeros(n)
    vals = np.empty(m + 1)
    for k in range(m + 1):
        vals[k] = c @ x
        x = F @ x + g
    grid = np.arange(m + 1) * dt
    vals -= level
    i = int(np.argmax(vals >= 0))
    if vals[i] < 0:
        raise ValueError(f"step response: does not reach {level:.4g} within {t_max:.4g} s")
    if i == 0:
        return 0.0
    return brentq(lambda t: step_response(A, b, c, t) - level, grid[i - 1], grid[i], xtol=1e-13, rtol=1e-14)


def two_point_fit(A, b, c, levels: str = "printed") -> LagDelayFit:
    """Two-point lag-delay fit of the step response of ``(A, b, c)`` (Eq. 20)."""
    if levels not in LEVELS:
        raise ValueError(f"levels={levels!r}: allowed {', '.join(LEVELS)}")
    A = np.atleast_2d(np.asarray(A, float))
    ev = np.linalg.eigvals(A)
    if np.any(ev.real >= 0):
        raise ValueError("two_point_fit: the open loop must be stable (a reaction curve settles)")
    k = float(-np.asarray(c, float).ravel() @ np.linalg.solve(A, np.asarray(b, float).ravel()))
    if not k > 0:
        raise ValueError(f"two_point_fit: static gain {k!r} must be > 0")
    hi, lo = LEVELS[levels]
    t_max = 20.0 / min(abs(ev.real))
    t1 = _crossing(A, b, c, hi * k, t_max)
    t2 = _crossing(A, b, c, lo * k, t_max)
    T = 1.5 * (t1 - t2)
    return LagDelayFit(k, T, t1 - T, t1, t2)


def qdr_settings(fit: LagDelayFit, h: float, rule: str = "PID") -> dict:
    """QDR settings of Table 1 with ``L = tau + h/2`` (Eq. 21); ``T_I = inf`` / ``T_D = 0``
    where the rule has no such term."""
    if rule not in RULES:
        raise ValueError(f"rule={rule!r}: allowed {', '.join(RULES)}")
    if not h > 0:
        raise ValueError(f"h={h!r}: the sampling period must be > 0")
    L = fit.tau + h / 2.0
    if not L > 0:
        raise ValueError(f"L={L!r}: the apparent delay tau + h/2 must be > 0")
    base = fit.T / (fit.k * L)
    if rule == "P":
        return {"k_P": base, "T_I": math.inf, "T_D": 0.0, "L": L}
    if rule == "PI":
        return {"k_P": 0.9 * base, "T_I": 3.33 * L, "T_D": 0.0, "L": L}
    return {"k_P": 1.2 * base, "T_I": 2.0 * L, "T_D": 0.5 * L, "L": L}
