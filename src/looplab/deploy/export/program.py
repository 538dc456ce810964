"""Generate a self-contained board program (CircuitPython ``code.py`` or MicroPython
``main.py``) that runs a looplab controller on the two-rotor rig (an analog tilt sensor,
two ESCs; the double-rotor testbed).

The controller arithmetic is the simulator's kernels (:mod:`.kernels`): the general
engine's controller frame (:func:`looplab.engine.frame.controller_frame`, with one output
and one input), the controller record's kernel behind the frame's signature and the
reference :func:`looplab.engine.references.smoothed_setpoint_ref`. Which record, its
parameters and the command limits are the plant's records of the export
(:mod:`looplab.studies.birotor.export_case`); the numbers come from the parameter file and
the options; the rest is :mod:`.board`. Any other plant's program is :mod:`.generic`'s.

Assumptions stated once (each an option, or a ``[board]`` table in the parameter file):

* tilt sensor (Murata SCA100T-D02): analog output 0..5 V read as *linear* over
  -90..+90 deg, i.e. 36 deg/V about 2.5 V; the ADC pin sees it through a divider
  (default 5/3.3, so 5 V reads as the 3.3 V ADC reference);
* ESC pulses: ``PULSE_BASE + u_i`` with ``PULSE_BASE = 1 ms`` (the usual idle pulse of a
  hobby ESC), at 50 Hz; u_i from the Fig. 4 distribution, hard-limited to
  [u_lowest, u_lowest + u_max];
* before the control loop the ESCs are armed for ``arm`` s at the bare PULSE_BASE.
"""

from __future__ import annotations

import datetime as _dt
import math
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from ... import __version__
from ...engine import frame
from ...engine.frame import controller_frame, frame_reset, frame_skip
from ...engine.references import setpoint_slot, smoothed_setpoint_ref, smoothed_setpoints
from ...plants.birotor.model import TABLE2, BirotorParams, distribute
from ...plants.birotor.setup import SENSOR_RANGE
from ...signals.reference import PAPER_SCHEDULE, SMOOTHER_T
from ...studies.birotor import export_case as case
from ...studies.birotor.export_case import CONTROLLERS, FRAMES, STEPS
from . import board
from .kernels import kernel_source

TARGETS = ("circuitpython", "micropython")
SETPOINT_SOURCES = ("knob", "schedule")
#: the kernels every program carries, besides the controller's: the engine's controller
#: frame, the reference it calls (set points written from outside through the four-lag
#: smoother) and the Fig. 4 distribution
SHARED_KERNELS = (controller_frame, frame_skip, frame_reset, smoothed_setpoint_ref, distribute)
__all__ = ["CONTROLLERS", "FRAMES", "STEPS", "TARGETS", "BoardConfig", "ExportSpec", "generate"]
#: the output of the rough set point in the reference's state (one output)
SETPOINT_SLOT = setpoint_slot(1, 0)


@dataclass(frozen=True)
class BoardConfig:
    """Hardware of the rig. Pins are board attribute names (CircuitPython ``board.A0``)
    or pin names/numbers (MicroPython ``machine.Pin``).

    Attributes
    ----------
    sensor_zero_v : float
        Sensor output at 0 deg, V.
    angle_per_volt : float
        Calibration slope, deg/V (180 deg over 5 V: 36).
    adc_ref_v : float
        ADC full scale, V (3.3 on the Metro M4).
    divider : float
        Sensor volts per pin volt (5/3.3 for a divider that maps 5 V to 3.3 V).
    pulse_base : float
        ESC pulse width at zero command, s.
    pwm_freq : float
        ESC PWM frequency, Hz.
    """

    sensor_zero_v: float = 2.5
    angle_per_volt: float = 36.0
    adc_ref_v: float = 3.3
    divider: float = 5.0 / 3.3
    pulse_base: float = 1e-3
    pwm_freq: float = 50.0
    sensor_pin: str = "A0"
    esc1_pin: str = "D5"
    esc2_pin: str = "D6"
    knob_pins: tuple = ("D2", "D3")

    def __post_init__(self):
        for name in ("angle_per_volt", "adc_ref_v", "divider", "pulse_base", "pwm_freq"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"board {name}={v!r}: must be a finite number > 0")
        if not (isinstance(self.sensor_zero_v, (int, float)) and math.isfinite(self.sensor_zero_v)):
            raise ValueError(f"board sensor_zero_v={self.sensor_zero_v!r}: must be a finite number")
        if len(self.knob_pins) not in (0, 2):
            raise ValueError(f"board knob_pins={self.knob_pins!r}: two pins (A, B) or none")

    @classmethod
    def from_file(cls, path, **overrides) -> BoardConfig:
        """The ``[board]`` table of a parameter file (if any), then ``overrides``."""
        values: dict[str, Any] = {}  # field -> value, checked by __post_init__
        if path is not None:
            table = tomllib.loads(Path(path).read_text()).get("board", {})
            names = {f.name for f in fields(cls)}
            for k, v in table.items():
                if k not in names:
                    raise ValueError(
                        f"--params {path}: [board] has unknown key {k!r}; allowed: {', '.join(sorted(names))}"
                    )
                values[k] = tuple(v) if k == "knob_pins" else v
        values.update({k: v for k, v in overrides.items() if v is not None})
        return cls(**values)


@dataclass(frozen=True)
class ExportSpec:
    """What to export.

    Attributes
    ----------
    target : str
        ``"circuitpython"`` or ``"micropython"``.
    controller : str
        ``"ctc"`` or ``"pid-ff"``.
    lam : float
        CTC gain Lambda, 1/s (default 2.25, as the CLI's).
    params : BirotorParams
        The controller's model (from ``--params``).
    period : float or None
        Control period, s, a whole number of ms (default: 0.016 CTC, Table 3's 0.008 PID-FF).
    oversample : int
        Sensor readings averaged per period.
    spinup : float
        Seconds of u = 0 (both rotors at u_lowest) before control, as in the paper.
    arm : float
        Seconds of bare PULSE_BASE before the spin-up (ESC arming).
    setpoint : str
        ``"knob"`` (knob and serial link) or ``"schedule"`` (the paper's schedule).
    beyond : SMC or CTCRFPT or None
        The parameters of ``"smc"`` / ``"ctc-rfpt"`` (:mod:`looplab.plants.birotor.beyond`;
        None: that controller's defaults with ``lam``).
    """

    target: str = "circuitpython"
    controller: str = "ctc"
    lam: float = 2.25
    params: BirotorParams = TABLE2
    period: float | None = None
    oversample: int = 50
    spinup: float = 5.0
    arm: float = 3.0
    setpoint: str = "knob"
    knob_deg: float = 2.0
    setpoint_limit: float = 60.0
    angle_limit: float = SENSOR_RANGE
    log_every: int = 1
    inverse_gain: str = "consistent"
    board: BoardConfig = field(default_factory=BoardConfig)
    schedule: tuple = PAPER_SCHEDULE
    beyond: object = None

    def __post_init__(self):
        if self.target not in TARGETS:
            raise ValueError(f"target={self.target!r}: allowed {', '.join(TARGETS)}")
        if self.controller not in CONTROLLERS:
            raise ValueError(f"controller={self.controller!r}: allowed {', '.join(CONTROLLERS)}")
        if self.setpoint not in SETPOINT_SOURCES:
            raise ValueError(f"setpoint={self.setpoint!r}: allowed {', '.join(SETPOINT_SOURCES)}")
        ms = self.Ts * 1000
        if not (math.isfinite(ms) and ms >= 1 and abs(ms - round(ms)) < 1e-9):
            raise ValueError(
                f"period={self.Ts!r}: must be a whole number of milliseconds >= 1 ms "
                "(the board's clock counts integer ms)"
            )
        if not (isinstance(self.oversample, int) and self.oversample >= 1):
            raise ValueError(f"oversample={self.oversample!r}: must be a whole number >= 1")
        for name in ("spinup", "arm"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name}={v!r}: must be a finite number >= 0")
        for name in ("knob_deg", "setpoint_limit", "angle_limit"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name}={v!r}: must be a finite number > 0")
        if self.angle_limit > SENSOR_RANGE:
            raise ValueError(
                f"angle_limit={self.angle_limit!r}: beyond the sensor's range of +-{SENSOR_RANGE:g} "
                "deg no measurement can trip it"
            )
        if not (isinstance(self.log_every, int) and self.log_every >= 1):
            raise ValueError(f"log_every={self.log_every!r}: must be a whole number >= 1")

    @property
    def Ts(self) -> float:
        if self.period is not None:
            return float(self.period)
        return case.default_period(self.controller)

    @property
    def k_start(self) -> int:
        """First controlled period, as the engine computes it from t_control."""
        return int(math.ceil(self.spinup / self.Ts - 1e-9))

    def records(self, plant=None):
        """The general engine's records of the paper's run of this export on ``plant``
        (default: the exported model): :func:`looplab.studies.birotor.export_case.records`."""
        return case.records(self, plant)

    def command_limits(self):
        """(u_min, u_max) of the command: the general engine's plant limits of the export's
        records, which the board's frame saturates to, as the engine's does."""
        plant = self.records()[0]
        return plant.u_min[0], plant.u_max[0]

    def controller_arrays(self):
        """(packed parameters, initial state) of the controller record."""
        ctrl = self.records()[1]
        return ctrl.params, list(ctrl.state0)

    def beyond_record(self):
        """The SMC / CTCRFPT record of this export (``beyond``, or the defaults with ``lam``)."""
        return case.beyond_record(self)


def _lit(v) -> str:
    """A Python literal both interpreters read back to the same double (repr round-trips)."""
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"non-finite value {v!r} cannot be exported")
        return repr(v)
    if isinstance(v, (list, tuple)):
        inner = ", ".join(_lit(x) for x in v)
        return f"[{inner}]" if isinstance(v, list) else f"({inner}{',' if len(v) == 1 else ''})"
    return repr(v)


def config_source(spec: ExportSpec) -> str:
    p, s0 = spec.controller_arrays()
    ref = smoothed_setpoints(("alpha",), spec.Ts, SMOOTHER_T)
    u_min, u_max = spec.command_limits()
    b = spec.board
    m = spec.params
    f = b.pwm_freq

    def duty(pulse):
        return int(pulse * f * 65535.0 + 0.5)

    duty_min, duty_max = duty(b.pulse_base + m.u_lowest), duty(b.pulse_base + m.u_lowest + m.u_max)
    if duty_max > 65535:
        raise ValueError(
            f"pwm_freq={f!r} Hz: the longest pulse {b.pulse_base + m.u_lowest + m.u_max!r} s "
            "does not fit in one PWM period"
        )
    lines = [
        f"TARGET = {spec.target!r}",
        f"CONTROLLER = {spec.controller!r}",
        f"CONTROLLER_STEP = {STEPS[spec.controller].__name__}",
        f"CONTROLLER_FRAME = {FRAMES[spec.controller].__name__}  # the step behind the frame's signature",
        f"CTRL_PARAMS = {_lit([float(x) for x in p])}",
        f"CTRL_STATE0 = {_lit([float(x) for x in s0])}",
        f"TS = {_lit(float(spec.Ts))}  # s, control period",
        f"TS_MS = {int(round(spec.Ts * 1000))}",
        f"K_START = {spec.k_start}  # first controlled tick: {spec.spinup:g} s of spin-up at u = 0",
        f"ARM_S = {_lit(float(spec.arm))}",
        f"N_OVERSAMPLE = {spec.oversample}",
        f"SMOOTHER_T = {_lit(float(SMOOTHER_T))}",
        # the reference: looplab.engine.references.smoothed_setpoints (ny, T, Phi, Gam)
        f"REF_PARAMS = {_lit([float(x) for x in ref.params])}",
        f"REF_STATE0 = {_lit([float(x) for x in ref.state0])}",
        f"SETPOINT_SLOT = {SETPOINT_SLOT}  # where the loop writes the rough set point in the reference's state",
        f"U_LOWEST = {_lit(float(m.u_lowest))}  # s",
        f"U_MAX = {_lit(float(m.u_max))}  # s",
        f"U_SAT_MIN = {_lit(float(u_min))}  # s, the command's saturation: the engine's loop limits",
        f"U_SAT_MAX = {_lit(float(u_max))}  # s",
        f"PULSE_BASE = {_lit(float(b.pulse_base))}  # s, ESC pulse at zero command",
        f"PWM_FREQ = {_lit(float(f))}  # Hz",
        f"DUTY_MIN = {duty_min}  # hard limits of the ESC duty (u_lowest .. u_lowest + u_max)",
        f"DUTY_MAX = {duty_max}",
        f"SENSOR_ZERO_V = {_lit(float(b.sensor_zero_v))}",
        f"ANGLE_PER_VOLT = {_lit(float(b.angle_per_volt))}",
        f"ADC_REF_V = {_lit(float(b.adc_ref_v))}",
        f"DIVIDER = {_lit(float(b.divider))}",
        f"SENSOR_PIN = {b.sensor_pin!r}",
        f"ESC1_PIN = {b.esc1_pin!r}",
        f"ESC2_PIN = {b.esc2_pin!r}",
        f"KNOB_PINS = {_lit(tuple(b.knob_pins))}",
        f"KNOB_DEG = {_lit(float(spec.knob_deg))}  # deg per detent",
        "QUAD_PER_DETENT = 4",
        f"SETPOINT_SOURCE = {spec.setpoint!r}",
        "INITIAL_SETPOINT = 0.0",
        f"SETPOINT_LIMIT = {_lit(float(spec.setpoint_limit))}",
        f"SCHEDULE = {_lit([(float(a), float(v)) for a, v in spec.schedule])}",
        f"ANGLE_LIMIT = {_lit(float(spec.angle_limit))}  # deg; the engine's: the sensor range {SENSOR_RANGE:g}",
        f"N_FRAME = {frame.N_FRAME}",
        f"N_FS = {frame.N_FS}",
        f"FAULT_STOP = {_lit(frame.FAULT_STOP)}",
        f"LOG_EVERY = {spec.log_every}",
    ]
    return "\n".join(lines) + "\n"


def header(spec: ExportSpec) -> str:
    what = case.summary(spec)
    name = "code.py" if spec.target == "circuitpython" else "main.py"
    date = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d")
    return (
        f'"""{what} on the double-rotor testbed, for {spec.target} (save as {name}).\n\n'
        f"Generated by looplab {__version__} on {date} (`looplab export {spec.target}`); model: "
        f"{spec.params.source}.\nThe controller functions below are looplab's simulation kernels, "
        "copied by inspect.getsource;\ndo not edit them here: change looplab and export again.\n\n"
        f"Serial log (USB, one CSV line per {spec.log_every} tick(s)): {board_log_header()}.\n"
        "Serial input: 'r 20' sets the setpoint to 20 deg, 'stop' latches the safe output.\n"
        '"""\n'
    )


def board_log_header() -> str:
    return "t_ms,alpha_deg,r_deg,setpoint_deg,u_us,u1_us,u2_us,overruns,fault"


def generate(spec: ExportSpec) -> str:
    """The board program's source text."""
    kernels = kernel_source([STEPS[spec.controller], FRAMES[spec.controller], *SHARED_KERNELS])
    ticks = board.TICKS_CIRCUITPYTHON if spec.target == "circuitpython" else board.TICKS_MICROPYTHON
    hw = board.HARDWARE_CIRCUITPYTHON if spec.target == "circuitpython" else board.HARDWARE_MICROPYTHON
    parts = [
        header(spec),
        "import math\nimport sys\nimport time\n\n",
        "# ---------------------------------------------------------------------------------------\n"
        "# controller arithmetic: looplab kernels\n"
        "# ---------------------------------------------------------------------------------------\n",
        kernels,
        "\n# configuration\n",
        config_source(spec),
        ticks,
        board.LOGIC,
        hw,
        board.MAIN,
    ]
    src = "".join(parts)
    compile(src, "code.py", "exec")  # a generator bug fails here, not on the board
    return src
