"""The constraints of Theorems 1-3 for one fictitious data set.

A data set is ``e`` (``(n, m)``, the plant input) and the regressors ``Phi`` (``(m, n, v)``:
for loop ``i`` the columns ``[y_i, y_Ii, y_Di][:v]``), so that the controller's output is
``u_i = Phi_i x_i`` with ``x_i = ([K_P]_ii, [K_I]_ii, [K_D]_ii)[:v]``. The stacked gain
vector is ``x = (x_1, ..., x_m)``; constraints are rows ``a . x >= b`` (the text's strict
``>`` with a relative margin ``tol``).

* :func:`theorem1`: Eq. 27 with ``u0`` of Eqs. 30-31 (the tangent plane to the sphere
  centred at ``-e`` of radius ``||e||/gamma_1`` at the point where the segment to the
  stabilising ``u_a`` meets it): sufficient for (17) ``||e||_2T < gamma_1 ||w||_2T``.
* :func:`theorem2_linear`: ``gamma_2 = 1``, Eq. 35 (the text's Theorem 2 cites (36): a typo).
* :func:`theorem2_cone`: ``gamma_2 < 1``, Eq. 38 as ``beta ||u||^2 <= 2 <e, u> + <e, e>``,
  ``beta = 1/gamma_2^2 - 1 > 0``: a second-order cone, equivalent to the LMI (39) with its
  lower-right block ``gamma_2^2/(1 - gamma_2^2) Sigma^-1`` (the printed ``gamma_2/(...)`` is a
  typo: (39) as printed is not (38)).
* :func:`theorem3`: ``gamma_2 > 1``, Theorem 1 with ``e -> e~ = gamma_2^2/(gamma_2^2 - 1) e``
  and ``gamma_1 -> gamma_2`` (Eq. 37).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DataSet:
    """``e``: ``(n, m)``; ``Phi``: ``(m, n, v)``; ``dt``; ``weights``: the inner product's
    quadrature weights per sample (``dt`` each for the rectangle rule)."""

    e: np.ndarray
    Phi: np.ndarray
    weights: np.ndarray
    tag: tuple = ()

    @property
    def m(self) -> int:
        return self.e.shape[1]

    @property
    def v(self) -> int:
        return self.Phi.shape[2]

    def ip(self, a: np.ndarray, b: np.ndarray) -> float:
        return float(np.einsum("n,nk,nk->", self.weights, a.reshape(a.shape[0], -1), b.reshape(b.shape[0], -1)))

    def u(self, x: np.ndarray) -> np.ndarray:
        """The controller output ``(n, m)`` for the stacked gains ``x``."""
        X = np.asarray(x, dtype=float).reshape(self.m, self.v)
        return np.einsum("inv,iv->ni", self.Phi, X)

    def rows(self, r: np.ndarray) -> np.ndarray:
        """``a`` with ``a . x = <r, u(x)>`` (``a_i = <r_i, Phi_i>``)."""
        return np.einsum("n,ni,inv->iv", self.weights, r, self.Phi).ravel()


@dataclass(frozen=True)
class Linear:
    """``a . x >= b``; ``q0`` the tangent point's parameter (``< 1``: ``K_a`` strictly inside)."""

    a: np.ndarray
    b: float
    q0: float = float("nan")
    kind: str = ""
    tag: tuple = ()


@dataclass(frozen=True)
class Cone:
    """``beta ||u(x)||^2 <= 2 <e, u(x)> + <e, e>``, written ``beta ||R x||^2 <= p . x + c``."""

    R: np.ndarray
    p: np.ndarray
    c: float
    beta: float
    tag: tuple = ()


def _tangent(d: DataSet, e: np.ndarray, gamma: float, x_a: np.ndarray, kind: str) -> Linear:
    u_a = d.u(x_a)
    ee = d.ip(e, e)
    ue = d.ip(u_a + e, u_a + e)
    if ue <= 0:
        raise ValueError(f"data set {d.tag}: u_a + e is zero; K_a gives no tangent point")
    q0 = float(np.sqrt(ee / ue) / gamma)
    u0 = q0 * u_a - (1 - q0) * e
    a = d.rows(e + u0)
    b = 0.5 * ((1 / gamma**2 - 1) * ee + d.ip(u0, u0))
    return Linear(a, float(b), q0, kind, d.tag)


def theorem1(d: DataSet, gamma1: float, x_a: np.ndarray) -> Linear:
    """Eq. 27 with Eqs. 30-31 for the stabilising gains ``x_a``."""
    if not gamma1 > 1:
        raise ValueError(f"gamma1={gamma1!r}: must be > 1 (S_I(0) = 0 and |S_I| -> 1 at high frequency)")
    return _tangent(d, d.e, gamma1, x_a, "theorem1")


def theorem2_linear(d: DataSet) -> Linear:
    """``gamma_2 = 1``: ``2 <e, u> + <e, e> > 0`` (Eq. 35)."""
    return Linear(2 * d.rows(d.e), -d.ip(d.e, d.e), kind="theorem2", tag=d.tag)


def theorem2_cone(d: DataSet, gamma2: float) -> Cone:
    if not 0 < gamma2 < 1:
        raise ValueError(f"gamma2={gamma2!r}: the cone form is for 0 < gamma2 < 1")
    # ||u||^2 = sum_i x_i^T Q_i x_i with Q_i the Gram matrix of loop i's regressors (Eq. 38);
    # Q_i = U_i^T Sigma_i U_i (eigen-decomposition, the text's SVD) gives the small factor
    # R = blockdiag(Sigma_i^1/2 U_i), ||u||^2 = ||R x||^2: v rows per loop instead of n
    m, _n, v = d.Phi.shape
    R = np.zeros((m * v, m * v))
    for i in range(m):
        Q = np.einsum("n,nk,nl->kl", d.weights, d.Phi[i], d.Phi[i])
        s, U = np.linalg.eigh(Q)
        R[i * v : (i + 1) * v, i * v : (i + 1) * v] = np.sqrt(np.clip(s, 0, None))[:, None] * U.T
    return Cone(R, 2 * d.rows(d.e), d.ip(d.e, d.e), 1 / gamma2**2 - 1, d.tag)


def theorem3(d: DataSet, gamma2: float, x_a: np.ndarray) -> Linear:
    if not gamma2 > 1:
        raise ValueError(f"gamma2={gamma2!r}: Theorem 3 is for gamma2 > 1")
    et = gamma2**2 / (gamma2**2 - 1) * d.e
    return _tangent(d, et, gamma2, x_a, "theorem3")


def satisfies_17(d: DataSet, x: np.ndarray, gamma1: float) -> tuple[bool, float]:
    """(17) on this data set: ``||e||_2T < gamma_1 ||w||_2T`` with ``w = e + u(x)``; and the ratio."""
    w = d.e + d.u(x)
    r = float(np.sqrt(d.ip(d.e, d.e) / d.ip(w, w)))
    return r < gamma1, r


def ratio_18(d: DataSet, x: np.ndarray) -> float:
    """``||u||_2T / ||w||_2T`` (the quantity (18) bounds by ``gamma_2``)."""
    u = d.u(x)
    w = d.e + u
    return float(np.sqrt(d.ip(u, u) / d.ip(w, w)))
