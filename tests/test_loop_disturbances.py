"""The general loop's disturbance inputs against integrals worked by hand.

Plant: ``x0' = u + w0``, ``x1' = w1`` under zero commands, so each state is the integral of
its disturbance input. Windows ``(t_on, t_off, value, input)`` add ``value`` on
``[t_on, t_off)``; a sampled signal is held on its grid and its last sample after its end;
white noise of intensity q is a held normal draw per inner step h scaled by sqrt(q / h), so
its integral is sqrt(q h) times a sum of standard normals: proportional to sqrt(q) for
the same seed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.core.kernel import kernel
from looplab.engine.frame import F_R
from looplab.engine.mimo import simulate_system
from looplab.engine.references import recorded
from looplab.engine.system import Disturbances, Run, SystemController, SystemPlant

TS = 0.25


@kernel
def integrate_w(x, uc, w, p, dx):
    dx[0] = uc[0] + w[0]
    dx[1] = w[1]


@kernel
def first_state(x, uc, p, y):
    y[0] = x[0]


@kernel
def apply_reference(s, p, frame, u):
    u[0] = frame[F_R, 0]


PLANT = SystemPlant(
    integrate_w, first_state, np.zeros(1), np.zeros(2), ("x0", "x1"), ("u",), ("y",), disturbances=("d0", "d1")
)
CTRL = SystemController(apply_reference, np.zeros(1), np.zeros(1), TS)


def _run(dist, n=8, substeps=2, seed=0):
    ref = recorded(("y",), np.zeros(n), TS)
    return simulate_system(
        PLANT, CTRL, ref, Run(duration=n * TS, substeps=substeps), dist=dist, seed=seed, backend="python"
    )


def test_windows_add_their_value_on_their_interval():
    dist = Disturbances(windows=((0.25, 0.75, -1.0, "d0"), (0.5, 1.5, 3.0, "d1")))
    res = _run(dist)
    assert res.final_state["x0"] == pytest.approx(-1.0 * 0.5, rel=1e-12)
    assert res.final_state["x1"] == pytest.approx(3.0 * 1.0, rel=1e-12)
    t = res.time
    np.testing.assert_array_equal(res["d1"], np.where((t >= 0.5) & (t < 1.5), 3.0, 0.0))
    np.testing.assert_array_equal(res["d0"], np.where((t >= 0.25) & (t < 0.75), -1.0, 0.0))
    np.testing.assert_allclose(res["x1"], 3.0 * np.clip(t - 0.5, 0.0, 1.0), rtol=1e-12, atol=1e-15)


def test_a_sampled_signal_is_held_and_its_last_sample_kept():
    """d0 = 1 on [0, 0.5), 2 on [0.5, 1), 4 from 1 on (the last of three samples) up to 2.5."""
    sig = np.array([[1.0, 0.0], [2.0, 0.5], [4.0, 0.0]])
    res = _run(Disturbances(signal=sig, signal_dt=0.5), n=10)
    assert res.final_state["x0"] == pytest.approx(1.0 * 0.5 + 2.0 * 0.5 + 4.0 * 1.5, rel=1e-12)
    assert res.final_state["x1"] == pytest.approx(0.5 * 0.5, rel=1e-12)
    np.testing.assert_array_equal(res["d0"], [1.0, 1.0, 2.0, 2.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0])


def test_white_noise_integrates_to_sqrt_q_h_times_a_normal_sum():
    one = _run(Disturbances(noise={"d1": 1.0}), seed=7)
    four = _run(Disturbances(noise={"d1": 4.0}), seed=7)
    x1 = one.final_state["x1"]
    assert x1 != 0.0
    # 16 inner steps of h = 0.125: x1 = sqrt(q h) * (sum of 16 normals), sd sqrt(q T) = sqrt(2)
    assert abs(x1) < 6.0 * math.sqrt(2.0)
    assert four.final_state["x1"] == pytest.approx(2.0 * x1, rel=1e-12)
    assert one.final_state["x0"] == 0.0  # d0 has no noise
    other = _run(Disturbances(noise={"d1": 1.0}), seed=8)
    assert other.final_state["x1"] != x1


def test_is_driven_says_whether_anything_drives_the_lanes():
    """The kernel's rule (lanes stacked: windows (lanes, n, 4), signal (lanes, rows, nw),
    intensities (lanes, nw)): windows, a signal, or any lane's intensity above 0."""
    from looplab.engine.mimo_loop import is_driven

    none_w, none_s = np.zeros((3, 0, 4)), np.zeros((3, 0, 2))
    quiet = np.zeros((3, 2))
    assert not is_driven(none_w, none_s, quiet)
    assert is_driven(np.zeros((3, 1, 4)), none_s, quiet)
    assert is_driven(none_w, np.zeros((3, 5, 2)), quiet)
    noisy = quiet.copy()
    noisy[2, 1] = 0.5  # one lane, one input
    assert is_driven(none_w, none_s, noisy)
