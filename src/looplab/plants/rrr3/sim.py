"""The rig's multirate loop in numpy (chapter 2, Sect. 5): one master period ``T`` = 0.5 ms
(incremental encoders, the controller, a zero-order hold on the commands), vision every
5 ms whose frame reaches the controller 5 ms after it was taken, absolute encoders (for S)
every 15 ms; the robot integrated by RK4 between master ticks.

The engine (``engine.mimo_loop``) has one controller period with whole-period output
delays and no per-output sample rates; the registry plant (plants/rrr3/engine.py) puts the
vision and absolute-encoder holds in its controller instead, and equals this loop where S is
not quantised (tests/test_ch02_engine.py). This loop also quantises S's angles to the
absolute encoders' 4096 counts, and it is what the study runs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import camera, fast
from . import kinematics as kin
from .controller import VisualPID, VisualPIDParams
from .params import Rrr3Params


def square(t, freq: float) -> np.ndarray:
    """+1 for the first half of each period of ``freq`` Hz, -1 for the second."""
    return np.where((np.asarray(t) * freq) % 1.0 < 0.5, 1.0, -1.0)


@dataclass(frozen=True)
class SquareRef:
    """The text's references in the image: 16 px square waves about the start image point,
    0.2 Hz in x and 0.4 Hz in y (text; the y amplitude is not restated: 16 px assumed)."""

    amp_x: float = 16.0
    amp_y: float = 16.0
    fx: float = 0.2
    fy: float = 0.4

    def __call__(self, t, home_px):
        return home_px + np.array([self.amp_x * square(t, self.fx), self.amp_y * square(t, self.fy)])


@dataclass
class Trace:
    t: np.ndarray  # s, every master period
    X: np.ndarray  # (n, 2) end effector, m
    Xi: np.ndarray  # (n, 2) true image point, px
    ref: np.ndarray  # (n, 2) image reference, px
    Y: np.ndarray  # (n, 2) image error the controller holds, px
    tau: np.ndarray  # (n, 3) commands, V
    min_sin_alpha: float  # the closest to a singularity along the run
    diverged_at: float | None = None  # s: the robot reached a singularity or left its workspace


def simulate(
    p: Rrr3Params = Rrr3Params(),
    c: VisualPIDParams = VisualPIDParams(),
    duration: float = 10.0,
    ref=SquareRef(),
    substeps: int = 1,
    vision_delay: int | None = None,
) -> Trace:
    """Run the loop for ``duration`` s. ``vision_delay``: periods between a frame's capture
    and its use (default ``c.vision_every``: the text's delay equal to the image period)."""
    A = kin.base_points(p.d)
    T = c.T
    n = int(round(duration / T))
    delay = c.vision_every if vision_delay is None else int(vision_delay)
    X = kin.centre(p.d) + np.array([p.x0, p.y0])
    V = np.zeros(2)
    home_px = camera.image(kin.centre(p.d), p)
    th, al = kin.inverse(X, A, p.L, int(p.branch))

    def abs_S(th, al):
        q = p.abs_encoder_step
        tq = camera.quantise(th, q)
        aq = camera.quantise(al, q)
        return kin.jacobians(tq, aq, p.L)[0]

    kp = fast.packed(p)
    ctrl = VisualPID(c, camera.quantise(th, p.encoder_step), abs_S(th, al))
    frames: dict[int, np.ndarray] = {}
    out_t = np.arange(n) * T
    out_X = np.empty((n, 2))
    out_Xi = np.empty((n, 2))
    out_ref = np.empty((n, 2))
    out_Y = np.empty((n, 2))
    out_tau = np.empty((n, 3))
    min_sin = 1.0
    h = T / substeps

    def f(x, v, torque):
        return v, np.array(fast.accel(x[0], x[1], v[0], v[1], torque[0], torque[1], torque[2], kp))

    for k in range(n):
        t = k * T
        q = fast.joints(X[0], X[1], kp)
        th, al = np.array(q[:3]), np.array(q[3:])
        min_sin = min(min_sin, float(np.min(np.abs(np.sin(al)))))
        if k % c.vision_every == 0:
            frames[k] = camera.measure(X, p)
        Y_new = None
        r = ref(t, home_px)
        cap = k - delay
        if cap in frames:
            Y_new = camera.image_error(r, frames.pop(cap), p)
        elif k == 0:  # at rest before the run: the first frame is the start pose
            Y_new = camera.image_error(r, camera.measure(X, p), p)
        S_new = abs_S(th, al) if k % c.abs_every == 0 else None
        tau_v = ctrl.step(Y_new, camera.quantise(th, p.encoder_step), S_new)
        out_X[k] = X
        out_Xi[k] = camera.image(X, p)
        out_ref[k] = r
        out_Y[k] = ctrl.Y
        out_tau[k] = tau_v
        torque = p.torque_per_volt * tau_v
        try:
            for _ in range(substeps):
                k1x, k1v = f(X, V, torque)
                k2x, k2v = f(X + 0.5 * h * k1x, V + 0.5 * h * k1v, torque)
                k3x, k3v = f(X + 0.5 * h * k2x, V + 0.5 * h * k2v, torque)
                k4x, k4v = f(X + h * k3x, V + h * k3v, torque)
                X = X + h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x)
                V = V + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
            ok = bool(np.all(np.isfinite(X)) and kin.reachable(X, A, p.L) and min_sin > 0.02)
        except (ZeroDivisionError, ValueError, OverflowError):
            ok = False
        if not ok:  # a singular pose or out of reach: the run ends here
            m = k + 1
            return Trace(out_t[:m], out_X[:m], out_Xi[:m], out_ref[:m], out_Y[:m], out_tau[:m], min_sin, t)
    return Trace(out_t, out_X, out_Xi, out_ref, out_Y, out_tau, min_sin)
