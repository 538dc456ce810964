"""The switched reluctance motor's nonlinear model of the book's chapter 4 (Song & Liu, Eqs. 12-13).

The chapter gives the SRM's average torque under the *quasi-linear* model (Wang 1999) with a
flat-topped phase current, Eq. 12::

    T_av = m N_r U_s^2 / (2 pi w_r^2) (th_off - th_1) [ (th_1 - th_on) / L_min
                                                       - 1/2 (th_off - th_1) / (L_max - L_min) ]

and its total differential, Eq. 13, whose voltage-PWM part (th_on, th_off fixed) is Eq. 14,
``dT = k_u dU_s - k_w dw`` with ``k_u = dT/dU_s = 2 T/U_s`` and ``k_w = -dT/dw = 2 T/w``.
It prints no value of m, N_r, the angles or the inductances; :class:`SRMNonlinearParams` says,
field by field, which value is the chapter's and which is assumed.

**The flux-linkage characteristic** the formula comes from (the quasi-linear model, not printed
in the chapter; assumed and tagged): per phase, two straight lines per rotor angle::

    psi(th, i) = L_min i + lam(th) (L_max - L_min) min(i, i_sat)

``lam`` rises linearly from 0 at th_1 to 1 at alignment (th_1 + beta), falls back over the next
beta and is 0 elsewhere on the rotor pitch 2 pi / N_r: below the knee current ``i_sat`` the
inductance is L(th) (L_min unaligned, L_max aligned); above it the incremental inductance is
L_min at every angle (saturation). **The torque characteristic** is the co-energy's angle
derivative::

    T(th, i) = lam'(th) (L_max - L_min) (i^2/2)              i <= i_sat
             = lam'(th) (L_max - L_min) i_sat (i - i_sat/2)  i >  i_sat

Eq. 12 is ``m N_r / (2 pi)`` times the area of the energy loop that a flat-topped current
``i_m = (U_s/w)(th_1 - th_on)/L_min`` traces between the unaligned line and the aligned curve,
with ``psi`` rising by ``dpsi = (U_s/w)(th_off - th_1) = (L_max - L_min) i_sat`` while the
current is flat: ``W = i_m dpsi - dpsi^2 / (2 (L_max - L_min))``. The knee ``i_sat`` is set so
that this holds at the calibration point (below); with th_off at alignment the current is then
exactly flat there (``U_s / w = (L_max - L_min) i_sat / beta``).

**What the plant simulates** (the engine's kernel): Fig. 8's loop with Eq. 12 in place of the
small-signal torque Eq. 14, in full (not deviation) variables::

    U_s  = inverter(u_asr)                          Eq. 16 (the readings of plants.srm.model)
    J dw/dt = T_av(U_s, w) - B w - T_L              Eq. 15
    T_w dw_m/dt = k_n w - w_m                       Eq. 17

Eq. 12 holds with a flat-topped current, i.e. above base speed; at low speed (w -> 0 makes it
infinite) the drive chops the current at ``i_lim`` (assumed), which caps ``U_s / w`` at the
value where Eq. 12's ``i_m`` reaches ``i_lim``: constant torque below base speed, Eq. 12 above.
A negative ``U_s`` gives no torque (voltage PWM with fixed motoring angles cannot brake), and
the command is limited to the PWM duty range [0, 1] (``u_asr`` in [0, U_dc / inverter gain]).

**Calibration** (the chapter's k_u, k_w against Eq. 12; a reading, :data:`CALIBRATIONS`): Eq. 12
scales as ``C U_s^2 / w^2`` with ``C`` set by the assumed geometry and L_min. At any steady state
of Eq. 15, ``T = B w + T_L``, so ``k_w = 2 T / w = 2 (B + T_L / w) >= 2 B = 2`` N m s/rad
whatever the assumed values: the printed k_w = 0.05 cannot be Eq. 13 of Eq. 12 at a steady
state of the chapter's loop. Each calibration keeps what it can:

* ``"ku"`` (the default): ``dT/dU_s = k_u = 22.45`` N m/V at Fig. 16's no-load operating point
  (w = 100 rad/s, T = B w = 100 N m, so U_s = 2 T / k_u = 8.909 V); k_w follows (2 there);
* ``"ku-kw"``: k_u and k_w both at one point of Eq. 12 at 100 rad/s (T = k_w w / 2 = 2.5 N m,
  U_s = 0.2227 V), which is not a steady state of Eq. 15; at Fig. 16's steady state the slopes
  are then k_u = 142 N m/V and k_w = 2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from ...core.kernel import kernel
from ...core.layout import layout, pack
from ...engine.system import SystemPlant
from .model import READINGS as INVERTER_READINGS
from .model import inverter_rate

#: calibrations of Eq. 12's scale against the chapter's k_u, k_w (module docstring)
CALIBRATIONS = ("ku", "ku-kw")
#: the chapter's printed values (Sect. 6.1) the calibration uses
KU, KW = 22.45, 0.05
#: Fig. 16's operating point: the set point, rad/s, and the load, N m
OMEGA_OP, LOAD = 100.0, 50.0
DEG = math.pi / 180.0
#: the packed parameters of :func:`srm_nl_deriv`: fields of :class:`SRMNonlinearParams`, the
#: inverter reading as its index in INVERTER_READINGS, Eq. 12's constant ``c`` and the cap
#: ``xlim`` on U_s / w (:meth:`SRMNonlinearParams.constant`, :meth:`~SRMNonlinearParams.x_lim`)
Q = layout("SRMNonlinearVector", "kc T J B kn Tw inverter c xlim")


@kernel
def average_torque(us, w, c, xlim):
    """Eq. 12 as ``c (U_s / w)^2``, ``U_s / w`` capped at ``xlim`` (current chopping below base
    speed); no torque for ``U_s <= 0``. N m."""
    if us <= 0.0:
        return 0.0
    x = xlim
    if w > 0.0 and us < xlim * w:
        x = us / w
    return c * x * x


@kernel
def srm_nl_deriv(x, uc, w, p, dx):
    """Fig. 8's loop with Eq. 12's torque (module docstring); states U_s, omega, omega_m."""
    dx[0] = inverter_rate(int(p[Q.inverter]), p[Q.kc], p[Q.T], uc, x[0])
    tq = average_torque(x[0], x[1], p[Q.c], p[Q.xlim])
    dx[1] = (tq - p[Q.B] * x[1] - w[0]) / p[Q.J]
    dx[2] = (p[Q.kn] * x[1] - x[2]) / p[Q.Tw]


@kernel
def srm_nl_output(x, uc, p, y):
    y[0] = x[2]
    y[1] = x[1]


def eq12(us, w, m, nr, th_on, th_off, th_1, l_min, l_max):
    """Eq. 12 as printed (no chopping cap), N m; angles in mechanical rad, inductances in H."""
    return (
        m
        * nr
        * us**2
        / (2 * math.pi * w**2)
        * (th_off - th_1)
        * ((th_1 - th_on) / l_min - 0.5 * (th_off - th_1) / (l_max - l_min))
    )


def _geometry_constant(m, nr, th_on, th_off, th_1, ratio):
    """``C L_min``: Eq. 12's ``C`` (T = C U_s^2 / w^2) times L_min, from the geometry and L_max / L_min."""
    return m * nr / (2 * math.pi) * (th_off - th_1) * ((th_1 - th_on) - 0.5 * (th_off - th_1) / (ratio - 1.0))


# the assumed geometry (SRMNonlinearParams' docstring)
_M, _NR, _BETA = 3, 8, 15.0 * DEG
_TH1, _THON, _THOFF = 0.0, -3.0 * DEG, 15.0 * DEG
_RATIO = 8.0
_B = 1.0
#: the chopping limit, times the flat-top current at Fig. 16's no-load steady state (assumed)
I_LIM_FACTOR = 1.5
#: the PWM supply, times the voltage Fig. 16's loaded steady state needs (assumed)
U_DC_FACTOR = 2.0


def calibrate(
    calibration: str = "ku",
    m: float = _M,
    nr: float = _NR,
    th_on: float = _THON,
    th_off: float = _THOFF,
    th_1: float = _TH1,
    ratio: float = _RATIO,
    B: float = _B,
) -> dict:
    """L_min, L_max, i_sat, i_lim and U_dc of a calibration (module docstring) for a geometry,
    SI units, with the calibration point (U_s, w, T)."""
    if calibration not in CALIBRATIONS:
        raise ValueError(f"calibration={calibration!r}: allowed {', '.join(CALIBRATIONS)}")
    w0 = OMEGA_OP
    t0 = B * w0 if calibration == "ku" else KW * w0 / 2.0
    if not t0 > 0:
        raise ValueError(f"B={B!r}: the 'ku' calibration needs B > 0 (T = B w at the operating point)")
    u0 = 2.0 * t0 / KU
    c = t0 * w0**2 / u0**2
    l_min = _geometry_constant(m, nr, th_on, th_off, th_1, ratio) / c
    l_max = ratio * l_min
    i_sat = (u0 / w0) * (th_off - th_1) / (l_max - l_min)
    # Fig. 16's no-load steady state: T = B w at 100 rad/s
    x_noload = math.sqrt(B * w0 / c)
    i_lim = I_LIM_FACTOR * x_noload * (th_1 - th_on) / l_min
    u_dc = U_DC_FACTOR * w0 * math.sqrt((B * w0 + LOAD) / c)
    return {
        "L_min": l_min,
        "L_max": l_max,
        "i_sat": i_sat,
        "i_lim": i_lim,
        "U_dc": u_dc,
        "point": {"U_s": u0, "omega": w0, "T": t0},
    }


#: the fields a calibration fills where they are left at None
CALIBRATED = ("L_min", "L_max", "i_sat", "i_lim", "U_dc")


@dataclass(frozen=True)
class SRMNonlinearParams:
    """The nonlinear SRM loop's parameters. *Chapter*: printed in Sect. 6.1 or the text;
    *assumed*: the chapter prints no value (docs/ch04.md). ``L_min``, ``L_max``, ``i_sat``,
    ``i_lim`` and ``U_dc`` left at None come from ``calibration`` on this geometry.

    Attributes
    ----------
    m : int
        Phases (assumed: 3; the chapter's cited SRM, Chen & Gu 2010, is a three-phase machine).
    Nr : int
        Rotor teeth (assumed: 8, a 12/8 machine).
    beta : float
        Angle over which the phase inductance rises from L_min to L_max, mechanical rad (assumed:
        15 deg, the stroke 2 pi / (m N_r) of a 12/8 machine with 15 deg stator and rotor poles).
    theta_1 : float
        Angle where the inductance starts to rise (the chapter's th_1), mechanical rad (the
        reference: 0).
    theta_on : float
        Turn-on angle, mechanical rad (assumed: 3 deg before th_1, enough for the current to
        reach the knee before the inductance rises).
    theta_off : float
        Turn-off angle, mechanical rad (assumed: th_1 + beta, at alignment: the flux then
        reaches the aligned curve, as Eq. 12's loop assumes).
    L_ratio : float
        L_max / L_min where L_max is left to the calibration (assumed: 8).
    L_min : float or None
        Unaligned inductance, H (assumed; from the calibration: 2.67 uH under ``"ku"``).
    L_max : float or None
        Aligned unsaturated inductance, H (assumed; from the calibration: L_ratio L_min).
    i_sat : float or None
        Knee current of the quasi-linear flux characteristic, A (assumed: where Eq. 12's loop
        closes on the aligned curve at the calibration point, 1247 A under ``"ku"``).
    i_lim : float or None
        Current-chopping limit below base speed, A (assumed: 1.5 times the flat-top current of
        Fig. 16's no-load steady state, 2619 A under ``"ku"``; 225 N m of torque).
    U_dc : float or None
        PWM supply, V (assumed: twice the voltage Fig. 16's loaded steady state needs, 21.8 V
        under ``"ku"``); the duty cycle in [0, 1] limits u_asr to [0, U_dc / inverter gain].
    kc, T, J, B, kn, Tw : float
        Inverter gain (45), chopping period (0.5 ms, s), inertia (1 kg m^2), viscous friction
        (1 N m s/rad), speed-feedback gain (1) and time constant (1.5 ms, s): the chapter's
        Sect. 6.1.
    inverter : str
        Reading of Eq. 16, as in :class:`looplab.plants.srm.SRMParams`.
    calibration : str
        Eq. 12's scale against the chapter's k_u, k_w (module docstring): ``"ku"`` (default)
        or ``"ku-kw"``; it fills the fields left at None.
    """

    m: int = _M
    Nr: int = _NR
    beta: float = _BETA
    theta_1: float = _TH1
    theta_on: float = _THON
    theta_off: float = _THOFF
    L_ratio: float = _RATIO
    L_min: float | None = None
    L_max: float | None = None
    i_sat: float | None = None
    i_lim: float | None = None
    U_dc: float | None = None
    kc: float = 45.0
    T: float = 0.5e-3
    J: float = 1.0
    B: float = _B
    kn: float = 1.0
    Tw: float = 1.5e-3
    inverter: str = "literal"
    calibration: str = "ku"

    def __post_init__(self):
        if self.calibration not in CALIBRATIONS:
            raise ValueError(f"calibration={self.calibration!r}: allowed {', '.join(CALIBRATIONS)}")
        for f in fields(self):
            if f.name in ("inverter", "calibration") or (f.name in CALIBRATED and getattr(self, f.name) is None):
                continue
            v = getattr(self, f.name)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)):
                raise ValueError(f"{f.name}={v!r}: must be a finite number")
        if not self.L_ratio > 1:
            raise ValueError(f"L_ratio={self.L_ratio!r}: must exceed 1")
        if any(getattr(self, n) is None for n in CALIBRATED):
            if not self.theta_on < self.theta_1 < self.theta_off:
                raise ValueError("angles: need theta_on < theta_1 < theta_off")
            c = calibrate(
                self.calibration, self.m, self.Nr, self.theta_on, self.theta_off, self.theta_1, self.L_ratio, self.B
            )
            for n in CALIBRATED:
                if getattr(self, n) is None:
                    object.__setattr__(self, n, float(c[n]))
        for name in ("m", "Nr", "beta", "L_min", "i_sat", "i_lim", "U_dc", "kc", "T", "J", "kn", "Tw"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name}={getattr(self, name)!r}: must be > 0")
        if self.B < 0:
            raise ValueError(f"B={self.B!r}: must be >= 0")
        if not self.L_max > self.L_min:
            raise ValueError(f"L_max={self.L_max!r}: must exceed L_min={self.L_min!r}")
        if not self.theta_on < self.theta_1 < self.theta_off <= self.theta_1 + self.beta:
            raise ValueError(
                f"angles theta_on={self.theta_on!r}, theta_1={self.theta_1!r}, theta_off={self.theta_off!r}: "
                "need theta_on < theta_1 < theta_off <= theta_1 + beta"
            )
        if not self.constant() > 0:
            raise ValueError("theta_on, theta_off, L_min, L_max: Eq. 12's bracket must be > 0 (no motoring torque)")
        if self.inverter not in INVERTER_READINGS:
            raise ValueError(f"inverter={self.inverter!r}: allowed {', '.join(INVERTER_READINGS)}")

    @classmethod
    def calibrated(cls, calibration: str = "ku", **kw) -> SRMNonlinearParams:
        """The parameters of ``calibration`` (the fields it fills computed afresh for ``kw``'s geometry)."""
        return cls(calibration=calibration, **kw)

    # -- Eq. 12 and its slopes ---------------------------------------------------------------

    def constant(self) -> float:
        """Eq. 12's ``C`` in ``T = C U_s^2 / w^2``, N m s^2/V^2 ... (J / (V s)^2 = 1/H)."""
        return (
            _geometry_constant(self.m, self.Nr, self.theta_on, self.theta_off, self.theta_1, self.L_max / self.L_min)  # type: ignore[operator]  # L_min, L_max, i_lim: set by __post_init__
            / self.L_min
        )

    def x_lim(self) -> float:
        """The cap on ``U_s / w`` (V s/rad) where Eq. 12's flat-top current reaches ``i_lim``."""
        return self.i_lim * self.L_min / (self.theta_1 - self.theta_on)  # type: ignore[operator]  # L_min, L_max, i_lim: set by __post_init__

    def torque(self, us: float, w: float) -> float:
        """The plant's average torque (Eq. 12 with the chopping cap), N m."""
        return average_torque(float(us), float(w), self.constant(), self.x_lim())

    def eq12(self, us: float, w: float) -> float:
        """Eq. 12 as printed, N m."""
        return eq12(us, w, self.m, self.Nr, self.theta_on, self.theta_off, self.theta_1, self.L_min, self.L_max)

    def flat_top_current(self, us: float, w: float) -> float:
        """Eq. 12's flat-top current ``i_m = (U_s / w)(th_1 - th_on) / L_min``, A."""
        return (us / w) * (self.theta_1 - self.theta_on) / self.L_min  # type: ignore[operator]  # L_min, L_max, i_lim: set by __post_init__

    def steady_state(self, load: float = 0.0, w: float = OMEGA_OP) -> dict:
        """The steady state of Eq. 15 at speed ``w``: torque, U_s, the command u_asr and Eq. 13's
        slopes k_u = dT/dU_s (N m/V), k_w = -dT/dw (N m s/rad) there (outside the chopping range)."""
        t = self.B * w + load
        us = w * math.sqrt(t / self.constant())
        gain = self.kc * (1.0 if self.inverter == "kc" else self.T)
        return {"T": t, "U_s": us, "u_asr": us / gain, "ku": 2 * t / us, "kw": 2 * t / w}

    def u_max(self) -> float:
        """The command u_asr at full duty (U_s = U_dc)."""
        return self.U_dc / (self.kc * (1.0 if self.inverter == "kc" else self.T))  # type: ignore[operator]  # L_min, L_max, i_lim: set by __post_init__

    # -- the flux-linkage and torque characteristics (module docstring) ----------------------

    def overlap(self, theta):
        """``lam(th)`` in [0, 1] and its slope ``d lam / d th`` (1/rad) over the rotor pitch."""
        th = np.mod(np.asarray(theta, dtype=float) - self.theta_1, 2 * math.pi / self.Nr)
        rise = th < self.beta
        fall = (th >= self.beta) & (th < 2 * self.beta)
        lam = np.where(rise, th / self.beta, np.where(fall, 2.0 - th / self.beta, 0.0))
        slope = np.where(rise, 1.0 / self.beta, np.where(fall, -1.0 / self.beta, 0.0))
        return lam, slope

    def flux_linkage(self, theta, i):
        """psi(th, i) of one phase, Wb (i >= 0, A)."""
        lam, _ = self.overlap(theta)
        i = np.asarray(i, dtype=float)
        return self.L_min * i + lam * (self.L_max - self.L_min) * np.minimum(i, self.i_sat)

    def coenergy(self, theta, i):
        """W'(th, i) = integral of psi di at constant th, J."""
        lam, _ = self.overlap(theta)
        i = np.asarray(i, dtype=float)
        k = np.minimum(i, self.i_sat)
        return 0.5 * self.L_min * i**2 + lam * (self.L_max - self.L_min) * (0.5 * k**2 + self.i_sat * (i - k))

    def phase_torque(self, theta, i):
        """T(th, i) = dW'/dth of one phase, N m."""
        _, slope = self.overlap(theta)
        i = np.asarray(i, dtype=float)
        k = np.minimum(i, self.i_sat)
        return slope * (self.L_max - self.L_min) * (0.5 * k**2 + self.i_sat * (i - k))


def srm_nonlinear_plant(params: SRMNonlinearParams = SRMNonlinearParams(), x0=None) -> SystemPlant:
    """The engine plant of the nonlinear SRM loop (module docstring); ``x0``: the initial
    [U_s, omega, omega_m] (default at rest)."""
    p = pack(
        Q,
        params,
        inverter=INVERTER_READINGS.index(params.inverter),
        c=params.constant(),
        xlim=params.x_lim(),
    )
    window = params.inverter == "window"
    return SystemPlant(
        srm_nl_deriv,
        srm_nl_output,
        p,
        np.zeros(3) if x0 is None else np.asarray(x0, dtype=float),
        states=("U_s", "omega", "omega_m"),
        inputs=("u_asr",),
        outputs=("omega_m", "omega"),
        disturbances=("T_L",),
        channels=((0, 0.0), (0, params.T)) if window else (),
        channel_names=("u_asr_applied", "u_asr_delayed") if window else (),
        u_min=(0.0,),
        u_max=(params.u_max(),),
        name="srm-nl",
        units={
            "time": "s",
            "U_s": "V",
            "omega": "rad/s",
            "omega_m": "rad/s",
            "u_asr": "V",
            "T_L": "N m",
            "u_asr_applied": "V",
            "u_asr_delayed": "V",
        },
    )
