"""The multi-loop PID against its module docstring's recurrence worked by hand, loop by loop:
crossed pairings, per-loop gains, set-point weights, the filtered derivative on the measurement,
the conditional integration at each limit, the defaults and broadcasting, the refusals."""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
import pytest

from looplab.controllers.multiloop_pid import MultiLoopPID, multiloop_pid
from looplab.engine.frame import F_R, F_Y

INF = math.inf


def run(gains, ts, r, y, nu=3, u_min=None, u_max=None):
    """r, y: (n, ny). Returns the commands (n, nu); the inputs start each period at 9 (decoys)."""
    ny = r.shape[1]
    u_min = [-INF] * nu if u_min is None else u_min
    u_max = [INF] * nu if u_max is None else u_max
    ctrl = multiloop_pid(gains, ts, [f"y{i}" for i in range(ny)], [f"u{j}" for j in range(nu)], u_min, u_max)
    s = ctrl.state0.copy()
    out = []
    for rk, yk in zip(r, y):
        fr = np.zeros((5, ny))
        fr[F_R], fr[F_Y] = rk, yk
        u = np.full(nu, 9.0)
        ctrl.step(s, ctrl.params, fr, u)
        out.append(u.copy())
    return np.array(out), ctrl, s


def hand_loop(kp, ki, kd, tf, b, ts, r, y, lo=-INF, hi=INF):
    i, d, yp, out = 0.0, 0.0, y[0], []
    for rk, yk in zip(r, y):
        d = (tf * d - kd * (yk - yp)) / (tf + ts)
        yp = yk
        e = rk - yk
        i_new = i + ki * ts * e
        v = kp * (b * rk - yk) + i_new + d
        if (v > hi and ki * e > 0) or (v < lo and ki * e < 0):
            i_new = i
            v = kp * (b * rk - yk) + i_new + d
        i = i_new
        out.append(min(max(v, lo), hi))
    return np.array(out)


def signals(n=25, ny=3, seed=3):
    rng = np.random.default_rng(seed)
    r = np.repeat(rng.normal(0, 2, (3, ny)), -(-n // 3), axis=0)[:n]  # steps
    y = np.cumsum(rng.normal(0, 0.4, (n, ny)), axis=0)
    return r, y


def test_crossed_loops_each_follow_the_recurrence():
    ts = 0.1
    r, y = signals()
    g = MultiLoopPID(kp=[1.5, -0.5], ki=[0.8, -0.3], kd=[0.3, -0.2], Tf=[0.2, 0.0], b=[0.5, 1.0], pairing=[2, 0])
    u, ctrl, _ = run(g, ts, r, y)
    np.testing.assert_allclose(
        u[:, 0], hand_loop(1.5, 0.8, 0.3, 0.2, 0.5, ts, r[:, 2], y[:, 2]), rtol=1e-12, atol=1e-12
    )
    np.testing.assert_allclose(
        u[:, 1], hand_loop(-0.5, -0.3, -0.2, 0.0, 1.0, ts, r[:, 0], y[:, 0]), rtol=1e-12, atol=1e-12
    )
    assert np.all(u[:, 2] == 0.0)  # no loop drives input 2
    assert ctrl.info["loops"] == ["y2 -> u0", "y0 -> u1"]


def test_defaults_are_a_pi_on_the_error_broadcast_to_every_loop():
    ts = 0.25
    r, y = signals(ny=2)
    u, _, _ = run(MultiLoopPID(kp=2.0, ki=0.5), ts, r, y, nu=2)
    for i in range(2):
        np.testing.assert_allclose(
            u[:, i], hand_loop(2.0, 0.5, 0.0, 0.0, 1.0, ts, r[:, i], y[:, i]), rtol=1e-12, atol=1e-12
        )


def test_derivative_on_the_measurement_has_no_setpoint_kick_and_starts_without_one():
    # kd only, Tf = 0: D = -kd (y_k - y_{k-1})/Ts; y jumps at k = 0 from nothing: no kick
    ts = 0.5
    r = np.array([[0.0], [5.0], [5.0], [5.0]])
    y = np.array([[3.0], [3.0], [4.0], [2.0]])
    u, _, _ = run(MultiLoopPID(kp=0.0, ki=0.0, kd=1.0), ts, r, y, nu=1)
    np.testing.assert_allclose(u[:, 0], [0.0, 0.0, -2.0, 4.0], rtol=0, atol=0)


def test_more_outputs_than_inputs_pairs_the_first_ones():
    r, y = signals(ny=3)
    u, _ctrl, _ = run(MultiLoopPID(kp=1.0, ki=0.0), 0.1, r, y, nu=2)
    np.testing.assert_allclose(u, r[:, :2] - y[:, :2], rtol=0, atol=1e-15)
    r, y = signals(ny=1)
    u, _, _ = run(MultiLoopPID(kp=1.0, ki=0.0), 0.1, r, y, nu=2)
    np.testing.assert_allclose(u[:, 0], r[:, 0] - y[:, 0], rtol=0, atol=1e-15)
    assert np.all(u[:, 1] == 0.0)


@pytest.mark.parametrize(
    ("kp", "ki", "errors", "integ", "u_last"),
    [
        # Ts = 0.5, limits +-1, y = 0: v = kp e + I, I += ki Ts e
        (0.25, 1.0, [4.0], 0.0, 1.0),  # above, pushing up: the integral stays
        (0.25, 1.0, [-4.0], 0.0, -1.0),  # below, pushing down: stays
        (0.5, 1.0, [1.0], 0.5, 1.0),  # exactly at the limit: integrates
        (0.5, 1.0, [-1.0], -0.5, -1.0),
        (0.25, 1.0, [0.4, 2.4], 0.2, 0.8),  # stays, and the command is recomputed: 0.6 + 0.2
        (0.25, 1.0, [-0.4, -2.4], -0.2, -0.8),
        (2.0, 0.5, [1.0], 0.0, 1.0),  # a push of 0.5 (< 1) into the upper limit: stays
        (2.0, 0.5, [-1.0], 0.0, -1.0),  # a push of -0.5 (> -1) into the lower limit: stays
        (4.0, -1.0, [1.0], -0.5, 1.0),  # a reverse-acting integral above the limit: integrates
        (4.0, -1.0, [-1.0], 0.5, -1.0),
    ],
)
def test_conditional_integration_at_the_limits(kp, ki, errors, integ, u_last):
    r = np.array(errors)[:, None]
    u, _, s = run(MultiLoopPID(kp=kp, ki=ki), 0.5, r, np.zeros_like(r), nu=1, u_min=[-1.0], u_max=[1.0])
    assert s[0] == pytest.approx(integ, abs=1e-15)
    assert u[-1, 0] == pytest.approx(u_last, abs=1e-15)


def test_crossed_loops_at_their_limits_follow_the_recurrence():
    # both loops saturate and freeze their integrals in some periods; y != 0, b != 1
    ts = 0.2
    r, y = signals(n=30, ny=2, seed=2)
    lo, hi = [-1.0, -2.0], [1.5, 0.5]
    g = MultiLoopPID(kp=[1.2, -0.8], ki=[2.0, -1.5], kd=[0.1, 0.0], Tf=[0.05, 0.0], b=[0.5, 2.0], pairing=[1, 0])
    u, _, _ = run(g, ts, r, y, nu=2, u_min=lo, u_max=hi)
    ref0 = hand_loop(1.2, 2.0, 0.1, 0.05, 0.5, ts, r[:, 1], y[:, 1], lo[0], hi[0])
    ref1 = hand_loop(-0.8, -1.5, 0.0, 0.0, 2.0, ts, r[:, 0], y[:, 0], lo[1], hi[1])
    np.testing.assert_allclose(u[:, 0], ref0, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(u[:, 1], ref1, rtol=1e-12, atol=1e-12)
    for ref, a, b in ((ref0, lo[0], hi[0]), (ref1, lo[1], hi[1])):
        assert a in ref and b in ref and np.any((ref > a) & (ref < b))


def test_a_loop_at_rest_raises_no_floating_point_warning():
    # zero error, at and beyond the limits: nothing divides by the error
    r = np.array([[0.0], [1.0], [1.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        u, _, _ = run(MultiLoopPID(kp=1.0, ki=0.5, b=3.0), 0.1, r, r.copy(), nu=1, u_min=[-1.0], u_max=[1.0])
    assert u[:, 0].tolist() == [0.0, 1.0, 1.0]


def test_each_loop_has_its_own_limits():
    r = np.array([[5.0, 5.0]])
    u, _, _ = run(MultiLoopPID(kp=1.0, ki=0.0), 0.1, r, np.zeros_like(r), nu=2, u_min=[-1.0, -2.0], u_max=[1.0, 2.0])
    assert u.tolist() == [[1.0, 2.0]]
    u, _, _ = run(MultiLoopPID(kp=1.0, ki=0.0), 0.1, -r, np.zeros_like(r), nu=2, u_min=[-1.0, -2.0], u_max=[1.0, 2.0])
    assert u.tolist() == [[-1.0, -2.0]]


def build(gains, ts=0.1, ny=2, nu=2):
    return multiloop_pid(gains, ts, [f"y{i}" for i in range(ny)], [f"u{j}" for j in range(nu)], [-INF] * nu, [INF] * nu)


@pytest.mark.parametrize(
    ("gains", "message"),
    [
        (MultiLoopPID(kp=[1.0, 2.0, 3.0], ki=0.0), r"^kp=\[1.0, 2.0, 3.0\]: need 2 value\(s\), one per loop$"),
        (MultiLoopPID(kp=1.0, ki=[0.0, math.nan]), r"^ki=\[0.0, nan\]: must be finite$"),
        (MultiLoopPID(kp=[], ki=0.0), r"^kp=\[\]: need 2 value\(s\), one per loop$"),
        (MultiLoopPID(kp=1.0, ki=0.0, Tf=[0.0, -0.1]), r"^Tf=\[0.0, -0.1\]: must be >= 0$"),
        (MultiLoopPID(kp=1.0, ki=0.0, pairing=[0, 2]), r"^pairing=\[0, 2\]: output index 2 is not one of 0..1$"),
        (MultiLoopPID(kp=1.0, ki=0.0, pairing=[-1]), r"^pairing=\[-1\]: output index -1 is not one of 0..1$"),
        (MultiLoopPID(kp=1.0, ki=0.0, pairing=[0, 3]), r"^pairing=\[0, 3\]: output index 3 is not one of 0..1$"),
        (MultiLoopPID(kp=1.0, ki=0.0, pairing=[0, 1, 1]), r"^pairing: 3 loops for 2 inputs$"),
    ],
)
def test_bad_gains_are_refused(gains, message):
    with pytest.raises(ValueError, match=message):
        build(gains)


@pytest.mark.parametrize("ts", [0.0, -0.1, math.nan, math.inf])
def test_bad_period_is_refused(ts):
    with pytest.raises(ValueError, match=f"^Ts={re.escape(repr(ts))}: must be > 0$"):
        build(MultiLoopPID(kp=1.0, ki=0.0), ts=ts)


def test_a_loop_may_be_paired_with_the_last_output():
    ctrl = build(MultiLoopPID(kp=1.0, ki=0.0, pairing=[1]), ny=2, nu=1)
    assert ctrl.info["loops"] == ["y1 -> u0"]
