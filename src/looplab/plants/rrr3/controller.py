"""The saturated-integral visual PID of chapter 2 (Eqs. 40-44) with the pseudo-inverse
allocation of a redundant robot (Eqs. 41-42), multirate as on the rig.

Per master period ``T`` (0.5 ms, text)::

    Xdot_hat = S^+ qdot_a                       qdot_a: backward difference of the encoders
    u        = K_P Y + K_I int f(Y) - K_D v Xdot_hat          (Eq. 43)
    tau_a    = (S^T)^+ u = S (S^T S)^-1 u                      (Eq. 42, 44)

``Y = R(beta)^T (X_i* - X_i)`` (px) is the image error, refreshed by the vision system every
``vision_every`` periods (5 ms, text); ``S`` is rebuilt from the absolute encoders every
``abs_every`` periods (15 ms, text). ``f(y) = eps tanh(y / eps)`` element-wise: in the class
F(m, eps) of Definition 1 with ``m = tanh(1)`` (the text names no f). ``v`` is the velocity
scale of the derivative term (module docs of :class:`VisualPIDParams`).

The controller knows only ``S`` (from measured joint angles), never the camera's ``eta h``,
``O`` or the robot's forward kinematics: the uncalibrated-camera property of the chapter.
It is written for any redundant robot with a velocity map ``qdot_a = S Xdot`` (n_a x 2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core.params import param, validate

#: Definition 1's m for f = eps tanh(y / eps)
M_TANH = math.tanh(1.0)


def f_sat(y, eps: float):
    """``eps tanh(y / eps)``: class F(tanh(1), eps) of Definition 1."""
    return eps * np.tanh(np.asarray(y, dtype=float) / eps)


@dataclass(frozen=True)
class VisualPIDParams:
    """Gains (text) and the assumed pieces.

    Attributes
    ----------
    kp, ki, kd : tuple
        text: K_P = diag(0.22, 0.22) V/px, K_I = diag(0.176, 0.156) V/(px s),
        K_D = diag(0.004, 0.004) V s/px (K_I = 0 for the runs without integral action).
    eps : float
        assumed: the integral's saturation level, 4 px.
    kd_scale : float
        assumed: ``v``, px/m: the derivative acts on ``v Xdot_hat``, the encoder-based
        velocity in image units. 504 px/m is the nominal camera scale. The text's
        ``K_D = 0.004`` read on Xdot in m/s adds 0.004 V s/m of damping, about 1/30 of the
        assumed joint friction's; with the text's K_P that loop is unstable under the 5 ms
        vision delay (the study shows it), so the gains only fit image units.
    u_max : float
        assumed: each joint's command is clipped to +-10 V.
    T : float
        text: master period 0.5 ms.
    vision_every, abs_every : int
        text: vision at 5 ms (10 periods), absolute encoders at 15 ms (30 periods).
    """

    kp: tuple = param((0.22, 0.22), "V/px", ge=0)
    ki: tuple = param((0.176, 0.156), "V/(px s)", ge=0)
    kd: tuple = param((0.004, 0.004), "V s/px", ge=0)
    eps: float = param(4.0, "px", gt=0)
    kd_scale: float = param(504.0, "px/m", gt=0)
    u_max: float = param(10.0, "V", gt=0)
    T: float = param(0.0005, "s", gt=0)
    vision_every: int = param(10, "1", ge=1)
    abs_every: int = param(30, "1", ge=1)

    def __post_init__(self):
        validate(self)
        for name in ("kp", "ki", "kd"):
            if len(getattr(self, name)) != 2:
                raise ValueError(f"{name}={getattr(self, name)!r}: two values (x, y) are needed")


class VisualPID:
    """One controller's state; :meth:`step` once per master period."""

    def __init__(self, p: VisualPIDParams, qa0, S0):
        self.p = p
        self.kp = np.asarray(p.kp, dtype=float)
        self.ki = np.asarray(p.ki, dtype=float)
        self.kd = np.asarray(p.kd, dtype=float)
        self.z = np.zeros(2)  # int_0^t f(Y)
        self.Y = np.zeros(2)
        self.qa_prev = np.asarray(qa0, dtype=float).copy()
        self.S = np.asarray(S0, dtype=float).copy()
        self.k = 0

    def step(self, Y_new, qa, S_new) -> np.ndarray:
        """Commands ``tau_a`` (V) from this period's readings.

        ``Y_new``: the image error when a frame arrives this period, else None (held);
        ``qa``: the incremental encoders' angles; ``S_new``: ``S`` when the absolute encoders
        report this period, else None (held)."""
        p = self.p
        if Y_new is not None:
            self.Y = np.asarray(Y_new, dtype=float)
        if S_new is not None:
            self.S = np.asarray(S_new, dtype=float)
        qa = np.asarray(qa, dtype=float)
        qd = (qa - self.qa_prev) / p.T
        self.qa_prev = qa.copy()
        S = self.S
        StS = S.T @ S
        xdot = np.linalg.solve(StS, S.T @ qd)  # S^+ qdot_a
        u = self.kp * self.Y + self.ki * self.z - self.kd * p.kd_scale * xdot
        tau = S @ np.linalg.solve(StS, u)  # (S^T)^+ u
        # the integral after the command: int_0^t f(Y) by the rectangle rule
        self.z = self.z + p.T * f_sat(self.Y, p.eps)
        self.k += 1
        return np.clip(tau, -p.u_max, p.u_max)
