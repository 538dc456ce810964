"""Exact stationary variances of a sampled-data loop (book chapter 6, Eqs. 24-28, 50-53).

A continuous plant ``dx = A x + b u + C xi`` (xi unit white noise) is sampled every ``h``
(signal ``z_i = d' x(ih)``) by a discrete linear controller whose command is held. Over
one period the plant is exactly ``x_{i+1} = F x_i + g u_i + w_i``, ``cov w = W``
(:func:`looplab.engine.lti.discretize`, Van Loan), so the closed loop is a discrete
linear system ``xi_{i+1} = Phi xi_i + Omega w_i`` whose covariance solves the discrete
Lyapunov equation ``V = Phi V Phi' + Omega W Omega'`` (scipy).

Two readings of "std y" are returned: the sampled ``var{y_i}`` (the chapter's Eq. 24,
which reproduces Table 2) and the period average of the continuous ``var y(t)``
(the cost of the LQG problem, Eq. 29), which adds the intersample motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..controllers.lqg import MVLQG
from ..controllers.pid import PID
from ..engine.lti import discretize, period_quadratic


@dataclass(frozen=True)
class ClosedLoop:
    """A sampled closed loop ``xi+ = Phi xi + Omega w`` with the plant state first.

    Attributes
    ----------
    Phi, Omega : ndarray
    W : ndarray
        Covariance of the plant-state increment ``w`` over a period.
    n : int
        Plant-state size (``xi[:n]`` is ``x_i``).
    t_u : ndarray
        Command ``u_i = t_u' xi_i``.
    """

    Phi: np.ndarray
    Omega: np.ndarray
    W: np.ndarray
    n: int
    t_u: np.ndarray

    @property
    def spectral_radius(self) -> float:
        return float(max(abs(np.linalg.eigvals(self.Phi)))) if self.Phi.size else 0.0

    def covariance(self) -> np.ndarray:
        if self.spectral_radius >= 1.0:
            raise ValueError(f"closed loop: unstable (spectral radius {self.spectral_radius:.6g} >= 1)")
        V = sla.solve_discrete_lyapunov(self.Phi, self.Omega @ self.W @ self.Omega.T)
        return 0.5 * (V + V.T)

    def autocovariance(self, row: np.ndarray, lags: int) -> np.ndarray:
        """``E[s_{i+k} s_i]`` for ``k = 0..lags-1`` of the signal ``s_i = row' xi_i``."""
        V = self.covariance()
        out = np.empty(lags)
        v = V @ row
        for k in range(lags):
            out[k] = row @ v
            v = self.Phi @ v
        return out


@dataclass(frozen=True)
class LoopVariance:
    """Stationary variances of a sampled loop; ``inf`` where the loop is unstable.

    Attributes
    ----------
    var_y : float
        Sampled output variance ``var{y_i}`` (Eq. 24 / 50).
    var_u : float
        Command variance ``var{u_i}`` (Eq. 25 / 51).
    var_y_cont : float
        Period average of the continuous output variance, ``(1/h) int var y(t) dt``.
    spectral_radius : float
    """

    var_y: float
    var_u: float
    var_y_cont: float
    spectral_radius: float

    @property
    def stable(self) -> bool:
        return self.spectral_radius < 1.0

    @property
    def std_y(self) -> float:
        return math.sqrt(self.var_y)

    @property
    def std_u(self) -> float:
        return math.sqrt(self.var_u)

    @property
    def std_y_cont(self) -> float:
        return math.sqrt(self.var_y_cont)

    def as_dict(self) -> dict:
        return {
            "std_y": self.std_y,
            "std_u": self.std_u,
            "std_y_cont": self.std_y_cont,
            "spectral_radius": self.spectral_radius,
        }


UNSTABLE = LoopVariance(math.inf, math.inf, math.inf, math.inf)


@dataclass(frozen=True)
class SampledPlant:
    """A continuous plant with its exact sampled model, computed once per period.

    Attributes
    ----------
    A, b, C : ndarray
        ``dx = A x + b u + C xi``.
    d_y, d : ndarray
        Output ``y = d_y' x`` and sampled signal ``z = d' x``.
    h : float
        Period, s.
    F, g, W : ndarray
        Exact sampled model (Eqs. 44-46).
    Q, qw : ndarray, float
        Period averages of ``y(t)^2`` (:func:`looplab.engine.lti.period_quadratic`).
    """

    A: np.ndarray
    b: np.ndarray
    C: np.ndarray
    d_y: np.ndarray
    d: np.ndarray
    h: float
    F: np.ndarray
    g: np.ndarray
    W: np.ndarray
    Q: np.ndarray
    qw: float

    @classmethod
    def build(cls, A, b, C, d_y, d, h: float, W=None) -> SampledPlant:
        """``W`` replaces the exact noise covariance (e.g. the simulated ZOH noise of
        :func:`looplab.engine.lti.zoh_noise_covariance`)."""
        A = np.atleast_2d(np.asarray(A, float))
        F, g, W0 = discretize(A, b, C, h)
        d_y = np.asarray(d_y, float)
        Q, qw = period_quadratic(A, b, C, np.outer(d_y, d_y), h)
        return cls(
            A,
            np.asarray(b, float),
            np.asarray(C, float),
            d_y,
            np.asarray(d, float),
            float(h),
            F,
            g,
            W0 if W is None else np.asarray(W, float),
            Q,
            qw,
        )


def pid_matrices(k_P: float, T_I: float, T_D: float, h: float):
    """Eq. 18: ``(F_r, g_r, d_r, e_r)`` of the chapter's PID (Eq. 15) on ``e_i = -z_i``.

    The same law as ``PID.standard(k_P, T_I, T_D, Ts=h, integrator="backward")``
    (the tests compare with :meth:`~looplab.controllers.pid.PID.state_space`); written
    out because the optimiser evaluates it thousands of times and python-control's
    ``minreal`` costs milliseconds per call.
    """
    PID.standard(k_P, T_I, T_D, Ts=h)  # validates the settings
    if math.isinf(T_I):
        # no integral action: drop the integrator state, whose unit pole would otherwise
        # sit unobservable on the unit circle and make the Lyapunov equation singular
        return np.zeros((1, 1)), np.ones(1), np.array([-k_P * T_D / h]), k_P * (1.0 + T_D / h)
    Fr = np.array([[1.0, 0.0], [0.0, 0.0]])
    gr = np.array([1.0, 1.0])
    dr = np.array([k_P * h / T_I, -k_P * T_D / h])
    er = k_P * (1.0 + h / T_I + T_D / h)
    return Fr, gr, dr, er


def controller_closed_loop(F, g, W, d, Ar, Br, Cr, Dr) -> ClosedLoop:
    """The plant ``(F, g)`` under a discrete controller ``x_r+ = Ar x_r + Br e``,
    ``u = Cr x_r + Dr e`` on ``e_i = -z_i = -d' x_i`` (Eq. 28)."""
    Br = np.asarray(Br, float).reshape(-1)
    Ar = np.asarray(Ar, float).reshape(Br.shape[0], Br.shape[0])
    Cr = np.asarray(Cr, float).reshape(-1)
    er = float(np.asarray(Dr, float).reshape(-1)[0])
    n, nr = F.shape[0], Br.shape[0]
    d = np.asarray(d, float)
    g = np.asarray(g, float)
    Phi = np.zeros((n + nr, n + nr))
    Phi[:n, :n] = F - er * np.outer(g, d)
    if nr:
        Phi[:n, n:] = np.outer(g, Cr)
        Phi[n:, :n] = -np.outer(Br, d)
        Phi[n:, n:] = Ar
    Omega = np.vstack([np.eye(n), np.zeros((nr, n))])
    t_u = np.concatenate([-er * d, Cr])
    return ClosedLoop(Phi, Omega, np.asarray(W, float), n, t_u)


def pid_closed_loop(sp: SampledPlant, pid: PID | None = None, settings=None) -> ClosedLoop:
    """The sampled plant under a looplab :class:`~looplab.controllers.pid.PID` (its
    :meth:`state_space`) or under the chapter's settings ``(k_P, T_I, T_D)`` (Eq. 18)."""
    if pid is not None:
        ss = pid.state_space()
        return controller_closed_loop(sp.F, sp.g, sp.W, sp.d, ss.A, ss.B, ss.C, ss.D)
    if settings is None:
        raise ValueError("pid_closed_loop: give pid= (a PID) or settings=(k_P, T_I, T_D)")
    k_P, T_I, T_D = settings
    Fr, gr, dr, er = pid_matrices(k_P, T_I, T_D, sp.h)
    return controller_closed_loop(sp.F, sp.g, sp.W, sp.d, Fr, gr, dr, er)


def lqg_closed_loop(lqg: MVLQG, W=None) -> ClosedLoop:
    """Eq. 53: the plant under the Kalman filter and the LQ law, state ``[x; xhat_{i|i}]``."""
    F, g, d, kf, L = lqg.F, lqg.g, lqg.d, lqg.kf, lqg.L
    n = F.shape[0]
    W = lqg.W if W is None else np.asarray(W, float)
    gL = np.outer(g, L)
    Lam = (np.eye(n) - np.outer(kf, d)) @ (F + gL)
    Psi = Lam + np.outer(kf, d @ gL)
    Phi = np.block([[F, gL], [np.outer(kf, d @ F), Psi]])
    Omega = np.vstack([np.eye(n), np.outer(kf, d)])
    return ClosedLoop(Phi, Omega, W, n, np.concatenate([np.zeros(n), L]))


def loop_variance(cl: ClosedLoop, sp: SampledPlant, continuous: bool = True) -> LoopVariance:
    """Variances of ``y = d_y' x`` and ``u`` of a closed loop on ``sp``; ``continuous``
    adds the period average of the continuous output variance (else NaN)."""
    rho = cl.spectral_radius
    if not rho < 1.0:
        return LoopVariance(math.inf, math.inf, math.inf, rho)
    V = cl.covariance()
    n = cl.n
    var_y = float(sp.d_y @ V[:n, :n] @ sp.d_y)
    var_u = float(cl.t_u @ V @ cl.t_u)
    var_c = math.nan
    if continuous:
        T = np.zeros((n + 1, V.shape[0]))
        T[:n, :n] = np.eye(n)
        T[n] = cl.t_u
        var_c = float(np.trace(T.T @ sp.Q @ T @ V)) + sp.qw
    return LoopVariance(var_y, var_u, var_c, rho)


def pid_variance(sp: SampledPlant, k_P: float, T_I: float, T_D: float, continuous: bool = True) -> LoopVariance:
    """Variances of the sampled plant under the chapter's PID (Eq. 15); an unstable
    loop gives ``inf``."""
    return loop_variance(pid_closed_loop(sp, settings=(k_P, T_I, T_D)), sp, continuous)


def lqg_variance(lqg: MVLQG, sp: SampledPlant, continuous: bool = True) -> LoopVariance:
    """Variances of the sampled plant under a designed :class:`MVLQG` (Eqs. 50-53);
    the noise covariance is ``sp.W`` (the design's own model may differ)."""
    return loop_variance(lqg_closed_loop(lqg, sp.W), sp, continuous)


def sample_variance_sd(cl: ClosedLoop, row, n_samples: int, max_lag: int | None = None) -> float:
    """Standard deviation of the estimator ``(1/N) sum s_i^2`` of ``var s`` (zero mean,
    Gaussian, stationary): ``sqrt((2/N^2) sum_{i,j} gamma(i-j)^2)`` from the exact
    autocovariance ``gamma`` of the loop. The sampling-error bound of a Monte Carlo run."""
    N = int(n_samples)
    lags = min(N, max_lag or N)
    gam = cl.autocovariance(np.asarray(row, float), lags)
    k = np.arange(lags)
    s = gam[0] ** 2 + 2.0 * np.sum((1.0 - k[1:] / N) * gam[1:] ** 2)
    return math.sqrt(2.0 * s / N)
