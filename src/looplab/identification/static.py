"""The static characteristic u = F(alpha) (Eq. 22) from a slow input ramp (Fig. 5).

On a slow enough ramp the arm is nearly stationary, so Eq. 21 holds sample by sample and
``u = sum_i c_i alpha^i`` is linear in the coefficients: ordinary linear least squares.
Confidence intervals are the t-distribution intervals on the covariance
``s^2 (X^T X)^-1`` (s^2 the residual variance on n - p degrees of freedom).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..plants.birotor.model import BirotorParams

#: BirotorParams holds c0..c4, so the order is 1..4
MAX_ORDER = 4


@dataclass(frozen=True)
class StaticFit:
    """A polynomial fit u = F(alpha).

    Attributes
    ----------
    coeffs : ndarray
        c0..c_order (s, s/deg, ..., s/deg^order).
    stderr : ndarray
        Standard errors of the coefficients.
    ci : ndarray
        (order + 1, 2) confidence intervals at ``level``.
    r2 : float
        Coefficient of determination of u.
    resid_std : float
        Residual standard deviation, s (on n - p degrees of freedom).
    n : int
        Samples used.
    level : float
        Confidence level of ``ci``.
    alpha_range : tuple
        (min, max) of the angles fitted, deg: F is only known there.
    """

    coeffs: np.ndarray
    stderr: np.ndarray
    ci: np.ndarray
    r2: float
    resid_std: float
    n: int
    level: float
    alpha_range: tuple

    @property
    def order(self) -> int:
        return len(self.coeffs) - 1

    def padded(self) -> tuple:
        """c0..c4 (zeros above the order), as :class:`BirotorParams` holds them."""
        c = np.zeros(MAX_ORDER + 1)
        c[: len(self.coeffs)] = self.coeffs
        return tuple(float(v) for v in c)

    def apply(self, base: BirotorParams, source: str = "identify static") -> BirotorParams:
        c = self.padded()
        return base.replace(c0=c[0], c1=c[1], c2=c[2], c3=c[3], c4=c[4], source=source)

    def summary(self) -> dict:
        return {
            "order": self.order,
            "coeffs": self.coeffs.tolist(),
            "stderr": self.stderr.tolist(),
            "ci": self.ci.tolist(),
            "level": self.level,
            "r2": self.r2,
            "resid_std": self.resid_std,
            "n": self.n,
            "alpha_range": list(self.alpha_range),
        }


def ramp_lag(params: BirotorParams) -> float:
    """How long the angle lags the command on a slow ramp, s: the dead time, plus the rise
    time in the readings of Eq. 17 that have one (a first-order lag, or its Taylor form,
    both delay a ramp by t_rise)."""
    return params.tau + (params.t_rise if params.actuator in ("lag", "taylor") else 0.0)


def fit_static(alpha, u, order: int = 4, level: float = 0.95, delay_samples: int = 0) -> StaticFit:
    """Least-squares fit of ``u = sum_{i<=order} c_i alpha^i``.

    ``delay_samples`` pairs ``alpha[k]`` with ``u[k - delay_samples]``: on a ramp the
    angle lags the command by the actuator's dead time and rise time (about
    tau + t_rise), which otherwise biases the curve by ramp rate x lag.

    The intervals assume white residuals. Sensor noise is white; the arm's ringing on
    the ramp is not, so on rig data they are optimistic (the tests state by how much).

    The angle is scaled to [-1, 1] for the solve (alpha^4 spans eight decades over
    +-90 deg, which would ruin the normal equations) and the coefficients and their
    covariance are scaled back exactly.
    """
    if not (isinstance(order, (int, np.integer)) and 1 <= order <= MAX_ORDER):
        raise ValueError(f"order={order!r}: allowed 1..{MAX_ORDER} (the model holds c0..c{MAX_ORDER})")
    if not 0 < level < 1:
        raise ValueError(f"level={level!r}: must be in (0, 1)")
    alpha = np.asarray(alpha, dtype=float)
    u = np.asarray(u, dtype=float)
    if delay_samples < 0 or delay_samples >= len(u) // 2:
        raise ValueError(f"delay={delay_samples!r} samples: must be >= 0 and under half the record")
    if delay_samples:
        alpha, u = alpha[delay_samples:], u[: len(u) - delay_samples]
    n, p = len(alpha), order + 1
    if n < p + 2:
        raise ValueError(f"static fit: {n} samples for {p} coefficients; need at least {p + 2}")
    scale = float(np.max(np.abs(alpha)))
    if scale == 0 or np.ptp(alpha) == 0:
        raise ValueError("static fit: alpha does not vary; a ramp must sweep the angle")
    X = np.vander(alpha / scale, p, increasing=True)
    b, _, rank, _ = np.linalg.lstsq(X, u, rcond=None)
    if rank < p:
        raise ValueError(f"static fit: only {rank} distinct angle levels for order {order}; sweep more angles")
    resid = u - X @ b
    dof = n - p
    s2 = float(resid @ resid) / dof
    cov_b = s2 * np.linalg.inv(X.T @ X)
    k = scale ** -np.arange(p)  # c_i = b_i / scale^i
    coeffs = b * k
    cov = cov_b * np.outer(k, k)
    se = np.sqrt(np.diag(cov))
    from scipy import stats  # imported here: ~0.3 s of every CLI start otherwise

    q = stats.t.ppf(0.5 + level / 2, dof)
    ss_tot = float(np.sum((u - u.mean()) ** 2))
    if ss_tot == 0:
        raise ValueError("static fit: u does not vary; a ramp must sweep the command")
    r2 = 1.0 - float(resid @ resid) / ss_tot
    return StaticFit(
        coeffs,
        se,
        np.column_stack([coeffs - q * se, coeffs + q * se]),
        r2,
        float(np.sqrt(s2)),
        n,
        level,
        (float(alpha.min()), float(alpha.max())),
    )
