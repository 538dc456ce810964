"""The Lyapunov check of Eq. 7 for the error dynamics e''' + K_D e'' + K_P e' + K_I e = 0."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LyapunovCheck:
    A: np.ndarray
    P: np.ndarray
    eigenvalues_A: np.ndarray
    eigenvalues_P: np.ndarray

    @property
    def stable(self) -> bool:
        return bool(np.all(self.eigenvalues_P > 0) and np.all(self.eigenvalues_A.real < 0))


def error_matrix(ki: float, kp: float, kd: float) -> np.ndarray:
    """A of Eq. 3 for x = [e_int, e, e']."""
    return np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-ki, -kp, -kd]])


def lyapunov_check(ki: float, kp: float, kd: float, Q: np.ndarray | None = None) -> LyapunovCheck:
    """Solve -Q = A^T P + P A (Eq. 7); stable iff P > 0 for Q > 0."""
    # here, not at the top: the registry imports every controller module, and
    # scipy.linalg would be ~0.25 s of each ``looplab simulate`` start
    from scipy.linalg import solve_continuous_lyapunov

    A = error_matrix(ki, kp, kd)
    Q = np.eye(3) if Q is None else np.asarray(Q, dtype=float)
    P = solve_continuous_lyapunov(A.T, -Q)
    P = 0.5 * (P + P.T)
    return LyapunovCheck(A, P, np.linalg.eigvals(A), np.linalg.eigvalsh(P))


def lyapunov_check_lambda(lam: float) -> LyapunovCheck:
    """The check for the one-parameter design K_I = L^3, K_P = 3 L^2, K_D = 3 L."""
    return lyapunov_check(lam**3, 3 * lam**2, 3 * lam)
