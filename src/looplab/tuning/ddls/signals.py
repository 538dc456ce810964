"""The data and the signal operators of the chapter.

A :class:`Record` is one response ``e(t), y(t)`` sampled every ``dt`` on ``[0, T]`` (``e``
the plant input, ``y`` the measured output, shape ``(n, m)``). The controller's output for
gains ``x_i = ([K_P]_ii, [K_I]_ii, [K_D]_ii)`` is ``u = K_P y + K_I y_I + K_D y_D`` (Eq. 21)
with ``y_I = int_0^t y`` and ``y_D = dy/dt``; loop ``i`` acts on output ``i``.

Discrete choices (the text: "approximately in the discrete time, Delta T = 0.05"):

* ``integral``: ``"trapezoid"`` (default) or ``"rectangle"`` (backward sum);
* ``derivative``: ``"gradient"`` (central differences, default), ``"backward"``, or
  ``("filtered", tau)`` for ``s/(tau s + 1)`` (the chapter's experiment uses tau = 0.01),
  discretised like the filter bank;
* ``inner``: ``<a, b>_T`` as ``"rectangle"`` (default, ``dt sum a b``) or ``"trapezoid"``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

INTEGRALS = ("trapezoid", "rectangle")
INNERS = ("rectangle", "trapezoid")


@dataclass(frozen=True)
class Record:
    """``e``, ``y``: arrays ``(n, m)``; ``dt``: sample period (time unit)."""

    e: np.ndarray
    y: np.ndarray
    dt: float

    def __post_init__(self):
        e = np.atleast_2d(np.asarray(self.e, dtype=float))
        y = np.atleast_2d(np.asarray(self.y, dtype=float))
        if e.shape[0] == 1 and e.shape[1] > 1 and y.shape == e.shape:
            e, y = e.T, y.T
        if e.shape != y.shape or e.shape[0] < 4:
            raise ValueError(f"record: e {e.shape} and y {y.shape} must have the same shape (n >= 4, m)")
        if not (np.isfinite(e).all() and np.isfinite(y).all()):
            raise ValueError("record: e and y must be finite")
        if not (math.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"dt={self.dt!r}: must be > 0")
        object.__setattr__(self, "e", e)
        object.__setattr__(self, "y", y)

    @property
    def n(self) -> int:
        return self.e.shape[0]

    @property
    def m(self) -> int:
        return self.e.shape[1]

    def debiased(self) -> Record:
        """Step 1's bias removal: the values before the excitation (the first sample) taken off."""
        return Record(self.e - self.e[:1], self.y - self.y[:1], self.dt)


def integral(y: np.ndarray, dt: float, how: str = "trapezoid") -> np.ndarray:
    from scipy.integrate import cumulative_trapezoid

    if how == "trapezoid":
        return cumulative_trapezoid(y, dx=dt, axis=0, initial=0.0)
    if how == "rectangle":
        return np.cumsum(y, axis=0) * dt
    raise ValueError(f"integral={how!r}: allowed {', '.join(INTEGRALS)}")


def derivative(y: np.ndarray, dt: float, how="gradient", method: str = "foh") -> np.ndarray:
    if how == "gradient":
        return np.gradient(y, dt, axis=0)
    if how == "backward":
        d = np.zeros_like(y)
        d[1:] = np.diff(y, axis=0) / dt
        return d
    if isinstance(how, (tuple, list)) and len(how) == 2 and how[0] == "filtered":
        from .filters import apply, discrete_sos

        tau = float(how[1])
        if not (math.isfinite(tau) and tau > 0):
            raise ValueError(f"derivative=('filtered', {how[1]!r}): tau must be > 0")
        return apply(discrete_sos(np.array([1.0, 0.0]), np.array([tau, 1.0]), dt, method), y)
    raise ValueError(f"derivative={how!r}: allowed 'gradient', 'backward' or ('filtered', tau)")


def inner(a: np.ndarray, b: np.ndarray, dt: float, how: str = "rectangle") -> float:
    """``<a, b>_T = int_0^T a^T b``."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if how == "rectangle":
        return float(np.sum(a * b) * dt)
    if how == "trapezoid":
        p = (a * b).reshape(a.shape[0], -1).sum(axis=1)
        return float((p.sum() - 0.5 * (p[0] + p[-1])) * dt)
    raise ValueError(f"inner={how!r}: allowed {', '.join(INNERS)}")
