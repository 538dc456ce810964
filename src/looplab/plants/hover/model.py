"""The two-rotor hovering system of book chapter 7, Section 6 (Saeki and Kishi), as a linear
stand-in: what the chapter gives, and the assumptions that make it a model.

What the chapter gives (Section 6, Eqs. 56-59):

* a 3-DOF rig: the arm AB turns about its centre O in yaw ``y1`` and roll ``y2`` (rad,
  encoders at O); the airframe CD turns on the axis AB in pitch ``theta`` (encoder at A);
* two rotors driven by DC motors; control inputs ``u1`` (thrust) and ``u2`` (rolling moment),
  mapped to motor voltages by a constant matrix ``K_uv``, the voltages limited to +-5 V;
* the pitch held by the PD ``0.4 + 0.2 s/(1 + 0.01 s)`` (found by trial and error); the rest
  treated as a 2-input, 2-output plant ``y = P(s) e`` (Eq. 56), ``e = K(s)(r - y)`` (Eq. 57);
* the plant is "marginally stable"; the data controller of Eq. 58 runs it in closed loop,
  the PD of Eq. 59 stabilises it, and the designed controller of Eq. 60 is run on it
  (its step responses are Figs. 23-26).

No model, no parameter and no data are printed (the text points to Saeki and Sakaue 2001 for
the plant). Everything below besides the pitch PD and the +-5 V is **assumed** (tagged
``ASSUMED`` in :class:`HoverParams`): a linearisation about hover in which

* each rotor's force follows its command through a first-order motor lag ``tau_m``;
* yaw and roll are free rotations with viscous friction (one pole at ``s = 0`` each: the
  "marginally stable" plant), gains ``k1``, ``k2`` (rad/s^2 per unit command, time constants
  ``T1``, ``T2``);
* the rotors' unequal use pitches the airframe (``kappa``), the pitch tilts the thrust into yaw
  (``c_theta``), and each rotor's command leaks into the other rotation (``c12``: the rotors'
  reaction torque on yaw; ``c21``: thrust on roll);
* ``K_uv = I``: the commands ``e`` are the motor voltages, limited to +-5 V (the pitch PD's
  share of the voltage is left inside the plant).

The values were chosen to be physically plausible for a bench rig (a motor lag of 50 ms,
rotations with half-second time constants) and so that the facts the chapter states hold:
marginally stable, stabilised by Eq. 58 and by Eq. 59, and run by Eq. 60 (the tests check
each). They are not fitted to anything: the chapter has nothing to fit them to.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.params import param, validate

#: the chapter's pitch PD, 0.4 + 0.2 s/(1 + 0.01 s) (Section 6)
PITCH_PD = {"kp": 0.4, "kd": 0.2, "tf": 0.01}
#: the motor-voltage limit, V (Section 6)
V_LIMIT = 5.0
#: Eqs. 58-60 as printed: diag(K_P), diag(K_I), diag(K_D), derivative filter s/(tf s + 1)
#: (Eq. 59's derivative is printed unfiltered: tf = 0)
EQ58 = {"k_p": (0.5, 0.1), "k_i": (1.0, 0.0), "k_d": (1.0, 0.5), "tf": 0.01}
EQ59 = {"k_p": (0.4, 0.4), "k_i": (0.0, 0.0), "k_d": (1.0, 0.5), "tf": 0.0}
EQ60 = {"k_p": (1.4549, 1.0624), "k_i": (0.0980, 0.1309), "k_d": (1.4914, 1.2581), "tf": 0.01}
#: the same as printed strings (the printed digits set a tolerance)
EQ60_TEXT = {"k_p": ("1.4549", "1.0624"), "k_i": ("0.0980", "0.1309"), "k_d": ("1.4914", "1.2581")}

STATES = ("f1", "f2", "y1", "y1_dot", "y2", "y2_dot", "theta", "theta_dot", "pd_filter")


@dataclass(frozen=True)
class HoverParams:
    """The hovering stand-in's parameters (time in s, angles in rad, commands in V).

    Attributes
    ----------
    tau_m : float
        ASSUMED. Motor (rotor force) lag, s.
    k1, T1 : float
        ASSUMED. Yaw: gain (rad/s^2 per V, times T1) and friction time constant, s:
        ``y1 = k1/(s (T1 s + 1)) f1 + ...``.
    k2, T2 : float
        ASSUMED. Roll, the same.
    c12, c21 : float
        ASSUMED. Cross-couplings: rotor 2's force on yaw, rotor 1's on roll (fractions of k1, k2).
    kappa : float
        ASSUMED. Pitching moment per V of rotor imbalance ``f1 - f2``.
    c_theta : float
        ASSUMED. Yaw acceleration per rad of pitch (the thrust tilted), times T1.
    b_theta, g_theta : float
        ASSUMED. Pitch: friction (1/s) and input gain (rad/s^2 per unit of the PD's output).
    pd_kp, pd_kd, pd_tf : float
        The chapter's pitch PD (``0.4 + 0.2 s/(1 + 0.01 s)``).
    v_limit : float
        The chapter's +-5 V, on each command (``K_uv = I``: ASSUMED).
    """

    tau_m: float = param(0.05, "s", gt=0)
    k1: float = param(2.0)
    T1: float = param(0.5, "s", gt=0)
    k2: float = param(2.0)
    T2: float = param(0.5, "s", gt=0)
    c12: float = param(0.2, "1")
    c21: float = param(0.3, "1")
    kappa: float = param(0.5)
    c_theta: float = param(1.0)
    b_theta: float = param(1.0, "1/s", ge=0)
    g_theta: float = param(10.0, gt=0)
    pd_kp: float = param(PITCH_PD["kp"])
    pd_kd: float = param(PITCH_PD["kd"], "s")
    pd_tf: float = param(PITCH_PD["tf"], "s", gt=0)
    v_limit: float = param(V_LIMIT, "V", gt=0)

    def __post_init__(self):
        validate(self)


def matrices(p: HoverParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C)`` of ``dx = A x + B e``, ``y = C x`` with the pitch loop closed
    (state :data:`STATES`; inputs ``e1, e2`` in V; outputs yaw ``y1``, roll ``y2`` in rad)."""
    n = len(STATES)
    i = {s: k for k, s in enumerate(STATES)}
    A = np.zeros((n, n))
    B = np.zeros((n, 2))
    # motor lags
    A[i["f1"], i["f1"]] = A[i["f2"], i["f2"]] = -1.0 / p.tau_m
    B[i["f1"], 0] = B[i["f2"], 1] = 1.0 / p.tau_m
    # yaw: T1 y1'' + y1' = k1 (f1 + c12 f2) + c_theta theta
    A[i["y1"], i["y1_dot"]] = 1.0
    A[i["y1_dot"], i["y1_dot"]] = -1.0 / p.T1
    A[i["y1_dot"], i["f1"]] = p.k1 / p.T1
    A[i["y1_dot"], i["f2"]] = p.k1 * p.c12 / p.T1
    A[i["y1_dot"], i["theta"]] = p.c_theta / p.T1
    # roll: T2 y2'' + y2' = k2 (f2 + c21 f1)
    A[i["y2"], i["y2_dot"]] = 1.0
    A[i["y2_dot"], i["y2_dot"]] = -1.0 / p.T2
    A[i["y2_dot"], i["f2"]] = p.k2 / p.T2
    A[i["y2_dot"], i["f1"]] = p.k2 * p.c21 / p.T2
    # pitch under the PD: theta'' = -b theta' + g (kappa (f1 - f2) - kp theta - kd D theta),
    # D theta = (theta - z)/tf with z' = (theta - z)/tf (the filtered derivative s/(tf s + 1))
    g = p.g_theta
    A[i["theta"], i["theta_dot"]] = 1.0
    A[i["theta_dot"], i["theta_dot"]] = -p.b_theta
    A[i["theta_dot"], i["theta"]] = -g * (p.pd_kp + p.pd_kd / p.pd_tf)
    A[i["theta_dot"], i["pd_filter"]] = g * p.pd_kd / p.pd_tf
    A[i["theta_dot"], i["f1"]] = g * p.kappa
    A[i["theta_dot"], i["f2"]] = -g * p.kappa
    A[i["pd_filter"], i["theta"]] = 1.0 / p.pd_tf
    A[i["pd_filter"], i["pd_filter"]] = -1.0 / p.pd_tf
    C = np.zeros((2, n))
    C[0, i["y1"]] = C[1, i["y2"]] = 1.0
    return A, B, C


def state_space(p: HoverParams = HoverParams()):
    """The plant ``P(s)`` of Eq. 56 as a python-control ``StateSpace``."""
    import control

    A, B, C = matrices(p)
    return control.ss(A, B, C, np.zeros((2, 2)), inputs=["e1", "e2"], outputs=["y1", "y2"], states=list(STATES))


def frequency_response(p: HoverParams, w) -> np.ndarray:
    """``P(j w)``, shape ``(len(w), 2, 2)``."""
    A, B, C = matrices(p)
    n = A.shape[0]
    w = np.atleast_1d(np.asarray(w, dtype=float))
    return np.stack([C @ np.linalg.solve(1j * x * np.eye(n) - A, B) for x in w])


def closed_loop_matrix(p: HoverParams, k_p, k_i, k_d, tf: float) -> np.ndarray:
    """The state matrix of the loop ``e = K(s)(r - y)`` with the multi-loop PID
    ``K = diag(k_p) + diag(k_i)/s + diag(k_d) s/(tf s + 1)`` (``tf = 0``: the derivative
    unfiltered, exact here because ``C B = 0``: ``dy/dt = C A x``). No limits (the linear loop)."""
    A, B, C = matrices(p)
    n = A.shape[0]
    kp, ki, kd = (np.asarray(v, dtype=float).reshape(2) for v in (k_p, k_i, k_d))
    if np.abs(C @ B).max() > 0:
        raise ValueError("closed_loop_matrix: the plant must have C B = 0")
    # controller states: the integrals q (q' = -y) and, for tf > 0, the derivative filters z
    # (z' = (-y - z)/tf, D = (-y - z)/tf)
    if tf > 0:
        m = n + 4
        M = np.zeros((m, m))
        M[:n, :n] = A
        M[n : n + 2, :n] = -C
        M[n + 2 :, :n] = -C / tf
        M[n + 2 :, n + 2 :] = -np.eye(2) / tf
        # e = -kp y + ki q + kd (-y - z)/tf
        E = np.zeros((2, m))
        E[:, :n] = -(np.diag(kp) + np.diag(kd) / tf) @ C
        E[:, n : n + 2] = np.diag(ki)
        E[:, n + 2 :] = -np.diag(kd) / tf
    elif tf == 0:
        m = n + 2
        M = np.zeros((m, m))
        M[:n, :n] = A
        M[n:, :n] = -C
        E = np.zeros((2, m))
        E[:, :n] = -np.diag(kp) @ C - np.diag(kd) @ C @ A
        E[:, n:] = np.diag(ki)
    else:
        raise ValueError(f"tf={tf!r}: must be >= 0")
    Bfull = np.zeros((m, 2))
    Bfull[:n] = B
    return M + Bfull @ E


def is_stabilising(p: HoverParams, k_p, k_i, k_d, tf: float) -> tuple[bool, float]:
    """``(stable, largest real part of the closed-loop poles)``. A loop without integral action
    (``k_i = 0``) has no integrator state: it is taken out of :func:`closed_loop_matrix`'s matrix."""
    M = closed_loop_matrix(p, k_p, k_i, k_d, tf)
    n = len(STATES)
    ki = np.asarray(k_i, dtype=float).reshape(2)
    drop = [n + j for j in range(2) if ki[j] == 0]
    M = np.delete(np.delete(M, drop, axis=0), drop, axis=1)
    worst = float(np.max(np.linalg.eigvals(M).real))
    return worst < 0.0, worst


def step_response(p: HoverParams, k_p, k_i, k_d, tf: float, output: int, step: float, T: float, dt: float = 0.01):
    """The linear loop's response to a set-point step ``r_output = step`` (``output`` 0: yaw,
    1: roll), the PID's proportional and integral parts on the error and its derivative on the
    measurement (as the engine's multi-loop PID; on the error the filtered derivative would kick
    the command far beyond the +-5 V). Returns ``(t, y (n, 2), e (n, 2))``; the limits are not
    applied (the peak of ``e`` says whether they would be reached)."""
    import scipy.signal as ss

    if tf <= 0:
        raise ValueError(f"tf={tf!r}: the step response needs a filtered derivative (> 0)")
    A, B, C = matrices(p)
    n = A.shape[0]
    M = closed_loop_matrix(p, k_p, k_i, k_d, tf)
    kp, ki = (np.asarray(v, dtype=float).reshape(2) for v in (k_p, k_i))
    r = np.zeros(2)
    r[output] = 1.0
    # the set point enters the integrals (q' = r - y) and the proportional term (e += kp r)
    Br = np.zeros((M.shape[0], 1))
    Br[n : n + 2, 0] = r
    Br[:n, 0] = B @ (kp * r)
    m = M.shape[0]
    E = np.zeros((2, m))  # e = -kp y + ki q - kd (y + z)/tf  (+ kp r)
    kd = np.asarray(k_d, dtype=float).reshape(2)
    E[:, :n] = -(np.diag(kp) + np.diag(kd) / tf) @ C
    E[:, n : n + 2] = np.diag(ki)
    E[:, n + 2 :] = -np.diag(kd) / tf
    Cout = np.vstack([np.hstack([C, np.zeros((2, m - n))]), E])
    Dout = np.vstack([np.zeros((2, 1)), (kp * r).reshape(2, 1)])
    t = np.arange(0.0, T + dt / 2, dt)
    _, out, _ = ss.lsim((M, Br, Cout, Dout), step * np.ones_like(t), t)
    return t, out[:, :2], out[:, 2:]
