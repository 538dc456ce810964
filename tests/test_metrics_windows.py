"""analysis.metrics' windows, edges and refusals, on signals worked by hand (rectangle rule)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.analysis import metrics as M

T = np.arange(0.0, 5.0, 0.5)  # 0, 0.5, ..., 4.5
E = np.array([1.0, -2.0, 3.0, -4.0, 5.0, -6.0, 7.0, -8.0, 9.0, -10.0])


def test_window_edges_on_sampled_times():
    # [1.0, 2.5): samples at 1.0, 1.5, 2.0 (times built by arange: 1.5 may be 1.5 +- 1 ulp)
    assert M.iae(T, E, 1.0, 2.5) == pytest.approx(0.5 * (3 + 4 + 5), rel=1e-12)
    assert M.ise(T, E, 1.0, 2.5) == pytest.approx(0.5 * (9 + 16 + 25), rel=1e-12)
    assert M.ise(T, E, 1.0) == pytest.approx(0.5 * sum(v * v for v in E[2:]), rel=1e-12)
    assert M.ise(T, E, None, 1.0) == pytest.approx(0.5 * (1 + 4), rel=1e-12)
    assert M.max_abs(T, E, 1.0, 2.5) == 5.0
    assert M.max_abs(T, E, None, 1.0) == 2.0
    # a window start a hair after a sample (1e-10, rounding) still takes it; 0.1 later does not
    assert M.iae(T, E, 1.0 + 1e-10, 2.5) == pytest.approx(0.5 * 12, rel=1e-12)
    assert M.iae(T, E, 1.1, 2.5) == pytest.approx(0.5 * 9, rel=1e-12)
    assert M.iae(T, E, 1.0, 2.5 + 1e-10) == pytest.approx(0.5 * 12, rel=1e-12)
    assert M.iae(T, E, 1.0, 2.6) == pytest.approx(0.5 * 18, rel=1e-12)
    # an integer-spaced grid: a window start half a period later drops the first sample
    t = np.arange(10.0)
    e = np.ones(10)
    assert M.iae(t, e, 2.5, 6.0) == pytest.approx(3.0, rel=1e-12)  # samples 3, 4, 5
    assert M.iae(t, e, 2.0, 5.5) == pytest.approx(4.0, rel=1e-12)  # samples 2, 3, 4, 5


def test_itae_counts_time_from_the_window_start():
    # from t0 = 1.0: (0 * 3 + 0.5 * 4 + 1.0 * 5) * 0.5
    assert M.itae(T, E, 1.0, 2.5) == pytest.approx(0.5 * (0.5 * 4 + 1.0 * 5), rel=1e-12)
    # t0 between samples: time still counted from t0 (the first sample at 1.5 weighs 0.25)
    assert M.itae(T, E, 1.25, 2.5) == pytest.approx(0.5 * (0.25 * 4 + 0.75 * 5), rel=1e-12)
    # no t0: from the first sample; a grid that does not start at 0
    t = np.array([3.0, 3.5, 4.0])
    assert M.itae(t, np.array([1.0, 2.0, 3.0])) == pytest.approx(0.5 * (0.5 * 2 + 1.0 * 3), rel=1e-12)
    # t0 = 0 given explicitly on that grid: (t - 0)
    assert M.itae(t, np.array([1.0, 2.0, 3.0]), 0.0) == pytest.approx(0.5 * (3 + 7 + 12), rel=1e-12)
    assert M.itae(T, E, 10.0) == 0.0  # empty window


def test_empty_windows_and_effort_edges():
    assert M.max_abs(T, E, 10.0) == 0.0
    assert M.iae(T, E, 10.0) == 0.0
    assert M.saturated_fraction([], -1.0, 1.0) == 0.0
    # a sample exactly at a limit counts as saturated; just inside does not
    assert M.saturated_fraction([1.0, -1.0, 0.999, -0.999], -1.0, 1.0) == 0.5
    assert M.saturated_fraction([2.0, 0.0, 0.0, 0.0], -1.0, 1.0) == 0.25
    assert M.total_variation([3.0]) == 0.0
    assert M.total_variation([0.0, -2.0, 1.0]) == 5.0


@pytest.mark.parametrize(
    ("t", "e"), [([0.0], [1.0]), ([[0.0, 1.0]], [[1.0, 2.0]]), ([0.0, 1.0, 2.0], [1.0, 2.0]), ([], [])]
)
def test_bad_signals_are_refused(t, e):
    with pytest.raises(ValueError, match="metrics"):
        M.iae(t, e)


def test_recovery_time_in_a_window():
    t = np.arange(0.0, 10.0, 1.0)
    e = np.array([9, 0, 5, 4, 3, 0.5, 2, 0.5, 0.1, 9])
    # the spike at 9 s is outside [2, 9): recovered at 7 s
    assert M.recovery_time(t, e, t_event=2.0, threshold=1.0, t_end=9.0) == 5.0
    # without the end, the last sample is above: not recovered
    assert M.recovery_time(t, e, t_event=2.0, threshold=1.0) == math.inf
    # the event's own sample counts (|e| = 5 at 2 s), the one before it does not
    assert M.recovery_time(t, e, t_event=2.0, threshold=4.5, t_end=9.0) == 1.0
    assert M.recovery_time(t, e, t_event=1.0, threshold=8.0, t_end=9.0) == 0.0
    # exactly at the threshold is below it
    assert M.recovery_time(t, np.full(10, 2.0), t_event=0.0, threshold=2.0) == 0.0
    for bad in (-1.0, 0.0):
        with pytest.raises(ValueError, match="threshold"):
            M.recovery_time(t, e, 2.0, bad)
    # above until the window's last sample (8 s): not recovered inside [2, 9)
    assert M.recovery_time(t, e, t_event=2.0, threshold=1e-3, t_end=9.0) == math.inf


def test_band_edges_are_half_open():
    t = np.arange(4.0)
    e = np.array([3.0, -4.0, 1.0, 1.0])
    f = np.array([0.2, 0.2, 0.4, 0.4])
    b = M.band_errors(t, e, f, [(0.2, 0.4), (0.4, 0.5)])
    assert b[0] == {"band_hz": [0.2, 0.4], "rms_error": pytest.approx(math.sqrt(12.5)), "max_abs_error": 4.0, "n": 2}
    assert b[1]["n"] == 2 and b[1]["rms_error"] == pytest.approx(1.0)
    assert M.band_errors(t, e, f, []) == []
