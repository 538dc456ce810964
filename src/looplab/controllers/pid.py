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
from ..core.layout import layout, pack

#: the packed parameters: the effective parallel gains, the derivative filter's coefficient
#: ``a``, the period, the limits, the anti-windup mode and tracking time, and three switches
Q = layout("PIDVector", "kp ki kd a Ts u_min u_max aw Tt dmeas ifwd beta")
N_PARAMS = len(Q)
#: the state: integral, previous derivative source, filtered derivative, started, manual mode,
#: manual output, previous error, last output
S = layout("PIDState", "i dprev d init manual uman eprev u")
N_STATE = len(S)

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
    dsrc = -y if p[Q.dmeas] != 0.0 else e
    if s[S.init] == 0.0:
        # no derivative kick at the start; the previous error stays 0 (from rest): the forward integral's
        # first period adds nothing, as Ts/(z - 1) (seeding it with e counted e_0 twice)
        s[S.dprev] = dsrc
        s[S.init] = 1.0
    ts = p[Q.Ts]
    raw = (dsrc - s[S.dprev]) / ts
    s[S.d] += p[Q.a] * (raw - s[S.d])
    s[S.dprev] = dsrc
    e_int = s[S.eprev] if p[Q.ifwd] != 0.0 else e
    s[S.eprev] = e
    p_term = p[Q.kp] * (p[Q.beta] * r - y)
    d_term = p[Q.kd] * s[S.d]
    if s[S.manual] != 0.0:
        # manual: hold the operator's output and let the integral track it (bumpless)
        u = s[S.uman]
        s[S.i] = u - p_term - d_term - ff
        s[S.u] = u
        return u
    i_new = s[S.i] + p[Q.ki] * ts * e_int
    v = p_term + i_new + d_term + ff
    u = min(max(v, p[Q.u_min]), p[Q.u_max])
    aw = p[Q.aw]
    if aw == 1.0:
        # clamping: freeze the integral while it pushes further into the limit
        if not ((v > p[Q.u_max] and e_int > 0.0) or (v < p[Q.u_min] and e_int < 0.0)):
            s[S.i] = i_new
    elif aw == 2.0:
        s[S.i] = i_new + (ts / p[Q.Tt]) * (u - v)
    else:
        s[S.i] = i_new
    s[S.u] = u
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
        tt = self.Tt
        if tt == 0:
            tt = math.sqrt(kd / ki) if (ki > 0 and kd > 0) else self.Ts
        return pack(
            Q,
            kp=kp,
            ki=ki,
            kd=kd,
            a=self.filter_coefficient(),
            Ts=self.Ts,
            u_min=max(self.u_min, -1e300),
            u_max=min(self.u_max, 1e300),
            aw=ANTI_WINDUP.index(self.anti_windup),
            Tt=tt,
            dmeas=self.derivative_on == "measurement",
            ifwd=self.integrator == "forward",
            beta=self.beta,
        )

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
        self._s[S.manual] = 1.0
        self._s[S.uman] = float(output)

    def set_auto(self) -> None:
        """Back to automatic without a bump: the integral already tracks the manual output."""
        self._s[S.manual] = 0.0

    def reset(self) -> None:
        self._s[:] = 0.0

    @property
    def integral(self) -> float:
        return float(self._s[S.i])
