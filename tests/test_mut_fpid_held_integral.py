"""The C-PID (the FPID kernel with its fuzzy part off) when conditional integration holds the
integral: the command is recomputed from the held integral with the derivative term added, worked
by hand for both integral modes (controllers/fpid.py)."""

import numpy as np
import pytest

from looplab.controllers.fpid import MODE_GAIN_TIMES_INTEGRAL, MODE_INTEGRATED_GAIN, P, S, fpid_step
from looplab.core.layout import pack
from looplab.engine.frame import F_R


@pytest.mark.parametrize("mode", [MODE_INTEGRATED_GAIN, MODE_GAIN_TIMES_INTEGRAL])
def test_a_held_integral_keeps_the_derivative_term(mode):
    ts, ki, kd, i0, e = 1.0, 1.0, 1.0, 0.3, 0.5
    p = pack(P, Ts=ts, kp0=0.0, ki0=ki, kd0=kd, Tf=0.0, u_min=-1.0, u_max=1.0, integral=mode,
             kick=0.0, fuzzy=0.0, output=0, nu=1)  # fmt: skip
    s = np.zeros(len(S))
    s[S.on], s[S.i], s[S.ep] = 1.0, i0, 0.0
    frame = np.zeros((5, 1))
    frame[F_R, 0] = e
    u = np.zeros(1)
    fpid_step(s, p, frame, u)
    d = e / ts  # (e - e_prev) / Ts with Tf = 0
    # unheld: v = ki-term(i0 + ...) + kd d > 1 with ki e > 0, so the integral is held at i0
    held = (ki * i0 if mode == MODE_GAIN_TIMES_INTEGRAL else i0) + kd * d
    assert s[S.i] == i0 and u[0] == pytest.approx(held, rel=1e-15)
