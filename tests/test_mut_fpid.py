"""The FPID's conditional integration where the integral gain is exactly 0.0 beyond a limit
(the module docstring: the integral is not advanced in a period whose command saturates in the
direction the error pushes, the push being Ki e): a zero Ki pushes neither way, so the integral
J += Ts e goes on. Reached with the FLC: ki0 = 0 and an output grid of step 0.6 ({-0.6, 0, 0.6}),
on which the Delta-Ki terms NM, NS, PS, PM (triangles between the grid points) have no area, so
a period that fires only those gives the system's empty value 0.0 (controllers.fuzzy.engine).
In the gain-times-integral form the J so stored enters the next period's command Ki J once the
FLC's Ki is no longer 0: the command is worked by hand from the recurrence."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from looplab.controllers import fpid as FP
from looplab.engine.frame import F_R, F_Y
from looplab.plants.lti import from_lti


def _run(errors, ts, lim):
    plant = from_lti(ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), outputs=["y"], u_min=[-lim], u_max=[lim])
    prm = FP.FPIDParams(kp0=1.0, ki0=0.0, kd0=0.0, grid_step=0.6, tables="liu", integral="gain-times-integral")
    ctrl = FP.fpid(prm, ts, plant)
    s = ctrl.state0.copy()
    us, states = [], []
    for e in errors:
        fr = np.zeros((5, 1))
        fr[F_R, 0], fr[F_Y, 0] = 10.0 + e, 10.0
        u = np.zeros(1)
        ctrl.step(s, ctrl.params, fr, u)
        us.append(u[0])
        states.append(s.copy())
    return np.array(us), states


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_zero_integral_gain_beyond_the_limit_still_integrates(sign):
    ts, lim = 1.0, 500.0
    e = np.array([1000.0, -50.0]) * sign
    u, st = _run(e, ts, lim)
    kp, ki, kd = (np.array([s[k] for s in st]) for k in (FP.S.kp, FP.S.ki, FP.S.kd))
    # period 1: e in PB (NB), ec = 0 (no kick): Liu's Delta-Ki is PM (NM), no area on the grid
    assert ki[0] == 0.0
    # period 2: e = -+50 rising back (ec in NB or PB): Delta-Ki is NB (PB), a real gain
    assert abs(ki[1]) > 0.1
    # period 1 is beyond the limit (|v| = 1000 > 500) with a push Ki e = 0: J advances to Ts e_1
    assert u[0] == sign * lim
    assert st[0][FP.S.i] == ts * e[0]
    j2 = ts * e[0] + ts * e[1]
    d2 = (e[1] - e[0]) / ts
    v2 = kp[1] * e[1] + ki[1] * j2 + kd[1] * d2
    assert abs(v2) < lim  # inside the limits: the command is v2 itself
    assert u[1] == pytest.approx(v2, rel=1e-12)
    assert st[1][FP.S.i] == pytest.approx(j2, rel=1e-12)
