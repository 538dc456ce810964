"""A linear plant's default frequency grid, its Padé form with some dead times zero, and its
exact sampling with a direct feedthrough and fractional or whole dead times.

References: the grid's documented rule (500 points, log-spaced from a hundredth of the
slowest pole or dead-time corner 1/d to 100 times the fastest, or to pi/dt for a discrete
plant; 0.01..100 when there is neither); python-control's ``pade`` for the rational form; and,
for the sampled plant, the step response worked by hand: ``x' = -a x + b u(t - d)``,
``y = x + D u(t - d)`` answers a unit step at t = 0 with
``y(t) = D + (b/a)(1 - e^{-a (t - d)})`` for ``t >= d`` (0 before).
"""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

from looplab.engine.linearize import LinearPlant


def _lp(A, B, C, D, src, delay, output_delay=None, dt=0.0, inputs=None, outputs=None):
    A, B, C, D = (np.atleast_2d(np.asarray(m, float)) for m in (A, B, C, D))
    ny = C.shape[0]
    inputs = inputs or tuple(f"u{j}" for j in range(max(src) + 1))
    outputs = outputs or tuple(f"y{i}" for i in range(ny))
    return LinearPlant(
        A=A,
        B=B,
        C=C,
        D=D,
        src=tuple(src),
        delay=tuple(delay),
        output_delay=tuple(output_delay or (0.0,) * ny),
        x0=np.zeros(A.shape[0]),
        u0=np.zeros(len(inputs)),
        y0=np.zeros(ny),
        inputs=inputs,
        outputs=outputs,
        states=tuple(f"x{i}" for i in range(A.shape[0])),
        dt=dt,
    )


def _ends(lp):
    w = np.asarray(lp.frd().omega)
    return len(w), w.min(), w.max()


def test_grid_spans_poles_and_dead_time_corners():
    # poles 0 (an integrator: no corner), -0.5, -50; channel dead times 0 and 0.004 s (corner 250)
    lp = _lp(
        np.diag([0.0, -0.5, -50.0]),
        [[1.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
        [[1.0, 1.0, 1.0]],
        [[0.0, 0.0]],
        (0, 1),
        (0.0, 0.004),
    )
    n, lo, hi = _ends(lp)
    assert n == 500
    assert lo == pytest.approx(0.5 / 100.0, rel=1e-12)
    assert hi == pytest.approx(100.0 * 250.0, rel=1e-12)


def test_grid_reaches_down_to_a_slow_dead_time_corner():
    # pole -2, output dead time 10 s (corner 0.1): from 0.001 to 200
    lp = _lp([[-2.0]], [[2.0]], [[1.0]], [[0.0]], (0,), (0.0,), output_delay=(10.0,))
    n, lo, hi = _ends(lp)
    assert (n, lo, hi) == (500, pytest.approx(1e-3, rel=1e-12), pytest.approx(200.0, rel=1e-12))


def test_grid_without_poles_or_dead_times_is_two_decades_around_one():
    lp = _lp([[0.0]], [[1.0]], [[1.0]], [[0.0]], (0,), (0.0,))
    assert _ends(lp) == (500, pytest.approx(0.01, rel=1e-12), pytest.approx(100.0, rel=1e-12))


def test_grid_of_a_discrete_plant_ends_at_the_nyquist_frequency():
    lp = _lp([[0.8]], [[0.5]], [[1.0]], [[0.0]], (0,), (0.0,), dt=0.1)
    assert _ends(lp) == (500, pytest.approx(0.01, rel=1e-12), pytest.approx(math.pi / 0.1, rel=1e-12))


def _eval(num, den, s):
    return np.polyval(num, s) / np.polyval(den, s)


def test_pade_keeps_the_undelayed_channel_and_output_exact():
    """y = 2/(s+1) u0(t - 0.5) + 1/(2s+1) u1: only u0's dead time becomes a Padé block."""
    lp = _lp(np.diag([-1.0, -0.5]), [[2.0, 0.0], [0.0, 0.5]], [[1.0, 1.0]], [[0.0, 0.0]], (0, 1), (0.5, 0.0))
    sys = lp.pade(3)
    assert sys.ninputs == 2 and sys.noutputs == 1
    pn, pd = ct.pade(0.5, 3)
    for w in (0.1, 1.0, 3.0):
        s = 1j * w
        got = np.asarray(sys(s)).reshape(1, 2)
        assert got[0, 0] == pytest.approx(2.0 / (s + 1.0) * _eval(pn, pd, s), rel=1e-10)
        assert got[0, 1] == pytest.approx(1.0 / (2.0 * s + 1.0), rel=1e-10)


def test_pade_order_must_be_a_whole_number_of_at_least_one():
    lp = _lp([[-1.0]], [[1.0]], [[1.0]], [[0.0]], (0,), (0.2,))
    assert lp.pade(1).nstates == 2
    for bad in (0, -1, 2.0):
        with pytest.raises(ValueError, match=r"^order=.*: a whole number >= 1$"):
            lp.pade(bad)


A_, B_, D_ = 2.0, 3.0, 0.5
TS = 0.1


def _step_response(sys, n):
    Ad, Bd, Cd, Dd = (np.asarray(m) for m in (sys.A, sys.B, sys.C, sys.D))
    x = np.zeros(Ad.shape[0])
    out = []
    for _ in range(n):
        out.append(Cd @ x + Dd[:, 0])
        x = Ad @ x + Bd[:, 0]
    return np.array(out)  # (n, ny)


def _hand(d, k):
    t = k * TS
    if t < d - 1e-12:
        return 0.0
    return D_ + B_ / A_ * (1.0 - math.exp(-A_ * (t - d)))


@pytest.mark.parametrize(("d", "held"), [(0.0, 0), (0.2, 2), (0.15, 2), (0.05, 1)])
def test_sampled_step_with_feedthrough_and_dead_time(d, held):
    """y_k = y(k Ts) of the hand solution; a dead time of m whole periods keeps m past
    commands as states, a fractional one m + 1 (m = floor(d / Ts))."""
    lp = _lp([[-A_]], [[B_]], [[1.0]], [[D_]], (0,), (d,))
    sys = lp.discretize(TS)
    assert sys.nstates == 1 + held
    y = _step_response(sys, 12)[:, 0]
    np.testing.assert_allclose(y, [_hand(d, k) for k in range(12)], rtol=1e-12, atol=1e-13)


def test_whole_period_dead_time_with_rounding_keeps_whole_periods():
    """0.9 s at Ts = 0.3 s is 3 periods (0.9 - 3 x 0.3 = 1.1e-16 in floating point)."""
    lp = _lp([[-A_]], [[B_]], [[1.0]], [[D_]], (0,), (0.9,))
    sys = lp.discretize(0.3)
    assert sys.nstates == 1 + 3
    Ad, Bd, Cd, Dd = (np.asarray(m) for m in (sys.A, sys.B, sys.C, sys.D))
    x, y = np.zeros(4), []
    for _ in range(6):
        y.append((Cd @ x + Dd[:, 0])[0])
        x = Ad @ x + Bd[:, 0]
    ref = [0.0, 0.0, 0.0] + [D_ + B_ / A_ * (1.0 - math.exp(-A_ * (k - 3) * 0.3)) for k in range(3, 6)]
    np.testing.assert_allclose(y, ref, rtol=1e-12, atol=1e-13)


def test_sampled_outputs_one_delayed_one_not():
    """Two outputs of the same lag, the second one period late: y1_k = y0_{k-1}."""
    lp = _lp([[-A_]], [[B_]], [[1.0], [1.0]], [[D_], [D_]], (0,), (0.0,), output_delay=(0.0, TS))
    y = _step_response(lp.discretize(TS), 8)
    np.testing.assert_allclose(y[:, 0], [_hand(0.0, k) for k in range(8)], rtol=1e-12)
    np.testing.assert_allclose(y[:, 1], [0.0] + [_hand(0.0, k) for k in range(7)], rtol=1e-12, atol=1e-13)
