"""The fixed pinhole camera of chapter 2 (Eqs. 30-37): optical axis normal to the robot's
plane, image coordinates in pixels, measured with a pixel quantum."""

from __future__ import annotations

import numpy as np

from .params import Rrr3Params


def rot2(beta: float) -> np.ndarray:
    """R(beta) of Eq. 32."""
    c, s = np.cos(beta), np.sin(beta)
    return np.array([[c, -s], [s, c]])


def image(X, p: Rrr3Params) -> np.ndarray:
    """Eq. 30: ``X_i = eta h R(beta) (X - O) + C_i``, px (not quantised)."""
    return p.eta_h * rot2(p.beta_cam) @ (np.asarray(X, dtype=float) - np.asarray(p.origin)) + np.array([p.cx, p.cy])


def quantise(v, quantum: float):
    """Round to the nearest multiple of ``quantum``, halves up as the engine's sensors do (0: unchanged)."""
    v = np.asarray(v, dtype=float)
    return v if quantum <= 0 else quantum * np.floor(v / quantum + 0.5)


def measure(X, p: Rrr3Params) -> np.ndarray:
    """What the vision system reports: Eq. 30 rounded to ``p.pixel_quantum``."""
    return quantise(image(X, p), p.pixel_quantum)


def world(Xi, p: Rrr3Params) -> np.ndarray:
    """Eq. 30 inverted: the plane point of image point ``Xi`` (for references given in px)."""
    return np.asarray(p.origin) + rot2(p.beta_cam).T @ (np.asarray(Xi, dtype=float) - np.array([p.cx, p.cy])) / p.eta_h


def image_error(Xi_ref, Xi, p: Rrr3Params) -> np.ndarray:
    """``Y = R(beta)^T (X_i* - X_i)`` (Eqs. 35, 43), px; ``= eta h (X* - X)`` unquantised."""
    return rot2(p.beta_cam).T @ (np.asarray(Xi_ref, dtype=float) - np.asarray(Xi, dtype=float))
