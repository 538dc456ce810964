"""The minimum-variance sampled-data LQG controller (book chapter 6, Sect. 3.2).

Control law: the continuous cost ``J = lim (1/Nh) E int (y^2 + lam u^2) dt`` under a
zero-order hold is a discrete LQ problem with a cross term (Eq. 35); its weights
``Q1, q12, q2`` are period averages of ``y^2`` (:func:`looplab.engine.lti.period_quadratic`)
and the gain comes from the discrete Riccati equation with the cross term
(``scipy.linalg.solve_discrete_are(..., s=q12)``, Eq. 40). It acts on the plant states
only (control path and disturbance; noise and filter states have no weight).

Estimator: the limiting Kalman filter of the whole sampled system (Eqs. 47-49). The
noise is coloured and lives in the state, so there is no measurement-noise term: the
filter Riccati equation has ``R = 0`` (scipy's generalised-eigenvalue solver takes it;
the residual is checked).

The engine-facing step :func:`dss_step` runs the filter and the law as one discrete
linear controller of the measured signal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.kernel import kernel
from ..core.layout import layout, pack

#: the head of :func:`dss_step`'s parameters: the state's length n; then F (n*n, row major), g, kf, d, L
H = layout("MVLQGHead", "n")
N_HEAD = len(H)

# scipy.linalg (via engine.lti too) is imported where a design needs it: the registry
# imports every controller module to list the generic controllers, and scipy.linalg
# would be ~0.25 s of each ``looplab simulate`` start that designs no LQG


def _sla():
    """scipy.linalg, imported on first use; kept as the module's ``sla`` (where a test puts
    a stand-in solver)."""
    mod = globals().get("sla")
    if mod is None:
        import scipy.linalg as mod

        globals()["sla"] = mod
    return mod


def __getattr__(name: str):
    if name == "sla":  # ``lqg.sla`` before any design: scipy.linalg, imported now
        return _sla()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass(frozen=True)
class MVLQG:
    """A designed MV LQG controller on the full sampled state ``x`` (length n).

    Attributes
    ----------
    L : ndarray (n,)
        Feedback ``u_i = L' xhat_{i|i}`` (``L = -k_x`` of Eq. 39, zero over noise and
        filter states).
    kf : ndarray (n,)
        Kalman gain (Eq. 49).
    F, g, W : ndarray
        The exact sampled model (Eqs. 42-46).
    d : ndarray (n,)
        Sampled signal ``z_i = d' x_i``.
    h : float
        Period, s.
    """

    L: np.ndarray
    kf: np.ndarray
    F: np.ndarray
    g: np.ndarray
    W: np.ndarray
    d: np.ndarray
    h: float

    def pack(self) -> np.ndarray:
        """Parameters of :func:`dss_step`: ``[n, F, g, kf, d, L]`` (the head: :data:`H`)."""
        n = len(self.d)
        return np.concatenate((pack(H, n=n), self.F.ravel(), self.g, self.kf, self.d, self.L))

    def initial_state(self) -> np.ndarray:
        """``xhat_{0|-1} = 0`` and a scratch copy (2n)."""
        return np.zeros(2 * len(self.d))


def lq_gain(A, b, d_y, plant_idx, h: float, lam: float = 0.0) -> np.ndarray:
    """Sampled-data LQ gain ``k_x`` on the plant states ``plant_idx`` (Eqs. 35-40).

    Returns ``k_x`` padded with zeros to the full state, for ``u_i = -k_x' x_i``.
    """
    if not lam >= 0:
        raise ValueError(f"lam={lam!r}: the control weight must be >= 0")
    idx = np.asarray(plant_idx)
    Ap = np.asarray(A)[np.ix_(idx, idx)]
    bp = np.asarray(b)[idx]
    dp = np.asarray(d_y)[idx]
    other = np.setdiff1d(np.arange(len(b)), idx)
    if np.any(np.asarray(A)[np.ix_(idx, other)] != 0):
        raise ValueError("plant_idx: the plant states must not depend on the other states")
    n = len(idx)
    from ..engine.lti import discretize, period_quadratic

    Fp, gp, _ = discretize(Ap, bp, np.zeros((n, 1)), h)
    Q, _ = period_quadratic(Ap, bp, np.zeros((n, 1)), np.outer(dp, dp), h)
    Q1, q12, q2 = Q[:n, :n], Q[:n, n:], Q[n:, n:] + lam
    K = _sla().solve_discrete_are(Fp, gp.reshape(-1, 1), Q1, q2, s=q12)
    kx = np.linalg.solve(q2 + gp @ K @ gp, (gp @ K @ Fp + q12.T)).ravel()
    full = np.zeros(len(b))
    full[idx] = kx
    return full


def kalman_gain(F, W, d) -> np.ndarray:
    """Limiting Kalman gain ``k^f = Sigma d/(d' Sigma d)`` of ``x+ = F x + w``,
    ``z = d' x`` without measurement noise (Eq. 49); ``Sigma`` the one-step prediction
    covariance."""
    dcol = np.asarray(d, float).reshape(-1, 1)
    S = _sla().solve_discrete_are(np.asarray(F).T, dcol, np.asarray(W), np.zeros((1, 1)))
    Sd = S @ dcol.ravel()
    den = float(dcol.ravel() @ Sd)
    res = W + F @ (S - np.outer(Sd, Sd) / den) @ F.T - S
    # `not ... <=`: a nan residual (d' Sigma d = 0, e.g. W = 0) fails too, instead of giving a nan gain
    if not np.all(np.isfinite(S)) or not den > 0 or not np.abs(res).max() <= 1e-8 * max(1.0, np.abs(S).max()):
        raise ValueError(
            f"kalman_gain: the filter Riccati equation has no reliable solution (residual {np.abs(res).max():.3g})"
        )
    return Sd / den


def design_mv_lqg(A, b, C, d_y, d, plant_idx, h: float, lam: float = 0.0) -> MVLQG:
    """MV LQG (``lam = 0``) for ``dx = A x + b u + C xi``, output ``y = d_y' x``, sampled
    signal ``z = d' x``; the law acts on ``plant_idx``."""
    from ..engine.lti import discretize

    F, g, W = discretize(A, b, C, h)
    kx = lq_gain(A, b, d_y, plant_idx, h, lam)
    kf = kalman_gain(F, W, d)
    return MVLQG(-kx, kf, F, g, W, np.asarray(d, float), float(h))


@kernel
def dss_step(s, p, y, v, r, rd, rdd):
    """Engine step of :class:`MVLQG`: measurement update, command, time update.

    ``s[:n]`` holds ``xhat_{i|i-1}``, ``s[n:2n]`` is scratch. The regulated signal is
    ``y - r`` (the chapter's reference is 0).
    """
    n = int(p[H.n])
    iF = N_HEAD
    ig = iF + n * n
    ik = ig + n
    idd = ik + n
    iL = idd + n
    innov = y - r
    for j in range(n):
        innov -= p[idd + j] * s[j]
    u = 0.0
    for j in range(n):
        s[n + j] = s[j] + p[ik + j] * innov
        u += p[iL + j] * s[n + j]
    for i in range(n):
        acc = p[ig + i] * u
        for j in range(n):
            acc += p[iF + i * n + j] * s[n + j]
        s[i] = acc
    return u
