"""A general discrete PID: parallel and ideal forms, filtered derivative, derivative on
measurement, output limits, anti-windup (clamping or back-calculation) and a bumpless
manual/auto switch.

The step is a plain function over a parameter vector and a state vector (no objects),
so the compiled engine and a microcontroller run this very code. :class:`PID` packs
and validates the parameters and is the handle a user holds.

Discretisation (Ts the period): the integral is ``Ts z/(z-1)`` (``"backward"``, it
includes the current error, as the book's chapter 6 controller) or ``Ts/(z-1)``
(``"forward"``); the derivative is a backward difference followed by a first-order
filter ``1/(Tf s + 1)``, discretised exactly (``"exact"``: a = 1 - exp(-Ts/Tf)) or by
the backward difference (``"backward"``: a = Ts/(Tf + Ts), python-control's
``backward_diff`` of ``Kd s/(Tf s + 1)``). Tf = 0 gives the unfiltered difference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.kernel import kernel

# parameter vector layout (effective parallel gains)
(Q_KP, Q_KI, Q_KD, Q_A, Q_TS, Q_UMIN, Q_UMAX, Q_AW, Q_TT, Q_DMEAS, Q_IFWD, Q_BETA) = range(12)
N_PARAMS = 12
# state vector layout
S_I, S_DPREV, S_D, S_INIT, S_MANUAL, S_UMAN, S_EPREV, S_U = range(8)
N_STATE = 8

FORMS = ("parallel", "ideal")
ANTI_WINDUP = ("none", "clamp", "backcalc")
INTEGRATORS = ("backward", "forward")
DFILTERS = ("exact", "backward")


@kernel
def pid_update(s, p, r, y, ff):
    """One PID period: error ``r - y``, feedforward ``ff`` added before the limits.

    Returns the limited output. ``s`` is updated in place.
    """
    e = r - y
    # derivative source: the error, or minus the measurement (no setpoint kick)
    dsrc = -y if p[Q_DMEAS] != 0.0 else e
    if s[S_INIT] == 0.0:
        # no derivative kick at the start; S_EPREV stays 0 (from rest): the forward integral's
        # first period adds nothing, as Ts/(z - 1) (seeding it with e counted e_0 twice)
        s[S_DPREV] = dsrc
        s[S_INIT] = 1.0
    ts = p[Q_TS]
    raw = (dsrc - s[S_DPREV]) / ts
    s[S_D] += p[Q_A] * (raw - s[S_D])
    s[S_DPREV] = dsrc
    e_int = s[S_EPREV] if p[Q_IFWD] != 0.0 else e
    s[S_EPREV] = e
    p_term = p[Q_KP] * (p[Q_BETA] * r - y)
    d_term = p[Q_KD] * s[S_D]
    if s[S_MANUAL] != 0.0:
        # manual: hold the operator's output and let the integral track it (bumpless)
        u = s[S_UMAN]
        s[S_I] = u - p_term - d_term - ff
        s[S_U] = u
        return u
    i_new = s[S_I] + p[Q_KI] * ts * e_int
    v = p_term + i_new + d_term + ff
    u = min(max(v, p[Q_UMIN]), p[Q_UMAX])
    aw = p[Q_AW]
    if aw == 1.0:
        # clamping: freeze the integral while it pushes further into the limit
        if not ((v > p[Q_UMAX] and e_int > 0.0) or (v < p[Q_UMIN] and e_int < 0.0)):
            s[S_I] = i_new
    elif aw == 2.0:
        s[S_I] = i_new + (ts / p[Q_TT]) * (u - v)
    else:
        s[S_I] = i_new
    s[S_U] = u
    return u


@kernel
def pid_step(s, p, y, v, r, rd, rdd):
    """Engine-facing step (common controller signature): plain PID on ``r - y``."""
    return pid_update(s, p, r, y, 0.0)


@dataclass(frozen=True)
class PID:
    """Discrete PID settings.

    Attributes
    ----------
    kp, ki, kd : float
        Gains. ``form="parallel"``: u = kp e + ki int(e) + kd de/dt.
        ``form="ideal"``: u = kp (e + ki int(e) + kd de/dt) (Simulink's ideal form).
    Ts : float
        Period, s.
    Tf : float
        Derivative filter time constant, s (0: none).
    u_min, u_max : float
        Output limits.
    anti_windup : str
        ``"none"``, ``"clamp"`` or ``"backcalc"`` (tracking time ``Tt``, default sqrt(Ti Td) or Ts).
    derivative_on : str
        ``"error"`` or ``"measurement"``.
    integrator, dfilter : str
        Discretisation, see the module docstring.
    beta : float
        Setpoint weight on the proportional term (1: error feedback).
    """

    kp: float
    ki: float = 0.0
    kd: float = 0.0
    Ts: float = 0.01
    Tf: float = 0.0
    form: str = "parallel"
    u_min: float = -math.inf
    u_max: float = math.inf
    anti_windup: str = "none"
    Tt: float = 0.0
    derivative_on: str = "error"
    integrator: str = "backward"
    dfilter: str = "exact"
    beta: float = 1.0

    def __post_init__(self):
        for name in ("kp", "ki", "kd", "Ts", "Tf", "Tt", "beta"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"{name}={v!r}: must be a finite number")
        if self.Ts <= 0:
            raise ValueError(f"Ts={self.Ts!r}: the period must be > 0")
        if self.Tf < 0 or self.Tt < 0:
            raise ValueError(f"Tf={self.Tf!r}, Tt={self.Tt!r}: must be >= 0")
        if not self.u_min < self.u_max:
            raise ValueError(f"u_min={self.u_min!r}, u_max={self.u_max!r}: need u_min < u_max")
        for name, allowed in (
            ("form", FORMS),
            ("anti_windup", ANTI_WINDUP),
            ("derivative_on", ("error", "measurement")),
            ("integrator", INTEGRATORS),
            ("dfilter", DFILTERS),
        ):
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name}={getattr(self, name)!r}: allowed {', '.join(allowed)}")

    @classmethod
    def standard(cls, kp: float, Ti: float, Td: float, **kw) -> PID:
        """ISA standard form kp (1 + 1/(Ti s) + Td s); ``Ti = inf`` for no integral."""
        if not Ti > 0:
            raise ValueError(f"Ti={Ti!r}: must be > 0 (inf for no integral action)")
        return cls(kp=kp, ki=0.0 if math.isinf(Ti) else 1.0 / Ti, kd=Td, form="ideal", **kw)

    @property
    def gains(self) -> tuple[float, float, float]:
        """Effective parallel gains (Kp, Ki, Kd)."""
        if self.form == "ideal":
            return self.kp, self.kp * self.ki, self.kp * self.kd
        return self.kp, self.ki, self.kd

    def filter_coefficient(self) -> float:
        if self.Tf == 0:
            return 1.0
        if self.dfilter == "exact":
            return 1.0 - math.exp(-self.Ts / self.Tf)
        return self.Ts / (self.Tf + self.Ts)

    def pack(self) -> np.ndarray:
        kp, ki, kd = self.gains
        p = np.zeros(N_PARAMS)
        p[Q_KP], p[Q_KI], p[Q_KD] = kp, ki, kd
        p[Q_A] = self.filter_coefficient()
        p[Q_TS] = self.Ts
        p[Q_UMIN], p[Q_UMAX] = max(self.u_min, -1e300), min(self.u_max, 1e300)
        p[Q_AW] = ANTI_WINDUP.index(self.anti_windup)
        tt = self.Tt
        if tt == 0:
            tt = math.sqrt(kd / ki) if (ki > 0 and kd > 0) else self.Ts
        p[Q_TT] = tt
        p[Q_DMEAS] = 1.0 if self.derivative_on == "measurement" else 0.0
        p[Q_IFWD] = 1.0 if self.integrator == "forward" else 0.0
        p[Q_BETA] = self.beta
        return p

    def initial_state(self) -> np.ndarray:
        return np.zeros(N_STATE)

    def transfer_function(self):
        """The discrete controller as a python-control ``TransferFunction`` (no limits)."""
        import control as ct

        kp, ki, kd = self.gains
        z = ct.tf([1.0, 0.0], [1.0], self.Ts)  # ct.tf("z", dt=...) is refused by control 0.10
        integ = self.Ts * z / (z - 1) if self.integrator == "backward" else self.Ts / (z - 1)
        a = self.filter_coefficient()
        # D_k = D_{k-1} + a ((x_k - x_{k-1})/Ts - D_{k-1})  =>  a (z-1)/(Ts (z - (1-a)))
        deriv = a * (z - 1) / (self.Ts * (z - (1 - a)))
        return kp + ki * integ + kd * deriv

    def state_space(self):
        """The discrete controller from error ``e`` to command ``u`` as a python-control
        ``StateSpace`` (a minimal realisation of :meth:`transfer_function`: no limits)."""
        import control as ct

        return ct.ss(ct.minreal(self.transfer_function(), verbose=False))


class PIDController:
    """A stateful PID for use outside the engine (interactive work, scripts, a board).

    >>> c = PIDController(PID(kp=2.0, ki=1.0, Ts=0.1))
    >>> round(c(setpoint=1.0, measurement=0.0), 3)
    2.1
    """

    def __init__(self, settings: PID):
        self.settings = settings
        self._p = settings.pack()
        self._s = settings.initial_state()

    def __call__(self, setpoint: float, measurement: float, feedforward: float = 0.0) -> float:
        for name, v in (("setpoint", setpoint), ("measurement", measurement), ("feedforward", feedforward)):
            if not math.isfinite(v):
                raise ValueError(f"{name}={v!r}: must be finite")
        return float(pid_update(self._s, self._p, float(setpoint), float(measurement), float(feedforward)))

    def set_manual(self, output: float) -> None:
        """Switch to manual, holding ``output``; the integral tracks it."""
        self._s[S_MANUAL] = 1.0
        self._s[S_UMAN] = float(output)

    def set_auto(self) -> None:
        """Back to automatic without a bump: the integral already tracks the manual output."""
        self._s[S_MANUAL] = 0.0

    def reset(self) -> None:
        self._s[:] = 0.0

    @property
    def integral(self) -> float:
        return float(self._s[S_I])
