"""Variance-optimal PID settings (book chapter 6, Eqs. 22-23) by Powell's method.

``p = [k_P, T_I, T_D]`` minimises a variance function supplied by the caller (the exact
sampled-data variance of :mod:`looplab.analysis.sampled_variance`), started from the QDR
settings. The chapter amends Powell's line searches with a scan of the stable range;
here an unstable or inadmissible point gets a large finite penalty that grows with the
violation, which keeps scipy's bracketing line search inside the stable region.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

PENALTY = 1e6


@dataclass(frozen=True)
class OptimalPID:
    """Result: the settings, the objective there, and scipy's report."""

    k_P: float
    T_I: float
    T_D: float
    value: float
    n_evaluations: int
    converged: bool
    message: str


def optimal_pid(
    variance: Callable[[float, float, float], float],
    start,
    xtol: float = 1e-6,
    ftol: float = 1e-12,
    maxfev: int = 20000,
) -> OptimalPID:
    """Minimise ``variance(k_P, T_I, T_D)`` (``inf`` when unstable) from ``start``.

    Parameters
    ----------
    variance : callable
        Returns the variance to minimise; ``inf``/NaN marks an unstable loop.
    start : (k_P, T_I, T_D)
        Initial guess, e.g. the QDR settings; must give a stable loop.
    xtol, ftol : float
        Powell's tolerances (scipy ``minimize(method="Powell")``). The chapter stops at
        ``||p^j - p^(j-1)|| < 0.01``; tighter defaults give the printed 4 digits.
    """
    x0 = np.asarray(start, dtype=float)
    if x0.shape != (3,) or not np.all(np.isfinite(x0)):
        raise ValueError(f"start={start!r}: need three finite numbers k_P, T_I, T_D")
    f0 = variance(*x0)
    if not math.isfinite(f0):
        raise ValueError(f"start={tuple(x0)!r}: the initial settings give an unstable loop")

    def obj(p):
        kp, ti, td = p
        viol = max(0.0, -kp) + max(0.0, 1e-6 - ti) + max(0.0, -td)
        if viol > 0:
            return PENALTY * (1.0 + viol)
        v = variance(kp, ti, td)
        return v if math.isfinite(v) else PENALTY

    res = minimize(obj, x0, method="Powell", options={"xtol": xtol, "ftol": ftol, "maxfev": maxfev})
    kp, ti, td = (float(v) for v in res.x)
    val = float(res.fun)
    if val >= PENALTY:
        raise ValueError("optimal_pid: no stable settings found")
    return OptimalPID(kp, ti, td, val, int(res.nfev), bool(res.success), str(res.message))
