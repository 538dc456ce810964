"""A loop with one input and one output in the flagship's terms: a plant, a controller,
a reference, a sensor and a loop set-up.

These are small frozen records holding *packed* arrays and kernel functions, so that one
record runs on every backend. The flagship's set-up builds them (:mod:`looplab.plants.birotor.setup`),
and chapter 6's studies; the general multi-input multi-output engine has its own records
with named signals (:mod:`looplab.engine.system`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: the single-output loop's integrators (the general engine's continuous ones)
METHODS = ("euler", "rk4", "rosenbrock")


def _finite(name, v, positive=False, nonneg=False):
    if not isinstance(v, (int, float, np.floating, np.integer)) or not math.isfinite(v):
        raise ValueError(f"{name}={v!r}: must be a finite number")
    if positive and v <= 0:
        raise ValueError(f"{name}={v!r}: must be > 0")
    if nonneg and v < 0:
        raise ValueError(f"{name}={v!r}: must be >= 0")


@dataclass(frozen=True)
class Plant:
    """A continuous plant with an actuator dead time.

    ``deriv(x, u, du, disturbance, p, dx)`` and ``output(x, p)`` are kernels;
    ``params`` their packed parameters; ``x0`` the initial state; ``tau`` the dead time (s);
    ``y_limit``: a *measurement* beyond it stops the run as diverged, before the period's
    command (the rule of the controller frame, :mod:`looplab.engine.frame`).
    """

    deriv: Callable
    output: Callable
    params: np.ndarray
    x0: np.ndarray
    tau: float = 0.0
    state_names: tuple = ()
    name: str = "plant"
    y_limit: float = math.inf  # a measurement beyond it counts as divergence (e.g. a sensor's range)

    def __post_init__(self):
        _finite("tau", self.tau, nonneg=True)


@dataclass(frozen=True)
class Controller:
    """A discrete controller: ``step(state, params, y, v, r, rd, rdd) -> u`` and its data."""

    step: Callable
    params: np.ndarray
    state0: np.ndarray
    Ts: float
    name: str = "controller"
    info: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Reference:
    """Reference of the loop.

    kind ``"smoothed"``: ``values`` (one per period) pass the four-lag smoother of time
    constant ``T``; ``"direct"``: ``values`` has columns r, r', r''; ``"chirp"``: the
    chirp record in ``chirp``. During the uncontrolled start-up the smoother follows the
    measured output, so control starts without a jump.
    """

    kind: str = "smoothed"
    values: np.ndarray | None = None
    T: float = 0.2
    chirp: Any = None


@dataclass(frozen=True)
class Sensor:
    """Measurement: Gaussian noise ``sigma`` (output units) per reading, ``oversample``
    readings averaged per period, each quantised to ``quantization`` (0: none). The
    velocity is ``"difference"`` (Delta y / Ts of the measurement) or a state index."""

    sigma: float = 0.0
    oversample: int = 1
    quantization: float = 0.0
    velocity: Any = "difference"

    def __post_init__(self):
        _finite("sigma", self.sigma, nonneg=True)
        _finite("quantization", self.quantization, nonneg=True)
        if not (isinstance(self.oversample, (int, np.integer)) and self.oversample >= 1):
            raise ValueError(f"oversample={self.oversample!r}: must be a whole number >= 1")
        if self.velocity != "difference" and not (isinstance(self.velocity, int) and self.velocity >= 0):
            raise ValueError(f"velocity={self.velocity!r}: allowed 'difference' or a state index")


@dataclass(frozen=True)
class Loop:
    """Timing and limits of the sampled-data loop.

    Attributes
    ----------
    duration : float
        Simulated time, s.
    t_control : float
        Control starts here; before it the command is 0 (uncontrolled start-up).
    substeps : int
        Inner integration steps per controller period.
    integrator : str
        ``"euler"`` or ``"rk4"``.
    u_min, u_max : float
        Saturation of the command.
    metric_window : tuple or None
        (t0, t1) of the error metrics; default: control start to the end.
    decimate : int
        Record every n-th period in the traces.
    record : bool
        False: metrics only, no traces.
    x_limit : float
        A plant state beyond it (or not finite) after a period's integration stops the run
        as diverged: a guard of the simulator, which a real rig does not have.
    """

    duration: float
    t_control: float = 0.0
    substeps: int = 1
    integrator: str = "rk4"
    u_min: float = -math.inf
    u_max: float = math.inf
    metric_window: tuple | None = None
    decimate: int = 1
    record: bool = True
    x_limit: float = 1e12

    def __post_init__(self):
        _finite("duration", self.duration, positive=True)
        _finite("t_control", self.t_control, nonneg=True)
        if not (isinstance(self.substeps, (int, np.integer)) and self.substeps >= 1):
            raise ValueError(f"substeps={self.substeps!r}: must be a whole number >= 1")
        if self.integrator not in METHODS:
            raise ValueError(f"integrator={self.integrator!r}: allowed {', '.join(METHODS)}")
        if not (isinstance(self.decimate, (int, np.integer)) and self.decimate >= 1):
            raise ValueError(f"decimate={self.decimate!r}: must be a whole number >= 1")
        if not self.u_min < self.u_max:
            raise ValueError(f"u_min={self.u_min!r}, u_max={self.u_max!r}: need u_min < u_max")
        if self.metric_window is not None:
            t0, t1 = self.metric_window
            _finite("metric_window start", t0, nonneg=True)
            _finite("metric_window end", t1)
            if t1 <= t0:
                raise ValueError(f"metric_window={self.metric_window!r}: need t0 < t1")
