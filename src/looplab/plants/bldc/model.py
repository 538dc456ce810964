"""The brushless DC motor of the book's chapter 4 (Song & Liu): the discrete ARX model the
chapter simulates (Eq. 25) and the continuous phase model (Eq. 10).

Eq. 25, ``y(k) = 0.417 y(k-1) + 0.102 y(k-2) + 3.058 u(k-1)`` (y the speed, rad/s; u the
regulator's output): a discrete plant of states ``[y(k), y(k-1)]``. The chapter gives no
sample time; :class:`ARXParams` ``sample_time`` (default 1 ms) only labels the time axis.

Eq. 10, ``d/dt [i_a, w] = [[-R/L, -k_v/L], [k_t/J, -B/J]] [i_a, w] + [[1/L, 0], [0, -1/J]] [u, T_L]``:
the chapter prints no values; :class:`StateSpaceParams` defaults to the DC-motor set of the
University of Michigan *Control Tutorials for MATLAB and Simulink* ("DC Motor Speed:
System Modeling": J = 0.01 kg m^2, b = 0.1 N m s, K = 0.01 (k_v = k_t), R = 1 ohm,
L = 0.5 H), a documented set, not the chapter's motor.

**The chapter's own motor** (:func:`chapter_motor`): Eq. 25 is exactly Eq. 10 stepped by the
semi-implicit Euler rule at a period T (the current first, then the speed with the new
current)::

    i(k+1) = i(k) + T (-R i(k) - k_v w(k) + u(k)) / L
    w(k+1) = w(k) + T (k_t i(k+1) - B w(k)) / J

whose speed obeys ``w(k) = (al + de - be ep) w(k-1) - al de w(k-2) + ga ep u(k-1)`` with
``al = 1 - T R/L``, ``de = 1 - T B/J``, ``be = T k_v/L``, ``ep = T k_t/J``, ``ga = T/L``: Eq. 25's
structure, one input sample of delay and no zero (forward Euler gives two samples of delay,
a zero-order hold a zero). Eq. 25's three numbers fix three combinations; with T = 1 ms (the
sample time read for Eq. 25), k_v = k_t (SI units), B/J = 10 1/s (the tutorial motor's ratio)
and L = 1 mH (assumed), they give R = 1.103 ohm, k_v = k_t = 0.1537 V s/rad, J = 5.03e-5
kg m^2, B = 5.03e-4 N m s/rad: a small motor with the chapter's DC gain (6.358 rad/s per
command unit) whose electrical time constant (0.91 ms) is shorter than the period, which is
why Eq. 25 has a negative pole (-0.173) no sampled continuous motor has.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core.kernel import kernel
from ...core.layout import layout_of, pack
from ...core.params import param, validate
from ...engine.system import SystemPlant


@kernel
def arx_next(x, uc, w, p, dx):
    """Eq. 25: the next state ``[y(k+1), y(k)]`` from ``[y(k), y(k-1)]`` and the held u(k)."""
    dx[0] = p[A.a1] * x[0] + p[A.a2] * x[1] + p[A.b1] * uc[0]
    dx[1] = x[0]


@kernel
def arx_output(x, uc, p, y):
    y[0] = x[0]


@kernel
def bldc_deriv(x, uc, w, p, dx):
    """Eq. 10: states [i_a, omega], inputs [u], disturbance [T_L]."""
    dx[0] = (-p[S.R] * x[0] - p[S.kv] * x[1] + uc[0]) / p[S.L]
    dx[1] = (p[S.kt] * x[0] - p[S.B] * x[1] - w[0]) / p[S.J]


@kernel
def bldc_output(x, uc, p, y):
    y[0] = x[1]


@dataclass(frozen=True)
class ARXParams:
    """Eq. 25's coefficients (the chapter's values) and the sample time it leaves open.

    Attributes
    ----------
    a1, a2 : float
        Autoregressive coefficients (0.417, 0.102), 1.
    b1 : float
        Input coefficient (3.058), rad/s per command unit.
    sample_time : float
        s per sample (not given by the chapter; default 1 ms).
    """

    a1: float = param(0.417, "1")
    a2: float = param(0.102, "1")
    b1: float = param(3.058, "rad/s")
    sample_time: float = param(1e-3, "s", gt=0)

    def __post_init__(self):
        validate(self)

    def dc_gain(self) -> float:
        return self.b1 / (1.0 - self.a1 - self.a2)


#: Eq. 25's packed coefficients (the kernels' ``p[A.a1]``); the sample time only labels time
A = layout_of(ARXParams, skip=("sample_time",), name="ARXVector")


@dataclass(frozen=True)
class StateSpaceParams:
    """Eq. 10's parameters (defaults: the Control Tutorials DC motor, module docstring).

    Attributes
    ----------
    R : float
        Phase resistance, ohm.
    L : float
        Phase inductance, H.
    kv : float
        Back-EMF constant, V s/rad.
    kt : float
        Torque constant, N m/A.
    J : float
        Inertia, kg m^2.
    B : float
        Viscous friction, N m s/rad.
    """

    R: float = param(1.0, "ohm", gt=0)
    L: float = param(0.5, "H", gt=0)
    kv: float = param(0.01, "V s/rad", gt=0)
    kt: float = param(0.01, "N m/A", gt=0)
    J: float = param(0.01, "kg m^2", gt=0)
    B: float = param(0.1, "N m s/rad", ge=0)

    def __post_init__(self):
        validate(self)

    def matrices(self):
        """(A, B, C, D) of Eq. 10 with inputs [u, T_L], output omega."""
        A = [[-self.R / self.L, -self.kv / self.L], [self.kt / self.J, -self.B / self.J]]
        B = [[1 / self.L, 0.0], [0.0, -1 / self.J]]
        return np.array(A), np.array(B), np.array([[0.0, 1.0]]), np.zeros((1, 2))


#: Eq. 10's packed parameters, the fields of :class:`StateSpaceParams` (``p[S.R]``)
S = layout_of(StateSpaceParams, name="StateSpaceVector")


def arx_plant(params: ARXParams = ARXParams()) -> SystemPlant:
    return SystemPlant(
        arx_next,
        arx_output,
        pack(A, params),
        np.zeros(2),
        states=("omega", "omega_prev"),
        inputs=("u",),
        outputs=("omega",),
        kind="discrete",
        sample_time=params.sample_time,
        name="bldc",
        units={"time": "s", "omega": "rad/s", "omega_prev": "rad/s", "u": "1", "u_applied": "1"},
    )


def state_space_plant(params: StateSpaceParams = StateSpaceParams()) -> SystemPlant:
    return SystemPlant(
        bldc_deriv,
        bldc_output,
        pack(S, params),
        np.zeros(2),
        states=("i_a", "omega"),
        inputs=("u",),
        outputs=("omega",),
        disturbances=("T_L",),
        name="bldc-ss",
        units={"time": "s", "i_a": "A", "omega": "rad/s", "u": "V", "u_applied": "V", "T_L": "N m"},
    )


#: the assumptions that make Eq. 25 the chapter's Eq. 10 (module docstring)
CHAPTER_MOTOR = {"T": 1e-3, "b_over_j": 10.0, "L": 1e-3}


def chapter_motor(
    a1: float = 0.417,
    a2: float = 0.102,
    b1: float = 3.058,
    T: float = CHAPTER_MOTOR["T"],
    b_over_j: float = CHAPTER_MOTOR["b_over_j"],
    L: float = CHAPTER_MOTOR["L"],
) -> StateSpaceParams:
    """Eq. 10's parameters whose semi-implicit Euler form at period ``T`` is Eq. 25
    (``y(k) = a1 y(k-1) + a2 y(k-2) + b1 u(k-1)``), with k_v = k_t, B/J = ``b_over_j`` and
    inductance ``L`` (module docstring)."""
    for n, v in (("T", T), ("b_over_j", b_over_j), ("L", L)):
        if not (math.isfinite(v) and (v > 0 or (n == "b_over_j" and v >= 0))):
            raise ValueError(f"{n}={v!r}: must be a finite number > 0")
    de = 1.0 - T * b_over_j
    if not de > 0:
        raise ValueError(f"b_over_j={b_over_j!r}: T B/J must stay below 1")
    al = -a2 / de
    k = (al + de - a1) / b1  # be ep / (ga ep) = k_v
    if not k > 0:
        raise ValueError(f"a1={a1!r}, a2={a2!r}, b1={b1!r}: no positive k_v with B/J = {b_over_j!r}")
    ga = T / L
    ep = b1 / ga
    J = T * k / ep
    return StateSpaceParams(R=(1.0 - al) * L / T, L=L, kv=k, kt=k, J=J, B=b_over_j * J)


def semi_implicit_euler(params: StateSpaceParams, T: float) -> tuple[float, float, float]:
    """``(a1, a2, b1)`` of the speed recursion of Eq. 10 stepped by semi-implicit Euler at ``T``."""
    al = 1.0 - T * params.R / params.L
    de = 1.0 - T * params.B / params.J
    be, ep, ga = T * params.kv / params.L, T * params.kt / params.J, T / params.L
    return al + de - be * ep, -al * de, ga * ep
