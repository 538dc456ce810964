"""The double-rotor aeromechanical testbed (Varga et al. 2021, Eqs. 15-22, Table 2).

Units, fixed once for the whole package (see ``shared/notes/ctc-paper.md`` C1):

* the angle alpha is in degrees, its rate in deg/s; the static curve F(alpha) and the
  damping d act on degrees;
* Theta multiplies the angular acceleration in rad/s^2 (this gives the free natural
  frequency of about 0.44 Hz that the paper calls "around 0.5 Hz");
* a control signal u is a pulse width in seconds; A turns pulse width into thrust (N/s).

Plant state ``x = [alpha (deg), alpha_dot (deg/s), a1, a2]``; ``a1, a2`` are the two
rotors' effective pulse widths in the first-order-lag actuator reading and unused
otherwise. The plant input is the *delayed* command (the engine holds the dead time).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

import numpy as np

from ...core.kernel import kernel
from ...core.layout import layout_of, pack
from ...core.params import param, validate

DEG = math.pi / 180.0

#: actuator readings of Eq. 17, each an explicit option
ACTUATORS = ("delay", "lag", "taylor")
#: inverse-model gains of Eq. 23: 2/(A L) (consistent with Eq. 21) or the printed 2L/A
INVERSE_GAINS = ("consistent", "printed")

N_STATES = 4


@dataclass(frozen=True)
class BirotorParams:
    """Identified model of the testbed. Defaults: the paper's Table 2 (and section 3).

    Attributes
    ----------
    theta : float
        Second moment of inertia, kg m^2 (acts on rad/s^2).
    d : float
        Viscous damping, N m s/deg.
    tau : float
        Actuation dead time, s.
    t_rise : float
        Actuation rise time, s (the lag or Taylor term of Eq. 17).
    L : float
        Rotor axis distance, m.
    m : float
        Arm mass with battery, kg. Documented only: the fitted F(alpha) replaces
        the gravity term of Eq. 15, whose offsets h_x, h_y the paper does not give.
    A : float
        Input-signal-to-force gain, N per s of pulse width.
    c0, c1, c2, c3, c4 : float
        Static characteristic u = F(alpha) = sum c_i alpha^i (Eq. 22): s, s/deg, ... s/deg^4.
    u_lowest : float
        Idle pulse width of both rotors, s (Fig. 4).
    u_max : float
        Saturation of the command, s; the lower limit is ``-u_max``.
    actuator : str
        Reading of Eq. 17: ``"delay"`` (pure dead time), ``"lag"`` (dead time then
        1/(1 + t_rise s)) or ``"taylor"`` (literal u(t-tau) - t_rise du/dt(t-tau)).
    """

    theta: float = param(0.0294, "kg m^2", gt=0)
    d: float = param(5.3e-7, "N m s/deg", ge=0)
    tau: float = param(0.08, "s", ge=0)
    t_rise: float = param(0.1578, "s", ge=0)
    L: float = param(0.6, "m", gt=0)
    m: float = param(0.51, "kg", ge=0)
    A: float = param(2296.2, "N/s", gt=0)
    c0: float = param(2.390e-5, "s")
    c1: float = param(5.878e-6, "s/deg")
    c2: float = param(4.102e-8, "s/deg^2")
    c3: float = param(5.477e-10, "s/deg^3")
    c4: float = param(-1.119e-11, "s/deg^4")
    u_lowest: float = param(1.3e-4, "s", ge=0)
    u_max: float = param(6e-4, "s", gt=0)
    # the reading that reproduces the most claims (docs/birotor-reproduction.md)
    actuator: str = param("delay", choices=ACTUATORS)
    source: str = "Varga et al. 2021, Table 2"

    def __post_init__(self):
        validate(self)  # the declared bounds; the cross-field check follows
        if self.actuator == "lag" and self.t_rise <= 0:
            raise ValueError("t_rise=0: the lag actuator needs t_rise > 0")

    # -- conveniences ---------------------------------------------------------------
    @property
    def static_coeffs(self) -> tuple[float, float, float, float, float]:
        return (self.c0, self.c1, self.c2, self.c3, self.c4)

    @property
    def torque_gain(self) -> float:
        """A L / 2, N m per s of pulse width (Eq. 19)."""
        return self.A * self.L / 2.0

    @property
    def max_torque(self) -> float:
        """Largest control torque A (L/2) u_max, N m."""
        return self.torque_gain * self.u_max

    def replace(self, **changes) -> BirotorParams:
        return replace(self, **changes)

    def scaled(self, **factors) -> BirotorParams:
        """A copy with named parameters multiplied; ``static=`` scales A and c0..c4 together.
        The copy's ``source`` says what was scaled (it is no longer the table it came from)."""
        ch: dict[str, Any] = {}
        for name, k in factors.items():
            if name == "static":
                for n in ("A", "c0", "c1", "c2", "c3", "c4"):
                    ch[n] = ch.get(n, getattr(self, n)) * k
            else:
                ch[name] = ch.get(name, getattr(self, name)) * k
        if factors:
            ch["source"] = f"{self.source}, " + ", ".join(f"{n} x {k:g}" for n, k in factors.items())
        return replace(self, **ch)

    def as_dict(self) -> dict:
        return asdict(self)

    def pack(self) -> np.ndarray:
        """Parameter vector read by :func:`deriv` (the layout :data:`P`)."""
        return pack(
            P,
            self,
            gain=self.torque_gain,
            kacc=1.0 / (self.theta * DEG),  # deg/s^2 per N m
            invtr=1.0 / self.t_rise if self.t_rise > 0 else 0.0,
        )

    def rest_angle(self) -> float:
        """Equilibrium with u = 0: the root of F(alpha) nearest 0 deg."""
        roots = np.roots([self.c4, self.c3, self.c2, self.c1, self.c0])
        real = roots[np.abs(roots.imag) < 1e-9].real
        return float(real[np.argmin(np.abs(real))])

    def natural_frequency(self) -> float:
        """Free (u = 0) natural frequency about the rest angle, Hz."""
        a0 = self.rest_angle()
        c = self.static_coeffs
        slope = sum(i * c[i] * a0 ** (i - 1) for i in range(1, 5))  # s/deg
        k = self.torque_gain * slope / DEG  # N m / rad
        return math.sqrt(k / self.theta) / (2 * math.pi)


#: the packed parameters read by the kernels: the record's numeric fields (the actuator
#: reading as its index in :data:`ACTUATORS`) but tau and u_max, which the engine applies,
#: and m, documented only; then three derived at packing time, so that the plant's
#: dependency chain has no division in it: the torque gain A L / 2, 1 / (Theta DEG), 1 / t_rise
P = layout_of(BirotorParams, "gain", "kacc", "invtr", skip=("tau", "m", "u_max", "source"))
N_PARAMS = len(P)

#: the paper's identified model
TABLE2 = BirotorParams()

PARAM_NAMES = tuple(f.name for f in fields(BirotorParams) if f.name not in ("source",))


@kernel
def static_curve(alpha, c0, c1, c2, c3, c4):
    """u = F(alpha) of Eq. 22 (alpha in deg, result in s).

    Estrin's scheme rather than Horner's: its dependency chain is three multiply-adds
    deep instead of four, and every RK4 stage of the plant waits on this polynomial (the
    two forms agree to ~1e-16 relative)."""
    a2 = alpha * alpha
    return (c0 + alpha * c1) + a2 * ((c2 + alpha * c3) + a2 * c4)


@kernel
def distribute(u, u_lowest, u_max):
    """Fig. 4: one signed command to the two rotors' pulse widths (u1, u2)."""
    # min/max rather than branches: the sign of a noisy command is a coin toss, and the
    # plant evaluates this at every RK4 stage (adding 0.0 leaves u_lowest exact)
    return u_lowest + min(max(u, 0.0), u_max), u_lowest + min(max(-u, 0.0), u_max)


@kernel
def deriv(x, u, du, w, p, dx):
    """Eq. 20 with the actuator of Eq. 17 in the reading ``p[P.actuator]``.

    ``u`` is the delayed, saturated command (s), ``du`` its rate (s/s, used by the
    Taylor reading), ``w[0]`` an additive disturbance torque (N m). The torque sign
    follows Eq. 19 (M_c has the sign of u).
    """
    u_max = 1e300  # the engine saturates; distribution only splits the sign here
    u1, u2 = distribute(u, p[P.u_lowest], u_max)
    mode = p[P.actuator]
    gain = p[P.gain]
    if mode == 1.0:
        dx[2] = (u1 - x[2]) * p[P.invtr]
        dx[3] = (u2 - x[3]) * p[P.invtr]
        mc = gain * (x[2] - x[3])
    else:
        dx[2] = 0.0
        dx[3] = 0.0
        mc = gain * (u1 - u2)
        if mode == 2.0:
            mc -= gain * p[P.t_rise] * du
    f = gain * static_curve(x[0], p[P.c0], p[P.c1], p[P.c2], p[P.c3], p[P.c4])
    dx[0] = x[1]
    dx[1] = (mc + w[0] - p[P.d] * x[1] - f) * p[P.kacc]  # Theta acts on rad/s^2


@kernel
def output(x, p):
    """Measured quantity: the tilt angle (deg)."""
    return x[0]


def initial_state(params: BirotorParams, alpha0: float = 0.0, omega0: float = 0.0) -> np.ndarray:
    """Plant state at rest with both rotors idling (lag states at u_lowest)."""
    return np.array([alpha0, omega0, params.u_lowest, params.u_lowest], dtype=float)
