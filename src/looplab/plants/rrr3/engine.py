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
from ...engine.frame import F_R, F_V, F_Y
from ...engine.system import SystemController, SystemPlant
from .fast import K_CB, K_CX, K_CY, K_EH, K_KA, K_L, K_OX, K_OY, K_SB, SIN_FLOOR, accel, leg_angles, packed
from .params import Rrr3Params

OUTPUTS = ("xi", "yi", "th1", "th2", "th3", "S11", "S12", "S21", "S22", "S31", "S32")


@kernel
def rrr3_deriv(x, uc, w, p, dx):
    ka = p[K_KA]
    ax, ay = accel(x[0], x[1], x[2], x[3], ka * uc[0], ka * uc[1], ka * uc[2], p)
    dx[0] = x[2]
    dx[1] = x[3]
    dx[2] = ax
    dx[3] = ay


@kernel
def rrr3_output(x, uc, p, y):
    eh = p[K_EH]
    cb, sb = p[K_CB], p[K_SB]
    ex = x[0] - p[K_OX]
    ey = x[1] - p[K_OY]
    y[0] = eh * (cb * ex - sb * ey) + p[K_CX]
    y[1] = eh * (sb * ex + cb * ey) + p[K_CY]
    L = p[K_L]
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


# controller parameters and state
(C_KP, C_KI, C_KD) = (0, 2, 4)  # two values each
C_EPS, C_KDS, C_T, C_NV, C_NA, C_NAJ, C_CB, C_SB = range(6, 14)
N_C = 14
S_K, S_Y, S_Z, S_S = 0, 1, 3, 5  # counter, held image error (2), integral (2), held S (2 n_a)


@kernel
def visual_pid_core(s, o, latch_y, latch_s, p, frame, u):
    """Eqs. 42-44 on the controller state from ``s[o]`` on (held Y, integral, held S); the
    image error is refreshed when ``latch_y``, ``S`` when ``latch_s``."""
    na = int(p[C_NAJ])
    sy, sz, ss = o, o + 2, o + 4
    if latch_y:  # a new frame: Y = R(beta)^T (X* - X_i)
        ex = frame[F_R, 0] - frame[F_Y, 0]
        ey = frame[F_R, 1] - frame[F_Y, 1]
        s[sy] = p[C_CB] * ex + p[C_SB] * ey
        s[sy + 1] = -p[C_SB] * ex + p[C_CB] * ey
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
    v = p[C_KDS]
    u1 = p[C_KP] * s[sy] + p[C_KI] * s[sz] - p[C_KD] * v * vx
    u2 = p[C_KP + 1] * s[sy + 1] + p[C_KI + 1] * s[sz + 1] - p[C_KD + 1] * v * vy
    # (S^T)^+ u = S (S^T S)^-1 u
    c1 = (a22 * u1 - a12 * u2) / det
    c2 = (a11 * u2 - a12 * u1) / det
    for i in range(na):
        u[i] = s[ss + 2 * i] * c1 + s[ss + 2 * i + 1] * c2
    # the integral of f(Y) = eps tanh(Y / eps), tanh by exp (a board's math may lack tanh)
    eps = p[C_EPS]
    for j in range(2):
        a = s[sy + j] / eps
        t = math.exp(-2.0 * abs(a))
        f = eps * (1.0 - t) / (1.0 + t)
        if a < 0.0:
            f = -f
        s[sz + j] += p[C_T] * f


@kernel
def visual_pid_step(s, p, frame, u):
    """The rig's multirate controller: a period counter ``s[0]`` picks the periods that
    latch a frame (every ``vision_every``) and S (every ``abs_every``)."""
    k = int(s[S_K])
    visual_pid_core(s, S_Y, k % int(p[C_NV]) == 0, k % int(p[C_NA]) == 0, p, frame, u)
    s[S_K] = k + 1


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
    p = np.zeros(N_C)
    p[C_KP : C_KP + 2] = c.kp
    p[C_KI : C_KI + 2] = c.ki
    p[C_KD : C_KD + 2] = c.kd
    p[C_EPS], p[C_KDS], p[C_T] = c.eps, c.kd_scale, Ts
    p[C_NV], p[C_NA], p[C_NAJ] = c.vision_every, c.abs_every, na
    p[C_CB], p[C_SB] = math.cos(beta_cam), math.sin(beta_cam)
    if single_rate:
        return SystemController(visual_pid_single_rate_step, p, np.zeros(4 + 2 * na), Ts, name=name)
    s0 = np.zeros(S_S + 2 * na)
    return SystemController(visual_pid_step, p, s0, Ts, name=name, traced=("k", "Y_x", "Y_y", "Z_x", "Z_y"))
