"""Multivariable PI tunings from a (continuous) LTI model, and the Lyapunov-cost tuning of
their scalars (book chapter 1, Wahab, Katebi and Balderud, Sect. 4).

With ``G(s) = C (sI - A)^-1 B``, ``G(0) = -C A^-1 B`` and the high-frequency gain ``C B``:

* M1, Davison (1976), Eq. 18: ``Kp = 0``, ``Ki = eps G(0)^-1``;
* M2, Penttinen and Koivo (1980), Eq. 19: ``Kp = rho (C B)^-1``, ``Ki = eps G(0)^-1``;
* M3, Maciejowski (1989): ``Kp = rho K_b``, ``Ki = eps K_b`` with ``K_b`` the real
  approximation of ``G(j w_b)^-1`` by ALIGN (Eq. 23, :func:`align`);
* M4, the chapter's blend, Eqs. 24-25: ``K = [alpha G(0) + (1 - alpha) C B]^-1``,
  ``Kp = rho K``, ``Ki = eps K``. (``G(0)`` is a gain and ``C B`` a gain per time unit,
  so ``alpha`` depends on the time unit; the chapter's is the day.)

The control law is ``u = Kp e + Ki int e`` (``e = r - y``), as
:mod:`looplab.controllers.mimo_pi` runs it.

Lyapunov-cost tuning (Eqs. 26-34): the loop's augmented state ``z = [x; v]``
(``v' = e``), with ``r = 0``: ``z' = A_c z``, ``A_c = [[A - B Kp C, B Ki], [-C, 0]]`` and
``u = K_z z``, ``K_z = [-Kp C, Ki]``; the cost ``J = int z'Qz + u'Ru dt = z0' P z0`` with
``A_c' P + P A_c + Q + K_z' R K_z = 0`` (Eq. 33). The chapter's ``Q`` is ``m x m``
(1e6 I) though ``z`` has ``n + m`` entries; the readings are options: ``q_on =
"integrators"`` (Q on ``v``, the default) or ``"outputs"`` (on ``y = C x``). The norm of
``P`` (Eq. 34, unspecified) is an option too: ``"2"`` (largest eigenvalue: the worst
``z0``), ``"fro"``, ``"trace"``. The scalars are found by Nelder-Mead on their logarithms
(the chapter: "the Matlab numerical optimisation function").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

METHODS = ("M1", "M2", "M3", "M4")
#: the scalars each method's gains depend on
SCALARS = {"M1": ("eps",), "M2": ("rho", "eps"), "M3": ("rho", "eps", "w_b"), "M4": ("rho", "eps", "alpha")}


def _ss(sys):
    """(A, B, C) of a continuous state space (python-control object or a tuple)."""
    if isinstance(sys, tuple):
        A, B, C = (np.atleast_2d(np.asarray(m, dtype=float)) for m in sys[:3])
    else:
        A, B, C = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C))
    n = A.shape[0]
    if A.shape != (n, n) or B.shape[0] != n or C.shape[1] != n:
        raise ValueError(f"state space: A {A.shape}, B {B.shape}, C {C.shape} do not fit")
    return A, B, C


def dc_gain(A, B, C) -> np.ndarray:
    """``G(0) = -C A^-1 B`` (Eq. 8)."""
    return -C @ np.linalg.solve(A, B)


def align(G: np.ndarray) -> np.ndarray:
    """ALIGN (Maciejowski 1989): the real ``K`` nearest to making ``G K`` diagonal with unit
    moduli, ``min_K,Theta || G K - e^{j Theta} ||_F`` (Eq. 23, with the conjugate
    transpose), column by column in closed form: for column ``i`` with ``r_i`` row ``i``
    of ``G`` and ``M = Re(G^H G)``, ``k_i = M^-1 (cos t Re r_i + sin t Im r_i)'`` where
    ``(cos t, sin t)`` is the leading eigenvector of the 2 x 2 form
    ``[Re r_i; Im r_i] M^-1 [Re r_i; Im r_i]'``. A real ``G`` gives ``G^-1``."""
    G = np.asarray(G, dtype=complex)
    if G.ndim != 2 or G.shape[0] != G.shape[1]:
        raise ValueError(f"align: need a square matrix, got {G.shape}")
    M = (G.conj().T @ G).real
    Minv = np.linalg.inv(M)
    n = G.shape[0]
    K = np.zeros((n, n))
    for i in range(n):
        ab = np.vstack([G[i].real, G[i].imag])
        w, V = np.linalg.eigh(ab @ Minv @ ab.T)
        c, s = V[:, np.argmax(w)]
        b = c * G[i].real + s * G[i].imag
        k = Minv @ b
        # the phase's sign is free: choose the one with Re (G K)_ii > 0
        if (G[i] @ k).real < 0:
            k = -k
        K[:, i] = k
    return K


@dataclass(frozen=True)
class MimoPIGains:
    """A tuning's result: ``Kp``, ``Ki`` (inputs x outputs), the method, its matrix ``K``
    (the structure the scalars multiply) and the scalars."""

    method: str
    kp: np.ndarray
    ki: np.ndarray
    K: np.ndarray
    rho: float
    eps: float
    extra: dict


def tune(sys, method: str, rho: float = 1.0, eps: float = 1.0, alpha: float = 0.5, w_b: float = 1.0) -> MimoPIGains:
    """The gains of ``method`` (M1..M4) for ``sys`` (square: as many inputs as outputs)."""
    if method not in METHODS:
        raise ValueError(f"method={method!r}: allowed {', '.join(METHODS)}")
    for name, v in (("rho", rho), ("eps", eps)):
        if not (np.isfinite(v) and v >= 0):
            raise ValueError(f"{name}={v!r}: must be a finite number >= 0")
    A, B, C = _ss(sys)
    if B.shape[1] != C.shape[0]:
        raise ValueError(f"tune: the plant is {C.shape[0]} x {B.shape[1]}; the methods need a square plant")
    G0 = dc_gain(A, B, C)
    CB = C @ B
    extra: dict = {}
    if method == "M1":
        K = np.linalg.inv(G0)
        kp, ki = np.zeros_like(K), eps * K
    elif method == "M2":
        K = np.linalg.inv(G0)
        kp, ki = rho * np.linalg.inv(CB), eps * K
        extra["Kc"] = np.linalg.inv(CB)
    elif method == "M3":
        if not (np.isfinite(w_b) and w_b > 0):
            raise ValueError(f"w_b={w_b!r}: the bandwidth must be > 0 rad per time unit")
        n = A.shape[0]
        Gb = C @ np.linalg.solve(1j * w_b * np.eye(n) - A, B)
        K = align(Gb)
        kp, ki = rho * K, eps * K
        extra["w_b"] = w_b
    else:
        if not (0.0 <= alpha <= 1.0):
            raise ValueError(f"alpha={alpha!r}: must be in [0, 1]")
        K = m4_matrix(G0, CB, alpha)
        kp, ki = rho * K, eps * K
        extra["alpha"] = alpha
    return MimoPIGains(method, kp, ki, K, float(rho), float(eps), extra)


def m4_matrix(G0: np.ndarray, CB: np.ndarray, alpha: float) -> np.ndarray:
    """Eq. 25: ``[alpha G(0) + (1 - alpha) C B]^-1``."""
    return np.linalg.inv(alpha * np.asarray(G0) + (1.0 - alpha) * np.asarray(CB))


def closed_loop(A, B, C, kp, ki):
    """``A_c`` and ``K_z`` of the loop (module docstring)."""
    m = C.shape[0]
    Ac = np.block([[A - B @ kp @ C, B @ ki], [-C, np.zeros((m, m))]])
    Kz = np.hstack([-kp @ C, ki])
    return Ac, Kz


def lyapunov_cost(sys, kp, ki, q: float = 1e6, r: float = 1e-3, q_on: str = "integrators", norm: str = "2"):
    """``(P, ||P||)`` of Eq. 33 for the gains (``(None, inf)`` if the loop is unstable, or so
    near marginal that the computed ``P`` is not positive semidefinite)."""
    from scipy.linalg import solve_continuous_lyapunov

    A, B, C = _ss(sys)
    n, m = A.shape[0], C.shape[0]
    Ac, Kz = closed_loop(A, B, C, np.asarray(kp, float), np.asarray(ki, float))
    if np.max(np.linalg.eigvals(Ac).real) >= 0:
        return None, np.inf
    if q_on == "integrators":
        Q = np.zeros((n + m, n + m))
        Q[n:, n:] = q * np.eye(m)
    elif q_on == "outputs":
        Cz = np.hstack([C, np.zeros((m, m))])
        Q = q * Cz.T @ Cz
    else:
        raise ValueError(f"q_on={q_on!r}: allowed integrators, outputs")
    R = r * np.eye(B.shape[1])
    P = solve_continuous_lyapunov(Ac.T, -(Q + Kz.T @ R @ Kz))
    if norm == "2":
        val = float(np.max(np.linalg.eigvalsh(0.5 * (P + P.T))))
    elif norm == "fro":
        val = float(np.linalg.norm(P))
    elif norm == "trace":
        val = float(np.trace(P))
    else:
        raise ValueError(f"norm={norm!r}: allowed 2, fro, trace")
    # J = int z'Qz + u'Ru dt >= 0: the P of a stable loop is positive semidefinite (Q + Kz' R Kz
    # is). Beside a marginal loop (integrator poles at -1e-19 when eps -> 0) the solve loses that
    # and returns a P of either sign, whose norm a search would take for a low (even negative)
    # cost: no finite cost is read from it, as from an unstable loop
    lam = np.linalg.eigvalsh(0.5 * (P + P.T))
    if lam[0] < -1e-9 * np.abs(lam).max():
        return None, np.inf
    return P, val


def optimise_scalars(
    sys,
    method: str,
    start: dict,
    q: float = 1e6,
    r: float = 1e-3,
    q_on: str = "integrators",
    norm: str = "2",
    free: tuple = ("rho", "eps"),
    maxiter: int = 400,
) -> tuple[MimoPIGains, float]:
    """Minimise ``||P||`` (Eq. 34) over the method's scalars named in ``free`` (M1: eps;
    M2: rho, eps; M3: those and w_b; M4: those and alpha; a named scalar the method does not
    use is left out), from ``start`` (``rho``, ``eps``, ``alpha``, ``w_b``; a missing one takes
    :func:`tune`'s default), by scipy's
    Nelder-Mead (``xatol`` 1e-4, ``fatol`` 1e-9, at most ``maxiter`` iterations) on their
    logarithms (``alpha`` on its logit). Returns the gains and the cost."""
    from scipy.optimize import minimize

    for f in free:
        if f not in SCALARS["M4"] + ("w_b",):
            raise ValueError(f"free: {f!r} is not one of rho, eps, alpha, w_b")
    # a scalar the method does not use would only add a flat direction to the simplex
    names = [f for f in free if f in SCALARS.get(method, ())]
    base = {"rho": 1.0, "eps": 1.0, "alpha": 0.5, "w_b": 1.0, **start}

    def unpack(z):
        p = dict(base)
        for k, v in zip(names, z):
            p[k] = 1.0 / (1.0 + np.exp(-v)) if k == "alpha" else float(np.exp(v))
        return p

    def pack(p):
        return [np.log(p[k] / (1.0 - p[k])) if k == "alpha" else np.log(p[k]) for k in names]

    def cost(z):
        p = unpack(z)
        g = tune(sys, method, **p)
        return lyapunov_cost(sys, g.kp, g.ki, q, r, q_on, norm)[1]

    # an unstable loop costs inf on purpose; Nelder-Mead's convergence test then subtracts
    # infinities, which numpy would report as a warning to the user on every such search
    with np.errstate(invalid="ignore"):
        res = minimize(
            cost, pack(base), method="Nelder-Mead", options={"maxiter": maxiter, "xatol": 1e-4, "fatol": 1e-9}
        )
    p = unpack(res.x)
    return tune(sys, method, **p), float(res.fun)
