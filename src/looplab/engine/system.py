"""What the general engine runs: a plant, a controller, a reference, sensors and a run set-up.

Small frozen records with named signals, validated when made; the packing into the flat
arrays of :mod:`looplab.engine.mimo_loop` happens in :mod:`looplab.engine.mimo`. Model
authors normally do not make these by hand: a registered plant or controller
(:mod:`looplab.registry`) builds them from named parameters.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from ..core.kernel import KernelFn
from .integrators import METHODS

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_.\[\]\->]*$")


def _vec(name: str, v: Any, n: int, fill: float | None = None) -> tuple[float, ...]:
    """``v`` as a tuple of ``n`` floats (a scalar is repeated; None gives ``fill``)."""
    if v is None:
        if fill is None:
            raise ValueError(f"{name}: required")
        v = fill
    a = np.atleast_1d(np.asarray(v, dtype=float))
    if a.size == 1 and n != 1:
        a = np.full(n, float(a[0]))
    if a.shape != (n,):
        raise ValueError(f"{name}={list(np.ravel(v))!r}: need {n} value(s), one per signal")
    if np.isnan(a).any():
        raise ValueError(f"{name}={a.tolist()!r}: NaN is not allowed")
    return tuple(float(x) for x in a)


def _names(kind: str, names: Any, n: int | None = None) -> tuple[str, ...]:
    names = tuple(names)
    for nm in names:
        if not (isinstance(nm, str) and _NAME.match(nm)):
            raise ValueError(
                f"{kind}: {nm!r} is not a valid signal name (a letter, then letters, digits and _ . [ ] - >)"
            )
    if len(set(names)) != len(names):
        raise ValueError(f"{kind}={list(names)!r}: names must be unique")
    if n is not None and len(names) != n:
        raise ValueError(f"{kind}: {len(names)} names for {n} signals")
    return cast("tuple[str, ...]", names)  # each checked above to be a str


@dataclass(frozen=True)
class SystemPlant:
    """A plant for the general engine.

    Attributes
    ----------
    deriv, output : kernels
        ``deriv(x, uc, w, p, dx)`` (continuous: the state derivative; discrete: the next
        state) and ``output(x, uc, p, y)``, on the packed ``params``.
    params : ndarray
        Packed parameters.
    x0 : ndarray
        Initial state.
    states, inputs, outputs, disturbances : tuple of str
        Signal names; ``inputs`` are the commands (the controller writes them). An output
        may have the name of the state it is (its trace is then the output's).
    channels : tuple of (int, float)
        The plant's input channels ``uc``: (command input index, dead time s). Default:
        one per input, no dead time.
    output_delay : tuple of float
        Dead time of each output, s; whole controller periods (fold them into
        ``channels`` for an exact fractional delay of an LTI plant).
    u_min, u_max : tuple of float
        Command limits per input (the engine saturates).
    y_limit : tuple of float
        A measurement |y_i| beyond it (or not finite) stops the run before that period's
        command, as the controller frame does (e.g. a sensor's range).
    kind : str
        ``"continuous"`` or ``"discrete"``.
    sample_time : float
        Discrete plants: the plant's sample period, s (the inner step).
    units : dict
        Unit of each named signal (time under ``"time"``).
    jacobian_pattern : ndarray or None
        Optional (nx, nx) bool: ``[i, j]`` where the derivative ``f_i`` may depend on
        ``x_j`` (every dependence, not the nonzeros at one state). Given, the Rosenbrock
        integrator forms its Jacobian from one slope per group of columns that share no row
        (:func:`looplab.engine.integrators.jacobian_groups`); with a complete pattern, the
        same bits as column by column.
    input_rates : bool
        True: ``uc`` carries after the channels each channel's rate, the backward
        difference of its held commands per period ``(u_m - u_{m-1}) / Ts`` (0 before the
        first command), for a model that reads the command's rate (the birotor's Taylor
        reading of the actuator, Eq. 17).
    """

    deriv: KernelFn
    output: KernelFn
    params: np.ndarray
    x0: np.ndarray
    states: tuple[Any, ...]
    inputs: tuple[Any, ...]
    outputs: tuple[Any, ...]
    disturbances: tuple[Any, ...] = ()
    channels: tuple[Any, ...] = ()
    output_delay: tuple[Any, ...] = ()
    u_min: tuple[Any, ...] = ()
    u_max: tuple[Any, ...] = ()
    y_limit: tuple[Any, ...] = ()
    kind: str = "continuous"
    sample_time: float = 0.0
    name: str = "plant"
    units: dict[str, str] = field(default_factory=dict)
    channel_names: tuple[Any, ...] = ()
    jacobian_pattern: np.ndarray | None = None
    input_rates: bool = False

    def __post_init__(self) -> None:
        nx = len(np.atleast_1d(self.x0))
        set_ = object.__setattr__
        set_(self, "x0", np.asarray(self.x0, dtype=float).reshape(nx))
        set_(self, "params", np.ascontiguousarray(self.params, dtype=float).reshape(-1))
        set_(self, "states", _names("states", self.states, nx))
        set_(self, "inputs", _names("inputs", self.inputs))
        set_(self, "outputs", _names("outputs", self.outputs))
        set_(self, "disturbances", _names("disturbances", self.disturbances))
        nu, ny = len(self.inputs), len(self.outputs)
        if nu < 1 or ny < 1:
            raise ValueError(f"plant {self.name!r}: needs at least one input and one output")
        # an output may carry the name of the state it reads; no other name is shared
        outs = tuple(o for o in self.outputs if o not in self.states)
        allnames = self.states + self.inputs + outs + self.disturbances
        dup = sorted({n for n in allnames if allnames.count(n) > 1})
        if dup:
            raise ValueError(
                f"plant {self.name!r}: signal name {dup[0]!r} is used twice (states, inputs, outputs "
                "and disturbances need distinct names)"
            )
        ch = self.channels or tuple((j, 0.0) for j in range(nu))
        for c in ch:
            if len(c) != 2 or not (0 <= int(c[0]) < nu) or not (math.isfinite(c[1]) and c[1] >= 0):
                raise ValueError(f"channels: {c!r}: need (input index 0..{nu - 1}, dead time >= 0 s)")
        set_(self, "channels", tuple((int(c[0]), float(c[1])) for c in ch))
        if not self.channel_names:
            if len(ch) == nu and all(c[0] == j for j, c in enumerate(ch)):
                names = tuple(f"{self.inputs[j]}_applied" for j in range(nu))
            else:
                names = tuple(f"{self.inputs[c[0]]}_ch{i}" for i, c in enumerate(ch))
            set_(self, "channel_names", names)
        set_(self, "channel_names", _names("channel_names", self.channel_names, len(ch)))
        set_(self, "output_delay", _vec("output_delay", self.output_delay or None, ny, 0.0))
        if self.jacobian_pattern is not None:
            jp = np.asarray(self.jacobian_pattern, dtype=bool)
            if jp.shape != (nx, nx):
                raise ValueError(f"jacobian_pattern: need shape ({nx}, {nx}) (states x states), got {jp.shape}")
            set_(self, "jacobian_pattern", jp)
        if min(self.output_delay) < 0:
            raise ValueError(f"output_delay={list(self.output_delay)!r}: must be >= 0 s")
        set_(self, "u_min", _vec("u_min", self.u_min or None, nu, -math.inf))
        set_(self, "u_max", _vec("u_max", self.u_max or None, nu, math.inf))
        for j in range(nu):
            if not self.u_min[j] < self.u_max[j]:
                raise ValueError(
                    f"{self.inputs[j]}: u_min={self.u_min[j]!r}, u_max={self.u_max[j]!r}: need u_min < u_max"
                )
        set_(self, "y_limit", _vec("y_limit", self.y_limit or None, ny, math.inf))
        if self.kind not in ("continuous", "discrete"):
            raise ValueError(f"kind={self.kind!r}: allowed continuous, discrete")
        if self.kind == "discrete" and not (math.isfinite(self.sample_time) and self.sample_time > 0):
            raise ValueError(f"sample_time={self.sample_time!r}: a discrete plant needs its sample period > 0 s")
        set_(self, "units", dict(self.units))

    @property
    def nx(self) -> int:
        return len(self.x0)

    def unit(self, signal: str) -> str:
        return self.units.get(signal, "")


@dataclass(frozen=True)
class SystemController:
    """A discrete controller: ``step(s, p, frame, u)`` at period ``Ts``.

    ``frame`` (5, ny) holds per output the measurement, its rate estimate, the reference
    and its two derivatives (rows ``F_*`` of :mod:`looplab.engine.mimo_loop`); the step
    writes one command per plant input into ``u``.

    ``traced`` names the leading entries of the controller's state that the trace records
    (an adaptive controller's gains, say), as they stand after each period's step.
    """

    step: KernelFn
    params: np.ndarray
    state0: np.ndarray
    Ts: float
    name: str = "controller"
    info: dict[str, Any] = field(default_factory=dict)
    traced: tuple[Any, ...] = ()

    def __post_init__(self) -> None:
        if not (isinstance(self.Ts, (int, float)) and math.isfinite(self.Ts) and self.Ts > 0):
            raise ValueError(f"Ts={self.Ts!r}: the controller period must be a finite number > 0 s")
        object.__setattr__(self, "params", np.ascontiguousarray(self.params, dtype=float).reshape(-1))
        object.__setattr__(self, "state0", np.ascontiguousarray(self.state0, dtype=float).reshape(-1))
        traced = tuple(self.traced)
        if not all(isinstance(n, str) and n for n in traced) or len(set(traced)) != len(traced):
            raise ValueError(f"traced={traced!r}: names of controller states must be distinct non-empty strings")
        if len(traced) > self.state0.size:
            raise ValueError(f"traced: {len(traced)} names for a controller state of {self.state0.size} entries")
        object.__setattr__(self, "traced", traced)


@dataclass(frozen=True)
class SystemReference:
    """A reference generator: ``kernel(s, p, t, active, frame)`` writes the controller
    frame's rows F_R, F_RD, F_RDD (:mod:`looplab.engine.frame`), each channel and its first
    two derivatives at ``t`` (see :mod:`looplab.engine.references`); ``s`` is its state,
    ``active`` False before control starts, row F_Y the measurements."""

    kernel: KernelFn
    params: np.ndarray
    state0: np.ndarray = field(default_factory=lambda: np.zeros(1))
    name: str = "reference"
    Ts: float = 0.0  # the controller period it was discretised for (0: any)
    #: per output, the reference's scale (its largest |level| or its range, whichever is
    #: larger; 0: the output has no reference of its own), for the default divergence bound
    #: (:data:`looplab.engine.mimo.DIVERGENCE_SPAN_FACTOR`); empty: not known
    span: tuple[Any, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "params", np.ascontiguousarray(self.params, dtype=float).reshape(-1))
        object.__setattr__(self, "span", tuple(float(v) for v in self.span))
        s = np.ascontiguousarray(self.state0, dtype=float).reshape(-1)
        object.__setattr__(self, "state0", s if s.size else np.zeros(1))


@dataclass(frozen=True)
class Sensors:
    """Measurement of every output: Gaussian noise ``sigma`` (output units, per reading),
    ``oversample`` readings averaged per period, each quantised to ``quantization`` (0:
    none). Scalars apply to every output."""

    sigma: Any = 0.0
    oversample: int = 1
    quantization: Any = 0.0
    #: ``{output name: state name}``: that output's rate in the controller frame is the
    #: state (a velocity sensor, exact), not the difference of its measurements
    velocity: Any = ()

    def __post_init__(self) -> None:
        if not (isinstance(self.oversample, (int, np.integer)) and self.oversample >= 1):
            raise ValueError(f"oversample={self.oversample!r}: must be a whole number >= 1")
        object.__setattr__(self, "velocity", tuple(sorted(dict(self.velocity).items())))

    def velocity_sources(self, plant: SystemPlant) -> np.ndarray:
        """Per output, the index of the state its rate is read from (-1: by difference)."""
        v = np.full(len(plant.outputs), -1, dtype=np.int64)
        for out, state in self.velocity:
            if out not in plant.outputs:
                raise ValueError(f"velocity: {out!r} is not an output (outputs: {', '.join(plant.outputs)})")
            if state not in plant.states:
                raise ValueError(f"velocity of {out}: {state!r} is not a state (states: {', '.join(plant.states)})")
            v[plant.outputs.index(out)] = plant.states.index(state)
        return v

    def vectors(self, ny: int) -> tuple[np.ndarray, np.ndarray]:
        sig = np.array(_vec("sigma", self.sigma, ny))
        q = np.array(_vec("quantization", self.quantization, ny))
        if (sig < 0).any() or not np.isfinite(sig).all():
            raise ValueError(f"sigma={sig.tolist()!r}: must be finite and >= 0")
        if (q < 0).any() or not np.isfinite(q).all():
            raise ValueError(f"quantization={q.tolist()!r}: must be finite and >= 0")
        return sig, q


@dataclass(frozen=True)
class Disturbances:
    """What drives the plant's disturbance inputs (all add up).

    Attributes
    ----------
    windows : tuple
        ``(t_on, t_off, value, input name)``: a constant on ``[t_on, t_off)``.
    noise : dict
        ``{input name: intensity}``: white noise of that two-sided spectral density,
        simulated as a held normal draw per inner step ``h`` scaled by sqrt(q / h),
        drawn in the loop from the run's process-noise stream.
    signal : ndarray or None
        (rows, nw) samples held on a grid of ``signal_dt`` s (a recorded disturbance).
    """

    windows: tuple[Any, ...] = ()
    noise: dict[str, float] = field(default_factory=dict)
    signal: Any = None
    signal_dt: float = 1.0


@dataclass(frozen=True)
class Run:
    """Timing, integration and metrics of a run.

    Attributes
    ----------
    duration : float
        Simulated time, s (or the plant's time unit).
    substeps : int
        Inner integration steps per controller period (discrete plants: fixed by their
        sample time).
    integrator : str
        ``"rk4"``, ``"euler"`` or ``"rosenbrock"`` (L-stable ROS2, for stiff plants).
    t_control : float
        Control starts here; before it every command is 0.
    metric_window : tuple or None
        (t0, t1) of the error metrics; default: control start to the end.
    decimate : int
        Record every n-th period.
    record : bool
        False: metrics only.
    x_limit : float
        A state beyond it counts as divergence.
    jacobian_every : int
        Rosenbrock only: inner steps on one Jacobian (and one factorised ``I - g dt J``);
        1 renews it every step. ROS2 keeps order 2 with a kept Jacobian (it is a W-method),
        so a larger value trades the cost of ``nx + 1`` slope evaluations and an LU per step
        for stability margin; choose it with the same convergence check as the step.
    """

    duration: float
    substeps: int = 1
    integrator: str = "rk4"
    t_control: float = 0.0
    metric_window: tuple[float, float] | None = None
    decimate: int = 1
    record: bool = True
    x_limit: float = 1e12
    jacobian_every: int = 1

    def __post_init__(self) -> None:
        if not (isinstance(self.duration, (int, float)) and math.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"duration={self.duration!r}: must be a finite number > 0")
        if not (isinstance(self.substeps, (int, np.integer)) and self.substeps >= 1):
            raise ValueError(f"substeps={self.substeps!r}: must be a whole number >= 1")
        if not (isinstance(self.jacobian_every, (int, np.integer)) and self.jacobian_every >= 1):
            raise ValueError(f"jacobian_every={self.jacobian_every!r}: must be a whole number >= 1")
        allowed = tuple(m for m in METHODS if m != "discrete")
        if self.integrator not in allowed:
            raise ValueError(f"integrator={self.integrator!r}: allowed {', '.join(allowed)}")
        if not (isinstance(self.t_control, (int, float)) and math.isfinite(self.t_control) and self.t_control >= 0):
            raise ValueError(f"t_control={self.t_control!r}: must be a finite number >= 0")
        if not (isinstance(self.decimate, (int, np.integer)) and self.decimate >= 1):
            raise ValueError(f"decimate={self.decimate!r}: must be a whole number >= 1")
        if self.t_control >= self.duration:
            raise ValueError(
                f"t_control={self.t_control!r}: must be < the run length {self.duration!r} (control would never start)"
            )
        if self.metric_window is not None:
            mw = self.metric_window
            if not (
                isinstance(mw, (tuple, list))
                and len(mw) == 2
                and all(isinstance(v, (int, float)) and math.isfinite(v) for v in mw)
                and 0 <= mw[0] < mw[1]
            ):
                raise ValueError(f"metric_window={mw!r}: need two numbers t0,t1 with 0 <= t0 < t1")
