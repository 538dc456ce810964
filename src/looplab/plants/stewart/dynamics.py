"""Dynamics of the chapter-5 platform: the 13 bodies of Eq. 8 (platform, six cylinder tubes,
six piston rods) in the twist ``nu = (cdot, omega)`` of Eq. 5 (Appendices A-B)::

    M*(q) nudot + h(q, nu) = J_l^T F_a + G*(q)                            Eqs. 6, 8

with ``h = V* nu``. **Platform** (Appendix A): ``M~ = blockdiag(m_p I, I_L)``,
``I_L = R I_p R^T``, ``h~ = (0, omega x I_L omega)`` (A.1b: ``Omega I_L omega``), and the gravity
force ``G~ = (0, 0, -m_p g, 0, 0, 0)`` (A.1c is damaged in the text; z up here).

**Legs** (Appendix B; spin about the leg's own axis ignored, as the chapter says). The upper
joint moves with ``v_a = J_a nu``, ``J_a = [I, -skew(R a_i)]`` (the chapter's ``J_ai``). The
tube's centre of mass sits ``e_t`` above the lower joint, the rod's ``e_u`` below the upper
joint, so with ``P = I - n n^T``::

    v_tube = (e_t / l) P v_a,   v_rod = ((l - e_u) / l) P v_a + n n^T v_a,   omega_leg = n x v_a / l

(the chapter's ``J_tc,ai`` and ``J_uc,ai``), and each leg adds ``J_a^T M_leg J_a`` to ``M~``::

    M_leg = (m_t e_t^2 + m_u (l - e_u)^2 + I_t + I_u) / l^2 P + m_u n n^T    (B.1b-B.2b)

``I_t``, ``I_u`` the transverse inertias about the parts' own centres of mass (B.2b's
``(I_a + I_b) / l^2 P`` is the rotational part). The velocity terms ``h`` are Kane's: each
body's ``J^T m a`` at ``nudot = 0``, from the exact accelerations of the leg (``n``'s second
derivative), not the printed B.2c-B.2d (whose inner transpose and missing tube term look
wrong in the text). ``tests/test_ch05_dynamics.py`` holds ``M*`` against an energy derivation
from the bodies' positions alone and against Pinocchio, ``h`` against the energy balance.

``stacked(q)`` gives the same model as 60 body velocities ``W nu`` with constant inertias
(and the platform's rotating one) for :func:`looplab.plants.parallel.project_dynamics`,
whose ``C`` makes ``Mdot - 2C`` skew-symmetric.
"""

from __future__ import annotations

import numpy as np

from ..parallel import project_dynamics, rot_zyx
from .kinematics import Geometry, rates_from_twist, skew
from .params import StewartParams


def cross(a, b) -> np.ndarray:
    """Row-wise cross product of (..., 3) arrays (numpy's ``cross`` is several times slower
    on six rows, and the simulation calls this thousands of times a second)."""
    out = np.empty(np.broadcast_shapes(np.shape(a), np.shape(b)))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def _dot(a, b) -> np.ndarray:
    return (a * b).sum(axis=-1)


class Dynamics:
    """``M*``, ``h``, ``G*`` of :class:`StewartParams` (module docstring)."""

    def __init__(self, p: StewartParams = StewartParams(), geometry: Geometry | None = None):
        self.p = p
        self.geo = geometry or Geometry(p)
        self.m = p.mass
        self.Ip = np.diag(p.inertia)
        self.gv = np.array([0.0, 0.0, -p.g])
        self.legs_on = p.leg_density > 0.0

    # -- pieces --------------------------------------------------------------------------
    def _state(self, q):
        L, r = self.geo.legs(q)
        l = np.linalg.norm(L, axis=1)
        return L, r, l, L / l[:, None]

    def inertia_L(self, q) -> np.ndarray:
        """``I_L = R I_p R^T`` (A.2b)."""
        R = rot_zyx(q[3], q[4], q[5])
        return R @ self.Ip @ R.T

    def platform_mass_matrix(self, q) -> np.ndarray:
        """``M~`` of Appendix A (the platform alone)."""
        M = np.zeros((6, 6))
        M[:3, :3] = self.m * np.eye(3)
        M[3:, 3:] = self.inertia_L(q)
        return M

    def mass_matrix(self, q) -> np.ndarray:
        """``M*`` (6 x 6, in the twist ``nu``)."""
        _, r, l, n = self._state(q)
        return self._mass(q, r, l, n)

    def _mass(self, q, r, l, n) -> np.ndarray:
        M = self.platform_mass_matrix(q)
        if not self.legs_on:
            return M
        p = self.p
        k = (p.m_t * p.e_t**2 + p.m_u * (l - p.e_u) ** 2 + p.I_t + p.I_u) / l**2
        nn = n[:, :, None] * n[:, None, :]
        Ml = k[:, None, None] * (np.eye(3) - nn) + p.m_u * nn  # (6, 3, 3)
        Ja = np.zeros((6, 3, 6))  # [I, -skew(r)]
        Ja[:, 0, 0] = Ja[:, 1, 1] = Ja[:, 2, 2] = 1.0
        Ja[:, 0, 4], Ja[:, 0, 5] = r[:, 2], -r[:, 1]
        Ja[:, 1, 3], Ja[:, 1, 5] = -r[:, 2], r[:, 0]
        Ja[:, 2, 3], Ja[:, 2, 4] = r[:, 1], -r[:, 0]
        return M + (Ja.transpose(0, 2, 1) @ Ml @ Ja).sum(axis=0)

    def eom(self, q, nu) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(M*, G* - h, J_l)`` at one state, the legs computed once: ``nudot =
        M*^-1 (J_l^T F + G* - h)``."""
        nu = np.asarray(nu, dtype=float)
        _L, r, l, n = self._state(q)
        M = self._mass(q, r, l, n)
        J = np.hstack([n, cross(r, n)])
        return M, self.gravity(q, (r, l, n)) - self.bias(q, nu, (r, l, n)), J

    def _leg_forces(self, q, nu, legs=None):
        """The force at each upper joint that the legs' inertia needs at ``nudot = 0`` (Kane's
        ``J^T m a`` per leg, in the joint's velocity), and ``r``."""
        p = self.p
        r, l, n = legs if legs is not None else self._state(q)[1:]
        cd, w = nu[:3], nu[3:]
        va = cd + cross(w, r)
        La = cross(w, cross(w, r))
        ld = _dot(n, va)
        nd = (va - ld[:, None] * n) / l[:, None]
        ldd = _dot(nd, va) + _dot(n, La)
        ndd = (La - ldd[:, None] * n - 2.0 * ld[:, None] * nd) / l[:, None]
        a_t = p.e_t * ndd
        a_u = ldd[:, None] * n + 2.0 * ld[:, None] * nd + (l - p.e_u)[:, None] * ndd
        alpha = cross(n, ndd)

        def proj(x):  # P x
            return x - _dot(n, x)[:, None] * n

        f = (p.e_t / l)[:, None] * proj(p.m_t * a_t)
        fu = p.m_u * a_u
        f += ((l - p.e_u) / l)[:, None] * proj(fu) + _dot(n, fu)[:, None] * n
        f += cross((p.I_t + p.I_u) * alpha, n) / l[:, None]
        return f, r

    def bias(self, q, nu, legs=None) -> np.ndarray:
        """``h = V* nu``: the velocity terms (Coriolis, centripetal, gyroscopic)."""
        nu = np.asarray(nu, dtype=float)
        w = nu[3:]
        h = np.zeros(6)
        h[3:] = cross(w, self.inertia_L(q) @ w)
        if self.legs_on:
            f, r = self._leg_forces(q, nu, legs)
            h[:3] += f.sum(axis=0)
            h[3:] += cross(r, f).sum(axis=0)
        return h

    def gravity(self, q, legs=None) -> np.ndarray:
        """``G*`` (B.1a): the generalised gravity force (on the right-hand side)."""
        G = np.zeros(6)
        G[:3] = self.m * self.gv
        if self.legs_on:
            p = self.p
            r, l, n = legs if legs is not None else self._state(q)[1:]
            ft = p.m_t * self.gv
            fu = p.m_u * self.gv
            nft = n @ ft
            nfu = n @ fu
            f = (p.e_t / l)[:, None] * (ft - nft[:, None] * n)
            f += ((l - p.e_u) / l)[:, None] * (fu - nfu[:, None] * n) + nfu[:, None] * n
            G[:3] += f.sum(axis=0)
            G[3:] += cross(r, f).sum(axis=0)
        return G

    def static_leg_forces(self, q) -> np.ndarray:
        """The leg forces that hold pose ``q`` at rest: ``J_l^T F = -G*``, N (push positive)."""
        return np.linalg.solve(self.geo.jacobian(q).T, -self.gravity(q))

    def accel(self, q, nu, F) -> np.ndarray:
        """``nudot`` under leg forces ``F`` (6,), N."""
        M, rhs, J = self.eom(q, nu)
        return np.linalg.solve(M, J.T @ np.asarray(F, dtype=float) + rhs)

    def energy(self, q, nu) -> tuple[float, float]:
        """``(T, U)``: kinetic ``nu^T M* nu / 2`` and potential energy (zero at ``z = 0``), J."""
        nu = np.asarray(nu, dtype=float)
        T = 0.5 * nu @ self.mass_matrix(q) @ nu
        U = self.m * self.p.g * q[2]
        if self.legs_on:
            p = self.p
            _, _, l, n = self._state(q)
            zb = self.geo.B[:, 2]
            U += p.g * np.sum(p.m_t * (zb + p.e_t * n[:, 2]) + p.m_u * (zb + (l - p.e_u) * n[:, 2]))
        return float(T), float(U)

    # -- the stacked-body form (for project_dynamics and the skew property) ------------------
    def stacked(self, q) -> tuple[np.ndarray, np.ndarray]:
        """``(W, M_bar)``: 60 body velocities ``W nu`` (platform twist; per leg tube velocity, rod
        velocity, leg angular velocity) and their block-diagonal inertia."""
        p = self.p
        _, r, l, n = self._state(q)
        W = [np.eye(6)]
        mb = [self.platform_mass_matrix(q)]
        for i in range(6):
            Ja = np.hstack([np.eye(3), -skew(r[i])])
            P = np.eye(3) - np.outer(n[i], n[i])
            W += [
                (p.e_t / l[i]) * P @ Ja,
                ((l[i] - p.e_u) / l[i] * P + np.outer(n[i], n[i])) @ Ja,
                skew(n[i]) @ Ja / l[i],
            ]
            mb += [p.m_t * np.eye(3), p.m_u * np.eye(3), (p.I_t + p.I_u) * np.eye(3)]
        Mbar = np.zeros((60, 60))
        k = 0
        for b in mb:
            s = b.shape[0]
            Mbar[k : k + s, k : k + s] = b
            k += s
        return np.vstack(W), Mbar

    def coriolis_matrix(self, q, nu, eps: float = 1e-6) -> np.ndarray:
        """``C`` with ``C nu = h`` and ``Mdot - 2C`` skew: :func:`project_dynamics` of
        :meth:`stacked`, ``Wdot`` by central differences along the motion. The platform's own
        block is ``(Omega I_L - I_L Omega) / 2 - skew(I_L omega) / 2``."""
        q = np.asarray(q, dtype=float)
        nu = np.asarray(nu, dtype=float)
        qd = rates_from_twist(q, nu)
        Wp, _ = self.stacked(q + eps * qd)
        Wm, _ = self.stacked(q - eps * qd)
        W, Mbar = self.stacked(q)
        Wdot = (Wp - Wm) / (2.0 * eps)
        Cbar = np.zeros_like(Mbar)
        IL = self.inertia_L(q)
        Om = skew(nu[3:])
        Cbar[3:6, 3:6] = 0.5 * (Om @ IL - IL @ Om) - 0.5 * skew(IL @ nu[3:])
        _, C, _ = project_dynamics(W, Wdot, Mbar, Cbar, np.zeros(60))
        return C
