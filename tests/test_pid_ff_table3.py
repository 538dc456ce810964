"""The PID with nonlinear feedforward against the CTC paper (Varga et al. 2021).

Table 3 (typed from the seed): K_P = 5.33e-6, K_I = 1.50, K_D = 0.37, T_D = 0.0079 s,
dt = 0.008 s. Table 2's static curve F(alpha) = c0 + c1 a + c2 a^2 + c3 a^3 + c4 a^4 with
c0..c4 = 2.390e-5, 5.878e-6, 4.102e-8, 5.477e-10, -1.119e-11 (Eq. 22) is the feedforward:
``u = F(alpha) + K_P (e + K_I e_int + K_D e'_f)`` (ideal form; backward-rectangle integral,
the derivative's first-order filter T_D discretised exactly: a = 1 - exp(-dt/T_D)).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.plants.birotor.model import BirotorParams
from looplab.plants.birotor.pid_ff import TABLE3, PIDFFGains, pid_ff_params, pid_ff_state, pid_ff_step

C_TABLE2 = (2.390e-5, 5.878e-6, 4.102e-8, 5.477e-10, -1.119e-11)
KP, KI, KD, TD, DT = 5.33e-6, 1.50, 0.37, 0.0079, 0.008


def _F(a):
    return sum(c * a**i for i, c in enumerate(C_TABLE2))


def test_table3_gains_are_the_printed_ones():
    assert (TABLE3.kp, TABLE3.ki, TABLE3.kd, TABLE3.td, TABLE3.Ts) == (KP, KI, KD, TD, DT)
    assert PIDFFGains() == TABLE3
    pid = TABLE3.pid()
    assert (pid.kp, pid.ki, pid.kd, pid.Tf, pid.Ts, pid.form) == (KP, KI, KD, TD, DT, "ideal")


@pytest.mark.parametrize("alpha", [-30.0, 12.0, 40.0])
def test_zero_error_gives_the_static_curve_of_table2(alpha):
    p = pid_ff_params(TABLE3, BirotorParams())
    s = pid_ff_state(TABLE3)
    z = np.zeros(1)
    u = pid_ff_step(s, p, alpha, z, alpha, 0.0, 0.0)
    assert u == pytest.approx(_F(alpha), rel=1e-12)


def test_an_error_step_adds_the_ideal_form_pid():
    p = pid_ff_params(TABLE3, BirotorParams())
    s = pid_ff_state(TABLE3)
    z = np.zeros(1)
    y, r = 20.0, 25.0
    pid_ff_step(s, p, y, z, y, 0.0, 0.0)  # the first period: e = 0 starts the derivative
    u = pid_ff_step(s, p, y, z, r, 0.0, 0.0)
    e = r - y
    a = 1.0 - math.exp(-DT / TD)
    ref = _F(y) + KP * (e + KI * DT * e + KD * a * e / DT)
    assert u == pytest.approx(ref, rel=1e-12)
    # a second period with the same error: the integral grows by K_I dt e, the filtered
    # derivative decays by (1 - a)
    u2 = pid_ff_step(s, p, y, z, r, 0.0, 0.0)
    ref2 = _F(y) + KP * (e + 2 * KI * DT * e + KD * (1 - a) * a * e / DT)
    assert u2 == pytest.approx(ref2, rel=1e-12)


def test_gain_set_checks():
    with pytest.raises(ValueError, match="td"):
        PIDFFGains(td=-1e-3)
    for Ts in (0.0, -0.008):
        with pytest.raises(ValueError, match="Ts"):
            PIDFFGains(Ts=Ts)
    g = PIDFFGains(td=0.0, Ts=0.5)
    assert (g.td, g.Ts) == (0.0, 0.5)
