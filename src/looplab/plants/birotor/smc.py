"""The sliding-mode controller of Varga et al. (2021), Eq. 13, on the CTC's structure.

Error metric (Eq. 13a) ``S = (Lambda + d/dt)^2 e_int = e' + 2 Lambda e + Lambda^2 e_int``
(deg/s), control goal (Eq. 13b) ``S' = -K tanh(S / w)``. Since
``S' = e'' + 2 Lambda e' + Lambda^2 e`` and ``e'' = alpha''_N - alpha''``, the kinematic
block asks for

``alpha''_des = alpha''_N + 2 Lambda e' + Lambda^2 e + K tanh(S / w)``  (deg/s^2),

and the inverse-dynamics block is the CTC's (Eq. 23, :mod:`looplab.plants.birotor.ctc`):
``u = g [Theta alpha''_des (rad/s^2) + d alpha' (deg/s)] + F(alpha)``. With an exact model
and no delay the loop then realises Eq. 13b, whose solution is
``sinh(S(t)/w) = sinh(S(0)/w) exp(-K t / w)``: S falls at the rate K while ``|S| >> w``
and decays with the rate ``K / w`` inside the boundary layer (tests/test_smc.py checks it).

Units: K in deg/s^2 (the most corrective acceleration), w in deg/s (the boundary layer's
half-width), Lambda in 1/s. The paper gives no values of K and w (the controller is named
for comparison only). The defaults (K = 60, w = 6) are an illustration, not a tuning, and
they perform poorly on this rig: K is below the 268 deg/s^2 that the Fig. 12 push causes,
so the 10 s push is never rejected, and the static set -25 % costs about 950 deg s of
Eq. 24 (``looplab reproduce birotor-compare``; docs/birotor-compare.md). looplab's robust
tuning is :data:`looplab.plants.birotor.presets.TUNED` ``["smc-tuned"]`` (Lambda 2.53,
K 520, w 193).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core.kernel import kernel
from ...core.layout import layout, pack
from ...core.params import param, validate
from .ctc import model_entries
from .model import BirotorParams, static_curve

DEG = math.pi / 180.0
#: the packed parameters: Eq. 13's Lambda, K and w, then the controller's (nominal) model:
#: Theta, d, the gain of Eq. 23, the period and the static curve's coefficients
M = layout("SMCVector", "lam k w theta d gain Ts c0 c1 c2 c3 c4")
N_PARAMS = len(M)
#: the state: e_int, and the last S (recorded for the analytic test and the board)
S = layout("SMCState", "eint sm")
N_STATE = len(S)


@dataclass(frozen=True)
class SMCParams:
    """Eq. 13 of the paper.

    Attributes
    ----------
    lam : float
        Lambda of Eq. 13a, 1/s.
    k : float
        K of Eq. 13b, deg/s^2.
    w : float
        w of Eq. 13b (the tanh boundary layer), deg/s.
    """

    lam: float = param(2.25, "1/s", gt=0)
    k: float = param(60.0, "deg/s^2", gt=0)
    w: float = param(6.0, "deg/s", gt=0)

    def __post_init__(self):
        validate(self)


@kernel
def smc_step(s, p, y, v, r, rd, rdd):
    """One control period of Eq. 13 (see the module): ``y`` angle (deg), ``v`` its rate
    estimate (deg/s), ``r, rd, rdd`` the nominal trajectory. Returns u (s)."""
    lam = p[M.lam]
    e = r - y
    ed = rd - v
    s[S.eint] += e * p[M.Ts]
    sm = ed + 2.0 * lam * e + lam * lam * s[S.eint]
    s[S.sm] = sm
    acc = rdd + 2.0 * lam * ed + lam * lam * e + p[M.k] * math.tanh(sm / p[M.w])
    ff = static_curve(y, p[M.c0], p[M.c1], p[M.c2], p[M.c3], p[M.c4])
    return p[M.gain] * (p[M.theta] * acc * DEG + p[M.d] * v) + ff


def smc_params(params: SMCParams, model: BirotorParams, Ts: float, reading: str = "consistent") -> np.ndarray:
    """Pack Eq. 13's parameters and the controller's (nominal) plant model."""
    if not (isinstance(Ts, (int, float)) and math.isfinite(Ts) and Ts > 0):
        raise ValueError(f"Ts={Ts!r}: must be a finite number > 0")
    # lam, k and w are the record's fields of those names
    return pack(
        M,
        params,
        **model_entries(model, Ts, reading),
    )


def boundary_layer_solution(s0: float, t, k: float, w: float):
    """S(t) of ``S' = -K tanh(S/w)`` from ``S(0) = s0``: ``w asinh(sinh(s0/w) e^{-K t/w})``.
    Overflow-safe for ``|s0| >> w`` (log-space while sinh would overflow) and underflow-safe
    deep in the tail (log-space where ``e^{-K t/w}`` is subnormal)."""
    t = np.asarray(t, dtype=float)
    a = abs(s0) / w
    if a < 700:
        decay = np.exp(-k * t / w)
        z = np.sinh(a) * decay
        # past K t/w = 708.4, e^{-K t/w} is subnormal (0 past 745) while sinh(a) e^{-K t/w}
        # may still be a normal number (8e-28 at a = 699, K t/w = 760): there, in log space
        deep = decay < np.finfo(float).tiny
        if np.any(deep):
            with np.errstate(divide="ignore"):  # s0 = 0: log 0 = -inf, and e^-inf = 0 = z
                z = np.where(deep, np.exp(np.log(np.sinh(a)) - k * t / w), z)
        return math.copysign(1.0, s0) * w * np.arcsinh(z)
    # sinh(a) ~ e^a / 2: asinh(z) = log(z + sqrt(z^2 + 1)), with z = exp(a - K t / w - log 2)
    lz = a - math.log(2.0) - k * t / w
    out = np.where(lz > 30, lz + math.log(2.0), np.arcsinh(np.exp(np.minimum(lz, 30))))
    return math.copysign(1.0, s0) * w * out
