"""Scalar forward dynamics and joint angles of the 3-RRR robot as kernels (plain arithmetic
and ``math`` on one packed array): the same model as
:func:`looplab.plants.rrr3.dynamics.accel`, written leg by leg, for the numpy multirate
simulation (some ten times faster than the small-array version) and for the engine's
plant kernels (plants/rrr3/engine.py). tests/test_ch02_dynamics.py holds the two equal.

Per leg, with ``qdot_i = W_i Xdot`` and ``b_i = Wdot_i Xdot``::

    (sum_i W_i^T M_bar_i W_i) Xddot = sum_i W_i^T ((tau_i - c thetadot_i, 0) - M_bar_i b_i - C_bar_i qdot_i - N_bar_i)
"""

from __future__ import annotations

import math

import numpy as np

from ...core.kernel import kernel
from .params import Rrr3Params

# the packed array: geometry and inertia, N_bar, base points, branch signs, then the camera
(K_L, K_LAM, K_BETA, K_GAM, K_VISC, K_ME) = range(6)
K_NB = 6  # 6 values
K_A = 12  # x1, y1, x2, y2, x3, y3
K_SIG = 18  # 3 signs
K_KA, K_EH, K_CB, K_SB, K_OX, K_OY, K_CX, K_CY = range(21, 29)
N_K = 29
#: |sin alpha| is held at least this far from 0 (a singular pose: the run's limit catches it)
SIN_FLOOR = 1e-9


def packed(p: Rrr3Params) -> np.ndarray:
    """The constants :func:`accel`, :func:`joints` and the engine kernels read."""
    from .kinematics import BRANCHES, base_points

    k = np.zeros(N_K)
    k[K_L], k[K_LAM], k[K_BETA], k[K_GAM], k[K_VISC], k[K_ME] = p.L, p.lam, p.beta, p.gam, p.viscous, p.end_mass
    k[K_NB : K_NB + 6] = p.n_bar
    k[K_A : K_A + 6] = base_points(p.d).ravel()
    k[K_SIG : K_SIG + 3] = BRANCHES[int(p.branch)]
    k[K_KA], k[K_EH] = p.torque_per_volt, p.eta_h
    k[K_CB], k[K_SB] = math.cos(p.beta_cam), math.sin(p.beta_cam)
    (k[K_OX], k[K_OY]), k[K_CX], k[K_CY] = p.origin, p.cx, p.cy
    return k


@kernel
def leg_angles(x, y, i, k):
    """``(theta_i, theta_i + alpha_i)`` of leg ``i`` at ``(x, y)`` on the packed branch."""
    L = k[K_L]
    dx = x - k[K_A + 2 * i]
    dy = y - k[K_A + 2 * i + 1]
    c = math.sqrt(dx * dx + dy * dy) / (2.0 * L)
    if c > 1.0:
        c = 1.0
    th = math.atan2(dy, dx) + k[K_SIG + i] * math.acos(c)
    ps = math.atan2(dy - L * math.sin(th), dx - L * math.cos(th))
    return th, ps


@kernel
def accel(x, y, vx, vy, t1, t2, t3, k):
    """``(xddot, yddot)`` under active-joint torques ``t1..t3`` (N m)."""
    L, lam, beta, gam, visc, me = k[K_L], k[K_LAM], k[K_BETA], k[K_GAM], k[K_VISC], k[K_ME]
    m11 = me
    m22 = me
    m12 = 0.0
    r1 = 0.0
    r2 = 0.0
    for i in range(3):
        th, ps = leg_angles(x, y, i, k)
        cth, sth = math.cos(th), math.sin(th)
        cps, sps = math.cos(ps), math.sin(ps)
        al = ps - th
        sa, ca = math.sin(al), math.cos(al)
        if abs(sa) < SIN_FLOOR:
            sa = SIN_FLOOR if sa >= 0.0 else -SIN_FLOOR
        ls = L * sa
        # W_i rows: S_i = e_psi / (L sa), H_i = -(e_th + e_psi) / (L sa)
        s0, s1 = cps / ls, sps / ls
        h0, h1 = -(cth + cps) / ls, -(sth + sps) / ls
        thd = s0 * vx + s1 * vy
        ald = h0 * vx + h1 * vy
        psd = thd + ald
        # Wdot_i Xdot (kinematics.jacobian_rates)
        lss = L * sa * sa
        bs = (psd * (-sps * vx + cps * vy) * sa - (cps * vx + sps * vy) * ca * ald) / lss
        nt = thd * (-sth * vx + cth * vy) + psd * (-sps * vx + cps * vy)
        bh = -(nt * sa - ((cth + cps) * vx + (sth + sps) * vy) * ca * ald) / lss
        a11 = lam + 2.0 * beta * ca
        a12 = gam + beta * ca
        a22 = gam
        tau = t1
        if i == 1:
            tau = t2
        elif i == 2:
            tau = t3
        # joint-space force not yet balanced: (tau - visc thd, 0) - M b - C qdot - N
        f0 = tau - visc * thd - (a11 * bs + a12 * bh) + beta * sa * ald * (thd + psd) - k[K_NB + i]
        f1 = -(a12 * bs + a22 * bh) - beta * sa * thd * thd - k[K_NB + 3 + i]
        # W_i^T M_bar_i W_i
        u0 = a11 * s0 + a12 * h0
        u1 = a11 * s1 + a12 * h1
        w0 = a12 * s0 + a22 * h0
        w1 = a12 * s1 + a22 * h1
        m11 += s0 * u0 + h0 * w0
        m12 += s0 * u1 + h0 * w1
        m22 += s1 * u1 + h1 * w1
        r1 += s0 * f0 + h0 * f1
        r2 += s1 * f0 + h1 * f1
    det = m11 * m22 - m12 * m12
    return (m22 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det


def joints(x, y, k) -> list:
    """``[theta_1..3, alpha_1..3]`` (wrapped to [-pi, pi)) on the packed branch."""
    out = [0.0] * 6
    for i in range(3):
        th, ps = leg_angles(x, y, i, k)
        out[i] = (th + math.pi) % (2.0 * math.pi) - math.pi
        out[i + 3] = (ps - th + math.pi) % (2.0 * math.pi) - math.pi
    return out
