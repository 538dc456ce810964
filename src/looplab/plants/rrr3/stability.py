"""Workspace, singularity map (Fig. 3) and Proposition 2's gain conditions (47)-(48).

The conditions are stated for the closed loop (46) ``M Xddot + C Xdot = K_P Y + K_I Z - K_D Xdot``
with the controller's units on both sides. Here the commands are volts and
``M Xddot + C Xdot + N = k_a u``, ``k_a`` = :attr:`Rrr3Params.torque_per_volt` (and the
derivative acts on ``v Xdot``, ``v`` = :attr:`VisualPIDParams.kd_scale`), so the conditions
are checked on ``M / k_a``, ``C / k_a`` and ``K_D v`` (V s/m)::

    (47)  lambda_min(K_D v) > lambda_max(M) / k_a + k_C2,  k_C2 = sqrt(2) eps k_C1 / (k_a eta h)
    (48)  lambda_min(K_P)   > lambda_max(K_I) + 2 lambda_max(M) / (k_a eta h)

with ``||C(X, Xdot)|| <= k_C1 ||Xdot||`` (Property 3). (48) adds V/px to V s^2/px: the text's
condition is not dimensionally homogeneous; it is evaluated with time in seconds.
Joint friction, which only adds damping, is left out (the conditions stay sufficient).
"""

from __future__ import annotations

import math

import numpy as np

from . import dynamics as dyn
from . import kinematics as kin
from .controller import VisualPIDParams
from .params import Rrr3Params


def workspace_map(p: Rrr3Params, n: int = 61, branch: int | None = None):
    """Over an ``n x n`` grid of the base triangle's bounding box: reachability, the smallest
    ``|sin alpha_i|`` (0: a leg stretched or folded, an inverse singularity) and the smallest
    singular value of the distal links' unit directions (0: all three parallel, a direct
    singularity of S). Returns ``(xs, ys, reach, min_sin, sigma_min)``; NaN where out of reach."""
    A = kin.base_points(p.d)
    b = int(p.branch) if branch is None else int(branch)
    xs = np.linspace(A[:, 0].min(), A[:, 0].max(), n)
    ys = np.linspace(A[:, 1].min(), A[:, 1].max(), n)
    reach = np.zeros((n, n), dtype=bool)
    min_sin = np.full((n, n), np.nan)
    smin = np.full((n, n), np.nan)
    for j, y in enumerate(ys):
        for i, x in enumerate(xs):
            X = np.array([x, y])
            if not kin.reachable(X, A, p.L):
                continue
            th, al = kin.inverse(X, A, p.L, b)
            reach[j, i] = True
            min_sin[j, i] = float(np.min(np.abs(np.sin(al))))
            E = np.column_stack((np.cos(th + al), np.sin(th + al)))
            smin[j, i] = float(np.linalg.svd(E, compute_uv=False)[-1])
    return xs, ys, reach, min_sin, smin


def region(p: Rrr3Params, half: float, n: int = 21) -> list[np.ndarray]:
    """Grid points within ``half`` m (in x and y) of the base centroid that every leg reaches."""
    A = kin.base_points(p.d)
    c = kin.centre(p.d)
    pts = [c + np.array([dx, dy]) for dx in np.linspace(-half, half, n) for dy in np.linspace(-half, half, n)]
    return [X for X in pts if kin.reachable(X, A, p.L)]


def kc1_at(X, p: Rrr3Params, A=None, ndir: int = 16) -> float:
    """``max ||C(X, v)||_2 / ||v||`` over unit velocities ``v`` (C is linear in v)."""
    best = 0.0
    for a in np.linspace(0.0, math.pi, ndir, endpoint=False):  # C(-v) = -C(v)
        v = np.array([math.cos(a), math.sin(a)])
        C = dyn.task_dynamics(X, v, p, A)[1]
        best = max(best, float(np.linalg.norm(C, 2)))
    return best


def conditions(p: Rrr3Params, c: VisualPIDParams, points) -> dict:
    """Conditions (47)-(48) over ``points`` (poses), with their margins (> 0: holds)."""
    A = kin.base_points(p.d)
    lam_max = 0.0
    lam_min = math.inf
    kc1 = 0.0
    min_sin = 1.0
    for X in points:
        ev = np.linalg.eigvalsh(dyn.mass_matrix(X, p, A))
        lam_max = max(lam_max, float(ev[-1]))
        lam_min = min(lam_min, float(ev[0]))
        kc1 = max(kc1, kc1_at(X, p, A))
        min_sin = min(min_sin, float(np.min(np.abs(np.sin(kin.inverse(X, A, p.L, int(p.branch))[1])))))
    ka, eh = p.torque_per_volt, p.eta_h
    kd = min(c.kd) * c.kd_scale
    kc2 = math.sqrt(2.0) * c.eps * kc1 / (ka * eh)
    rhs47 = lam_max / ka + kc2
    rhs48 = max(c.ki) + 2.0 * lam_max / (ka * eh)
    return {
        "points": len(points),
        "min_abs_sin_alpha": min_sin,
        "lambda_max_M_kg": lam_max,
        "lambda_min_M_kg": lam_min,
        "k_C1_kg_per_m": kc1,
        "k_C2_V_s_per_m": kc2,
        "eq47": {"lhs_min_KD_V_s_per_m": kd, "rhs": rhs47, "margin": kd - rhs47, "holds": bool(kd > rhs47)},
        "eq48": {
            "lhs_min_KP_V_per_px": min(c.kp),
            "rhs": rhs48,
            "margin": min(c.kp) - rhs48,
            "holds": bool(min(c.kp) > rhs48),
        },
    }
