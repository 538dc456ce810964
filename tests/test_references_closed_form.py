"""The engine's reference generators (engine/references.py) frame by frame, against closed forms.

Each kernel writes rows F_R, F_RD, F_RDD of the controller frame at ``t``. References:
steps are the levels typed below; a sine and a linear chirp have their textbook derivatives
(the chirp's phase ``2 pi (f0 t + (f1 - f0) t^2 / (2 D)) + phase``, checked against central
differences of its own values); a first-order reference model ``x' = -a x + a c`` answers a
unit command with ``1 - e^{-a t}``; the four-lag smoother (four lags of T in series) answers a
unit step with the Erlang-4 distribution ``1 - e^{-t/T} sum_{k<4} (t/T)^k / k!``, its rate
the density ``t^3 e^{-t/T} / (6 T^4)``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.engine.frame import F_R, F_RD, F_RDD, F_Y, N_FRAME
from looplab.engine.references import (
    chirps,
    recorded,
    reference_model,
    setpoint_slot,
    sine,
    smoothed_setpoints,
    smoothed_start_chirp,
    smoothed_start_table,
    smoothed_steps,
    steps,
)


def _at(ref, t, active=True, y=0.0, s=None, ny=None):
    ny = ny or int(ref.params[0])
    fr = np.full((N_FRAME, ny), 7.0)  # stale values: the kernel must write every row
    fr[F_Y] = y
    s = ref.state0.copy() if s is None else s
    ref.kernel(s, ref.params, t, active, fr)
    return fr, s


def test_steps_levels_per_channel_and_their_span():
    ref = steps(("a", "b", "c"), {"a": 1.5, "b": [(0.5, 1.0), (0.2, -2.0)]})
    assert ref.span == (1.5, 3.0, 0.0)  # b: |levels| up to 2, range 3
    for t, want in [
        (0.0, (1.5, 0.0)),
        (0.19, (1.5, 0.0)),
        (0.2 - 1e-10, (1.5, -2.0)),
        (0.35, (1.5, -2.0)),
        (0.5, (1.5, 1.0)),
        (10.0, (1.5, 1.0)),
    ]:
        fr, _ = _at(ref, t)
        np.testing.assert_array_equal(fr[F_R], [*want, 0.0])
        np.testing.assert_array_equal(fr[F_RD], 0.0)
        np.testing.assert_array_equal(fr[F_RDD], 0.0)


def test_steps_before_the_first_time_are_zero():
    ref = steps(("a",), {"a": [(0.3, 2.0)]})
    assert _at(ref, 0.29)[0][F_R, 0] == 0.0
    assert _at(ref, 0.3)[0][F_R, 0] == 2.0


def test_steps_refuse_unknown_outputs_and_non_finite_values():
    with pytest.raises(ValueError, match=r"^reference: 'q' is not an output \(outputs: a, b\)$"):
        steps(("a", "b"), {"q": 1.0, "z": 2.0})
    with pytest.raises(ValueError, match="times and levels must be finite"):
        steps(("a",), {"a": [(0.0, math.nan)]})


def test_sine_and_its_derivatives():
    ref = sine(("a", "b"), {"a": {"amplitude": 2.0, "frequency": 0.5, "phase": 0.3, "offset": 1.0}})
    assert ref.span == (3.0, 0.0)
    w = 2 * math.pi * 0.5
    for t in (0.0, 0.7, 2.2):
        fr, _ = _at(ref, t)
        assert fr[F_R, 0] == pytest.approx(1.0 + 2.0 * math.sin(w * t + 0.3), rel=1e-13)
        assert fr[F_RD, 0] == pytest.approx(2.0 * w * math.cos(w * t + 0.3), rel=1e-13)
        assert fr[F_RDD, 0] == pytest.approx(-2.0 * w * w * math.sin(w * t + 0.3), rel=1e-13)
        np.testing.assert_array_equal(fr[:, 1][[F_R, F_RD, F_RDD]], 0.0)


def test_sine_defaults_are_zero_frequency_and_phase():
    ref = sine(("a",), {"a": {"amplitude": 2.0, "offset": 0.5}})
    for t in (0.0, 0.3, 1.7):
        fr, _ = _at(ref, t)
        np.testing.assert_array_equal(fr[[F_R, F_RD, F_RDD], 0], [0.5, 0.0, 0.0])


def test_recorded_is_held_and_keeps_its_last_sample():
    samples = np.array([[1.0, -1.0], [2.0, -2.0], [4.0, -4.0]])
    ref = recorded(("a", "b"), samples, 0.5)
    assert ref.span == (4.0, 4.0)
    for t, k in [(0.0, 0), (0.49, 0), (0.5 - 1e-10, 1), (0.9, 1), (1.0, 2), (1.5, 2), (7.0, 2), (-1.0, 0)]:
        fr, _ = _at(ref, t)
        np.testing.assert_array_equal(fr[F_R], samples[k])
        np.testing.assert_array_equal(fr[F_RD], 0.0)
        np.testing.assert_array_equal(fr[F_RDD], 0.0)
    with pytest.raises(ValueError, match=r"^reference samples: 2 columns for 1 outputs$"):
        recorded(("a",), samples, 0.5)
    with pytest.raises(ValueError, match=r"^reference dt=0\.0: must be > 0$"):
        recorded(("a", "b"), samples, 0.0)
    with pytest.raises(ValueError, match="NaN or infinite"):
        recorded(("a",), [1.0, math.inf], 0.5)


def _chirp_value(t, f0, f1, dur, amp, ph):
    if t <= dur:
        return amp * math.sin(2 * math.pi * (f0 * t + (f1 - f0) * t * t / (2 * dur)) + ph)
    return amp * math.sin(2 * math.pi * (f0 * dur + (f1 - f0) * dur / 2 + f1 * (t - dur)) + ph)


def test_chirps_start_at_t0_and_hold_f1_after_their_duration():
    c = {"f0": 0.2, "f1": 1.0, "duration": 2.0, "amplitude": 1.5, "phase": 0.1, "t0": 0.5}
    ref = chirps(("a", "b"), {"a": c})
    assert ref.span == (1.5, 0.0)
    fr, _ = _at(ref, 0.49)
    np.testing.assert_array_equal(fr[[F_R, F_RD, F_RDD], 0], 0.0)
    d = 1e-5
    for t in (0.5, 1.3, 2.4, 3.7):  # before and after the sweep's end at t0 + 2
        tau = t - 0.5
        want = _chirp_value(tau, 0.2, 1.0, 2.0, 1.5, 0.1)
        fr, _ = _at(ref, t)
        assert fr[F_R, 0] == pytest.approx(want, rel=1e-12, abs=1e-14)
        if abs(tau - 2.0) > 2 * d:
            rate = (_chirp_value(tau + d, 0.2, 1.0, 2.0, 1.5, 0.1) - _chirp_value(tau - d, 0.2, 1.0, 2.0, 1.5, 0.1)) / (
                2 * d
            )
            acc = (
                _chirp_value(tau + d, 0.2, 1.0, 2.0, 1.5, 0.1)
                - 2 * want
                + _chirp_value(tau - d, 0.2, 1.0, 2.0, 1.5, 0.1)
            ) / (d * d)
            assert fr[F_RD, 0] == pytest.approx(rate, rel=1e-6, abs=1e-7)
            assert fr[F_RDD, 0] == pytest.approx(acc, rel=1e-3, abs=1e-3)
        np.testing.assert_array_equal(fr[[F_R, F_RD, F_RDD], 1], 0.0)
    with pytest.raises(ValueError, match=r"^reference chirp: duration=0\.0: must be > 0$"):
        chirps(("a",), {"a": {"duration": 0.0}})
    assert chirps(("a",), {"a": {"amplitude": 1.0}}).params[3] == 1.0  # default duration 1 s


def test_a_first_order_reference_model():
    a, ts = 2.0, 0.1
    ref = reference_model(("r",), [[-a]], [[a]], [[1.0]], [[(0.0, 1.0)]], ts)
    s = ref.state0.copy()
    for k in range(12):
        fr, s = _at(ref, k * ts, s=s, ny=1)
        t = k * ts
        r = 1 - math.exp(-a * t)
        assert fr[F_R, 0] == pytest.approx(r, rel=1e-12, abs=1e-15)
        assert fr[F_RD, 0] == pytest.approx(a * math.exp(-a * t), rel=1e-12)
        assert fr[F_RDD, 0] == pytest.approx(-a * a * math.exp(-a * t), rel=1e-12)


def test_a_reference_model_from_its_initial_state_with_two_commands():
    """x' = -x + c0 - c1, r = (2 x, x): from x0 = 1 with c0 = 1 from 0.3 s, c1 = 0."""
    ts = 0.1
    ref = reference_model(("r1", "r2"), [[-1.0]], [[1.0, -1.0]], [[2.0], [1.0]], [[(0.3, 1.0)], 0.0], ts, x0=[1.0])
    s = ref.state0.copy()
    for k in range(10):
        fr, s = _at(ref, k * ts, s=s, ny=2)
        t = k * ts
        x = math.exp(-t) if t < 0.3 - 1e-9 else 1 + (math.exp(-0.3) - 1) * math.exp(-(t - 0.3))
        assert fr[F_R, 0] == pytest.approx(2 * x, rel=1e-12)
        assert fr[F_R, 1] == pytest.approx(x, rel=1e-12)
    with pytest.raises(ValueError, match=r"^reference model: 1 command\(s\) for the 2 column\(s\) of B$"):
        reference_model(("r",), [[-1.0]], [[1.0, 1.0]], [[1.0]], [1.0], ts)
    with pytest.raises(ValueError, match="must be finite"):
        reference_model(("r",), [[math.nan]], [[1.0]], [[1.0]], [1.0], ts)


def test_a_three_state_reference_model_with_two_commands_and_two_outputs():
    """x' = A x + B c with constant c from t = 0 and x0 given: x(t) = e^{At} x0 + A^-1 (e^{At} - I) B c
    (scipy's expm), r = C x, r' = C x', r'' = C A x'."""
    from scipy.linalg import expm

    A = np.array([[-1.0, 0.5, 0.0], [0.2, -2.0, 0.3], [0.0, 0.4, -3.0]])
    B = np.array([[1.0, 0.0], [0.5, -1.0], [0.0, 2.0]])
    C = np.array([[1.0, -0.5, 0.25], [0.0, 2.0, -1.0]])
    c = np.array([1.5, -0.5])
    x0 = np.array([0.2, -0.1, 0.4])
    ts = 0.1
    ref = reference_model(("r1", "r2"), A, B, C, [c[0], c[1]], ts, x0=x0)
    s = ref.state0.copy()
    for k in range(8):
        fr, s = _at(ref, k * ts, s=s, ny=2)
        E = expm(A * k * ts)
        x = E @ x0 + np.linalg.solve(A, (E - np.eye(3)) @ B @ c)
        xd = A @ x + B @ c
        np.testing.assert_allclose(fr[F_R], C @ x, rtol=1e-10, atol=1e-13)
        np.testing.assert_allclose(fr[F_RD], C @ xd, rtol=1e-10, atol=1e-13)
        np.testing.assert_allclose(fr[F_RDD], C @ A @ xd, rtol=1e-10, atol=1e-13)


def _erlang4(t, T):
    u = t / T
    cdf = 1 - math.exp(-u) * (1 + u + u * u / 2 + u**3 / 6)
    pdf = t**3 * math.exp(-u) / (6 * T**4)
    dpdf = math.exp(-u) * (3 * t * t / (6 * T**4) - t**3 / (6 * T**5))
    return cdf, pdf, dpdf


def test_smoothed_steps_is_the_four_lag_step_response():
    ts, T = 0.05, 0.2
    ref = smoothed_steps(("a",), {"a": 1.0}, ts, T)
    s = ref.state0.copy()
    for k in range(30):
        fr, s = _at(ref, k * ts, s=s)
        want = _erlang4(k * ts, T)
        np.testing.assert_allclose(fr[[F_R, F_RD, F_RDD], 0], want, rtol=1e-10, atol=1e-12)


def test_smoothed_steps_whose_first_step_comes_later():
    """No level before 0.3 s (the table's row -1 for six periods), then a unit step."""
    ts, T = 0.05, 0.2
    ref = smoothed_steps(("a",), {"a": [(0.3, 1.0)]}, ts, T)
    s = ref.state0.copy()
    for k in range(30):
        fr, s = _at(ref, k * ts, s=s)
        t = k * ts
        want = _erlang4(t - 0.3, T)[0] if t >= 0.3 - 1e-9 else 0.0
        assert fr[F_R, 0] == pytest.approx(want, rel=1e-9, abs=1e-12)


def test_smoothed_steps_follow_the_measurement_until_control_starts():
    ts, T = 0.05, 0.2
    ref = smoothed_steps(("a", "b"), {"a": [(0.5, 1.0)], "b": 2.0}, ts, T)
    s = ref.state0.copy()
    for k in range(5):  # not active: the smoother sits on the measurements
        fr, s = _at(ref, k * ts, active=False, y=np.array([0.3, -0.4]), s=s)
        np.testing.assert_allclose(fr[F_R], [0.3, -0.4], rtol=1e-13)
    # active from t = 0.25: channel a's level is 0 until 0.5, b's is 2 from the start
    for k in range(5, 40):
        fr, s = _at(ref, k * ts, y=np.array([0.3, -0.4]), s=s)
        t = k * ts
        b = -0.4 + 2.4 * _erlang4(t - 0.25, T)[0]
        a = 0.3 - 0.3 * _erlang4(t - 0.25, T)[0] + (_erlang4(t - 0.5, T)[0] if t >= 0.5 else 0.0)
        assert fr[F_R, 1] == pytest.approx(b, rel=1e-9)
        assert fr[F_R, 0] == pytest.approx(a, rel=1e-9, abs=1e-12)


def test_smoothed_setpoints_read_their_slot():
    ts, T = 0.05, 0.2
    ref = smoothed_setpoints(("a", "b"), ts, T)
    s = ref.state0.copy()
    s[setpoint_slot(2, 1)] = 3.0  # b's rough set point; a's stays 0
    assert setpoint_slot(2, 1) == 4 * 2 + 6 + 1
    for k in range(20):
        fr, s = _at(ref, k * ts, s=s)
        np.testing.assert_allclose(fr[F_R], [0.0, 3.0 * _erlang4(k * ts, T)[0]], rtol=1e-10, atol=1e-13)


def test_smoothed_start_table_reads_its_rows_once_control_starts():
    ts = 0.1
    table = np.array([[1.0, 0.1, 0.01], [2.0, 0.2, 0.02], [3.0, 0.3, 0.03]])
    ref = smoothed_start_table(("a",), table, ts)
    s = ref.state0.copy()
    fr, s = _at(ref, 0.0, active=False, y=0.7, s=s)
    assert fr[F_R, 0] == pytest.approx(0.7, rel=1e-13)
    for k, row in [(1, 1), (2, 2), (5, 2), (0, 0)]:
        fr, s = _at(ref, k * ts, s=s)
        np.testing.assert_array_equal(fr[[F_R, F_RD, F_RDD], 0], table[row])
    with pytest.raises(ValueError, match=r"need \(periods >= 1, 3\)"):
        smoothed_start_table(("a",), np.zeros((2, 2)), ts)
    with pytest.raises(ValueError, match="values must be finite"):
        smoothed_start_table(("a",), [[math.nan, 0.0, 0.0]], ts)


def test_smoothed_start_table_of_two_outputs():
    ts = 0.1
    table = np.array([[1.0, 0.1, 0.01, -1.0, -0.1, -0.01], [2.0, 0.2, 0.02, -2.0, -0.2, -0.02]])
    ref = smoothed_start_table(("a", "b"), table, ts)
    s = ref.state0.copy()
    fr, s = _at(ref, 0.0, active=False, y=np.array([0.5, -0.5]), s=s)
    np.testing.assert_allclose(fr[F_R], [0.5, -0.5], rtol=1e-13)
    fr, s = _at(ref, ts, s=s)
    np.testing.assert_array_equal(fr[[F_R, F_RD, F_RDD]].T.ravel(), table[1])


def test_smoothed_start_chirp_s_smoother_is_four_lags_of_0_2_s():
    """Before control the smoother follows a measurement step from 0 to 1 (at the second
    frame): its output is the Erlang-4 step response of T = 0.2 s (the default)."""
    ts = 0.02
    ref = smoothed_start_chirp(("y",), 0.1, 0.5, 4.0, 2.0, ts)
    s = ref.state0.copy()
    _at(ref, 0.0, active=False, y=0.0, s=s)
    for k in range(1, 20):
        fr, s = _at(ref, k * ts, active=False, y=1.0, s=s)
        assert fr[F_R, 0] == pytest.approx(_erlang4((k - 1) * ts, 0.2)[0], rel=1e-9, abs=1e-13)


def test_smoothed_start_chirp_continues_the_smoother_s_phase():
    ts, amp = 0.01, 2.0
    ref = smoothed_start_chirp(("y",), 0.1, 0.5, 4.0, amp, ts)
    s = ref.state0.copy()
    fr, s = _at(ref, 0.0, active=False, y=1.0, s=s)  # the smoother starts at 1.0 and stays
    assert fr[F_R, 0] == pytest.approx(1.0, rel=1e-13)
    ph = math.asin(1.0 / amp)
    for k in range(1, 6):
        t = k * ts  # control from 0.01 s on
        fr, s = _at(ref, t, s=s)
        assert fr[F_R, 0] == pytest.approx(_chirp_value(t - ts, 0.1, 0.5, 4.0, amp, ph), rel=1e-12)
    # a start below zero: the phase asin(-0.75)
    s = ref.state0.copy()
    _at(ref, 0.0, active=False, y=-1.5, s=s)
    fr, s = _at(ref, ts, s=s)
    assert fr[F_R, 0] == pytest.approx(amp * math.sin(math.asin(-0.75)), rel=1e-12)
    for kw, msg in [({"amplitude": -1.0}, "both must be > 0"), ({"f0": math.inf}, r"chirp f0=inf: must be finite")]:
        args = {"f0": 0.1, "f1": 0.5, "duration": 4.0, "amplitude": amp, **kw}
        with pytest.raises(ValueError, match=msg):
            smoothed_start_chirp(("y",), Ts=ts, **args)
    with pytest.raises(ValueError, match="one output, not 2"):
        smoothed_start_chirp(("a", "b"), 0.1, 0.5, 4.0, amp, ts)
