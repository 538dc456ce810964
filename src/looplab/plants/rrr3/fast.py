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
from ...core.layout import layout, pack
from .params import Rrr3Params

#: the packed array: the link length and Eq. 24's lumped inertias, the joint friction and end
#: mass, N_bar on theta_1..3 and alpha_1..3, the base points A_1..3, the branch's signs, then
#: the command's torque per volt and the camera (eta h, R(beta), the image origin O, the centre)
K = layout(
    "Rrr3Vector",
    "L lam beta gam viscous end_mass n_th1 n_th2 n_th3 n_al1 n_al2 n_al3 ax1 ay1 ax2 ay2 ax3 ay3 sg1 sg2 sg3 "
    "torque_per_volt eta_h cb sb o_x o_y cx cy",
)
N_K = len(K)
#: |sin alpha| is held at least this far from 0 (a singular pose: the run's limit catches it)
SIN_FLOOR = 1e-9


def packed(p: Rrr3Params) -> np.ndarray:
    """The constants :func:`accel`, :func:`joints` and the engine kernels read."""
    from .kinematics import BRANCHES, base_points

    nb = p.n_bar
    a = base_points(p.d).ravel()
    sg = BRANCHES[int(p.branch)]
    o_x, o_y = p.origin
    return pack(
        K,
        p,
        lam=p.lam,
        beta=p.beta,
        gam=p.gam,
        n_th1=nb[0],
        n_th2=nb[1],
        n_th3=nb[2],
        n_al1=nb[3],
        n_al2=nb[4],
        n_al3=nb[5],
        ax1=a[0],
        ay1=a[1],
        ax2=a[2],
        ay2=a[3],
        ax3=a[4],
        ay3=a[5],
        sg1=sg[0],
        sg2=sg[1],
        sg3=sg[2],
        eta_h=p.eta_h,
        cb=math.cos(p.beta_cam),
        sb=math.sin(p.beta_cam),
        o_x=o_x,
        o_y=o_y,
    )


@kernel
def leg_angles(x, y, i, k):
    """``(theta_i, theta_i + alpha_i)`` of leg ``i`` at ``(x, y)`` on the packed branch."""
    L = k[K.L]
    dx = x - k[K.ax1 + 2 * i]
    dy = y - k[K.ay1 + 2 * i]
    c = math.sqrt(dx * dx + dy * dy) / (2.0 * L)
    if c > 1.0:
        c = 1.0
    th = math.atan2(dy, dx) + k[K.sg1 + i] * math.acos(c)
    ps = math.atan2(dy - L * math.sin(th), dx - L * math.cos(th))
    return th, ps


@kernel
def accel(x, y, vx, vy, t1, t2, t3, k):
    """``(xddot, yddot)`` under active-joint torques ``t1..t3`` (N m)."""
    L, lam, beta, gam, visc, me = k[K.L], k[K.lam], k[K.beta], k[K.gam], k[K.viscous], k[K.end_mass]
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
        f0 = tau - visc * thd - (a11 * bs + a12 * bh) + beta * sa * ald * (thd + psd) - k[K.n_th1 + i]
        f1 = -(a12 * bs + a22 * bh) - beta * sa * thd * thd - k[K.n_al1 + i]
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
