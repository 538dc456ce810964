"""The 3-RRR robot and its visual PID as engine kernels (``looplab simulate rrr3``).

Plant: states ``x, y, vx, vy`` (m, m/s), commands ``u1..u3`` (V, +-10), outputs

- ``xi, yi``: the camera's image point (Eq. 30), px, measured 5 ms late (``output_delay``)
  and quantised to 1 px by the scenario's sensors;
- ``th1..th3``: the incremental encoders' active angles, rad (quantised likewise);
- ``S11 .. S32``: the entries of ``S`` (Eq. 11) from the joint angles: what the absolute
  encoders give the controller (unquantised here).

Controller ``visual-pid`` (:func:`visual_pid_step`): Eqs. 42-44 at the master period, the
image error latched every ``vision_every`` periods and ``S`` every ``abs_every`` periods,
so that one controller period (0.5 ms) with a whole-period output delay gives the rig's
three rates. What the engine lacks for this: per-output sample periods (each sensor's
own rate and hold); the controller's latches stand in for them, which makes the
multirate part of the controller rather than of the sensors. The numpy loop in
plants/rrr3/sim.py does the same, with the absolute encoders' 4096-count quantisation on S;
tests/test_ch02_engine.py holds the two equal.

The controller reads only its outputs by position: the two image coordinates first, then
``n_a`` joint angles, then ``S`` row by row (``n_a`` x 2); it knows no kinematics, so it
serves any redundant robot with ``qdot_a = S Xdot``.
"""

from __future__ import annotations

import math

import numpy as np

from ...core.kernel import kernel
from ...core.layout import entries, layout, pack
from ...engine.frame import F_R, F_V, F_Y
from ...engine.system import SystemController, SystemPlant
from .fast import SIN_FLOOR, K, accel, leg_angles, packed
from .params import Rrr3Params

OUTPUTS = ("xi", "yi", "th1", "th2", "th3", "S11", "S12", "S21", "S22", "S31", "S32")


@kernel
def rrr3_deriv(x, uc, w, p, dx):
    ka = p[K.torque_per_volt]
    ax, ay = accel(x[0], x[1], x[2], x[3], ka * uc[0], ka * uc[1], ka * uc[2], p)
    dx[0] = x[2]
    dx[1] = x[3]
    dx[2] = ax
    dx[3] = ay


@kernel
def rrr3_output(x, uc, p, y):
    eh = p[K.eta_h]
    cb, sb = p[K.cb], p[K.sb]
    ex = x[0] - p[K.o_x]
    ey = x[1] - p[K.o_y]
    y[0] = eh * (cb * ex - sb * ey) + p[K.cx]
    y[1] = eh * (sb * ex + cb * ey) + p[K.cy]
    L = p[K.L]
    for i in range(3):
        th, ps = leg_angles(x[0], x[1], i, p)
        y[2 + i] = (th + math.pi) % (2.0 * math.pi) - math.pi
        ls = L * math.sin(ps - th)
        if abs(ls) < SIN_FLOOR:
            ls = SIN_FLOOR
        y[5 + 2 * i] = math.cos(ps) / ls
        y[6 + 2 * i] = math.sin(ps) / ls


def rrr3_plant(p: Rrr3Params = Rrr3Params()) -> SystemPlant:
    """The engine plant (module docstring); starts at rest at the base centroid + (x0, y0)."""
    from .kinematics import centre

    X0 = centre(p.d) + np.array([p.x0, p.y0])
    units = {"time": "s", "xi": "px", "yi": "px", "x": "m", "y": "m", "vx": "m/s", "vy": "m/s"}
    units.update({f"u{i}": "V" for i in (1, 2, 3)})
    units.update({f"th{i}": "rad" for i in (1, 2, 3)})
    units.update({n: "1/m" for n in OUTPUTS[5:]})
    return SystemPlant(
        rrr3_deriv,
        rrr3_output,
        packed(p),
        np.array([X0[0], X0[1], 0.0, 0.0]),
        states=("x", "y", "vx", "vy"),
        inputs=("u1", "u2", "u3"),
        outputs=OUTPUTS,
        output_delay=(0.005, 0.005) + (0.0,) * 9,
        u_min=(-10.0,) * 3,
        u_max=(10.0,) * 3,
        name="rrr3",
        units=units,
    )


#: the controller's parameters: the diagonal gains (x, y), :class:`VisualPIDParams`'s ``eps``,
#: ``kd_scale``, the period, the two latch intervals, the count n_a of active joints, and the
#: camera's R(beta)
C = layout("VisualPIDVector", "kp_x kp_y ki_x ki_y kd_x kd_y eps kd_scale Ts vision_every abs_every n_a cb sb")
N_C = len(C)
#: the multirate controller's state: the period counter, the held image error Y and the
#: integral Z; the held S (2 n_a) follows
S = layout("VisualPIDState", "k Y_x Y_y Z_x Z_y")


@kernel
def visual_pid_core(s, o, latch_y, latch_s, p, frame, u):
    """Eqs. 42-44 on the controller state from ``s[o]`` on (held Y, integral, held S); the
    image error is refreshed when ``latch_y``, ``S`` when ``latch_s``."""
    na = int(p[C.n_a])
    sy, sz, ss = o, o + 2, o + 4
    if latch_y:  # a new frame: Y = R(beta)^T (X* - X_i)
        ex = frame[F_R, 0] - frame[F_Y, 0]
        ey = frame[F_R, 1] - frame[F_Y, 1]
        s[sy] = p[C.cb] * ex + p[C.sb] * ey
        s[sy + 1] = -p[C.sb] * ex + p[C.cb] * ey
    if latch_s:  # the absolute encoders: a new S
        for j in range(2 * na):
            s[ss + j] = frame[F_Y, 2 + na + j]
    # S^T S and S^T qdot_a (qdot_a: the encoders' backward difference)
    a11 = 0.0
    a12 = 0.0
    a22 = 0.0
    b1 = 0.0
    b2 = 0.0
    for i in range(na):
        s0 = s[ss + 2 * i]
        s1 = s[ss + 2 * i + 1]
        qd = frame[F_V, 2 + i]
        a11 += s0 * s0
        a12 += s0 * s1
        a22 += s1 * s1
        b1 += s0 * qd
        b2 += s1 * qd
    det = a11 * a22 - a12 * a12
    vx = (a22 * b1 - a12 * b2) / det
    vy = (a11 * b2 - a12 * b1) / det
    v = p[C.kd_scale]
    u1 = p[C.kp_x] * s[sy] + p[C.ki_x] * s[sz] - p[C.kd_x] * v * vx
    u2 = p[C.kp_y] * s[sy + 1] + p[C.ki_y] * s[sz + 1] - p[C.kd_y] * v * vy
    # (S^T)^+ u = S (S^T S)^-1 u
    c1 = (a22 * u1 - a12 * u2) / det
    c2 = (a11 * u2 - a12 * u1) / det
    for i in range(na):
        u[i] = s[ss + 2 * i] * c1 + s[ss + 2 * i + 1] * c2
    # the integral of f(Y) = eps tanh(Y / eps), tanh by exp (a board's math may lack tanh)
    eps = p[C.eps]
    for j in range(2):
        a = s[sy + j] / eps
        t = math.exp(-2.0 * abs(a))
        f = eps * (1.0 - t) / (1.0 + t)
        if a < 0.0:
            f = -f
        s[sz + j] += p[C.Ts] * f


@kernel
def visual_pid_step(s, p, frame, u):
    """The rig's multirate controller: a period counter ``s[0]`` picks the periods that
    latch a frame (every ``vision_every``) and S (every ``abs_every``)."""
    k = int(s[S.k])
    visual_pid_core(s, S.Y_x, k % int(p[C.vision_every]) == 0, k % int(p[C.abs_every]) == 0, p, frame, u)
    s[S.k] = k + 1


@kernel
def visual_pid_single_rate_step(s, p, frame, u):
    """Every reading every period, no counter: the controller ``looplab analyze`` linearises
    (a counter is no LTI state)."""
    visual_pid_core(s, 0, True, True, p, frame, u)


def visual_pid(
    c, plant: SystemPlant, Ts: float, beta_cam: float = 0.0, name: str = "visual-pid", single_rate: bool = False
) -> SystemController:
    """The controller on ``plant`` whose outputs are laid out as :data:`OUTPUTS` (image 2,
    joints n_a, S n_a x 2). ``c`` is a :class:`~looplab.plants.rrr3.controller.VisualPIDParams`;
    the period is ``Ts`` (``c.T`` is the numpy loop's). ``single_rate``: every reading every
    period (:func:`visual_pid_single_rate_step`), for the linearised loop."""
    ny = len(plant.outputs)
    na = (ny - 2) // 3
    if ny != 2 + 3 * na or na < 2:
        raise ValueError(f"visual-pid: outputs {plant.outputs}: need 2 image, n_a joint and 2 n_a S entries")
    p = pack(
        C,
        c,
        kp_x=c.kp[0],
        kp_y=c.kp[1],
        ki_x=c.ki[0],
        ki_y=c.ki[1],
        kd_x=c.kd[0],
        kd_y=c.kd[1],
        Ts=Ts,
        n_a=na,
        cb=math.cos(beta_cam),
        sb=math.sin(beta_cam),
    )
    if single_rate:
        return SystemController(visual_pid_single_rate_step, p, np.zeros(4 + 2 * na), Ts, name=name)
    s0 = np.zeros(len(S) + 2 * na)
    return SystemController(visual_pid_step, p, s0, Ts, name=name, traced=entries(S))
