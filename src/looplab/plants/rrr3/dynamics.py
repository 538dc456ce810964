"""Dynamics of the chapter-2 3-RRR robot: per-leg 2-link models (Eq. 24) projected onto the
end effector through ``W`` (Eqs. 25-28, :func:`looplab.plants.parallel.project_dynamics`).

Leg i with ``theta`` absolute and ``alpha`` relative (Eq. 24)::

    M_bar_i = [[lam + 2 beta cos(alpha), gam + beta cos(alpha)],
               [gam + beta cos(alpha),   gam                 ]]
    C_bar_i = [[-beta alphadot sin(alpha), -beta (thetadot + alphadot) sin(alpha)],
               [ beta thetadot sin(alpha),  0                                   ]]

``C_bar_21 = beta thetadot sin(alpha)`` is derived from the Christoffel symbols of
``M_bar_i`` (tests/test_ch02_dynamics.py redoes it with sympy); the chapter prints
``beta alphadot sin(alpha)``, which breaks the skew symmetry of ``Mdot_bar - 2 C_bar``.
The plane is horizontal (no gravity). The closed chain::

    M Xddot + C Xdot + N = S^T tau_a        (Eq. 28; passive torques tau_p = 0)

with ``tau_a`` the active-joint torques (here the actuators' torque per volt times the
commands, less viscous friction).
"""

from __future__ import annotations

import numpy as np

from .. import parallel
from . import kinematics as kin
from .params import Rrr3Params


def leg_mc(theta: float, alpha: float, thetadot: float, alphadot: float, lam: float, beta: float, gam: float):
    """``(M_bar_i, C_bar_i)`` of one leg (Eq. 24, C_bar_21 derived)."""
    ca, sa = np.cos(alpha), np.sin(alpha)
    M = np.array([[lam + 2.0 * beta * ca, gam + beta * ca], [gam + beta * ca, gam]])
    C = np.array([[-beta * alphadot * sa, -beta * (thetadot + alphadot) * sa], [beta * thetadot * sa, 0.0]])
    return M, C


def stacked(theta, alpha, thetadot, alphadot, p: Rrr3Params):
    """``(M_bar, C_bar, N_bar)`` of all six joints in Eq. 3's order (theta_1..3, alpha_1..3)."""
    Mb = np.zeros((6, 6))
    Cb = np.zeros((6, 6))
    for i in range(3):
        m, c = leg_mc(theta[i], alpha[i], thetadot[i], alphadot[i], p.lam, p.beta, p.gam)
        idx = (i, i + 3)
        Mb[np.ix_(idx, idx)] = m
        Cb[np.ix_(idx, idx)] = c
    return Mb, Cb, np.asarray(p.n_bar, dtype=float)


def joint_state(X, Xdot, p: Rrr3Params, A=None):
    """``(theta, alpha, W, Wdot)`` on the working branch at pose ``X`` moving at ``Xdot``."""
    A = kin.base_points(p.d) if A is None else A
    theta, alpha = kin.inverse(X, A, p.L, int(p.branch))
    W, Wd = kin.jacobian_rates(theta, alpha, Xdot, p.L)
    return theta, alpha, W, Wd


def task_dynamics(X, Xdot, p: Rrr3Params, A=None):
    """``(M, C, N, S)`` of Eq. 28 at ``(X, Xdot)``; an end mass (if any) adds to ``M``."""
    theta, alpha, W, Wd = joint_state(X, Xdot, p, A)
    qd = W @ np.asarray(Xdot, dtype=float)
    Mb, Cb, Nb = stacked(theta, alpha, qd[:3], qd[3:], p)
    M, C, N = parallel.project_dynamics(W, Wd, Mb, Cb, Nb)
    if p.end_mass:
        M = M + p.end_mass * np.eye(2)
    return M, C, N, W[:3]


def mass_matrix(X, p: Rrr3Params, A=None) -> np.ndarray:
    """``M(X)`` of Eq. 28."""
    return task_dynamics(X, np.zeros(2), p, A)[0]


def accel(X, Xdot, tau_a, p: Rrr3Params, A=None) -> np.ndarray:
    """``Xddot`` under active-joint torques ``tau_a`` (N m) and viscous joint friction."""
    M, C, N, S = task_dynamics(X, Xdot, p, A)
    thd = S @ Xdot
    tau = np.asarray(tau_a, dtype=float) - p.viscous * thd
    return np.linalg.solve(M, S.T @ tau - C @ Xdot - N)


def mdot_fd(X, Xdot, p: Rrr3Params, h: float = 1e-7, A=None) -> np.ndarray:
    """``dM/dt`` along ``Xdot`` by central differences (for the skew check)."""
    X = np.asarray(X, dtype=float)
    Xdot = np.asarray(Xdot, dtype=float)
    return (mass_matrix(X + h * Xdot, p, A) - mass_matrix(X - h * Xdot, p, A)) / (2.0 * h)
