"""Metrics on hand-computed signals, and the engine's streamed metrics vs the post-hoc ones."""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.analysis import metrics as M
from looplab.engine.result import siso_metrics
from looplab.plants.birotor.setup import BirotorScenario, simulate

T = np.arange(0.0, 2.0, 0.5)  # 0, 0.5, 1, 1.5 (rectangle rule, dt = 0.5)
E = np.array([1.0, -2.0, 3.0, -4.0])


def test_iae_ise_itae_by_hand():
    assert M.iae(T, E) == pytest.approx(0.5 * (1 + 2 + 3 + 4))
    assert M.ise(T, E) == pytest.approx(0.5 * (1 + 4 + 9 + 16))
    assert M.itae(T, E) == pytest.approx(0.5 * (0 * 1 + 0.5 * 2 + 1.0 * 3 + 1.5 * 4))
    assert M.max_abs(T, E) == 4.0


def test_window_is_half_open():
    # [0.5, 1.5): the samples at 0.5 and 1.0 only
    assert M.iae(T, E, 0.5, 1.5) == pytest.approx(0.5 * (2 + 3))
    assert M.itae(T, E, 0.5, 1.5) == pytest.approx(0.5 * (0 * 2 + 0.5 * 3))
    assert M.max_abs(T, E, 0.5, 1.5) == 3.0


def test_iae_of_a_sine_converges_to_the_integral():
    t = np.arange(0.0, 10.0, 1e-3)
    # |sin| over 5 periods of 2 s: 5 * 2 * (2/pi)
    assert M.iae(t, np.sin(math.pi * t)) == pytest.approx(20 / math.pi, rel=1e-5)
    assert M.ise(t, np.sin(math.pi * t)) == pytest.approx(5.0, rel=1e-5)


def test_effort_metrics_by_hand():
    u = np.array([0.0, 1.0, 1.0, -1.0, 0.5])
    assert M.total_variation(u) == pytest.approx(1 + 0 + 2 + 1.5)
    assert M.saturated_fraction(u, -1.0, 1.0) == pytest.approx(3 / 5)


def test_recovery_time():
    t = np.arange(0.0, 10.0, 1.0)
    e = np.array([0, 0, 5, 4, 3, 0.5, 2, 0.5, 0.1, 0])
    assert M.recovery_time(t, e, t_event=2.0, threshold=1.0) == 5.0  # last above at 6 s -> under from 7 s
    assert M.recovery_time(t, e, t_event=2.0, threshold=10.0) == 0.0
    assert M.recovery_time(t, np.full(10, 5.0), t_event=2.0, threshold=1.0) == math.inf
    with pytest.raises(ValueError, match="threshold"):
        M.recovery_time(t, e, 2.0, 0.0)


def test_band_errors():
    t = np.arange(6.0)
    e = np.array([1.0, -1.0, 2.0, 2.0, 0.0, 0.0])
    f = np.array([0.1, 0.1, 0.3, 0.3, 0.9, 0.9])
    b = M.band_errors(t, e, f, [(0.0, 0.2), (0.2, 0.4), (1.0, 2.0)])
    assert b[0]["rms_error"] == pytest.approx(1.0) and b[0]["n"] == 2
    assert b[1]["max_abs_error"] == 2.0
    assert b[2]["n"] == 0 and b[2]["rms_error"] is None


def test_bad_signals_are_refused():
    with pytest.raises(ValueError):
        M.iae([0.0, 1.0], [1.0, 2.0, 3.0])


@pytest.mark.parametrize("controller", ["ctc", "pid-ff"])
def test_streamed_metrics_equal_post_hoc(controller):
    s = BirotorScenario(controller=controller, duration=25.0, metric_window=(5.0, 25.0))
    r = simulate(s, seed=1, backend="numba")
    assert r.status == "ok"
    t, e = r.time, r["alpha_ref"] - r["alpha"]
    m = siso_metrics(r.metrics)
    assert m["iae"] == pytest.approx(M.iae(t, e, 5.0, 25.0), rel=1e-12)
    assert m["ise"] == pytest.approx(M.ise(t, e, 5.0, 25.0), rel=1e-12)
    assert m["itae"] == pytest.approx(M.itae(t, e, 5.0, 25.0), rel=1e-12)
    assert m["max_abs_error"] == pytest.approx(M.max_abs(t, e, 5.0, 25.0), rel=1e-12)
    active = t >= s.t_control - 1e-9
    u = r["u"][active]
    assert m["total_variation_u"] == pytest.approx(M.total_variation(u), rel=1e-12)
    assert m["saturated_fraction"] == pytest.approx(M.saturated_fraction(u, -s.plant.u_max, s.plant.u_max))
    assert m["iae"] > 1.0  # a real signal, not zeros
