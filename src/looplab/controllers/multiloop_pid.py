"""Multi-loop (decentralised) PID: one PID per loop, each pairing one measured output with
one command input (the classical structure for columns such as Wood-Berry's).

Per loop ``i`` with error ``e = r - y``, at period ``Ts``::

    P = kp (b r - y)
    I_k = I_{k-1} + ki Ts e_k                       (backward rectangle)
    D_k = Tf/(Tf + Ts) D_{k-1} - kd/(Tf + Ts) (y_k - y_{k-1})   (on the measurement, filtered)
    u = P + I + D, clamped to [u_min, u_max]

The integral is not advanced in a period whose command saturates in the direction the
error pushes (conditional integration, the simplest anti-windup). ``kd = 0`` and
``Tf = 0`` give a PI. Inputs no loop drives get 0.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..core.kernel import kernel
from ..core.layout import layout, pack
from ..engine.frame import F_R, F_Y
from ..engine.system import SystemController

#: the packed parameters' head: the number of loops, of plant inputs, the period
H = layout("MultiLoopHead", "nloop nu Ts")
N_HEAD = len(H)
#: then per loop (at ``N_HEAD + N_LOOP i``): its output and input, the gains, the derivative
#: filter, the set-point weight and the command limits
L = layout("MultiLoopVector", "out inp kp ki kd Tf b u_min u_max")
N_LOOP = len(L)
#: the state per loop (at ``N_S i``): integral, filtered derivative, previous measurement, started
S = layout("MultiLoopState", "i d yp on")
N_S = len(S)


@kernel
def multiloop_pid_step(s, p, frame, u):
    """One period of every loop (layout: :data:`H`, :data:`L`, :data:`S`)."""
    nloop = int(p[H.nloop])
    nu = int(p[H.nu])
    ts = p[H.Ts]
    for j in range(nu):
        u[j] = 0.0
    for i in range(nloop):
        b = N_HEAD + N_LOOP * i
        o = int(p[b + L.out])
        j = int(p[b + L.inp])
        y = frame[F_Y, o]
        r = frame[F_R, o]
        e = r - y
        sb = N_S * i
        if s[sb + S.on] == 0.0:
            s[sb + S.yp] = y
            s[sb + S.on] = 1.0
        tf = p[b + L.Tf]
        dterm = (tf * s[sb + S.d] - p[b + L.kd] * (y - s[sb + S.yp])) / (tf + ts)
        s[sb + S.d] = dterm
        s[sb + S.yp] = y
        i_new = s[sb + S.i] + p[b + L.ki] * ts * e
        v = p[b + L.kp] * (p[b + L.b] * r - y) + i_new + dterm
        lo = p[b + L.u_min]
        hi = p[b + L.u_max]
        push = p[b + L.ki] * e
        if (v > hi and push > 0.0) or (v < lo and push < 0.0):
            i_new = s[sb + S.i]  # conditional integration
            v = p[b + L.kp] * (p[b + L.b] * r - y) + i_new + dterm
        s[sb + S.i] = i_new
        u[j] += min(max(v, lo), hi)


@dataclass(frozen=True)
class MultiLoopPID:
    """Gains of a multi-loop PID, one entry per loop.

    Attributes
    ----------
    kp, ki, kd : sequence of float
        Proportional (command units per output unit), integral (per output unit and time
        unit) and derivative (times time unit) gains; the sign of a loop's gains is its
        action (negative for a reverse-acting loop).
    Tf : sequence of float
        Derivative filter time constants (time unit); 0 with kd = 0 for a PI.
    b : sequence of float
        Set-point weights of the proportional term (1: error feedback).
    pairing : sequence of int or None
        Output index of each loop; loop ``i`` drives input ``i``. Default: output i.
    """

    kp: Sequence[float]
    ki: Sequence[float]
    kd: Sequence[float] | None = None
    Tf: Sequence[float] | None = None
    b: Sequence[float] | None = None
    pairing: Sequence[int] | None = None

    def arrays(self, nloop: int) -> dict:
        out = {}
        for name in ("kp", "ki", "kd", "Tf", "b"):
            v = getattr(self, name)
            if v is None:
                v = 1.0 if name == "b" else 0.0
            a = np.atleast_1d(np.asarray(v, dtype=float))
            if a.size == 1:
                a = np.full(nloop, float(a[0]))
            if a.shape != (nloop,):
                raise ValueError(f"{name}={a.tolist()!r}: need {nloop} value(s), one per loop")
            if not np.isfinite(a).all():
                raise ValueError(f"{name}={a.tolist()!r}: must be finite")
            out[name] = a
        if (out["Tf"] < 0).any():
            raise ValueError(f"Tf={out['Tf'].tolist()!r}: must be >= 0")
        return out


def multiloop_pid(
    gains: MultiLoopPID,
    Ts: float,
    outputs: Sequence[str],
    inputs: Sequence[str],
    u_min: Sequence[float],
    u_max: Sequence[float],
    name: str = "pid",
) -> SystemController:
    """The engine controller of ``gains`` on a plant with these outputs and inputs."""
    nu = len(inputs)
    nloop = min(nu, len(outputs)) if gains.pairing is None else len(gains.pairing)
    if nloop > nu:
        raise ValueError(f"pairing: {nloop} loops for {nu} inputs")
    pair = list(range(nloop)) if gains.pairing is None else [int(v) for v in gains.pairing]
    for o in pair:
        if not 0 <= o < len(outputs):
            raise ValueError(f"pairing={pair!r}: output index {o} is not one of 0..{len(outputs) - 1}")
    g = gains.arrays(nloop)
    if not (math.isfinite(Ts) and Ts > 0):
        raise ValueError(f"Ts={Ts!r}: must be > 0")
    p = [pack(H, nloop=nloop, nu=nu, Ts=Ts)]
    for i in range(nloop):
        p.append(
            pack(
                L,
                out=pair[i],
                inp=i,
                kp=g["kp"][i],
                ki=g["ki"][i],
                kd=g["kd"][i],
                Tf=g["Tf"][i],
                b=g["b"][i],
                u_min=max(u_min[i], -1e300),
                u_max=min(u_max[i], 1e300),
            )
        )
    info = {
        "loops": [f"{outputs[pair[i]]} -> {inputs[i]}" for i in range(nloop)],
        **{k: v.tolist() for k, v in g.items()},
    }
    return SystemController(multiloop_pid_step, np.concatenate(p), np.zeros(N_S * nloop), Ts, name=name, info=info)
