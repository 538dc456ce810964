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
from .model import INVERSE_GAINS, BirotorParams, static_curve

DEG = math.pi / 180.0
C_LAMBDA, C_THETA, C_D, C_GAIN, C_TS, C_C0, C_C1, C_C2, C_C3, C_C4 = range(10)
N_PARAMS = 10
S_EINT = 0
N_STATE = 1


@kernel
def ctc_step(s, p, y, v, r, rd, rdd):
    """One control period. ``y`` angle (deg), ``v`` its rate estimate (deg/s),
    ``r, rd, rdd`` the nominal trajectory and its derivatives. Returns u (s)."""
    lam = p[C_LAMBDA]
    e = r - y
    ed = rd - v
    s[S_EINT] += e * p[C_TS]
    acc = rdd + lam * lam * lam * s[S_EINT] + 3.0 * lam * lam * e + 3.0 * lam * ed
    ff = static_curve(y, p[C_C0], p[C_C1], p[C_C2], p[C_C3], p[C_C4])
    return p[C_GAIN] * (p[C_THETA] * acc * DEG + p[C_D] * v) + ff


def inverse_gain(model: BirotorParams, reading: str = "consistent") -> float:
    """The gain of Eq. 23 under the named reading."""
    if reading not in INVERSE_GAINS:
        raise ValueError(f"inverse_gain={reading!r}: allowed {', '.join(INVERSE_GAINS)}")
    return 2.0 / (model.A * model.L) if reading == "consistent" else 2.0 * model.L / model.A


def ctc_params(lam: float, model: BirotorParams, Ts: float, reading: str = "consistent") -> np.ndarray:
    """Pack the CTC parameters: Lambda and the controller's (nominal) plant model."""
    if not (isinstance(lam, (int, float)) and math.isfinite(lam) and lam > 0):
        raise ValueError(f"lambda={lam!r}: must be a finite number > 0")
    p = np.zeros(N_PARAMS)
    p[C_LAMBDA], p[C_THETA], p[C_D] = lam, model.theta, model.d
    p[C_GAIN] = inverse_gain(model, reading)
    p[C_TS] = Ts
    p[C_C0 : C_C4 + 1] = model.static_coeffs
    return p


def ctc_gains(lam: float) -> tuple[float, float, float]:
    """(K_I, K_P, K_D) of Eq. 10."""
    return lam**3, 3 * lam**2, 3 * lam
