"""Assumed modes of the chapter-8 link (Eqs. 3-9): a clamped-free Euler-Bernoulli beam with a
tip mass, on a hub of inertia ``I_h``.

The deflection in the rotating frame is ``delta(x, t) = sum_i phi_i(x) q_i(t)`` with
``phi_i`` the eigenfunctions of the clamped-free beam carrying the tip mass ``m_t`` (the
boundary conditions of Eqs. 5-8 with the hub held). With ``beta = beta_i L``,
``mu = m_t / (rho L)``, the frequency equation is (Blevins, *Formulas for natural frequency
and mode shape*, table 8-1, clamped-free with tip mass)::

    1 + cos(beta) cosh(beta) + mu beta (cos(beta) sinh(beta) - sin(beta) cosh(beta)) = 0

solved root by root by a bracketing root finder (scipy.optimize.brentq) on the brackets
``((i - 1) pi, i pi)`` (one root each, i >= 1). Lagrange's equations of the kinetic energy
``1/2 I_h theta'^2 + 1/2 int rho (x theta' + delta')^2 dx + 1/2 m_t (L theta' + delta'(L))^2``
and the strain energy ``1/2 int EI delta''^2 dx`` give (Eq. 9 for the hub, Eq. 4 projected
on each mode: Galerkin)::

    [m_tt  m_tq] [theta'']   [0  0] [theta]   [T]
    [m_qt  M_qq] [q''    ] + [0  K] [q    ] = [0]

    m_tt = I_h + rho L^3 / 3 + m_t L^2
    m_tq_i = rho int x phi_i dx + m_t L phi_i(L)
    M_qq_ij = rho int phi_i phi_j dx + m_t phi_i(L) phi_j(L)   (diagonal: the modes are orthogonal)
    K_ij = EI int phi_i'' phi_j'' dx                            (= omega_i^2 M_qq_ii on the diagonal)

The integrals are Gauss-Legendre quadratures of the analytic shapes (not the orthogonality
relations), so that the diagonal of ``M_qq`` and ``K`` is a check of the roots and shapes
(tests/test_ch08_beam.py). The shapes are written in a form without the cancellation of
``cosh - sinh`` at large ``beta x``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: the largest number of modes (the shapes' exponentials stay well inside float range)
MAX_MODES = 12
#: Gauss-Legendre points of the Galerkin integrals
QUAD_POINTS = 200


def frequency_function(beta: float, mu: float) -> float:
    """The clamped-free frequency equation with the tip-mass ratio ``mu = m_t / (rho L)``,
    divided by ``cosh(beta)`` (the same roots, no overflow)."""
    c, s = math.cos(beta), math.sin(beta)
    return 1.0 / math.cosh(beta) + c + mu * beta * (c * math.tanh(beta) - s)


def roots(n: int, mu: float = 0.0) -> np.ndarray:
    """The first ``n`` roots ``beta_i L`` of :func:`frequency_function` (brentq, one bracket
    ``((i-1) pi, i pi)`` per root: the divided function is ``cos`` plus terms that keep one sign
    change in each such interval for ``mu >= 0``)."""
    from scipy.optimize import brentq

    if not (isinstance(n, (int, np.integer)) and 1 <= n <= MAX_MODES):
        raise ValueError(f"modes={n!r}: must be a whole number from 1 to {MAX_MODES}")
    if not (math.isfinite(mu) and mu >= 0):
        raise ValueError(f"mu={mu!r}: the tip-mass ratio must be a finite number >= 0")
    out = []
    for i in range(1, n + 1):
        a, b = (i - 1) * math.pi + 1e-9, i * math.pi
        fa, fb = frequency_function(a, mu), frequency_function(b, mu)
        if fa * fb > 0:  # pragma: no cover - the bracket argument above says it cannot happen
            raise RuntimeError(f"no sign change of the frequency equation on ({a}, {b}) with mu={mu}")
        out.append(brentq(frequency_function, a, b, args=(mu,), xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200))
    return np.array(out)


def sigma(beta: float) -> float:
    """The shape's ratio from the free end's zero moment (Eq. 7): phi''(L) = 0."""
    return (math.cosh(beta) + math.cos(beta)) / (math.sinh(beta) + math.sin(beta))


def _one_minus_sigma(beta: float) -> float:
    # 1 - sigma without cancellation: (sinh + sin - cosh - cos) / (sinh + sin), sinh - cosh = -e^-b
    return (-math.exp(-beta) + math.sin(beta) - math.cos(beta)) / (math.sinh(beta) + math.sin(beta))


def shape(beta: float, xi, derivative: int = 0) -> np.ndarray:
    """The clamped-free shape ``phi(xi) = cosh(b xi) - cos(b xi) - sigma (sinh(b xi) - sin(b xi))``
    (xi = x / L) or its ``derivative``-th derivative in xi (0-3), unnormalised."""
    xi = np.asarray(xi, dtype=float)
    y = beta * xi
    s = sigma(beta)
    oms = _one_minus_sigma(beta)
    # cosh y - s sinh y = ((1 - s) e^y + (1 + s) e^-y) / 2; its derivatives alternate the sign of e^-y
    ep, em = np.exp(y), np.exp(-y)
    sign = -1.0 if derivative % 2 else 1.0
    hyper = 0.5 * (oms * ep + sign * (1.0 + s) * em)
    trig = [
        -np.cos(y) + s * np.sin(y),
        np.sin(y) + s * np.cos(y),
        np.cos(y) - s * np.sin(y),
        -np.sin(y) - s * np.cos(y),
    ][derivative]
    return beta**derivative * (hyper + trig)


@dataclass(frozen=True)
class Modes:
    """The Galerkin model of :func:`assumed_modes` (SI units).

    Attributes
    ----------
    beta_L : ndarray
        The roots ``beta_i L``.
    omega : ndarray
        The clamped (hub held) natural frequencies, rad/s.
    scale : ndarray
        Each shape's factor: ``phi_i(L) = 1`` (a mode's coordinate is its tip deflection, m).
    M : ndarray
        (n+1, n+1) mass matrix over ``[theta, q_1..q_n]``.
    K : ndarray
        (n+1, n+1) stiffness matrix (row and column 0 zero: the hub is free).
    tip : ndarray
        ``phi_i(L)`` (all 1).
    root_curvature : ndarray
        ``phi_i''(0)`` (1/m^2): the root strain is ``(h/2) sum phi_i''(0) q_i``.
    """

    beta_L: np.ndarray
    omega: np.ndarray
    scale: np.ndarray
    M: np.ndarray
    K: np.ndarray
    tip: np.ndarray
    root_curvature: np.ndarray


def assumed_modes(n: int, EI: float, rho: float, L: float, I_h: float, m_t: float) -> Modes:
    """The hub-beam-tip-mass model on ``n`` clamped-free-with-tip-mass modes (module docstring)."""
    for name, v in (("EI", EI), ("rho", rho), ("L", L), ("I_h", I_h)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name}={v!r}: must be a finite number > 0")
    mu = m_t / (rho * L)
    b = roots(n, mu)
    xg, wg = np.polynomial.legendre.leggauss(QUAD_POINTS)
    xi = 0.5 * (xg + 1.0)  # on [0, 1]
    wx = 0.5 * wg * L  # dx weights
    phi = np.array([shape(bi, xi) for bi in b])
    tip_raw = np.array([shape(bi, 1.0) for bi in b])
    scale = 1.0 / tip_raw
    phi = phi * scale[:, None]
    d2 = np.array([shape(bi, xi, 2) for bi in b]) * scale[:, None] / L**2
    x = xi * L
    M = np.zeros((n + 1, n + 1))
    K = np.zeros((n + 1, n + 1))
    M[0, 0] = I_h + rho * L**3 / 3.0 + m_t * L**2
    M[0, 1:] = M[1:, 0] = rho * (phi * x) @ wx + m_t * L  # phi_i(L) = 1
    M[1:, 1:] = rho * (phi * wx) @ phi.T + m_t
    K[1:, 1:] = EI * (d2 * wx) @ d2.T
    omega = b**2 / L**2 * math.sqrt(EI / rho)
    d2_0 = np.array([shape(bi, 0.0, 2) for bi in b]) * scale / L**2
    return Modes(b, omega, scale, M, K, np.ones(n), d2_0)
