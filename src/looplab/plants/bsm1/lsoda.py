"""An independent reference for the engine's fixed-step runs: scipy's LSODA (adaptive
order and step, stiff/non-stiff switching) on the same right-hand side, at tight tolerance.

The influent is held over each row of its file (as in the engine and in bsm2-python), so
the integration restarts at every row boundary: an adaptive method must not step across
the jumps. The commands are held over each controller period in the same way.
"""

from __future__ import annotations

import numpy as np

from .influent import influent
from .model import NX, bsm1_deriv, bsm1_system
from .simulate import open_loop_commands


def lsoda_open_loop(x0, days: float, kind: str = "dry", out_dt: float = 1.0 / 2880.0, rtol: float = 1e-8) -> dict:
    """The open loop from ``x0`` over ``days`` of influent ``kind`` by LSODA (``rtol``,
    ``atol = rtol`` times ``max(|x0|, 1)``); returns ``{"time", "states" (NX, n)}`` at the
    multiples of ``out_dt`` (d) from 0 to ``days``."""
    from scipy.integrate import solve_ivp

    from ...core.kernel import compiled

    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (NX,):
        raise ValueError(f"x0: need {NX} values")
    if not (days > 0 and out_dt > 0 and rtol > 0):
        raise ValueError(f"days={days!r}, out_dt={out_dt!r}, rtol={rtol!r}: must be > 0")
    sig, sdt = influent(kind)
    p = bsm1_system().params
    u = open_loop_commands()
    f = compiled(bsm1_deriv)
    atol = rtol * np.maximum(np.abs(x0), 1.0)
    n_out = int(round(days / out_dt))
    t_out = np.arange(n_out + 1) * out_dt
    states = np.zeros((NX, n_out + 1))
    states[:, 0] = x0
    x = x0.copy()
    t = 0.0
    row = 0
    while t < days - 1e-12:
        t_end = min((row + 1) * sdt, days)
        w = np.ascontiguousarray(sig[min(row, len(sig) - 1)])

        def rhs(_t, z, w=w):
            dx = np.zeros(NX)
            f(z.copy(), u, w, p, dx)
            return dx

        idx = np.flatnonzero((t_out > t + 1e-12) & (t_out <= t_end + 1e-12))
        t_eval = np.append(np.clip(t_out[idx], t, t_end), t_end)  # t_end last: the next segment's start
        sol = solve_ivp(rhs, (t, t_end), x, method="LSODA", rtol=rtol, atol=atol, t_eval=np.unique(t_eval))
        if sol.status != 0:
            raise RuntimeError(f"LSODA failed at t = {t:g} d: {sol.message}")
        ys = {float(tt): sol.y[:, i] for i, tt in enumerate(sol.t)}
        for j in idx:
            states[:, j] = ys[float(min(max(t_out[j], t), t_end))]
        x = sol.y[:, -1]
        t = t_end
        row += 1
    return {"time": t_out, "states": states}
