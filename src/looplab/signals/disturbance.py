"""Additive disturbance torque schedules: a list of windows ``(t_on, t_off, value)``."""

from __future__ import annotations

import numpy as np

from ..core.kernel import kernel


def windows(*items) -> np.ndarray:
    """Pack ``(t_on, t_off, value)`` triples into the (n, 3) array the engine reads."""
    arr = np.array([tuple(map(float, w)) for w in items], dtype=float).reshape(-1, 3)
    if np.any(~np.isfinite(arr)):
        raise ValueError("disturbance: window values must be finite")
    if np.any(arr[:, 1] <= arr[:, 0]):
        raise ValueError("disturbance: each window needs t_off > t_on")
    return arr


NONE = np.zeros((0, 3))


@kernel
def disturbance_at(t, win):
    """Sum of the windows active at time ``t`` (on at t_on, off at t_off)."""
    v = 0.0
    for i in range(win.shape[0]):
        if win[i, 0] <= t < win[i, 1]:
            v += win[i, 2]
    return v
