"""Survivors of the diagonal LTI controller's mutation run after its kernel read its vectors through
layouts (session 38): three loops (a state of two entries per loop) against python-control's Tustin
sampling, a negative derivative gain without a lowpass refused like a positive one, and gains, lowpasses
and a default pairing that agree among themselves but not with kp refused by the shape check."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from looplab.controllers.diagonal_lti import diagonal_lti, loop_ss
from looplab.engine.frame import F_R, F_Y


def tustin(kp, ki, kd, tf, ts, e):
    """(kp + ki/s + kd s)/(tf s + 1) sampled by python-control (Tustin), run on e."""
    d = ct.sample_system(ct.tf([kd, kp, ki], [tf, 1.0, 0.0]), ts, method="tustin")
    return np.asarray(ct.forced_response(d, T=ts * np.arange(len(e)), U=e)[1])


def test_three_loops_are_each_the_tustin_sampled_transfer_function():
    ts, n = 0.1, 40
    gains = [(1.5, 0.8, 0.3, 0.2), (2.0, 0.5, 0.0, 0.1), (-0.7, 0.4, 0.1, 0.3)]
    rng = np.random.default_rng(7)
    r, y = rng.normal(0, 1, (n, 3)), np.cumsum(rng.normal(0, 0.3, (n, 3)), axis=0)
    kp, ki, kd, tf = (list(g) for g in zip(*gains))
    ctrl = diagonal_lti(kp, ki, kd, tf, ts, nu=3, pairing=[1, 2, 0])
    s = ctrl.state0.copy()
    got = []
    for rk, yk in zip(r, y):
        fr = np.zeros((5, 3))
        fr[F_R], fr[F_Y] = rk, yk
        u = np.full(3, 9.0)
        ctrl.step(s, ctrl.params, fr, u)
        got.append(u.copy())
    got = np.array(got)
    for i, (g, o) in enumerate(zip(gains, [1, 2, 0])):
        np.testing.assert_allclose(got[:, i], tustin(*g, ts, r[:, o] - y[:, o]), rtol=1e-9, atol=1e-12)


def test_a_negative_derivative_without_a_lowpass_is_refused_by_name():
    # kd s is not proper whatever kd's sign
    with pytest.raises(ValueError, match=r"^kd=-0.1 needs a lowpass tf > 0"):
        loop_ss(1.0, 0.0, -0.1, 0.0, 0.1)


def test_gains_and_lowpasses_shorter_than_kp_and_the_pairing_are_refused():
    with pytest.raises(ValueError, match=r"one value per loop \(got 3, 2, 2, 2, 3\)"):
        diagonal_lti([1.0, 1.0, 1.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], 0.1, nu=3)
