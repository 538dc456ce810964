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
from ...core.layout import layout, pack
from ...core.params import param, validate
from .ctc import model_entries
from .model import BirotorParams, static_curve

DEG = math.pi / 180.0
SIGMOIDS = ("tanh", "linear")
PAIRINGS = ("delayed", "literal")
RING = 32  # periods of deformed/desired/command history (the largest lag + 1)
#: the packed parameters: Lambda, K_c, B_c, A_c, the sigmoid (its index in SIGMOIDS), the
#: acceleration filter's coefficient, the saturation watched, the lag, the pairing (its index
#: in PAIRINGS), then the controller's (nominal) model: Theta, d, the gain of Eq. 23, the
#: period and the static curve's coefficients
R = layout("RFPTVector", "lam k_c b_c a_c sigmoid cacc u_limit lag pairing theta d gain Ts c0 c1 c2 c3 c4")
N_PARAMS = len(R)
#: the state: e_int, previous velocity, filtered realised acceleration, periods controlled,
#: the current deformation, then (at the offsets RS_X, RS_XD, RS_U) rings of the deformed
#: values, desired values, commands
RS = layout("RFPTState", "eint vprev acc n deform")
RS_X = len(RS)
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
    lam = p[R.lam]
    ts = p[R.Ts]
    e = r - y
    ed = rd - v
    s[RS.eint] += e * ts
    xd = rdd + lam * lam * lam * s[RS.eint] + 3.0 * lam * lam * e + 3.0 * lam * ed
    n = int(s[RS.n])
    if n < 1:
        s[RS.acc] = 0.0
    else:
        # the realised acceleration: the velocity estimate's difference, low-passed
        s[RS.acc] += p[R.cacc] * ((v - s[RS.vprev]) / ts - s[RS.acc])
    s[RS.vprev] = v
    lag = int(p[R.lag])
    now = n % RING
    if p[R.pairing] == 0.0:
        # delayed pairing: the response belongs to the values of `lag` periods ago
        if n > lag:
            old = (n - lag) % RING
            if abs(s[RS_U + old]) < p[R.u_limit]:
                xo = s[RS_X + old]
                xdo = s[RS_XD + old]
                s[RS.deform] = rfpt_map(xo, s[RS.acc], xdo, p[R.k_c], p[R.b_c], p[R.a_c], p[R.sigmoid]) - xdo
        x = xd + s[RS.deform]
    else:
        last = (n - 1) % RING
        if n < 2 or abs(s[RS_U + last]) >= p[R.u_limit]:
            x = xd
        else:
            x = rfpt_map(s[RS_X + last], s[RS.acc], xd, p[R.k_c], p[R.b_c], p[R.a_c], p[R.sigmoid])
        s[RS.deform] = x - xd
    s[RS_X + now] = x
    s[RS_XD + now] = xd
    s[RS.n] = n + 1.0
    ff = static_curve(y, p[R.c0], p[R.c1], p[R.c2], p[R.c3], p[R.c4])
    u = p[R.gain] * (p[R.theta] * x * DEG + p[R.d] * v) + ff
    s[RS_U + now] = u
    return u


def rfpt_params(
    params: RFPTParams, model: BirotorParams, Ts: float, reading: str = "consistent", u_limit: float | None = None
) -> np.ndarray:
    """Pack the block's parameters and the controller's model; ``u_limit`` (s) is the
    saturation the block watches (default the model's ``u_max``)."""
    if not (isinstance(Ts, (int, float)) and math.isfinite(Ts) and Ts > 0):
        raise ValueError(f"Ts={Ts!r}: must be a finite number > 0")
    # lam, k_c, b_c, a_c and the words sigmoid and pairing (as their indices) are the record's
    # fields of those names
    return pack(
        R,
        params,
        cacc=1.0 - math.exp(-Ts / params.t_acc) if params.t_acc > 0 else 1.0,
        u_limit=model.u_max if u_limit is None else u_limit,
        lag=params.lag_for(model, Ts),
        **model_entries(model, Ts, reading),
    )
