"""Kinematics of the chapter-2 planar 3-RRR robot (book ch. 2, Eqs. 1-14), plain numpy.

Leg i: the active joint at ``A_i`` turns the proximal link (angle ``theta_i`` from the x
axis), the passive joint ``P_i = A_i + L e(theta_i)`` turns the distal link by
``alpha_i`` *relative to* the proximal one, and all three distal links meet at the end
effector ``X = P_i + L e(theta_i + alpha_i)`` (``e(a) = (cos a, sin a)``).

- forward kinematics (Eqs. 4-6): ``X`` is the circumcentre of ``P_1 P_2 P_3``, since every
  distal link has the same length: :func:`forward`;
- inverse kinematics (Eqs. 8-10): per leg ``phi cos(theta) + gamma sin(theta) = xi`` with
  ``phi = 2L(x - x_A)``, ``gamma = 2L(y - y_A)``, ``xi = |X - A|^2``, so
  ``theta = atan2(gamma, phi) + sigma acos(xi / sqrt(phi^2 + gamma^2))``, ``sigma = +-1``:
  2^3 = 8 branches (:data:`BRANCHES`), written with atan2/acos rather than the text's
  arctan of a ratio; :func:`inverse`;
- differential kinematics (Eqs. 11-14): ``thetadot = S Xdot``, ``alphadot = H Xdot``,
  ``qdot = W Xdot`` with ``q = (theta_1..3, alpha_1..3)`` (Eq. 3): :func:`jacobians`, and
  ``Wdot`` for the dynamics (derived here: the text does not write it).
"""

from __future__ import annotations

import math

import numpy as np

#: the 8 branch sign vectors (sigma_1, sigma_2, sigma_3), lettered a-h. A reading: Fig. 4 is
#: not in the text, which calls "a" and "e" preferable; here they are the two symmetric
#: branches, every elbow turned the same way, (+,+,+) and (-,-,-)
BRANCHES = ((1, 1, 1), (1, 1, -1), (1, -1, 1), (-1, 1, 1), (-1, -1, -1), (-1, -1, 1), (-1, 1, -1), (1, -1, -1))


def base_points(d: float) -> np.ndarray:
    """Active-joint centres ``A_i`` (3x2, m): an equilateral triangle of side ``d`` with
    ``A_1`` at the origin and ``A_2`` on the x axis (the text gives no coordinates)."""
    return np.array([[0.0, 0.0], [d, 0.0], [0.5 * d, 0.5 * math.sqrt(3.0) * d]])


def centre(d: float) -> np.ndarray:
    """The base triangle's centroid (the home pose), m."""
    return base_points(d).mean(axis=0)


def passive_points(theta, A, L: float) -> np.ndarray:
    """``P_i = A_i + L (cos theta_i, sin theta_i)`` (Eq. 6), 3x2."""
    theta = np.asarray(theta, dtype=float)
    return A + L * np.column_stack((np.cos(theta), np.sin(theta)))


def forward(theta, A, L: float) -> np.ndarray:
    """End effector from the active angles: the circumcentre of P1 P2 P3 (Eqs. 4-5).

    Raises ValueError where the three points are collinear (no circumcentre)."""
    P = passive_points(theta, A, L)
    (x1, y1), (x2, y2), (x3, y3) = P
    den = 2.0 * (x1 * (y2 - y3) + x2 * (y3 - y1) + x3 * (y1 - y2))
    scale = max(float(np.max(np.abs(P))), 1e-300) ** 2
    if abs(den) <= 1e-14 * scale:
        raise ValueError(f"forward kinematics: P1, P2, P3 collinear at theta={np.asarray(theta).tolist()}")
    n1, n2, n3 = x1 * x1 + y1 * y1, x2 * x2 + y2 * y2, x3 * x3 + y3 * y3
    x = (n1 * (y2 - y3) + n2 * (y3 - y1) + n3 * (y1 - y2)) / den
    y = (n1 * (x3 - x2) + n2 * (x1 - x3) + n3 * (x2 - x1)) / den
    return np.array([x, y])


def wrap(a):
    """Angle(s) wrapped to [-pi, pi)."""
    return (np.asarray(a, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


def reachable(X, A, L: float) -> bool:
    """Whether every leg reaches ``X``: ``|X - A_i| <= 2 L`` and ``> 0``."""
    rho = np.linalg.norm(np.asarray(X, dtype=float) - A, axis=1)
    return bool(np.all(rho <= 2.0 * L) and np.all(rho > 0.0))


def inverse(X, A, L: float, branch=BRANCHES[0]) -> tuple[np.ndarray, np.ndarray]:
    """Active and passive angles ``(theta, alpha)`` of one branch (Eqs. 8-10), rad.

    ``branch`` is a sign vector of :data:`BRANCHES` (or its index). ``alpha`` is wrapped to
    [-pi, pi). Raises ValueError where a leg cannot reach ``X``."""
    if isinstance(branch, (int, np.integer)):
        branch = BRANCHES[int(branch)]
    X = np.asarray(X, dtype=float)
    D = X - A
    phi = 2.0 * L * D[:, 0]
    gam = 2.0 * L * D[:, 1]
    xi = D[:, 0] ** 2 + D[:, 1] ** 2
    r = np.sqrt(phi * phi + gam * gam)
    c = np.divide(xi, r, out=np.full_like(xi, np.inf), where=r > 0)
    if np.any(c > 1.0 + 1e-12) or np.any(r == 0):
        bad = int(np.argmax(np.where(r > 0, c, np.inf)))
        raise ValueError(
            f"inverse kinematics: X={X.tolist()} out of reach of leg {bad + 1} "
            f"(|X - A| = {math.sqrt(xi[bad]):.4g} m, allowed (0, 2L = {2 * L:.4g}] m)"
        )
    sig = np.asarray(branch, dtype=float)
    theta = np.arctan2(gam, phi) + sig * np.arccos(np.minimum(c, 1.0))
    # Eq. 10 with atan2: the distal link's direction minus theta
    alpha = wrap(np.arctan2(D[:, 1] - L * np.sin(theta), D[:, 0] - L * np.cos(theta)) - theta)
    return wrap(theta), alpha


def jacobians(theta, alpha, L: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``S`` (3x2, Eq. 11), ``H`` (3x2, Eqs. 12-13) and ``W = [S; H]`` (6x2, Eq. 14), 1/m.

    ``S_i = e(theta_i + alpha_i)^T / (L sin alpha_i)``, ``H_i = -d_i^T / (L^2 sin alpha_i)``
    with ``d_i = X - A_i = L (e(theta_i) + e(theta_i + alpha_i))``. Singular (infinite)
    where a ``sin alpha_i = 0`` (a leg stretched or folded)."""
    theta = np.asarray(theta, dtype=float)
    alpha = np.asarray(alpha, dtype=float)
    psi = theta + alpha
    s = L * np.sin(alpha)
    S = np.column_stack((np.cos(psi), np.sin(psi))) / s[:, None]
    dvec = L * np.column_stack((np.cos(theta) + np.cos(psi), np.sin(theta) + np.sin(psi)))
    H = -dvec / (L * s)[:, None]
    return S, H, np.vstack((S, H))


def jacobian_rates(theta, alpha, Xdot, L: float) -> tuple[np.ndarray, np.ndarray]:
    """``(W, Wdot)`` at joint angles ``(theta, alpha)`` moving with end-effector velocity
    ``Xdot`` (derived by differentiating Eqs. 11-13 in time)."""
    theta = np.asarray(theta, dtype=float)
    alpha = np.asarray(alpha, dtype=float)
    Xdot = np.asarray(Xdot, dtype=float)
    S, H, W = jacobians(theta, alpha, L)
    thd = S @ Xdot
    ald = H @ Xdot
    psi = theta + alpha
    psd = thd + ald
    sa, ca = np.sin(alpha), np.cos(alpha)
    e_psi = np.column_stack((np.cos(psi), np.sin(psi)))
    n_psi = np.column_stack((-np.sin(psi), np.cos(psi)))
    e_th = np.column_stack((np.cos(theta), np.sin(theta)))
    n_th = np.column_stack((-np.sin(theta), np.cos(theta)))
    # S_i = e_psi / (L sa):  d/dt = (psd n_psi sa - e_psi ca ald) / (L sa^2)
    Sd = (psd[:, None] * n_psi * sa[:, None] - e_psi * (ca * ald)[:, None]) / (L * sa * sa)[:, None]
    # H_i = -(e_th + e_psi) / (L sa)
    num = thd[:, None] * n_th + psd[:, None] * n_psi
    Hd = -(num * sa[:, None] - (e_th + e_psi) * (ca * ald)[:, None]) / (L * sa * sa)[:, None]
    return W, np.vstack((Sd, Hd))


def branch_name(index: int) -> str:
    """The letter a-h of :data:`BRANCHES` ``[index]`` (a reading of Fig. 4, see there)."""
    return "abcdefgh"[index]
