"""signals/reference.py: the rough schedule, the knob stream, the chirp and the smoother's
refusals, against values worked by hand.

The linear chirp ``A sin(2 pi (f0 t + (f1 - f0) t^2 / (2 D)) + phase)`` has the rate
``A w cos`` and the acceleration ``A (w' cos - w^2 sin)`` with ``w = 2 pi (f0 + (f1 - f0) t / D)``;
after ``D`` the frequency stays ``f1`` and the phase goes on from ``2 pi (f0 + f1) D / 2``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.signals.reference import Chirp, chirp, knob_stream, schedule, smoother_matrices


def test_schedule_holds_each_level_from_its_start():
    steps = ((1.0, 5.0), (2.0, -3.0), (4.0, 0.5))
    t = [0.0, 0.99, 1.0, 1.5, 2.0, 3.99, 4.0, 100.0]
    np.testing.assert_array_equal(schedule(t, steps), [5.0, 5.0, 5.0, 5.0, -3.0, -3.0, 0.5, 0.5])
    with pytest.raises(ValueError, match=r"^schedule: start times must increase$"):
        schedule(t, ((0.0, 1.0), (0.0, 2.0)))
    with pytest.raises(ValueError, match="must increase"):
        schedule(t, ((1.0, 1.0), (0.5, 2.0)))


def test_knob_stream_adds_its_clicks_from_their_times():
    t = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
    r = knob_stream(t, [(0.5, 3), (1.5, -1)], step_deg=2.0)
    np.testing.assert_array_equal(r, [0.0, 6.0, 6.0, 4.0, 4.0])
    np.testing.assert_array_equal(knob_stream(t, [(1.0, 2)]), [0.0, 0.0, 4.0, 4.0, 4.0])  # 2 deg a click
    with pytest.raises(ValueError, match=r"^knob clicks=0\.5: must be whole detents$"):
        knob_stream(t, [(0.0, 0.5)])


@pytest.mark.parametrize(("Ts", "T"), [(0.0, 0.2), (0.01, 0.0), (-0.01, 0.2), (0.01, -1.0)])
def test_the_smoother_needs_positive_periods(Ts, T):
    with pytest.raises(ValueError, match=r"^smoother: T=.* and Ts=.* must be > 0$"):
        smoother_matrices(Ts, T)


def test_smoother_matrices_are_the_four_lag_chain():
    """Phi = e^{A Ts} of four lags 1/(T s + 1) in series: lower triangular Toeplitz with
    e^{-u} u^k / k! (u = Ts / T); Gam the Erlang distributions 1 - e^{-u} sum_{j<=k} u^j / j!."""
    Ts, T = 0.05, 0.2
    u = Ts / T
    e = math.exp(-u)
    phi, gam = smoother_matrices(Ts, T)
    for i in range(4):
        for j in range(4):
            k = i - j
            want = e * u**k / math.factorial(k) if k >= 0 else 0.0
            assert phi[i, j] == pytest.approx(want, rel=1e-12, abs=1e-16)
        assert gam[i] == pytest.approx(1 - e * sum(u**j / math.factorial(j) for j in range(i + 1)), rel=1e-12)
    phi[0, 0] = 9.0  # a copy: the memoised matrices stay as they were
    assert smoother_matrices(Ts, T)[0][0, 0] == pytest.approx(e, rel=1e-12)


F0, F1, D, A, PH = 0.2, 1.0, 2.0, 1.5, 0.3


@pytest.mark.parametrize("t", [0.0, 0.7, 2.0])
def test_chirp_during_the_sweep(t):
    k = (F1 - F0) / D
    ph = 2 * math.pi * (F0 * t + 0.5 * k * t * t) + PH
    w = 2 * math.pi * (F0 + k * t)
    a, d, dd = chirp(t, F0, F1, D, A, PH)
    assert (a, d, dd) == pytest.approx(
        (A * math.sin(ph), A * w * math.cos(ph), A * (2 * math.pi * k * math.cos(ph) - w * w * math.sin(ph))), rel=1e-12
    )


@pytest.mark.parametrize("t", [2.5, 7.25])
def test_chirp_after_the_sweep_holds_f1(t):
    ph = 2 * math.pi * ((F0 + F1) * D / 2 + F1 * (t - D)) + PH
    w = 2 * math.pi * F1
    a, d, dd = chirp(t, F0, F1, D, A, PH)
    assert (a, d, dd) == pytest.approx((A * math.sin(ph), A * w * math.cos(ph), -A * w * w * math.sin(ph)), rel=1e-12)


def test_the_chirp_is_continuous_at_the_end_of_its_sweep():
    before = chirp(D - 1e-9, F0, F1, D, A, PH)
    after = chirp(D + 1e-9, F0, F1, D, A, PH)
    assert before[0] == pytest.approx(after[0], abs=1e-7)
    assert before[1] == pytest.approx(after[1], abs=1e-6)


def test_chirp_record_frequency_and_refusals():
    c = Chirp(f0=0.1, f1=0.5, duration=4.0, amplitude=2.0)
    np.testing.assert_allclose(c.frequency([0.0, 2.0, 4.0, 9.0]), [0.1, 0.3, 0.5, 0.5], rtol=1e-12)
    assert Chirp() == Chirp(0.001, 0.57, 120.0, 30.0)
    Chirp(f0=0.0)  # a sweep may start at 0 Hz
    for kw in ({"f0": -0.1}, {"f1": 0.0}, {"duration": 0.0}, {"amplitude": 0.0}):
        with pytest.raises(ValueError, match=r"^chirp: need f0 >= 0, f1 > 0, duration > 0, amplitude > 0, got Chirp"):
            Chirp(**kw)
