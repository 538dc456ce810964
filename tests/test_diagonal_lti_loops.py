"""The diagonal LTI controller, loop by loop, against python-control's Tustin sampling of
(kp + ki/s + kd s)/(tf s + 1) (ct.sample_system, method "tustin") run on the loop's error; the
pairings, the inputs no loop drives, the refusals, and the registered pid-lowpass's broadcasting."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

from looplab.controllers.diagonal_lti import PIDLowpass, PIDLowpassParams, diagonal_lti, loop_ss
from looplab.engine.frame import F_R, F_Y
from looplab.plants.lti import from_lti


def reference(kp, ki, kd, tf, ts, e):
    c = ct.tf([kd, kp, ki], [tf, 1.0, 0.0]) if ki != 0 or tf > 0 else ct.tf([kd, kp], [tf, 1.0])
    d = ct.sample_system(c, ts, method="tustin")
    _, y = ct.forced_response(d, T=ts * np.arange(len(e)), U=e)
    return np.asarray(y)


def run(ctrl, r, y, nu):
    s = ctrl.state0.copy()
    out = []
    for rk, yk in zip(r, y):
        fr = np.zeros((5, r.shape[1]))
        fr[F_R], fr[F_Y] = rk, yk
        u = np.full(nu, 9.0)
        ctrl.step(s, ctrl.params, fr, u)
        out.append(u.copy())
    return np.array(out)


def signals(n=30, ny=3, seed=2):
    rng = np.random.default_rng(seed)
    return rng.normal(0, 1, (n, ny)), np.cumsum(rng.normal(0, 0.3, (n, ny)), axis=0)


@pytest.mark.parametrize(
    "gains",
    [
        (1.5, 0.8, 0.3, 0.2),  # PID with lowpass
        (2.0, 0.5, 0.0, 0.0),  # PI
        (0.7, 0.0, 0.0, 0.1),  # P with lowpass
        (0.0, 1.2, 0.0, 0.3),  # I with lowpass
        (-1.0, -0.3, -0.2, 0.5),  # reverse acting
    ],
)
def test_each_loop_is_the_tustin_sampled_transfer_function(gains):
    ts = 0.1
    r, y = signals()
    ctrl = diagonal_lti([gains[0], 1.0], [gains[1], 0.0], [gains[2], 0.0], [gains[3], 0.0], ts, nu=3, pairing=[2, 0])
    u = run(ctrl, r, y, 3)
    np.testing.assert_allclose(u[:, 0], reference(*gains, ts, r[:, 2] - y[:, 2]), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(u[:, 1], r[:, 0] - y[:, 0], rtol=0, atol=1e-14)
    assert np.all(u[:, 2] == 0.0)


def test_a_single_tf_applies_to_every_loop_and_the_default_pairing_is_output_i():
    ts = 0.05
    r, y = signals(ny=2)
    u = run(diagonal_lti([1.0, 2.0], [0.5, 0.25], [0.1, 0.0], 0.2, ts, nu=2), r, y, 2)
    np.testing.assert_allclose(u[:, 0], reference(1.0, 0.5, 0.1, 0.2, ts, r[:, 0] - y[:, 0]), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(u[:, 1], reference(2.0, 0.25, 0.0, 0.2, ts, r[:, 1] - y[:, 1]), rtol=1e-9, atol=1e-12)


@pytest.mark.filterwarnings("ignore::scipy.signal.BadCoefficients")  # scipy's note on an all-zero numerator
def test_zero_gains_give_zero():
    _A, _B, C, D = loop_ss(0.0, 0.0, 0.0, 0.0, 0.1)
    assert D == 0.0 and not C.any()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((1.0, 0.0, 0.1, 0.0, 0.1), r"^kd=0.1 needs a lowpass tf > 0"),
        ((1.0, 0.0, 0.0, -0.1, 0.1), r"^tf=-0.1: must be >= 0$"),
        (
            (1.0, 0.0, 0.0, 0.04, 0.1),
            r"^tf=0.04: below half the controller period Ts=0.1, the Tustin lowpass rings \(pole at z = -0.111\)",
        ),
        ((math.nan, 0.0, 0.0, 0.0, 0.1), r"^kp, ki, kd, tf = nan, 0.0, 0.0, 0.0: must be finite$"),
        ((1.0, math.inf, 0.0, 0.0, 0.1), "must be finite"),
        ((1.0, 0.0, 0.0, 0.0, 0.0), r"^Ts=0.0: must be > 0$"),
        ((1.0, 0.0, 0.0, 0.0, -0.1), r"^Ts=-0.1: must be > 0$"),
        ((1.0, 0.0, 0.0, 0.0, math.nan), r"^Ts=nan: must be > 0$"),
    ],
)
def test_bad_loop_settings_are_refused(args, message):
    with pytest.raises(ValueError, match=message):
        loop_ss(*args)


def test_a_lowpass_of_exactly_half_the_period_is_allowed():
    A, _, _, _ = loop_ss(1.0, 0.0, 0.0, 0.05, 0.1)
    assert A[0, 0] == pytest.approx(0.0, abs=1e-15)  # Tustin's pole (2 tf - Ts)/(2 tf + Ts) = 0


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        (dict(kp=[1.0, 1.0], ki=[0.0], kd=[0.0, 0.0], tf=0.0, nu=2), r"one value per loop \(got 2, 1, 2, 2, 2\)"),
        (dict(kp=[1.0], ki=[0.0], kd=[0.0], tf=[0.0, 0.0], nu=2), r"one value per loop \(got 1, 1, 1, 2, 1\)"),
        (dict(kp=[1.0, 1.0], ki=[0.0], kd=[0.0], tf=[0.0, 0.0], nu=2), r"one value per loop \(got 2, 1, 1, 2, 2\)"),
        (dict(kp=[1.0], ki=[0.0], kd=[0.0], tf=0.0, nu=2, pairing=[0, 1]), r"one value per loop \(got 1, 1, 1, 1, 2\)"),
        (dict(kp=[], ki=[], kd=[], tf=0.0, nu=2), "one value per loop"),
        (dict(kp=[1.0, 1.0], ki=[0.0, 0.0], kd=[0.0, 0.0], tf=0.0, nu=1), r"^kp: 2 loops for 1 inputs"),
    ],
)
def test_bad_shapes_are_refused(kw, message):
    with pytest.raises(ValueError, match=message):
        diagonal_lti(Ts=0.1, **kw)


def plant(ny=2, nu=2):
    return from_lti(
        ct.ss(-np.eye(max(ny, nu)), np.eye(max(ny, nu))[:, :nu], np.eye(max(ny, nu))[:ny], np.zeros((ny, nu)))
    )


def test_pid_lowpass_broadcasts_one_value_to_min_nu_ny_loops():
    ts = 0.1
    r, y = signals(ny=3)
    ctrl = PIDLowpass().build(PIDLowpassParams(kp=(1.5,), ki=(0.5,)), plant(ny=3, nu=2), ts)
    u = run(ctrl, r, y, 2)
    for i in range(2):
        np.testing.assert_allclose(u[:, i], reference(1.5, 0.5, 0.0, 0.0, ts, r[:, i] - y[:, i]), rtol=1e-9, atol=1e-12)


def test_pid_lowpass_per_loop_values_and_pairing():
    ts = 0.1
    r, y = signals(ny=2)
    prm = PIDLowpassParams(kp=(1.0, 2.0), ki=(0.5,), kd=(0.0, 0.2), tf=(0.3,), pairing=(1, 0))
    u = run(PIDLowpass().build(prm, plant(), ts), r, y, 2)
    np.testing.assert_allclose(u[:, 0], reference(1.0, 0.5, 0.0, 0.3, ts, r[:, 1] - y[:, 1]), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(u[:, 1], reference(2.0, 0.5, 0.2, 0.3, ts, r[:, 0] - y[:, 0]), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize(
    ("prm", "message"),
    [
        (
            PIDLowpassParams(kp=(1.0, 2.0, 3.0), ki=(0.0, 0.0)),
            r"^ki=\[0.0, 0.0\]: one value per loop \(3\) or one for all$",
        ),
        (PIDLowpassParams(pairing=(0, 2)), r"^pairing=\[0, 2\]: one output index in 0..1 per loop \(2\)$"),
        (PIDLowpassParams(pairing=(0, -1)), r"^pairing=\[0, -1\]: one output index in 0..1 per loop \(2\)$"),
        (PIDLowpassParams(pairing=(0,)), r"^pairing=\[0\]: one output index"),
        (PIDLowpassParams(pairing=(0, 1, 0)), r"^pairing=\[0, 1, 0\]: one output index in 0..1 per loop \(2\)$"),
    ],
)
def test_pid_lowpass_refusals(prm, message):
    with pytest.raises(ValueError, match=message):
        PIDLowpass().build(prm, plant(), 0.1)
