"""Diagonal (decentralised) LTI controller: per loop a PID in series with a first-order
lowpass, ``C_i(s) = (kp_i + ki_i/s + kd_i s)/(tf_i s + 1)``, on the error ``e = r - y``,
discretised by the bilinear (Tustin) rule at the controller period.

Per loop a discrete second-order state space ``x+ = A x + B e``, ``u = C x + D e``. This is
the form of Saeki and Kishi's data-driven PID design (book ch. 7, Eq. 55: the plant taken
as ``P(s)/(0.1 s + 1)``, i.e. the lowpass on the P, I and D terms alike), which the
multi-loop PID of :mod:`looplab.controllers.multiloop_pid` (derivative alone filtered, on
the measurement) cannot express; ``tf = 0`` and ``kd = 0`` give a PI. Any number of loops
on any plant, each pairing one output with one input.

No limits and no anti-windup: the engine saturates the applied command, but the integral
state keeps integrating the error while it does. For plants whose commands saturate use
the registered ``pid`` (conditional integration).

Registered as the generic controller ``pid-lowpass`` (:class:`PIDLowpass`) when this
module is imported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.kernel import kernel
from ..core.layout import layout, pack
from ..core.params import param, validate
from ..engine.frame import F_R, F_Y
from ..engine.system import SystemController, SystemPlant
from ..registry import ControllerModel, register_controller

#: the packed parameters' head: the number of loops, of plant inputs
H = layout("DiagLTIHead", "nloop nu")
N_HEAD = len(H)
#: then per loop (at ``N_HEAD + N_LOOP i``): its output and input, the discrete state space
#: ``A`` (row major), ``B``, ``C``, ``D`` of :func:`loop_ss`
L = layout("DiagLTIVector", "out inp a11 a12 a21 a22 b1 b2 c1 c2 d")
N_LOOP = len(L)
# state: two per loop


@kernel
def diag_lti_step(s, p, frame, u):
    """One period of every loop (layout: :data:`H`, :data:`L`)."""
    nloop = int(p[H.nloop])
    nu = int(p[H.nu])
    for j in range(nu):
        u[j] = 0.0
    for i in range(nloop):
        b = N_HEAD + N_LOOP * i
        o = int(p[b + L.out])
        j = int(p[b + L.inp])
        e = frame[F_R, o] - frame[F_Y, o]
        x1 = s[2 * i]
        x2 = s[2 * i + 1]
        u[j] += p[b + L.c1] * x1 + p[b + L.c2] * x2 + p[b + L.d] * e
        s[2 * i] = p[b + L.a11] * x1 + p[b + L.a12] * x2 + p[b + L.b1] * e
        s[2 * i + 1] = p[b + L.a21] * x1 + p[b + L.a22] * x2 + p[b + L.b2] * e


def loop_ss(kp: float, ki: float, kd: float, tf: float, Ts: float) -> tuple:
    """``(A, B, C, D)`` (2 states, zero-padded) of ``(kp + ki/s + kd s)/(tf s + 1)`` by
    Tustin at period ``Ts`` (scipy's ``tf2ss`` and ``cont2discrete``)."""
    from scipy.signal import cont2discrete, tf2ss

    if not all(math.isfinite(v) for v in (kp, ki, kd, tf)):
        raise ValueError(f"kp, ki, kd, tf = {kp!r}, {ki!r}, {kd!r}, {tf!r}: must be finite")
    if tf < 0:
        raise ValueError(f"tf={tf!r}: must be >= 0")
    if not (math.isfinite(Ts) and Ts > 0):
        raise ValueError(f"Ts={Ts!r}: must be > 0")
    if kd != 0 and tf <= 0:
        raise ValueError(f"kd={kd!r} needs a lowpass tf > 0 (an ideal derivative is not proper)")
    if 0 < tf < Ts / 2:
        # Tustin puts the lowpass pole at z = (2 tf - Ts)/(2 tf + Ts): negative, a mode that
        # flips sign every period, instead of the continuous lowpass
        raise ValueError(
            f"tf={tf!r}: below half the controller period Ts={Ts!r}, the Tustin lowpass rings (pole at "
            f"z = {(2 * tf - Ts) / (2 * tf + Ts):.3g}); use a shorter period (--set Ts=...) or a larger tf"
        )
    num = np.array([kd, kp, ki], dtype=float)
    den = np.polymul([1.0, 0.0], [tf, 1.0]) if tf > 0 else np.array([0.0, 1.0, 0.0])
    num, den = np.trim_zeros(num, "f"), np.trim_zeros(den, "f")
    if num.size == 0:
        num = np.zeros(1)
    A, B, C, D = tf2ss(num, den)
    Ad, Bd, Cd, Dd, _ = cont2discrete((A, B, C, D), Ts, method="bilinear")
    n = Ad.shape[0]
    A2, B2, C2 = np.zeros((2, 2)), np.zeros(2), np.zeros(2)
    A2[:n, :n] = Ad
    B2[:n] = Bd[:, 0]
    C2[:n] = Cd[0]
    return A2, B2, C2, float(Dd[0, 0])


def diagonal_lti(kp, ki, kd, tf, Ts: float, nu: int, pairing=None, name: str = "diag-lti") -> SystemController:
    """A :class:`~looplab.engine.system.SystemController`: loop ``i`` drives input ``i``
    from output ``pairing[i]`` (default ``i``) with ``(kp[i] + ki[i]/s + kd[i] s)/(tf[i] s + 1)``.
    ``tf`` is one value per loop or a single value for all."""
    kp, ki, kd = (tuple(float(v) for v in x) for x in (kp, ki, kd))
    n = len(kp)
    tfs = tuple(float(v) for v in np.atleast_1d(tf))
    tfs = tfs * n if len(tfs) == 1 else tfs
    pairing = tuple(range(n)) if not pairing else tuple(int(v) for v in pairing)
    if n == 0 or not (len(ki) == len(kd) == len(tfs) == len(pairing) == n):
        raise ValueError(
            f"kp, ki, kd, tf, pairing: one value per loop (got {len(kp)}, {len(ki)}, {len(kd)}, {len(tfs)}, "
            f"{len(pairing)})"
        )
    if n > nu:
        raise ValueError(f"kp: {n} loops for {nu} inputs (loop i drives input i)")
    p = [pack(H, nloop=n, nu=nu)]
    for i in range(n):
        A, B, Cc, D = loop_ss(kp[i], ki[i], kd[i], tfs[i], Ts)
        p.append(
            pack(
                L,
                out=pairing[i],
                inp=i,
                a11=A[0, 0],
                a12=A[0, 1],
                a21=A[1, 0],
                a22=A[1, 1],
                b1=B[0],
                b2=B[1],
                c1=Cc[0],
                c2=Cc[1],
                d=D,
            )
        )
    return SystemController(diag_lti_step, np.concatenate(p), np.zeros(2 * n), Ts, name=name)


@dataclass(frozen=True)
class PIDLowpassParams:
    """Per-loop gains of ``(kp + ki/s + kd s)/(tf s + 1)`` (a single value applies to every loop).

    Attributes
    ----------
    kp : tuple
        Proportional gains, command units per output unit.
    ki : tuple
        Integral gains, command units per output unit and time unit.
    kd : tuple
        Derivative gains, command units times time unit per output unit.
    tf : tuple
        Lowpass time constants in series with the whole PID, time unit (0: none; needs kd = 0).
    pairing : tuple
        Output index of each loop (loop i drives input i); empty: output i.
    """

    kp: tuple = param((1.0,))
    ki: tuple = param((0.0,))
    kd: tuple = param((0.0,))
    tf: tuple = param((0.0,), "time unit", ge=0)
    pairing: tuple = param(())  # output indices: checked against the plant in build

    def __post_init__(self):
        validate(self)


@register_controller
class PIDLowpass(ControllerModel):
    name = "pid-lowpass"
    summary = (
        "multi-loop PID in series with a lowpass, (kp + ki/s + kd s)/(tf s + 1) on the error, Tustin "
        "(book ch. 7, Eq. 55's form; no anti-windup)"
    )
    Params = PIDLowpassParams

    def build(self, params: PIDLowpassParams, plant: SystemPlant, Ts: float) -> SystemController:
        nu, ny = len(plant.inputs), len(plant.outputs)
        vals = {k: tuple(np.atleast_1d(np.asarray(getattr(params, k), dtype=float))) for k in ("kp", "ki", "kd", "tf")}
        n = max(len(v) for v in vals.values())
        if n == 1:
            n = min(nu, ny)
        for k, v in vals.items():
            if len(v) not in (1, n):
                raise ValueError(f"{k}={[float(x) for x in v]!r}: one value per loop ({n}) or one for all")
            vals[k] = v * n if len(v) == 1 else v
        pairing = tuple(int(v) for v in params.pairing) or tuple(range(n))
        if len(pairing) != n or any(not 0 <= o < ny for o in pairing):
            raise ValueError(f"pairing={list(params.pairing)!r}: one output index in 0..{ny - 1} per loop ({n})")
        return diagonal_lti(vals["kp"], vals["ki"], vals["kd"], vals["tf"], Ts, nu, pairing, name=self.name)
