"""Shared mechanics of parallel (closed-chain) robots, plain numpy.

Used by the chapter-2 planar 3-RRR robot (``plants/rrr3``), the chapter-5 Gough-Stewart
platform and any user's parallel mechanism. It is a module, not a folder, so that the plant
registry (which finds plants by folder) does not take it for a plant.

What is here:

- rotations: :func:`rot_zyx` (Z-Y-X Euler angles, chapter 5 Eq. 2) and the map from Euler
  rates to the angular velocity in the base frame, :func:`euler_rates_to_omega_zyx`;
- the projection of serial-leg (joint-space) dynamics onto the task coordinates through
  the velocity map ``qdot_legs = W xdot`` (chapter 2 Eq. 28): :func:`project_dynamics`;
- Newton-Raphson forward kinematics with a clear failure: :func:`newton_fk`;
- property checks: :func:`is_spd` (inertia symmetric positive definite) and
  :func:`skew_defect` (how far ``Mdot - 2C`` is from skew-symmetric);
- :func:`finite_difference_jacobian` (central differences), the reference the tests hold
  analytic Jacobians against.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = [
    "euler_rates_to_omega_zyx",
    "finite_difference_jacobian",
    "is_spd",
    "newton_fk",
    "project_dynamics",
    "rot_x",
    "rot_y",
    "rot_z",
    "rot_zyx",
    "skew_defect",
]


def rot_x(a: float) -> np.ndarray:
    """Rotation by ``a`` rad about x."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    """Rotation by ``a`` rad about y."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    """Rotation by ``a`` rad about z."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_zyx(phi: float, theta: float, psi: float) -> np.ndarray:
    """Z-Y-X Euler rotation ``R = Rz(psi) Ry(theta) Rx(phi)`` (chapter 5, Eq. 2).

    ``phi`` (roll, about x), ``theta`` (pitch, about y), ``psi`` (yaw, about z), in rad,
    all about the fixed base axes read right to left. Written out as the chapter prints it
    (c = cos, s = sin, 4 = phi, 5 = theta, 6 = psi)::

        [[c5 c6,  c6 s5 s4 - s6 c4,  s6 s4 + c6 s5 c4],
         [s6 c5,  c6 c4 + s6 s5 s4,  s6 s5 c4 - c6 s4],
         [-s5,    c5 s4,             c5 c4           ]]
    """
    c4, s4 = np.cos(phi), np.sin(phi)
    c5, s5 = np.cos(theta), np.sin(theta)
    c6, s6 = np.cos(psi), np.sin(psi)
    return np.array(
        [
            [c5 * c6, c6 * s5 * s4 - s6 * c4, s6 * s4 + c6 * s5 * c4],
            [s6 * c5, c6 * c4 + s6 * s5 * s4, s6 * s5 * c4 - c6 * s4],
            [-s5, c5 * s4, c5 * c4],
        ]
    )


def euler_rates_to_omega_zyx(phi: float, theta: float, psi: float) -> np.ndarray:
    """3x3 ``E`` with ``omega = E @ (phidot, thetadot, psidot)`` for :func:`rot_zyx`.

    ``omega`` is the angular velocity in the base frame, defined by
    ``Rdot = skew(omega) R``. It is not the vector of Euler rates (chapter 5, Eq. 5 keeps
    the two apart): ``omega = psidot ez + thetadot Rz(psi) ey + phidot Rz(psi) Ry(theta) ex``.
    ``E`` is singular at ``cos(theta) = 0`` (gimbal lock).
    """
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    del phi  # omega does not depend on the first rotation's angle
    return np.array([[cp * ct, -sp, 0.0], [sp * ct, cp, 0.0], [-st, 0.0, 1.0]])


def project_dynamics(
    W: np.ndarray,
    Wdot: np.ndarray,
    M_bar: np.ndarray,
    C_bar: np.ndarray,
    N_bar: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Task-space ``(M, C, N)`` of serial legs tied by ``qdot_legs = W xdot`` (chapter 2 Eq. 28).

    ``M_bar`` (n x n), ``C_bar`` (n x n) and ``N_bar`` (n,) are the stacked (block-diagonal)
    dynamics of the legs' joints, ``W`` (n x m) and ``Wdot`` map the task velocity onto
    all leg joints. By the principle of virtual work::

        M = W^T M_bar W,  C = W^T (M_bar Wdot + C_bar W),  N = W^T N_bar

    and ``M xddot + C xdot + N = W^T tau_legs``. The skew property of ``Mdot_bar - 2 C_bar``
    carries over to ``Mdot - 2 C`` (with ``Mdot = d(W^T M_bar W)/dt``).
    """
    W = np.asarray(W, dtype=float)
    Wdot = np.asarray(Wdot, dtype=float)
    M_bar = np.asarray(M_bar, dtype=float)
    C_bar = np.asarray(C_bar, dtype=float)
    N_bar = np.asarray(N_bar, dtype=float)
    n, m = W.shape
    for name, arr, shape in (
        ("Wdot", Wdot, (n, m)),
        ("M_bar", M_bar, (n, n)),
        ("C_bar", C_bar, (n, n)),
    ):
        if arr.shape != shape:
            raise ValueError(f"{name} has shape {arr.shape}; W is {W.shape}, so {shape} is needed")
    if N_bar.shape != (n,):
        raise ValueError(f"N_bar has shape {N_bar.shape}; W is {W.shape}, so ({n},) is needed")
    M = W.T @ M_bar @ W
    C = W.T @ (M_bar @ Wdot + C_bar @ W)
    N = W.T @ N_bar
    return M, C, N


def newton_fk(
    residual: Callable[[np.ndarray], np.ndarray],
    jacobian: Callable[[np.ndarray], np.ndarray],
    x0,
    tol: float = 1e-12,
    max_iter: int = 50,
) -> tuple[np.ndarray, int, float]:
    """Newton-Raphson on ``residual(x) = 0``: ``x <- x - J(x)^-1 r(x)`` (chapter 5, Eq. 3).

    For forward kinematics ``residual(x)`` is typically ``lengths(x) - measured`` and
    ``jacobian`` its derivative. Stops when the residual's 2-norm is at most ``tol``.
    Returns ``(x, iterations, final residual norm)``. Raises ``ValueError`` when it has
    not converged after ``max_iter`` steps, or when the Jacobian is singular or a value
    is not finite; the message says which and gives the residual.
    A square Jacobian is solved; a non-square one (redundant) by least squares.
    """
    if not (tol > 0):
        raise ValueError(f"tol = {tol!r}; a positive number is allowed")
    if int(max_iter) != max_iter or max_iter < 1:
        raise ValueError(f"max_iter = {max_iter!r}; a positive integer is allowed")
    x = np.array(x0, dtype=float).ravel()
    r = np.asarray(residual(x), dtype=float).ravel()
    norm = float(np.linalg.norm(r))
    it = 0
    while norm > tol:
        if it >= max_iter:
            raise ValueError(
                f"newton_fk did not converge: residual norm {norm:.3e} > tol {tol:.1e} "
                f"after max_iter = {max_iter} iterations"
            )
        if not np.all(np.isfinite(r)):
            raise ValueError(f"newton_fk: residual not finite at iteration {it}: {r}")
        J = np.asarray(jacobian(x), dtype=float)
        J = J.reshape(r.size, x.size)
        try:
            if J.shape[0] == J.shape[1]:
                dx = np.linalg.solve(J, r)
            else:
                dx = np.linalg.lstsq(J, r, rcond=None)[0]
        except np.linalg.LinAlgError as exc:
            raise ValueError(
                f"newton_fk: singular Jacobian at iteration {it} (x = {x}, residual norm {norm:.3e}): {exc}"
            ) from None
        x = x - dx
        it += 1
        r = np.asarray(residual(x), dtype=float).ravel()
        norm = float(np.linalg.norm(r))
    return x, it, norm


def is_spd(M, rtol: float = 1e-10) -> bool:
    """Whether ``M`` is symmetric (to ``rtol`` of its largest entry) and positive definite.

    Positive definite by a Cholesky factorisation of its symmetric part.
    """
    M = np.asarray(M, dtype=float)
    if M.ndim != 2 or M.shape[0] != M.shape[1] or not np.all(np.isfinite(M)):
        return False
    scale = max(float(np.max(np.abs(M))), np.finfo(float).tiny)
    if np.max(np.abs(M - M.T)) > rtol * scale:
        return False
    try:
        np.linalg.cholesky(0.5 * (M + M.T))
    except np.linalg.LinAlgError:
        return False
    return True


def skew_defect(Mdot, C) -> float:
    """``max|(Mdot - 2C) + (Mdot - 2C)^T|``: zero when ``Mdot - 2C`` is skew-symmetric.

    The passivity property of a Lagrangian mechanism whose ``C`` is built from the
    Christoffel symbols (or any ``C`` with ``Mdot = C + C^T``).
    """
    A = np.asarray(Mdot, dtype=float) - 2.0 * np.asarray(C, dtype=float)
    return float(np.max(np.abs(A + A.T)))


def finite_difference_jacobian(f: Callable[[np.ndarray], np.ndarray], x, h: float = 1e-6) -> np.ndarray:
    """Central-difference Jacobian ``J[i, j] = (f(x + h e_j) - f(x - h e_j))_i / (2h)``.

    Error O(h^2); ``f`` returns an array (flattened to the rows).
    """
    if not (h > 0):
        raise ValueError(f"h = {h!r}; a positive step is allowed")
    x = np.array(x, dtype=float).ravel()
    f0 = np.asarray(f(x), dtype=float).ravel()
    J = np.empty((f0.size, x.size))
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = h
        J[:, j] = (np.asarray(f(x + e), dtype=float).ravel() - np.asarray(f(x - e), dtype=float).ravel()) / (2.0 * h)
    return J
