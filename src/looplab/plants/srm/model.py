"""The switched reluctance motor's small-signal speed loop (book chapter 4, Eqs. 14-17).

Voltage-PWM control with fixed turn-on/turn-off angles linearises the average torque
(Eq. 14, ``dT = k_u dU_s - k_w dw``); the mechanics (Eq. 15), the inverter (Eq. 16) and the
speed feedback filter (Eq. 17) give, in deviations from the operating point::

    J dw/dt   = k_u U_s - (B + k_w) w - T_L
    T_w dw_m/dt = k_n w - w_m                          (the measured speed, Eq. 17)

and the inverter ``U_s = G_c(s) U_ASR`` under one of three readings of Eq. 16:

* ``"literal"``: ``k_c T / (1 + T s)`` as printed (DC gain k_c T = 0.0225): ``T dU_s/dt = k_c T u - U_s``;
* ``"kc"``: ``k_c / (1 + T s)``, the usual inverter model (DC gain k_c = 45);
* ``"window"``: the exact left side ``k_c (1 - e^{-Ts})/s``: ``U_s`` is k_c times the integral
  of u over the last T s (DC gain k_c T, as the literal one, of which it is the
  first-order Pade-free original): ``dU_s/dt = k_c (u(t) - u(t - T))``, the delayed copy
  being a plant input channel with dead time T (exact in the engine).

States ``U_s`` (V), ``omega`` (rad/s), ``omega_m`` (rad/s); input ``u_asr`` (the speed
regulator's output, V); disturbance ``T_L`` (N m); outputs ``omega_m`` (what the regulator
sees) and ``omega``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.kernel import kernel
from ...core.layout import layout_of, pack
from ...core.params import param, validate
from ...engine.system import SystemPlant

READINGS = ("literal", "kc", "window")
# the inverter reading ``r`` as the packed ``p[P.inverter]`` holds it (the index in READINGS)
R_LITERAL, R_KC, R_WINDOW = range(3)


@kernel
def inverter_rate(r, kc, t, uc, us):
    """dU_s/dt of the inverter (Eq. 16) in reading ``r``; ``uc`` = [u(t)] or, for the window
    reading, [u(t), u(t - T)]. One copy for the quasi-linear and the nonlinear SRM."""
    if r == R_LITERAL:
        return (kc * t * uc[0] - us) / t
    if r == R_KC:
        return (kc * uc[0] - us) / t
    return kc * (uc[0] - uc[1])


@kernel
def srm_deriv(x, uc, w, p, dx):
    """Eqs. 14-17 (module docstring); ``uc`` = [u(t)] or, for the window reading, [u(t), u(t - T)]."""
    dx[0] = inverter_rate(int(p[P.inverter]), p[P.kc], p[P.T], uc, x[0])
    dx[1] = (p[P.ku] * x[0] - (p[P.B] + p[P.kw]) * x[1] - w[0]) / p[P.J]
    dx[2] = (p[P.kn] * x[1] - x[2]) / p[P.Tw]


@kernel
def srm_output(x, uc, p, y):
    y[0] = x[2]
    y[1] = x[1]


@dataclass(frozen=True)
class SRMParams:
    """The SRM loop's parameters (defaults: Sect. 6.1 of the chapter).

    Attributes
    ----------
    kc : float
        Inverter gain K_c (45), V/V.
    T : float
        Inverter (chopping) period, s (0.5 ms).
    ku : float
        Torque per supply voltage k_u (22.45), N m/V.
    J : float
        Inertia (1), kg m^2.
    B : float
        Viscous friction (1), N m s/rad.
    kn : float
        Speed-feedback gain k_n (1).
    Tw : float
        Speed-feedback time constant T_omega, s (1.5 ms).
    kw : float
        Torque per speed k_omega (0.05), N m s/rad.
    inverter : str
        Reading of Eq. 16: ``"literal"``, ``"kc"`` or ``"window"`` (module docstring).
    """

    kc: float = param(45.0, "V/V", gt=0)
    T: float = param(0.5e-3, "s", gt=0)
    ku: float = param(22.45, "N m/V", gt=0)
    J: float = param(1.0, "kg m^2", gt=0)
    B: float = param(1.0, "N m s/rad", ge=0)
    kn: float = param(1.0, "1", gt=0)
    Tw: float = param(1.5e-3, "s", gt=0)
    kw: float = param(0.05, "N m s/rad", ge=0)
    inverter: str = param("literal", choices=tuple(READINGS))

    def __post_init__(self):
        validate(self)

    def transfer(self):
        """The loop's transfer functions as python-control objects: ``(G_u, G_L, G_w)``, from
        u_asr to omega, from T_L to omega, and the feedback filter (the window reading's
        inverter by its first-order approximation, i.e. as the literal one)."""
        import control

        s = control.tf("s")
        gc = (self.kc if self.inverter == "kc" else self.kc * self.T) / (1 + self.T * s)
        mech = 1 / (self.J * s + self.B + self.kw)
        return gc * self.ku * mech, -mech, self.kn / (1 + self.Tw * s)


#: the packed parameters of :func:`srm_deriv`: the fields of :class:`SRMParams`, the
#: inverter reading as its index in READINGS
P = layout_of(SRMParams, name="SRMVector")


def srm_plant(params: SRMParams = SRMParams()) -> SystemPlant:
    """The engine plant of the SRM loop."""
    p = pack(P, params)
    window = params.inverter == "window"
    return SystemPlant(
        srm_deriv,
        srm_output,
        p,
        np.zeros(3),
        states=("U_s", "omega", "omega_m"),
        inputs=("u_asr",),
        outputs=("omega_m", "omega"),
        disturbances=("T_L",),
        channels=((0, 0.0), (0, params.T)) if window else (),
        channel_names=("u_asr_applied", "u_asr_delayed") if window else (),
        name="srm",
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
