"""Kinematics of the chapter-5 Gough-Stewart platform: joints, inverse kinematics (Eq. 1),
the leg Jacobian and Newton-Raphson forward kinematics (Eq. 3).

Pose ``q = (surge, sway, heave, roll, pitch, yaw)`` (m, rad): the position ``c`` of the
platform's reference point in {L} and the Z-Y-X Euler angles of Eq. 2
(:func:`looplab.plants.parallel.rot_zyx`). The velocity of Eq. 5 is the twist
``nu = (cdot, omega)``, ``omega`` the angular velocity in {L}, which is *not* the vector of
Euler rates: ``omega = E(q) (phidot, thetadot, psidot)``
(:func:`~looplab.plants.parallel.euler_rates_to_omega_zyx`).

Leg ``i`` runs from the lower joint ``b_i`` to the upper joint ``c + R a_i``::

    L_i = R a_i + c - b_i,   l_i = |L_i|,   n_i = L_i / l_i                 Eq. 1
    ldot_i = n_i . cdot + (R a_i x n_i) . omega                              J_l (twist)

so the Jacobian of Eq. 6 (``tau = J_l^T F_a``) has rows ``[n_i^T, (R a_i x n_i)^T]``, and the
derivative of the lengths by the pose is ``dl/dq = J_l blockdiag(I, E)``. Eq. 3 prints
``J_l^-1``; Newton needs ``dl/dq`` (the two differ off home by ``E``), so :func:`forward`
uses ``dl/dq`` (``literal=True``: the printed ``J_l``, a quasi-Newton that still converges
near home, only more slowly).
"""

from __future__ import annotations

import math

import numpy as np

from ..parallel import euler_rates_to_omega_zyx, newton_fk, rot_zyx
from .params import StewartParams


def skew(v) -> np.ndarray:
    """``skew(v) @ w == cross(v, w)``."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _pair_points(radius: float, spacing: float, centre_deg: float) -> np.ndarray:
    """Six points on a circle, in three pairs ``spacing`` apart (a chord) centred at
    ``centre_deg + 0/120/240``; ordered pair by pair, the smaller angle first."""
    half = math.asin(spacing / (2.0 * radius))
    pts = []
    for k in range(3):
        c = math.radians(centre_deg + 120.0 * k)
        for s in (-1.0, 1.0):
            a = c + s * half
            pts.append((radius * math.cos(a), radius * math.sin(a)))
    return np.array(pts)


class Geometry:
    """The joints of :class:`StewartParams` (the layout in its module docstring).

    ``A`` (6 x 3): upper joints in {B}; ``B`` (6 x 3): lower joints in {L} (``z = -h0``);
    leg ``i`` joins ``B[i]`` and ``A[i]``."""

    def __init__(self, p: StewartParams = StewartParams()):
        self.p = p
        lower = _pair_points(p.R_d, p.d_d, p.lower_centre_deg)
        upper = _pair_points(p.R_u, p.d_u, p.upper_centre_deg)
        # each lower joint to the nearest upper joint (a one-to-one match in the paired layout)
        d = np.linalg.norm(lower[:, None, :] - upper[None, :, :], axis=2)
        match = np.argmin(d, axis=1)
        if sorted(match.tolist()) != list(range(6)):
            raise ValueError("stewart geometry: the lower and upper joints do not pair one to one")
        self.horizontal = float(d[0, match[0]])
        if not self.horizontal < p.l0:
            raise ValueError(f"l0={p.l0!r}: must exceed the legs' horizontal reach {self.horizontal:.4f} m")
        self.h0 = math.sqrt(p.l0**2 - self.horizontal**2)
        self.A = np.column_stack([upper[match], np.zeros(6)])
        self.B = np.column_stack([lower, np.full(6, -self.h0)])

    # -- inverse kinematics ----------------------------------------------------------------
    def legs(self, q) -> tuple[np.ndarray, np.ndarray]:
        """``(L, r)``: the leg vectors ``L_i`` (6 x 3, Eq. 1) and ``r_i = R a_i`` (6 x 3)."""
        q = np.asarray(q, dtype=float)
        R = rot_zyx(q[3], q[4], q[5])
        r = self.A @ R.T
        return r + q[:3] - self.B, r

    def lengths(self, q) -> np.ndarray:
        """The six leg lengths at pose ``q`` (Eq. 1's column norms), m."""
        L, _ = self.legs(q)
        return np.linalg.norm(L, axis=1)

    # -- Jacobians ---------------------------------------------------------------------------
    def jacobian(self, q) -> np.ndarray:
        """``J_l`` (6 x 6): ``ldot = J_l (cdot, omega)``, rows ``[n_i, r_i x n_i]``."""
        L, r = self.legs(q)
        n = L / np.linalg.norm(L, axis=1)[:, None]
        return np.hstack([n, np.cross(r, n)])

    def jacobian_q(self, q) -> np.ndarray:
        """``dl/dq`` (6 x 6) = ``J_l blockdiag(I, E(q))``."""
        J = self.jacobian(q)
        E = euler_rates_to_omega_zyx(q[3], q[4], q[5])
        return np.hstack([J[:, :3], J[:, 3:] @ E])

    # -- forward kinematics ------------------------------------------------------------------
    def forward(self, lengths, q0=None, tol: float = 1e-12, max_iter: int = 30, literal: bool = False):
        """``(q, iterations, residual)``: the pose whose leg lengths are ``lengths``, by
        Newton-Raphson from ``q0`` (home if None); Eq. 3 with ``dl/dq`` (module docstring;
        ``literal``: with the printed ``J_l``). Raises ``ValueError`` if it does not converge."""
        target = np.asarray(lengths, dtype=float)
        x0 = np.zeros(6) if q0 is None else np.asarray(q0, dtype=float)
        jac = self.jacobian if literal else self.jacobian_q
        return newton_fk(lambda q: self.lengths(q) - target, jac, x0, tol=tol, max_iter=max_iter)

    def in_stroke(self, q) -> bool:
        """Whether every leg is within ``l0 +- stroke`` at ``q``."""
        l = self.lengths(q)
        return bool(np.all(l >= self.p.l_min) and np.all(l <= self.p.l_max))


def omega_from_rates(q, qdot) -> np.ndarray:
    """The twist ``(cdot, omega)`` of pose rates ``qdot``."""
    E = euler_rates_to_omega_zyx(q[3], q[4], q[5])
    return np.concatenate([qdot[:3], E @ np.asarray(qdot[3:], dtype=float)])


def rates_from_twist(q, nu) -> np.ndarray:
    """The pose rates ``qdot`` of the twist ``nu = (cdot, omega)`` (singular at pitch +-90 deg)."""
    E = euler_rates_to_omega_zyx(q[3], q[4], q[5])
    return np.concatenate([nu[:3], np.linalg.solve(E, nu[3:])])
