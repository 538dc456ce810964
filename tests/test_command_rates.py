"""The general engine's command-rate channels (``SystemPlant.input_rates``) and the
references that start from the flagship's smoother, against exact solutions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.core.kernel import kernel
from looplab.engine.frame import F_R, F_RD, F_RDD, F_Y, N_FRAME
from looplab.engine.mimo import simulate_system
from looplab.engine.references import recorded, smoothed_start_chirp, smoothed_start_table
from looplab.engine.system import Run, SystemController, SystemPlant
from looplab.signals.reference import smoother_matrices


@kernel
def rate_integrator(x, uc, w, p, dx):
    """x' = the rate of the delayed command: x(t) telescopes to the held command."""
    dx[0] = uc[1]


@kernel
def state_output(x, uc, p, y):
    y[0] = x[0]


@kernel
def follow_reference(s, p, frame, u):
    u[0] = frame[F_R, 0]


@pytest.mark.parametrize("q", [0, 2])
def test_the_rate_channel_is_the_held_commands_backward_difference(q):
    """The command of period j is the recorded reference r_j; through a dead time of q whole
    periods the rate channel over period k is (r_{k-q} - r_{k-q-1}) / Ts, so its integral at
    k Ts is r_{k-1-q} exactly (RK4 is exact on a constant slope; r before the first is 0)."""
    ts, n = 0.1, 30
    r = np.random.default_rng(3).normal(size=n)
    plant = SystemPlant(
        rate_integrator,
        state_output,
        np.zeros(1),
        np.zeros(1),
        states=("x",),
        inputs=("u",),
        outputs=("y",),
        channels=((0, q * ts),),
        input_rates=True,
    )
    ctrl = SystemController(follow_reference, np.zeros(1), np.zeros(1), ts)
    res = simulate_system(plant, ctrl, recorded(("y",), r, ts), Run(duration=n * ts, substeps=3), backend="python")
    want = np.array([r[k - 1 - q] if k - 1 - q >= 0 else 0.0 for k in range(n)])
    np.testing.assert_allclose(res["x"], want, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(res["u"], r)


def _frame(y):
    fr = np.zeros((N_FRAME, 1))
    fr[F_Y, 0] = y
    return fr


def test_the_chirp_starts_where_the_smoother_is_and_has_its_derivatives():
    """Before control the smoother follows the measurement (the flagship's start-up); the
    chirp then starts at the smoother's output (its phase asin(s4 / A)), and its derivatives
    are those of its own samples."""
    ts, amp = 0.01, 30.0
    ref = smoothed_start_chirp(("y",), 0.001, 0.57, 120.0, amp, ts)
    s = ref.state0.copy()
    fr = _frame(0.0)
    for k in range(50):  # a measurement ramp during the start-up
        fr[F_Y, 0] = 0.2 * k
        ref.kernel(s, ref.params, k * ts, False, fr)
    s4 = s[3]
    assert 0.0 < s4 < 10.0  # the smoother lags the ramp
    t0 = 50 * ts
    vals = []
    for t in (t0, t0 + 1.0 - 1e-5, t0 + 1.0, t0 + 1.0 + 1e-5):
        ref.kernel(s, ref.params, t, True, fr)
        vals.append(fr[F_R:, 0].copy())
    assert vals[0][0] == pytest.approx(s4, rel=1e-12)
    assert vals[0][1] == pytest.approx(2 * math.pi * 0.001 * math.sqrt(amp * amp - s4 * s4), rel=1e-9)
    assert (vals[3][0] - vals[1][0]) / 2e-5 == pytest.approx(vals[2][1], rel=1e-6)
    assert (vals[3][1] - vals[1][1]) / 2e-5 == pytest.approx(vals[2][2], rel=1e-5)


def test_the_table_holds_after_its_end_and_the_start_up_is_the_smoother():
    ts = 0.02
    tab = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])
    ref = smoothed_start_table(("y",), tab, ts)
    s = ref.state0.copy()
    fr = _frame(2.0)
    ref.kernel(s, ref.params, 0.0, False, fr)  # the first measurement starts the smoother at it
    assert fr[F_R, 0] == 2.0 and fr[F_RD, 0] == 0.0 and fr[F_RDD, 0] == 0.0
    fr[F_Y, 0] = 3.0
    ref.kernel(s, ref.params, ts, False, fr)
    phi, gam = smoother_matrices(ts, 0.2)
    s1 = phi @ np.full(4, 2.0) + gam * 2.0  # held at the measurement 2.0 over the period
    assert fr[F_R, 0] == pytest.approx(s1[3], rel=1e-15)
    for k, row in ((0, tab[0]), (1, tab[1]), (7, tab[1])):
        ref.kernel(s, ref.params, k * ts, True, fr)
        np.testing.assert_array_equal(fr[F_R:, 0], row)
    with pytest.raises(ValueError, match="need \\(periods >= 1, 3\\)"):
        smoothed_start_table(("y",), np.zeros((3, 2)), ts)
