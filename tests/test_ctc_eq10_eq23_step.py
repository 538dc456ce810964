"""One period of the CTC controller against Eqs. 10 and 23 of Varga et al. (2021), typed here.

Eq. 10: ``alpha''_des = alpha''_N + L^3 e_int + 3 L^2 e + 3 L e'``; Eq. 23:
``u = g [Theta alpha''_des + d alpha'] + F(alpha)`` with alpha'' in rad/s^2 (Theta in kg m^2,
the angle in deg), ``g = 2/(A L)`` (consistent with Eq. 21) or the printed ``2 L / A``, and
F(alpha) = c0 + c1 a + ... + c4 a^4 of Table 2: Theta = 0.0294, d = 5.3e-7, A = 2296.2,
L = 0.6, c0..c4 = 2.390e-5, 5.878e-6, 4.102e-8, 5.477e-10, -1.119e-11.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.plants.birotor.ctc import N_STATE, ctc_gains, ctc_params, ctc_step, inverse_gain
from looplab.plants.birotor.model import BirotorParams

THETA, D, A, L_ARM = 0.0294, 5.3e-7, 2296.2, 0.6
C2 = (2.390e-5, 5.878e-6, 4.102e-8, 5.477e-10, -1.119e-11)


def _F(a):
    return sum(c * a**i for i, c in enumerate(C2))


def _u(lam, g, eint, e, ed, rdd, y, v):
    acc = rdd + lam**3 * eint + 3 * lam**2 * e + 3 * lam * ed
    return g * (THETA * acc * math.pi / 180.0 + D * v) + _F(y)


def test_the_inverse_gains_of_eq23():
    m = BirotorParams()
    assert inverse_gain(m) == pytest.approx(2.0 / (A * L_ARM), rel=1e-15)
    assert inverse_gain(m, "consistent") == pytest.approx(2.0 / (A * L_ARM), rel=1e-15)
    assert inverse_gain(m, "printed") == pytest.approx(2.0 * L_ARM / A, rel=1e-15)
    with pytest.raises(ValueError, match="inverse_gain"):
        inverse_gain(m, "Printed")


@pytest.mark.parametrize("reading", ["consistent", "printed"])
@pytest.mark.parametrize("lam", [2.25, 1.75, 0.8])
def test_two_periods_are_eqs_10_and_23(reading, lam):
    Ts = 0.016
    g = 2.0 / (A * L_ARM) if reading == "consistent" else 2.0 * L_ARM / A
    p = ctc_params(lam, BirotorParams(), Ts, reading)
    s = np.zeros(N_STATE)
    y1, v1, r1, rd1, rdd1 = 12.0, -3.0, 15.0, 4.0, 0.7
    u1 = ctc_step(s, p, y1, v1, r1, rd1, rdd1)
    eint = (r1 - y1) * Ts  # the rectangle rule, the current error included
    assert u1 == pytest.approx(_u(lam, g, eint, r1 - y1, rd1 - v1, rdd1, y1, v1), rel=1e-12)
    y2, v2, r2, rd2, rdd2 = -20.0, 5.0, -24.5, -1.0, -2.0
    u2 = ctc_step(s, p, y2, v2, r2, rd2, rdd2)
    eint += (r2 - y2) * Ts
    assert u2 == pytest.approx(_u(lam, g, eint, r2 - y2, rd2 - v2, rdd2, y2, v2), rel=1e-12)


def test_eq10_gains_put_a_triple_pole_at_minus_lambda():
    for lam in (1.75, 2.25, 3.0):
        ki, kp, kd = ctc_gains(lam)
        assert (ki, kp, kd) == pytest.approx((lam**3, 3 * lam**2, 3 * lam), rel=1e-15)
        # e_int''' + K_D e_int'' + K_P e_int' + K_I e_int = 0 is (s + Lambda)^3
        np.testing.assert_allclose(np.poly([-lam] * 3), [1.0, kd, kp, ki], rtol=1e-14)


@pytest.mark.parametrize("lam", [0.0, -1.0, -0.5, math.nan, math.inf, "2.25", None])
def test_lambda_must_be_a_finite_positive_number(lam):
    with pytest.raises(ValueError, match="lambda"):
        ctc_params(lam, BirotorParams(), 0.016)


def test_a_small_lambda_is_allowed():
    p = ctc_params(0.5, BirotorParams(), 0.016)
    s = np.zeros(N_STATE)
    # zero error and zero rates at alpha = 0: the command is F(0) = c0
    assert ctc_step(s, p, 0.0, 0.0, 0.0, 0.0, 0.0) == pytest.approx(C2[0], rel=1e-15)
