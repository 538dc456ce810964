"""The paper's closed loops on the double-rotor testbed, as one scenario record.

``BirotorScenario`` holds every choice of a run: the true plant and the controller's
model (they differ in the robustness study), the controller and its gain, the actuator
and inverse-gain readings, reference, noise, start-up and integration. ``build`` turns
it into the engine's records; ``simulate`` runs it.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, fields, replace

import numpy as np

from ...engine.simulate import n_periods
from ...engine.spec import Controller, Loop, Plant, Reference, Sensor
from ...signals import disturbance as dist_mod
from ...signals.reference import PAPER_DURATION, PAPER_SCHEDULE, Chirp, schedule
from . import model as bm
from .ctc import N_STATE as CTC_NSTATE
from .ctc import ctc_params, ctc_step
from .model import TABLE2, BirotorParams
from .pid_ff import TABLE3, PIDFFGains, pid_ff_params, pid_ff_state, pid_ff_step

CONTROLLERS = ("ctc", "pid-ff")
REFERENCES = ("paper", "chirp", "steps")
PAPER_SIGMA = 0.5053  # deg, the simulation's sensor noise
#: the plant states' names in the flagship's results
STATE_NAMES = ("alpha", "alpha_dot", "a1", "a2")
SENSOR_RANGE = 90.0  # deg, the tilt sensor's range: beyond it the run counts as diverged
CTC_TS = 0.016
# Fig. 8 and Fig. 9 of the paper
PAPER_LAMBDAS = (1.75, 2.00, 2.25, 2.50, 2.75, 3.00)


@dataclass(frozen=True)
class BirotorScenario:
    """A run of the paper's testbed.

    Attributes
    ----------
    plant : BirotorParams
        The simulated (true) plant.
    model : BirotorParams or None
        The controller's model; None: the same as ``plant`` (exact model).
    controller : str
        ``"ctc"`` or ``"pid-ff"``.
    lam : float
        CTC gain Lambda, 1/s.
    inverse_gain : str
        Eq. 23 gain reading: ``"consistent"`` 2/(A L) or ``"printed"`` 2L/A.
    pid : PIDFFGains
        PID-FF gains and period (Table 3).
    Ts : float
        CTC period, s (PID-FF uses ``pid.Ts``).
    reference : str
        ``"paper"`` (the rough schedule through the smoother), ``"chirp"`` or ``"steps"``
        (``steps``: a custom schedule of ``(start s, level deg)`` pairs).
    steps : tuple
        The schedule for ``reference="steps"`` (also a knob stream).
    chirp : Chirp
        The chirp for ``reference="chirp"``; the run lasts ``t_control + chirp.duration``.
    duration : float
        Run length for the schedule references, s.
    t_control : float
        End of the uncontrolled start-up, s.
    sigma, oversample, quantization : float, int, float
        Sensor noise (deg, per reading), readings per period, quantisation (deg).
    inner_step : float
        Plant integration step, s (rounded to a whole number of steps per period).
    integrator : str
        ``"rk4"`` or ``"euler"`` (the paper's script: Euler at 0.016 s).
    alpha0 : float
        Initial angle, deg (released at rest; the paper does not state it).
    disturbance : tuple
        ``(t_on, t_off, torque N m)`` windows of an additive torque.
    metric_window : tuple
        Window of the error metrics; (5, 85) is Eq. 24.
    """

    plant: BirotorParams = TABLE2
    model: BirotorParams | None = None
    controller: str = "ctc"
    lam: float = 2.25
    inverse_gain: str = "consistent"
    pid: PIDFFGains = TABLE3
    Ts: float = CTC_TS
    reference: str = "paper"
    steps: tuple = PAPER_SCHEDULE
    chirp: Chirp = field(default_factory=Chirp)
    duration: float = PAPER_DURATION
    t_control: float = 5.0
    sigma: float = PAPER_SIGMA
    oversample: int = 1
    quantization: float = 0.0
    inner_step: float = 0.004
    integrator: str = "rk4"
    alpha0: float = 0.0
    disturbance: tuple = ()
    metric_window: tuple = (5.0, 85.0)

    def __post_init__(self):
        if self.controller not in CONTROLLERS:
            raise ValueError(f"controller={self.controller!r}: allowed {', '.join(CONTROLLERS)}")
        if self.reference not in REFERENCES:
            raise ValueError(f"reference={self.reference!r}: allowed {', '.join(REFERENCES)}")
        for name in ("lam", "Ts", "duration", "inner_step"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name}={v!r}: must be a finite number > 0")
        for name in ("t_control", "sigma", "quantization"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name}={v!r}: must be a finite number >= 0")
        if not (isinstance(self.alpha0, (int, float)) and math.isfinite(self.alpha0)):
            raise ValueError(f"alpha0={self.alpha0!r}: must be a finite number (deg)")
        if self.t_control >= self.total_time:
            raise ValueError(
                f"t_control={self.t_control!r}: must be < the run length {self.total_time!r} s "
                "(control would never start)"
            )

    def replace(self, **changes) -> BirotorScenario:
        return replace(self, **changes)

    @property
    def controller_model(self) -> BirotorParams:
        return self.plant if self.model is None else self.model

    @property
    def period(self) -> float:
        return self.Ts if self.controller == "ctc" else self.pid.Ts

    @property
    def total_time(self) -> float:
        return self.t_control + self.chirp.duration if self.reference == "chirp" else self.duration

    def describe(self) -> dict:
        d = {
            f.name: getattr(self, f.name)
            for f in fields(self)
            if f.name not in ("plant", "model", "pid", "chirp", "steps", "disturbance")
        }
        d["actuator"] = self.plant.actuator
        return d


@functools.lru_cache(maxsize=32)
def _rough_reference(steps: tuple, n: int, Ts: float) -> np.ndarray:
    # memoised: a study builds the same schedule for every run, and evaluating it is
    # ~0.1 ms, a tenth of a compiled flagship run
    return schedule(np.arange(n) * Ts, steps)


def build(s: BirotorScenario):
    """The engine's records for scenario ``s``: (plant, controller, reference, loop, sensor, disturbance)."""
    p = s.plant
    model = s.controller_model
    plant = Plant(
        bm.deriv,
        bm.output,
        p.pack(),
        bm.initial_state(p, s.alpha0),
        tau=p.tau,
        state_names=STATE_NAMES,
        name="birotor",
        y_limit=SENSOR_RANGE,
    )
    Ts = s.period
    if s.controller == "ctc":
        ctrl = Controller(
            ctc_step,
            ctc_params(s.lam, model, Ts, s.inverse_gain),
            np.zeros(CTC_NSTATE),
            Ts,
            name="ctc",
            info={"lambda": s.lam, "inverse_gain": s.inverse_gain},
        )
    else:
        ctrl = Controller(
            pid_ff_step,
            pid_ff_params(s.pid, model),
            pid_ff_state(s.pid),
            Ts,
            name="pid-ff",
            info={"kp": s.pid.kp, "ki": s.pid.ki, "kd": s.pid.kd, "td": s.pid.td},
        )
    T = s.total_time
    substeps = max(1, int(round(Ts / s.inner_step)))
    loop = Loop(
        duration=T,
        t_control=s.t_control,
        substeps=substeps,
        integrator=s.integrator,
        u_min=-p.u_max,
        u_max=p.u_max,
        metric_window=s.metric_window if s.reference != "chirp" else (s.t_control, T),
    )
    n = n_periods(loop, Ts)
    if s.reference == "chirp":
        ref = Reference(kind="chirp", chirp=s.chirp)
    else:
        steps = PAPER_SCHEDULE if s.reference == "paper" else s.steps
        ref = Reference(kind="smoothed", values=_rough_reference(tuple(map(tuple, steps)), n, Ts).copy())
    sensor = Sensor(sigma=s.sigma, oversample=s.oversample, quantization=s.quantization)
    dist = dist_mod.windows(*s.disturbance) if s.disturbance else dist_mod.NONE
    return plant, ctrl, ref, loop, sensor, dist


def simulate(s: BirotorScenario, seed: int | None = 0, backend: str = "python", record: bool = True, decimate: int = 1):
    """Simulate the paper's closed loop once, on the general engine
    (:func:`looplab.plants.birotor.system.general_engine_records`; :func:`build` gives the same
    loop in the single-output records of :mod:`looplab.engine.spec`, bit for bit).

    Parameters
    ----------
    s : BirotorScenario
        Plant, the controller's model, controller (``ctc`` or ``pid-ff``) and its
        settings, reference, sensor and timing.
    seed : int or None
        Selects the sensor noise (numpy's ``default_rng(seed)``); None: no noise drawn.
    backend : str
        ``"python"`` (interpreted, the default here: no compilation on a first call from a
        script or a test) or ``"numba"`` (compiled; what the ``looplab`` commands use, cached
        on disk). Both give the same bits.
    record : bool
        Keep the traces (False: metrics only).
    decimate : int
        Record every n-th control period.

    Returns
    -------
    SimResult
        ``metrics`` (``iae`` is Eq. 24 over the metric window, deg s; ``status``),
        ``time``, ``signals`` (``ref``, ``y``, ``u``, ...), ``to_pandas()`` (units in
        ``df.attrs["units"]``), ``step_metrics()`` and ``plot()``.
    """
    from ...engine.mimo import simulate_system
    from ...engine.result import SimResult
    from .system import general_engine_records

    plant, ctrl, ref, run, sensors, dist = general_engine_records(s)
    run = replace(run, record=record, decimate=decimate)
    meta = {"scenario": s.describe(), "seed": seed}
    res = simulate_system(plant, ctrl, ref, run, sensors, dist, seed=seed, backend=backend, meta=meta)
    return SimResult.from_system(res, plant, STATE_NAMES)
