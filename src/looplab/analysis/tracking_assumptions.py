"""The assumptions of adaptive PID asymptotic tracking (Tamura and Ohmori, book chapter 9)
checked on any square plant ``x' = A x + B u + d_i``, ``y = C x + d_o`` and reference model
``x_M' = A_M x_M + B_M u_M``, ``y_M = C_M x_M``; the ideal trajectories ``x*``, ``u*``.

* Assumption 1: ``rank [[A, B], [C, 0]] = n + m`` and ``lambda_i(M11) lambda_j(A_M) != 1``
  with ``[[M11, M12], [M21, M22]] = [[A, B], [C, 0]]^-1`` (the Stein equation of Appendix A
  then has one solution).
* Assumption 2: ``rank [C_M; C_M A_M] = n_M`` (Appendix B's ``S1, S2`` exist).
* Assumption 3: the zero dynamics are asymptotically stable: every invariant zero (a finite
  generalised eigenvalue of the Rosenbrock pencil) has a negative real part.
* Assumption 4: (a) ``CB = 0`` and ``CAB > 0`` (Case A, Theorem 1) or (b) ``CB > 0``
  (Case B, Corollary 1). ``> 0`` is read as symmetric positive definite: the proof's
  Lyapunov function (37) weighs ``Psi`` with ``(CAB)^-1``, a quadratic form only for a
  symmetric positive definite ``CAB``; the symmetric part alone is reported too.

Ideal trajectories (Eqs. 9-10, Appendix A): ``x* = T11 x_M + T12 u_M - M11 d_i - M12 d_o``,
``u* = T21 x_M + T22 u_M - M21 d_i - M22 d_o`` with ``T11 = M11 T11 A_M + M12 C_M``,
``T12 = M11 T11 B_M``, ``T22 = M21 T11 B_M``, ``T21 = M21 T11 A_M + M22 C_M``; Appendix B:
``[S1 S2] [C_M; C_M A_M] = T21``. The proof's ``P_xi`` (Eqs. 33-35) is :func:`p_xi`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: relative tolerance of the rank and equality tests
TOL = 1e-9


@dataclass(frozen=True)
class Check:
    """One assumption: ``ok`` and, when it fails, ``why`` names the condition and its value."""

    number: str
    name: str
    ok: bool
    why: str
    values: dict = field(default_factory=dict)


@dataclass(frozen=True)
class TrackingCheck:
    """Every assumption of the chapter on one plant and reference model.

    Attributes
    ----------
    checks : dict
        ``"1"``, ``"2"``, ``"3"``, ``"4"`` -> :class:`Check`.
    case : str or None
        ``"A"`` (Assumption 4a), ``"B"`` (4b) or None (neither holds).
    zeros : ndarray
        Invariant zeros.
    """

    checks: dict
    case: str | None
    zeros: np.ndarray

    @property
    def ok(self) -> bool:
        return all(c.ok for c in self.checks.values())

    def as_dict(self) -> dict:
        return {k: bool(c.ok) for k, c in self.checks.items()}

    def failures(self) -> list[str]:
        return [f"Assumption {c.number} ({c.name}) fails: {c.why}" for c in self.checks.values() if not c.ok]


def _square(A, B, C):
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    if A.shape != (n, n):
        raise ValueError(f"A: shape {A.shape}, need a square matrix")
    B = np.asarray(B, dtype=float).reshape(n, -1)
    m = B.shape[1]
    C = np.atleast_2d(np.asarray(C, dtype=float))
    if C.shape != (m, n):
        raise ValueError(f"C: shape {C.shape}, need ({m}, {n}): as many outputs as inputs (m = {m}), n = {n} states")
    for nm, M in (("A", A), ("B", B), ("C", C)):
        if not np.isfinite(M).all():
            raise ValueError(f"{nm}: must be finite")
    return A, B, C


def _model(A_M, B_M, C_M, m):
    A_M = np.atleast_2d(np.asarray(A_M, dtype=float))
    nm = A_M.shape[0]
    if A_M.shape != (nm, nm):
        raise ValueError(f"A_M: shape {A_M.shape}, need a square matrix")
    B_M = np.zeros((nm, 0)) if B_M is None else np.asarray(B_M, dtype=float).reshape(nm, -1)
    C_M = np.atleast_2d(np.asarray(C_M, dtype=float))
    if C_M.shape != (m, nm):
        raise ValueError(f"C_M: shape {C_M.shape}, need ({m}, {nm}): one row per plant output")
    return A_M, B_M, C_M


def rosenbrock(A, B, C) -> np.ndarray:
    """``[[A, B], [C, 0]]``."""
    A, B, C = _square(A, B, C)
    m = B.shape[1]
    return np.block([[A, B], [C, np.zeros((m, m))]])


def invariant_zeros(A, B, C) -> np.ndarray:
    """The invariant zeros of the square system ``(A, B, C, 0)``: the finite generalised
    eigenvalues ``s`` of ``[[A, B], [C, 0]] v = s [[I, 0], [0, 0]] v`` (scipy's QZ).

    Raises ValueError when the pencil is singular (every ``s`` a zero: not a regular pencil)."""
    from scipy.linalg import eig

    A, B, C = _square(A, B, C)
    n, m = A.shape[0], B.shape[1]
    M = rosenbrock(A, B, C)
    E = np.zeros_like(M)
    E[:n, :n] = np.eye(n)
    # the normal rank test: det(M - s E) = det(A - s I) det(-C (A - s I)^-1 B) is a polynomial of
    # degree <= n - m, so a regular pencil loses rank at n - m points at most and has full rank at
    # one at least of n - m + 1 distinct points; a singular one has full rank nowhere (and m > n
    # leaves no point: [C, 0] has rank <= n < m). The points are on M's own scale, so that the
    # relative rank test reads the same plant in any units (zeros of c M are c times M's): points
    # of order 1 beside a plant of entries 1e-5 made M - s E ill-conditioned and a regular pencil,
    # whose R = M had full rank for Assumption 1, was called singular
    scale = float(np.abs(M).max()) or 1.0
    points = scale * (0.7137 + 0.3191 * np.arange(n - m + 1))
    if not any(np.linalg.matrix_rank(M - s0 * E, tol=TOL * scale) == n + m for s0 in points):
        raise ValueError("invariant zeros: the Rosenbrock pencil is singular (normal rank < n + m)")
    w = eig(M, E, right=False, homogeneous_eigvals=True)
    alpha, beta = w[0], w[1]
    finite = np.abs(beta) > 1e-10 * np.maximum(1.0, np.abs(alpha))
    z = alpha[finite] / beta[finite]
    return z[np.argsort(z.real)]


def partition(A, B, C) -> tuple:
    """``(M11, M12, M21, M22)`` of ``[[A, B], [C, 0]]^-1`` (Assumption 1's rank needed)."""
    A, B, C = _square(A, B, C)
    n = A.shape[0]
    Mi = np.linalg.inv(rosenbrock(A, B, C))
    return Mi[:n, :n], Mi[:n, n:], Mi[n:, :n], Mi[n:, n:]


def stein_t11(M11, M12, A_M, C_M) -> np.ndarray:
    """The solution ``T11`` of ``T11 = M11 T11 A_M + M12 C_M`` (Appendix A, Eq. 51).

    Written with the Kronecker form ``(I - A_M^T (x) M11) vec T11 = vec(M12 C_M)`` (column
    stacking) because scipy has no solver for this two-sided (Stein / discrete Sylvester)
    form with a singular ``M11`` (which it is whenever ``CB = 0``); the size ``n n_M`` is
    small. It is unique iff no ``lambda_i(M11) lambda_j(A_M)`` is 1 (Assumption 1)."""
    n, nm = M11.shape[0], A_M.shape[0]
    K = np.eye(n * nm) - np.kron(A_M.T, M11)
    rhs = (M12 @ C_M).reshape(-1, order="F")
    return np.linalg.solve(K, rhs).reshape((n, nm), order="F")


@dataclass(frozen=True)
class IdealTrajectories:
    """Eqs. 9-10 and Appendices A-B: ``x* = T11 x_M + T12 u_M - M11 d_i - M12 d_o``,
    ``u* = T21 x_M + T22 u_M - M21 d_i - M22 d_o``, ``T21 = S1 C_M + S2 C_M A_M``."""

    T11: np.ndarray
    T12: np.ndarray
    T21: np.ndarray
    T22: np.ndarray
    M11: np.ndarray
    M12: np.ndarray
    M21: np.ndarray
    M22: np.ndarray
    S1: np.ndarray
    S2: np.ndarray

    def x_star(self, x_M, u_M, d_i, d_o) -> np.ndarray:
        """``x*`` for one ``x_M`` (n_M,) or many (n_M, k)."""
        return self.T11 @ x_M + _col(self.T12 @ u_M - self.M11 @ d_i - self.M12 @ d_o, x_M)

    def u_star(self, x_M, u_M, d_i, d_o) -> np.ndarray:
        return self.T21 @ x_M + _col(self.T22 @ u_M - self.M21 @ d_i - self.M22 @ d_o, x_M)

    def d_tilde(self, C_M, B_M, u_M, d_i, d_o) -> np.ndarray:
        """The constant of Eq. 17: ``(S2 C_M B_M - T22) u_M + M21 d_i + M22 d_o``."""
        return (self.S2 @ C_M @ B_M - self.T22) @ u_M + self.M21 @ d_i + self.M22 @ d_o


def _col(v, like):
    return v if np.ndim(like) == 1 else v[:, None]


def ideal_trajectories(A, B, C, A_M, B_M, C_M) -> IdealTrajectories:
    """The matrices of Eqs. 9-10 and 15 (Assumptions 1 and 2 needed: ValueError otherwise)."""
    A, B, C = _square(A, B, C)
    m = B.shape[1]
    A_M, B_M, C_M = _model(A_M, B_M, C_M, m)
    chk = check_assumptions(A, B, C, A_M, B_M, C_M)
    for k in ("1", "2"):
        if not chk.checks[k].ok:
            raise ValueError(f"ideal trajectories: Assumption {k} fails: {chk.checks[k].why}")
    M11, M12, M21, M22 = partition(A, B, C)
    T11 = stein_t11(M11, M12, A_M, C_M)
    T12 = M11 @ T11 @ B_M
    T22 = M21 @ T11 @ B_M
    T21 = M21 @ T11 @ A_M + M22 @ C_M
    O = np.vstack([C_M, C_M @ A_M])
    # [S1 S2] O = T21: one solution (least norm when 2m > n_M); Assumption 2 makes it exact
    S = np.linalg.lstsq(O.T, T21.T, rcond=None)[0].T
    return IdealTrajectories(T11, T12, T21, T22, M11, M12, M21, M22, S[:, :m], S[:, m:])


def _pd(M, tol=TOL):
    """(symmetric, symmetric part positive definite, min eigenvalue of the symmetric part)."""
    scale = max(1.0, float(np.abs(M).max()))
    sym = bool(np.abs(M - M.T).max() <= tol * scale)
    lam = float(np.linalg.eigvalsh(0.5 * (M + M.T)).min())
    return sym, lam > tol * scale, lam


def check_assumptions(A, B, C, A_M, B_M, C_M, tol: float = TOL) -> TrackingCheck:
    """Check Assumptions 1-4 of the chapter; each :class:`Check` says why it fails. ``tol`` is the
    relative tolerance of every rank, zero and symmetry test (``tol = 0``: exact tests)."""
    A, B, C = _square(A, B, C)
    n, m = A.shape[0], B.shape[1]
    A_M, B_M, C_M = _model(A_M, B_M, C_M, m)
    nm = A_M.shape[0]
    checks = {}
    R = rosenbrock(A, B, C)
    scale = max(1.0, float(np.abs(R).max()))
    rank = int(np.linalg.matrix_rank(R, tol=tol * scale))
    if rank < n + m:
        checks["1"] = Check(
            "1", "servo rank condition", False, f"rank [[A, B], [C, 0]] = {rank} < n + m = {n + m}", {"rank": rank}
        )
    else:
        M11 = partition(A, B, C)[0]
        prods = np.outer(np.linalg.eigvals(M11), np.linalg.eigvals(A_M)).ravel()
        gap = float(np.abs(prods - 1.0).min()) if prods.size else np.inf
        ok = gap > 1e-8
        checks["1"] = Check(
            "1",
            "servo rank condition",
            ok,
            ""
            if ok
            else f"lambda_i(M11) lambda_j(A_M) = 1 (closest |product - 1| = {gap:.3g}): Stein equation singular",
            {"rank": rank, "min_abs_product_minus_1": gap},
        )
    O = np.vstack([C_M, C_M @ A_M])
    r2 = int(np.linalg.matrix_rank(O, tol=tol * max(1.0, float(np.abs(O).max()))))
    checks["2"] = Check(
        "2",
        "reference observable from y_M, y_M'",
        r2 == nm,
        "" if r2 == nm else f"rank [C_M; C_M A_M] = {r2} < n_M = {nm}",
        {"rank": r2},
    )
    try:
        z = invariant_zeros(A, B, C)
        worst = float(z.real.max()) if z.size else -np.inf
        ok3 = worst < 0
        why3 = "" if ok3 else f"invariant zero with real part {worst:.4g} >= 0 (non-minimum phase)"
    except ValueError as exc:
        z, ok3, why3, worst = np.zeros(0, complex), False, str(exc), np.nan
    checks["3"] = Check(
        "3",
        "minimum phase (stable zero dynamics)",
        ok3,
        why3,
        {"zeros": [complex(v) for v in z], "max_real_part": worst},
    )
    CB = C @ B
    CAB = C @ A @ B
    bscale = max(1.0, float(np.abs(B).max()) * float(np.abs(C).max()))
    cb_zero = bool(np.abs(CB).max() <= tol * bscale)
    # the same tol as the rank and CB = 0 tests: "> 0" (symmetric positive definite) is judged with it too
    s_cab, pd_cab, l_cab = _pd(CAB, tol)
    s_cb, pd_cb, l_cb = _pd(CB, tol)
    vals = {"CB": CB.tolist(), "CAB": CAB.tolist(), "min_eig_sym_CB": l_cb, "min_eig_sym_CAB": l_cab}
    case = None
    if cb_zero:
        if s_cab and pd_cab:
            case, why4 = "A", ""
        else:
            why4 = "CB = 0 but CAB is not > 0: " + (
                "not symmetric" if not s_cab else f"min eigenvalue {l_cab:.4g} <= 0"
            )
            if pd_cab and not s_cab:
                why4 += " (its symmetric part is positive definite)"
    else:
        if s_cb and pd_cb:
            case, why4 = "B", ""
        else:
            why4 = "CB != 0 and CB is not > 0: " + ("not symmetric" if not s_cb else f"min eigenvalue {l_cb:.4g} <= 0")
    vals["case"] = case
    checks["4"] = Check("4", "relative degree <= 2, high-frequency gain > 0", case is not None, why4, vals)
    # the normal form's zero dynamics have n - m r states (r = 2 in Case A, 1 in Case B)
    if case is not None and ok3:
        expect = n - (2 if case == "A" else 1) * m
        if len(z) != expect:
            checks["3"] = Check(
                "3",
                "minimum phase (stable zero dynamics)",
                False,
                f"{len(z)} finite zeros, but the normal form of Case {case} has {expect} zero-dynamics states",
                checks["3"].values,
            )
    return TrackingCheck(checks, case, z)


def k_xi(H1, H2, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """``K_xi1 = eps H1^-1``, ``K_xi2 = eps H2^-1 (I + H1 / eps)`` (Eq. 33; proof only)."""
    H1, H2 = np.atleast_2d(H1), np.atleast_2d(H2)
    m = H1.shape[0]
    return eps * np.linalg.inv(H1), eps * np.linalg.inv(H2) @ (np.eye(m) + H1 / eps)


def p_xi(H1, H2, eps: float) -> np.ndarray:
    """Eq. 35: ``[[eps (H1 H2^-1 + H1^-1 H2) + H1 H2^-1 H1, H1], [H1, H2]]``, the solution
    of Eq. 34 ``P (A_xi - B_xi K_xi) + (.)^T P = -2 eps I`` for diagonal ``H1, H2 > 0``."""
    H1, H2 = np.atleast_2d(H1), np.atleast_2d(H2)
    if not eps > 0:
        raise ValueError(f"eps={eps!r}: must be > 0")
    i1, i2 = np.linalg.inv(H1), np.linalg.inv(H2)
    P1 = eps * (H1 @ i2 + i1 @ H2) + H1 @ i2 @ H1
    return np.block([[P1, H1], [H1.T, H2]])


def xi_closed_loop(H1, H2, eps: float) -> np.ndarray:
    """``A_xi - B_xi K_xi`` of Eqs. 26 and 33."""
    H1 = np.atleast_2d(H1)
    m = H1.shape[0]
    K1, K2 = k_xi(H1, H2, eps)
    return np.block([[np.zeros((m, m)), np.eye(m)], [-K1, -K2]])
