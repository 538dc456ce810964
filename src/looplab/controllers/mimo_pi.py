"""Discrete multivariable PI with matrix gains, command limits and anti-windup.

Per period ``Ts``, with ``e = r - y`` over the ``ny`` outputs (the frame's measurements and
references) and ``nu`` commands::

    v = u0 + Kp e + I                      (Kp, Ki: nu x ny matrices; u0: operating point)
    u = clamp(v, u_min, u_max)
    I <- I + Ts Ki e + a (u - v),   a = 1 - exp(-Ts / Tt)   (back-calculation)

The back-calculation is the tracking anti-windup of the BSM1 default controllers
(Alex et al. 2008, tracking time ``Tt``); writing its gain as ``1 - exp(-Ts/Tt)`` (the
exact discretisation of the tracking lag) keeps it stable for any ``Ts / Tt``, where the
forward-Euler gain ``Ts / Tt`` diverges beyond 2. ``Tt = inf`` switches it off. Zero
gains give a constant command ``u0`` (an open loop at the operating point).

``looplab.tuning.mimo_pi`` designs ``Kp`` and ``Ki`` (Davison, Penttinen-Koivo,
Maciejowski, the chapter-1 blend); this module only runs them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..core.kernel import kernel
from ..core.layout import layout, pack
from ..core.params import param, validate
from ..engine.frame import F_R, F_Y
from ..engine.system import SystemController
from ..registry import ControllerModel, register_controller

#: the packed parameters' head: the number of outputs, of commands, the period; then Kp (nu*ny,
#: row major), Ki (nu*ny), u0 (nu), u_min (nu), u_max (nu), aw (nu)
M = layout("MimoPIHead", "ny nu Ts")
N_HEAD = len(M)
#: the head of :func:`feedforward_step`'s parameters: outputs, commands; then F (nu*ny), u0 (nu)
FF = layout("FeedforwardHead", "ny nu")
N_FF_HEAD = len(FF)


@kernel
def mimo_pi_step(s, p, frame, u):
    """One period (layout in the module docstring); ``s`` holds the ``nu`` integrals."""
    ny = int(p[M.ny])
    nu = int(p[M.nu])
    ts = p[M.Ts]
    kp = N_HEAD
    ki = kp + nu * ny
    u0 = ki + nu * ny
    lo = u0 + nu
    hi = lo + nu
    aw = hi + nu
    for j in range(nu):
        v = p[u0 + j] + s[j]
        acc = 0.0
        for i in range(ny):
            e = frame[F_R, i] - frame[F_Y, i]
            v += p[kp + j * ny + i] * e
            acc += p[ki + j * ny + i] * e
        uj = min(max(v, p[lo + j]), p[hi + j])
        s[j] += ts * acc + p[aw + j] * (uj - v)
        u[j] = uj


@dataclass(frozen=True)
class MimoPI:
    """Gains of a discrete multivariable PI.

    Attributes
    ----------
    kp, ki : array (nu, ny)
        Proportional gain (command unit per output unit) and integral gain (command unit
        per output unit and time unit).
    u0 : array (nu,)
        Command at zero error and zero integral (the operating point).
    u_min, u_max : array (nu,)
        Command limits (the controller saturates and its anti-windup tracks them).
    tt : array (nu,)
        Tracking time of the anti-windup, time unit (``inf``: none).
    """

    kp: np.ndarray
    ki: np.ndarray
    u0: np.ndarray
    u_min: np.ndarray
    u_max: np.ndarray
    tt: np.ndarray

    def __post_init__(self):
        kp = np.atleast_2d(np.asarray(self.kp, dtype=float))
        ki = np.atleast_2d(np.asarray(self.ki, dtype=float))
        if kp.shape != ki.shape:
            raise ValueError(f"kp {kp.shape} and ki {ki.shape}: need the same shape (inputs x outputs)")
        nu = kp.shape[0]
        vecs = {}
        for name in ("u0", "u_min", "u_max", "tt"):
            v = np.asarray(getattr(self, name), dtype=float).reshape(-1)
            if v.size == 1:
                v = np.full(nu, float(v[0]))
            if v.shape != (nu,):
                raise ValueError(f"{name}={v.tolist()!r}: need {nu} values, one per command")
            vecs[name] = v
        if not (np.isfinite(kp).all() and np.isfinite(ki).all() and np.isfinite(vecs["u0"]).all()):
            raise ValueError("kp, ki, u0: must be finite")
        if (vecs["tt"] <= 0).any() or np.isnan(vecs["tt"]).any():
            raise ValueError(f"tt={vecs['tt'].tolist()!r}: tracking times must be > 0 (inf: no anti-windup)")
        if not (vecs["u_min"] < vecs["u_max"]).all():
            raise ValueError(f"u_min={vecs['u_min'].tolist()!r}, u_max={vecs['u_max'].tolist()!r}: need u_min < u_max")
        object.__setattr__(self, "kp", kp)
        object.__setattr__(self, "ki", ki)
        for k, v in vecs.items():
            object.__setattr__(self, k, v)

    @property
    def shape(self) -> tuple:
        return self.kp.shape

    def pack(self, Ts: float) -> np.ndarray:
        nu, ny = self.kp.shape
        aw = np.where(np.isfinite(self.tt), 1.0 - np.exp(-Ts / self.tt), 0.0)
        lo = np.maximum(self.u_min, -1e300)
        hi = np.minimum(self.u_max, 1e300)
        return np.concatenate((pack(M, ny=ny, nu=nu, Ts=Ts), self.kp.ravel(), self.ki.ravel(), self.u0, lo, hi, aw))


def mimo_pi(
    gains: MimoPI,
    Ts: float,
    outputs: Sequence[str],
    inputs: Sequence[str],
    integral0=None,
    name: str = "mimo-pi",
) -> SystemController:
    """A :class:`MimoPI` as a controller of the general engine.

    Parameters
    ----------
    gains : MimoPI
        Its ``kp``/``ki`` are (len(inputs), len(outputs)): one row per plant input, one
        column per plant output (zero columns for outputs it does not use).
    integral0 : array (nu,), optional
        Initial integrals (e.g. ``u_ss - u0`` to start at a steady state).
    """
    if not (isinstance(Ts, (int, float)) and math.isfinite(Ts) and Ts > 0):
        raise ValueError(f"Ts={Ts!r}: the controller period must be a finite number > 0")
    nu, ny = gains.shape
    if (nu, ny) != (len(inputs), len(outputs)):
        raise ValueError(
            f"gains {gains.shape}: the plant has {len(inputs)} inputs and {len(outputs)} outputs (need inputs x outputs)"
        )
    s0 = np.zeros(nu) if integral0 is None else np.asarray(integral0, dtype=float).reshape(nu)
    info = {"kp": gains.kp.tolist(), "ki": gains.ki.tolist(), "u0": gains.u0.tolist()}
    return SystemController(mimo_pi_step, gains.pack(Ts), s0, Ts, name=name, info=info)


def constant_command(u: Sequence[float] | np.ndarray, ny: int, Ts: float, name: str = "open-loop") -> SystemController:
    """A controller that holds the commands ``u`` (a zero-gain :class:`MimoPI`)."""
    u = np.asarray(u, dtype=float).reshape(-1)
    z = np.zeros((u.size, ny))
    g = MimoPI(z, z, u, np.full(u.size, -np.inf), np.full(u.size, np.inf), np.full(u.size, np.inf))
    return SystemController(mimo_pi_step, g.pack(Ts), np.zeros(u.size), Ts, name=name, info={"u": u.tolist()})


@dataclass(frozen=True)
class MimoPIParams:
    """Settings of the registered ``mimo-pi`` (matrices as row tuples, inputs x outputs, or
    flat row major, as ``--set controller.kp=1,0,0,2`` gives them).

    Every entry is checked here, before any work; the counts against the plant's inputs
    and outputs when the controller is built, still before the run.

    Attributes
    ----------
    kp, ki : tuple of tuples
        Proportional gain (command unit per output unit) and integral gain (command unit
        per output unit and time unit); a single value means that value times the
        identity (square plants).
    u0 : tuple
        Operating-point commands (one per input, or one for all).
    tt : tuple
        Anti-windup tracking times, time unit (one per input, or one for all; inf: none).
    """

    kp: tuple = param((0.0,), doc="proportional gain, inputs x outputs, rows or row major; 1 value: times I")
    ki: tuple = param((0.0,), doc="integral gain per time unit, inputs x outputs; 1 value: times I")
    u0: tuple = param((0.0,), doc="operating-point commands: one per input, or one for all")
    # inf: no anti-windup, so not finite; NaN still fails the bound
    tt: tuple = param(
        (math.inf,),
        "time unit",
        gt=0,
        finite=False,
        what="a tracking time",
        doc="anti-windup tracking times (inf: none)",
    )

    def __post_init__(self):
        validate(self)


def _matrix(name: str, v, nu: int, ny: int) -> np.ndarray:
    try:
        a = np.asarray(v, dtype=float)
    except ValueError:  # ragged rows (the record checked every entry is a number)
        raise ValueError(f"{name}={v!r}: rows of unequal length (need {nu} rows of {ny}, inputs x outputs)") from None
    if a.size == 1:
        if nu != ny:
            raise ValueError(f"{name}={v!r}: a single value needs a square plant ({nu} inputs, {ny} outputs)")
        return float(a.ravel()[0]) * np.eye(nu)
    if a.size != nu * ny:
        raise ValueError(f"{name}: {a.size} values for a {nu} x {ny} matrix (inputs x outputs)")
    if a.ndim > 1 and a.shape != (nu, ny):  # rows given: the right count in the wrong shape is a slip
        raise ValueError(f"{name}: {a.shape[0]} rows of {a.shape[1]} for a {nu} x {ny} matrix (inputs x outputs)")
    return a.reshape(nu, ny)


def _per_input(name: str, v, nu: int) -> np.ndarray:
    a = np.asarray(v, dtype=float).ravel()
    if a.size not in (1, nu):
        raise ValueError(f"{name}={v!r}: need 1 or {nu} values (one per input)")
    return np.resize(a, nu)


@register_controller
class MimoPIController(ControllerModel):
    name = "mimo-pi"
    summary = "multivariable PI: matrix gains Kp, Ki (inputs x outputs), limits, back-calculation anti-windup"
    Params = MimoPIParams

    def build(self, params: MimoPIParams, plant, Ts: float) -> SystemController:
        nu, ny = len(plant.inputs), len(plant.outputs)
        g = MimoPI(
            _matrix("kp", params.kp, nu, ny),
            _matrix("ki", params.ki, nu, ny),
            _per_input("u0", params.u0, nu),
            np.asarray(plant.u_min),
            np.asarray(plant.u_max),
            _per_input("tt", params.tt, nu),
        )
        return mimo_pi(g, Ts, plant.outputs, plant.inputs, name=self.name)


@kernel
def feedforward_step(s, p, frame, u):
    """``u = u0 + F r``: the commands follow the reference channels (an open-loop
    excitation such as a PRBS played through a recorded reference). ``p = [ny, nu, F
    (nu*ny), u0 (nu)]`` (the head: :data:`FF`)."""
    ny = int(p[FF.ny])
    nu = int(p[FF.nu])
    for j in range(nu):
        v = p[N_FF_HEAD + nu * ny + j]
        for i in range(ny):
            v += p[N_FF_HEAD + j * ny + i] * frame[F_R, i]
        u[j] = v


def reference_feedforward(F, u0, Ts: float, name: str = "feedforward") -> SystemController:
    """A controller whose commands are ``u0 + F r`` (no feedback): with
    :func:`looplab.engine.references.recorded` it plays an excitation into the plant."""
    F = np.atleast_2d(np.asarray(F, dtype=float))
    u0 = np.asarray(u0, dtype=float).reshape(-1)
    nu, ny = F.shape
    if u0.shape != (nu,):
        raise ValueError(f"u0: need {nu} values, one per command")
    p = np.concatenate((pack(FF, ny=ny, nu=nu), F.ravel(), u0))
    return SystemController(feedforward_step, p, np.zeros(1), Ts, name=name)
