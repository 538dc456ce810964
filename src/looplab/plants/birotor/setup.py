"""The paper's closed loops on the double-rotor testbed, as one scenario record.

``BirotorScenario`` holds every choice of a run: the true plant and the controller's
model (they differ in the robustness study), the controller and its gain, the actuator
and inverse-gain readings, reference, noise, start-up and integration.
:func:`looplab.plants.birotor.system.general_engine_records` turns it into the general
engine's records; ``simulate`` runs it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

from ...signals.reference import PAPER_DURATION, PAPER_SCHEDULE, Chirp
from .model import TABLE2, BirotorParams
from .pid_ff import TABLE3, PIDFFGains

CONTROLLERS = ("ctc", "pid-ff")
REFERENCES = ("paper", "chirp", "steps")
PAPER_SIGMA = 0.5053  # deg, the simulation's sensor noise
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


#: the single-output names of a run's traces in the flagship's CSV files and runs store
#: (``looplab birotor simulate --save-trace``, the HIL records' layout that
#: :mod:`looplab.store.compare` reads), and the general engine's signal of each
TRACE_COLUMNS = {
    "ref": "alpha_ref",
    "ref_d": "alpha_ref_d",
    "ref_dd": "alpha_ref_dd",
    "y": "alpha",
    "y_meas": "alpha_meas",
    "v_est": "alpha_meas_rate",
    "u": "u",
    "u_applied": "u_applied",
    "disturbance": "torque",
    "alpha": "angle",
    "alpha_dot": "angle_rate",
    "a1": "a1",
    "a2": "a2",
}


def trace_frame(res):
    """The traces of a flagship run (a :class:`~looplab.engine.mimo.SystemResult` of
    :func:`simulate`) as a DataFrame indexed by time under the single-output names of
    :data:`TRACE_COLUMNS`; ``df.attrs["units"]`` the units."""
    import pandas as pd

    df = pd.DataFrame({"time": res.time, **{k: res.signals[v] for k, v in TRACE_COLUMNS.items()}})
    df = df.set_index("time")
    df.attrs["units"] = {"time": "s", **{k: res.units.get(v, "") for k, v in TRACE_COLUMNS.items()}}
    return df


def simulate(
    s: BirotorScenario,
    seed: int | None = 0,
    backend: str = "python",
    record: bool = True,
    decimate: int = 1,
    spec=None,
):
    """Simulate the paper's closed loop once, on the general engine
    (:func:`looplab.plants.birotor.system.general_engine_records`).

    Parameters
    ----------
    s : BirotorScenario
        Plant, the controller's model, controller (``ctc`` or ``pid-ff``) and its
        settings, reference, sensor and timing.
    seed : int or None
        Selects the sensor noise (numpy's ``default_rng(seed)``); None: no noise drawn.
    backend : str
        ``"python"`` (interpreted, the default here: no compilation on a first call from a
        script or a test), ``"numba"`` (compiled; what the ``looplab`` commands use, cached
        on disk) or ``"auto"``. All give the same bits.
    record : bool
        Keep the traces (False: metrics only).
    decimate : int
        Record every n-th control period.
    spec : object or None
        A controller record of :mod:`.beyond` (``SMC``, ``CTCRFPT``) run on the CTC's
        scenario instead of ``s.controller``.

    Returns
    -------
    SystemResult
        ``metrics`` (``iae`` is Eq. 24 over the metric window, deg s; ``status``; per output
        ``alpha`` and input ``u``), ``time``, ``signals`` (``alpha``, ``alpha_ref``, ``u``,
        ...), ``to_pandas()`` (units in ``df.attrs["units"]``), ``step_metrics()`` and
        ``plot()``; :func:`trace_frame` names the traces as the flagship's CSV files do.
    """
    from ...engine.mimo import simulate_system
    from .system import general_engine_records

    plant, ctrl, ref, run, sensors, dist = general_engine_records(s, spec)
    run = replace(run, record=record, decimate=decimate)
    meta = {"scenario": s.describe(), "seed": seed}
    if spec is not None:
        meta.update(controller=ctrl.name, controller_params=dict(ctrl.info))
    return simulate_system(plant, ctrl, ref, run, sensors, dist, seed=seed, backend=backend, meta=meta)
