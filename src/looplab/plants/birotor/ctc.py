"""The one-parameter Computed Torque Control of Varga et al. (2021).

Kinematic block (Eq. 10): ``alpha''_des = alpha''_N + L^3 e_int + 3 L^2 e + 3 L e'``,
the PID with K_I = L^3, K_P = 3 L^2, K_D = 3 L (L the gain Lambda, 1/s), which places
the error poles at the triple -Lambda. Inverse dynamics (Eq. 23):
``u = g [Theta alpha''_des (rad/s^2) + d alpha' (deg/s)] + F(alpha)`` with the gain
``g = 2/(A L)`` (consistent with Eq. 21) or the printed ``2 L / A``.
"""

from __future__ import annotations

import math

import numpy as np

from ...core.kernel import kernel
from ...core.layout import layout, pack
from .model import INVERSE_GAINS, BirotorParams, static_curve

DEG = math.pi / 180.0
#: the packed parameters: Lambda, then the controller's (nominal) model: Theta, d, the gain
#: of Eq. 23, the period and the static curve's coefficients
C = layout("CTCVector", "lam theta d gain Ts c0 c1 c2 c3 c4")
N_PARAMS = len(C)
#: the state: the integral of the error
S = layout("CTCState", "eint")
N_STATE = len(S)


@kernel
def ctc_step(s, p, y, v, r, rd, rdd):
    """One control period. ``y`` angle (deg), ``v`` its rate estimate (deg/s),
    ``r, rd, rdd`` the nominal trajectory and its derivatives. Returns u (s)."""
    lam = p[C.lam]
    e = r - y
    ed = rd - v
    s[S.eint] += e * p[C.Ts]
    acc = rdd + lam * lam * lam * s[S.eint] + 3.0 * lam * lam * e + 3.0 * lam * ed
    ff = static_curve(y, p[C.c0], p[C.c1], p[C.c2], p[C.c3], p[C.c4])
    return p[C.gain] * (p[C.theta] * acc * DEG + p[C.d] * v) + ff


def inverse_gain(model: BirotorParams, reading: str = "consistent") -> float:
    """The gain of Eq. 23 under the named reading."""
    if reading not in INVERSE_GAINS:
        raise ValueError(f"inverse_gain={reading!r}: allowed {', '.join(INVERSE_GAINS)}")
    return 2.0 / (model.A * model.L) if reading == "consistent" else 2.0 * model.L / model.A


def model_entries(model: BirotorParams, Ts: float, reading: str = "consistent") -> dict[str, float]:
    """The inverse model's entries that the CTC, the sliding mode and the CTC+RFPT pack alike:
    theta, d, the inverse gain (Eq. 23, ``reading``), the period and c0..c4 of F(alpha)."""
    c0, c1, c2, c3, c4 = model.static_coeffs
    gain = inverse_gain(model, reading)
    return {
        "theta": model.theta,
        "d": model.d,
        "gain": gain,
        "Ts": Ts,
        "c0": c0,
        "c1": c1,
        "c2": c2,
        "c3": c3,
        "c4": c4,
    }


def ctc_params(lam: float, model: BirotorParams, Ts: float, reading: str = "consistent") -> np.ndarray:
    """Pack the CTC parameters: Lambda and the controller's (nominal) plant model."""
    if not (isinstance(lam, (int, float)) and math.isfinite(lam) and lam > 0):
        raise ValueError(f"lambda={lam!r}: must be a finite number > 0")
    return pack(C, lam=lam, **model_entries(model, Ts, reading))


def ctc_gains(lam: float) -> tuple[float, float, float]:
    """(K_I, K_P, K_D) of Eq. 10."""
    return lam**3, 3 * lam**2, 3 * lam
