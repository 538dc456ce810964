"""The fixed-point adaptive block between the CTC's kinematic and inverse-dynamics blocks.

Varga et al. (2021, Section 5) propose, as future work, a block that "deforms" the desired
acceleration from the last realised acceleration and the last deformed value, with the
"Robust Fixed Point Transformation" (RFPT) of their reference 21:

    Tar, J. K.; Bitó, J. F.; Nádai, L.; Tenreiro Machado, J. A. "Robust Fixed Point
    Transformations in Adaptive Control Using Local Basin of Attraction",
    Acta Polytechnica Hungarica 6(1), 21-37, 2009

(the form below as summarised in Tar, "Replacement of Lyapunov function by locally
convergent robust fixed point transformations in model-based control, a brief summary",
J. Adv. Comput. Intell. Intell. Inform. 14(2), 224-236, 2010: "three adaptive
parameters"). With ``f`` the system's response (the realised acceleration produced by
the deformed one) and ``x_d`` the desired value,

    G(x | x_d) = (x + K_c) [1 + B_c sigma(A_c (f(x) - x_d))] - K_c,
    x_{n+1} = G(x_n | x_d,{n+1}),

sigma = tanh. Whenever ``f(x*) = x_d``, ``G(x*) = x*``: the solution of the control task
is a fixed point, and the iteration converges to it where
``|1 + B_c A_c f'(x*) (x* + K_c)| < 1`` (B_c = +-1 picks the direction, K_c a large
shift keeps ``x + K_c`` of one sign, A_c small sets the step). With an exact model and
no delay ``f`` is the identity and the deformed value is the desired one: the CTC is
unchanged (tests/test_rfpt.py). The later variant implemented here (option
``sigmoid="linear"``) replaces tanh by the truncated linear sigmoid
``clip(z, -1, 1)`` of Kósi, Bitó and Tar, "Fine tuning with sigmoid functions in Robust
Fixed Point Transformation" (Óbuda University); the sigmoid-generated variant of the
paper's references 23-24 (Dineva, Tar, Várkonyi-Kóczy 2015) is not implemented (its
generating function was not available to us).

The realised acceleration is what a rig has: the difference of the frame's velocity
estimate over one period (itself a difference of the noisy, averaged tilt reading, i.e.
a second difference of the measurement, seen through the dead time), low-passed with
the time constant ``t_acc``. The iteration pairs that estimate with the last deformed
value, as the paper's sentence says; the dead time makes the pair stale by
``tau / Ts`` periods, which a small A_c tolerates (docs/birotor-compare.md).

Two readings of "the last deformed value", each an option (``pairing``):

* ``"literal"``: ``x_{n+1} = G(x_n | x_d,{n+1})`` with the newest realised acceleration
  as ``f(x_n)``, the form of reference 21 as printed. The response it sees belongs to an
  older deformed value (the dead time, the velocity and acceleration differences and the
  filter make it ``lag`` periods old), and with an exact model the iteration is a
  low-pass of the desired acceleration with the step ``-B_c A_c K_c``: the CTC is not
  left unchanged unless that step is 1 and the response fresh.
* ``"delayed"`` (default): the realised acceleration is paired with the deformed and the
  desired value of ``lag`` periods earlier, the ones that produced it, and the
  deformation found there, ``G(x_{n-lag} | x_d,{n-lag}) - x_d,{n-lag}``, is carried onto
  the current desired value. With an exact model the response equals the deformed value,
  ``G(x_d | x_d) = x_d``: the deformation stays zero and the CTC is unchanged up to the
  error of the acceleration estimate (tests/test_rfpt.py).

While the command that produced the response was saturated, the response does not answer
the deformed value: the deformation is then held (``"delayed"``), or the iteration
restarts from the desired value (``"literal"``, the RFPT papers' usual reset).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core.kernel import kernel
from ...core.params import param, validate
from .ctc import inverse_gain
from .model import BirotorParams, static_curve

DEG = math.pi / 180.0
SIGMOIDS = ("tanh", "linear")
PAIRINGS = ("delayed", "literal")
RING = 32  # periods of deformed/desired/command history (the largest lag + 1)
(R_LAMBDA, R_KC, R_BC, R_AC, R_SIG, R_CACC, R_ULIM, R_LAG, R_PAIR, R_THETA, R_D, R_GAIN, R_TS, R_C0) = range(14)
N_PARAMS = R_C0 + 5
# state: e_int, previous velocity, filtered realised acceleration, periods controlled,
# the current deformation, then rings of the deformed values, desired values, commands
RS_EINT, RS_VPREV, RS_ACC, RS_N, RS_DEF = range(5)
RS_X = 5
RS_XD = RS_X + RING
RS_U = RS_XD + RING
N_STATE = RS_U + RING


@dataclass(frozen=True)
class RFPTParams:
    """CTC (Eq. 10) with the RFPT block of reference 21.

    Attributes
    ----------
    lam : float
        CTC gain Lambda, 1/s.
    k_c : float
        K_c, deg/s^2 (a large shift; x + K_c must keep its sign).
    b_c : float
        B_c, +1 or -1.
    a_c : float
        A_c, s^2/deg. Near the fixed point one iteration corrects the fraction
        ``-B_c A_c K_c`` of the response error (:attr:`step_gain`).
    sigmoid : str
        ``"tanh"`` (reference 21) or ``"linear"`` (the truncated linear sigmoid).
    t_acc : float
        Time constant of the first-order low-pass on the realised acceleration, s
        (0: the raw difference).
    pairing : str
        ``"delayed"`` or ``"literal"`` (module docstring).
    lag : int or None
        Periods between a deformed value and the realised acceleration it shows in;
        None: from the controller's model, ``round(tau / Ts + 1.5 + t_acc / Ts)``.
    """

    lam: float = param(2.25, "1/s", gt=0)
    k_c: float = param(1e5, "deg/s^2", gt=0)
    b_c: float = param(-1.0)  # +1 or -1: checked below
    a_c: float = param(5e-8, "s^2/deg", gt=0)
    sigmoid: str = param("tanh", choices=SIGMOIDS)
    t_acc: float = param(0.1, "s", ge=0)
    pairing: str = param("delayed", choices=PAIRINGS)
    lag: int | None = param(None, "periods")  # a whole number from 1 to RING - 1: checked below

    def __post_init__(self):
        validate(self)
        if self.b_c not in (1, -1):
            raise ValueError(f"b_c={self.b_c!r}: allowed +1 or -1")
        if isinstance(self.lag, float) and self.lag.is_integer():
            # a whole number given as text (``--set lag=12``) arrives as a float
            object.__setattr__(self, "lag", int(self.lag))
        if self.lag is not None and not (isinstance(self.lag, int) and 1 <= self.lag < RING):
            raise ValueError(f"lag={self.lag!r}: a whole number of periods from 1 to {RING - 1}, or None")

    @property
    def step_gain(self) -> float:
        """``-B_c A_c K_c``: the fraction of the response error corrected per iteration
        near the fixed point (for ``|x| << K_c``)."""
        return -self.b_c * self.a_c * self.k_c

    def lag_for(self, model: BirotorParams, Ts: float) -> int:
        if self.lag is not None:
            return self.lag
        return max(1, min(RING - 1, int(round(model.tau / Ts + 1.5 + self.t_acc / Ts))))


@kernel
def rfpt_sigmoid(z, kind):
    """tanh (``kind`` 0) or the truncated linear sigmoid ``clip(z, -1, 1)`` (1)."""
    if kind == 0.0:
        return math.tanh(z)
    return min(max(z, -1.0), 1.0)


@kernel
def rfpt_map(x, response, desired, kc, bc, ac, kind):
    """``G(x | x_d) = (x + K_c)[1 + B_c sigma(A_c (f - x_d))] - K_c`` with ``f`` the
    response to ``x`` (reference 21)."""
    return (x + kc) * (1.0 + bc * rfpt_sigmoid(ac * (response - desired), kind)) - kc


@kernel
def ctc_rfpt_step(s, p, y, v, r, rd, rdd):
    """One control period: the CTC's desired acceleration (Eq. 10), deformed by the RFPT
    block, through the inverse dynamics (Eq. 23). Returns u (s)."""
    lam = p[R_LAMBDA]
    ts = p[R_TS]
    e = r - y
    ed = rd - v
    s[RS_EINT] += e * ts
    xd = rdd + lam * lam * lam * s[RS_EINT] + 3.0 * lam * lam * e + 3.0 * lam * ed
    n = int(s[RS_N])
    if n < 1:
        s[RS_ACC] = 0.0
    else:
        # the realised acceleration: the velocity estimate's difference, low-passed
        s[RS_ACC] += p[R_CACC] * ((v - s[RS_VPREV]) / ts - s[RS_ACC])
    s[RS_VPREV] = v
    lag = int(p[R_LAG])
    now = n % RING
    if p[R_PAIR] == 0.0:
        # delayed pairing: the response belongs to the values of `lag` periods ago
        if n > lag:
            old = (n - lag) % RING
            if abs(s[RS_U + old]) < p[R_ULIM]:
                xo = s[RS_X + old]
                xdo = s[RS_XD + old]
                s[RS_DEF] = rfpt_map(xo, s[RS_ACC], xdo, p[R_KC], p[R_BC], p[R_AC], p[R_SIG]) - xdo
        x = xd + s[RS_DEF]
    else:
        last = (n - 1) % RING
        if n < 2 or abs(s[RS_U + last]) >= p[R_ULIM]:
            x = xd
        else:
            x = rfpt_map(s[RS_X + last], s[RS_ACC], xd, p[R_KC], p[R_BC], p[R_AC], p[R_SIG])
        s[RS_DEF] = x - xd
    s[RS_X + now] = x
    s[RS_XD + now] = xd
    s[RS_N] = n + 1.0
    ff = static_curve(y, p[R_C0], p[R_C0 + 1], p[R_C0 + 2], p[R_C0 + 3], p[R_C0 + 4])
    u = p[R_GAIN] * (p[R_THETA] * x * DEG + p[R_D] * v) + ff
    s[RS_U + now] = u
    return u


def rfpt_params(
    params: RFPTParams, model: BirotorParams, Ts: float, reading: str = "consistent", u_limit: float | None = None
) -> np.ndarray:
    """Pack the block's parameters and the controller's model; ``u_limit`` (s) is the
    saturation the block watches (default the model's ``u_max``)."""
    if not (isinstance(Ts, (int, float)) and math.isfinite(Ts) and Ts > 0):
        raise ValueError(f"Ts={Ts!r}: must be a finite number > 0")
    p = np.zeros(N_PARAMS)
    p[R_LAMBDA], p[R_KC], p[R_BC], p[R_AC] = params.lam, params.k_c, params.b_c, params.a_c
    p[R_SIG] = SIGMOIDS.index(params.sigmoid)
    p[R_CACC] = 1.0 - math.exp(-Ts / params.t_acc) if params.t_acc > 0 else 1.0
    p[R_ULIM] = model.u_max if u_limit is None else u_limit
    p[R_LAG] = params.lag_for(model, Ts)
    p[R_PAIR] = PAIRINGS.index(params.pairing)
    p[R_THETA], p[R_D] = model.theta, model.d
    p[R_GAIN] = inverse_gain(model, reading)
    p[R_TS] = Ts
    p[R_C0 : R_C0 + 5] = model.static_coeffs
    return p
