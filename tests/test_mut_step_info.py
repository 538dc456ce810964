"""engine/step_info.py on short hand-made records whose figures are known exactly (the
definitions of the module's docstring, python-control's step_info): each threshold is met
exactly at one sample, so a comparison read with or without equality shows; the steps go
up and down, start away from 0 and at t != 0."""

from __future__ import annotations

import control
import numpy as np
import pytest

from looplab.engine.step_info import declares_start_step, response_steps, step_info, step_segments, step_summary

T = np.array([2.0, 2.5, 3.5, 5.0, 7.0, 9.5, 12.5])


def test_thresholds_met_exactly_at_a_sample():
    # y0 = 1, yf = 3 (df = 2), rise limits 25 % and 75 %: 1.5 and 2.5 (dyadic: exact in binary)
    y = np.array([1.0, 1.5, 2.5, 3.5, 2.5, 3.125, 3.0])
    s = step_info(T, y, setpoint=3.25, band=0.25, rise=(0.25, 0.75))
    assert s["rise_time"] == 3.5 - 2.5  # 1.5 reached at t = 2.5, 2.5 at t = 3.5
    # |d/df - 1| is 0.25 (on the band: outside) at 3.5 (t = 5) and 2.5 (t = 7), 0.0625 at 3.125
    assert s["settling_time"] == 9.5 - 2.0
    assert s["overshoot_pct"] == 25.0
    assert s["undershoot_pct"] == 0.0
    assert (s["peak"], s["peak_time"]) == (3.5, 3.0)
    assert s["steady_state_error"] == 0.25
    assert (s["t_step"], s["from"], s["to"], s["final"], s["settling_band"]) == (2.0, 1.0, 3.25, 3.0, 0.25)


def test_a_step_down_with_undershoot():
    # from 4 down to 2 (df = -2), first against the step up to 4.5 (25 % undershoot), beyond to 1.0 (50 %)
    y = np.array([4.0, 4.5, 3.5, 2.5, 1.0, 2.125, 2.0])
    s = step_info(T, y, setpoint=2.0, band=0.1, rise=(0.25, 0.75))
    assert s["rise_time"] == 5.0 - 3.5  # 3.5 = 4 - 0.25 * 2 at t = 3.5, 2.5 = 4 - 0.75 * 2 at t = 5
    assert s["undershoot_pct"] == 25.0
    assert s["overshoot_pct"] == 50.0
    # |d/df - 1|: 0.0625 at 2.125 (inside), 0.5 at 1.0 (outside): settled from t = 9.5
    assert s["settling_time"] == 9.5 - 2.0
    assert (s["peak"], s["peak_time"]) == (1.0, 5.0)  # the largest |y - y0|
    assert s["steady_state_error"] == 0.0


def test_a_response_that_never_reaches_the_rise_limit_and_no_excursions():
    y = np.array([0.0, 0.05, 0.2, 0.4, 0.6, 0.8, 1.0])
    s = step_info(T, y, 1.0, rise=(0.1, 0.95))
    assert s["rise_time"] == 12.5 - 3.5  # 0.95 only at the last sample
    assert s["overshoot_pct"] == 0.0 and s["undershoot_pct"] == 0.0
    assert s["settling_time"] == 12.5 - 2.0  # 0.8 is 20 % away: only the last sample is inside
    s = step_info(T, y, 1.0, rise=(0.0, 1.0))  # the widest limits allowed
    assert s["rise_time"] == 12.5 - 2.0


def test_a_response_that_settles_from_the_start():
    y = np.array([0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0])
    s = step_info(T, y, 1.0)
    assert s["settling_time"] == 2.5 - 2.0  # only y0 is outside
    assert s["rise_time"] == 0.0


def test_no_step_gives_no_figures():
    for y in (np.full(7, 2.0), np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, np.nan])):
        s = step_info(T, y, 2.5)
        assert s["rise_time"] is s["settling_time"] is s["overshoot_pct"] is s["undershoot_pct"] is None
        assert s["peak"] is s["peak_time"] is None
    assert step_info(T, np.full(7, 2.0), 2.5)["steady_state_error"] == 0.5


def test_python_control_on_a_second_order_step():
    sys = control.tf([2.0], [1, 0.8, 1.0])
    t, y = control.step_response(sys, T=np.linspace(0, 30, 3001))
    ref = control.step_info(y, t, yfinal=float(y[-1]), SettlingTimeThreshold=0.05, RiseTimeLimits=(0.2, 0.8))
    ours = step_info(t, y, 2.0, band=0.05, rise=(0.2, 0.8))
    assert ours["rise_time"] == pytest.approx(ref["RiseTime"], abs=1e-12)
    assert ours["settling_time"] == pytest.approx(ref["SettlingTime"], abs=1e-12)
    assert ours["overshoot_pct"] == pytest.approx(ref["Overshoot"], rel=1e-9)
    assert ours["peak"] == pytest.approx(ref["Peak"], rel=1e-12)
    assert ours["peak_time"] == pytest.approx(ref["PeakTime"], abs=1e-12)


@pytest.mark.parametrize(
    ("t", "y", "kw", "msg"),
    [
        ([0.0, 1.0], [0.0, 1.0, 2.0], {}, r"^step_info: t and y need the same length >= 2, got \(2,\) and \(3,\)$"),
        ([0.0], [1.0], {}, r"^step_info: t and y need the same length >= 2, got \(1,\) and \(1,\)$"),
        ([[0.0, 1.0]], [[0.0, 1.0]], {}, r"^step_info: t and y need the same length >= 2, got \(1, 2\) and \(1, 2\)$"),
        ([0.0, 1.0], [0.0, 1.0], {"band": 0.0}, r"^band=0.0: must be a fraction in \(0, 1\)$"),
        ([0.0, 1.0], [0.0, 1.0], {"band": 1.0}, r"^band=1.0: must be a fraction in \(0, 1\)$"),
        ([0.0, 1.0], [0.0, 1.0], {"rise": (-0.1, 0.9)}, r"^rise=\(-0.1, 0.9\): need 0 <= low < high <= 1$"),
        ([0.0, 1.0], [0.0, 1.0], {"rise": (0.5, 0.5)}, r"^rise=\(0.5, 0.5\): need 0 <= low < high <= 1$"),
        ([0.0, 1.0], [0.0, 1.0], {"rise": (0.1, 1.1)}, r"^rise=\(0.1, 1.1\): need 0 <= low < high <= 1$"),
    ],
)
def test_refusals(t, y, kw, msg):
    with pytest.raises(ValueError, match=msg):
        step_info(t, y, 1.0, **kw)


def test_band_and_rise_limits_just_inside_are_accepted():
    assert step_info([0.0, 1.0], [0.0, 1.0], 1.0, band=0.999)["settling_band"] == 0.999
    assert step_info([0.0, 1.0], [0.0, 1.0], 1.0, band=1e-9)["settling_time"] == 1.0


def test_segments_of_a_reference():
    t = np.arange(10.0)
    r = np.array([0.0, 0.0, 1.0, 1.0, 1.0, 2.0, 3.0, 3.0, 3.0, 3.0])  # a step at 1, a two-sample ramp at 4
    assert step_segments(t, r) == [(1, 4), (4, 10)]
    assert step_segments(t, r, y=np.zeros(10)) == [(1, 4), (4, 10)]  # r[0] == y[0]: no step at the start
    assert step_segments(t, r, y=np.full(10, 0.5)) == [(1, 4), (4, 10)]  # (0, 1) is too short to count
    r2 = np.array([5.0, 5.0, 5.0, 6.0, 6.0, 6.0])
    assert step_segments(t[:6], r2, y=np.zeros(6)) == [(0, 2), (2, 6)]
    assert step_segments([0.0], [1.0]) == [] and step_segments([], []) == []
    # a change at the very first sample starts a segment at 0
    assert step_segments(t[:4], np.array([0.0, 1.0, 1.0, 1.0])) == [(0, 4)]
    # a change at the last sample: the segment is the sample before it and the last one
    assert step_segments(t[:4], np.array([0.0, 0.0, 0.0, 1.0])) == [(2, 4)]
    assert step_segments(t[:4], np.array([0.0, 0.0, 1.0, 1.0])) == [(1, 4)]
    # the start is compared with the reference's first sample, not its last
    r3 = np.array([0.0, 0.0, 0.0, 1.0, 1.0])
    assert step_segments(t[:5], r3, y=np.ones(5)) == [(0, 2), (2, 5)]
    assert step_segments(t[:5], r3, y=np.zeros(5)) == [(2, 5)]


def test_segments_ignore_changes_below_the_relative_tolerance():
    t = np.arange(6.0)
    big = np.array([1e6, 1e6, 1e6 + 1e-4, 1e6 + 1e-4, 1e6 + 1e-4, 1e6 + 1e-4])  # 1e-10 of the scale
    assert step_segments(t, big) == []
    assert step_segments(t, big, rel_tol=1e-11) == [(1, 6)]
    small = np.array([0.0, 0.0, 5e-10, 5e-10, 5e-10, 5e-10])  # scale is 1 below |r| = 1
    assert step_segments(t, small) == []
    assert step_segments(t, small, rel_tol=1e-10) == [(1, 6)]
    assert step_segments(t, np.zeros(6), y=np.full(6, 5e-10)) == []
    assert step_segments(t, np.zeros(6), y=np.full(6, 2e-9)) == [(0, 6)]
    # a change of exactly rel_tol x scale is no step (dyadic numbers: no rounding)
    on = np.array([0.0, 0.0, 0.25, 0.25, 0.25, 0.25])
    assert step_segments(t, on, rel_tol=0.25) == []
    assert step_segments(t, on, rel_tol=0.125) == [(1, 6)]


def test_response_steps_take_the_set_point_at_the_end_of_each_segment():
    t = np.arange(8.0)
    r = np.array([1.0, 1.0, 1.0, 2.0, 2.0, 4.0, 4.0, 4.0])
    y = np.array([0.0, 1.0, 1.0, 1.5, 2.0, 3.0, 4.0, 4.0])
    steps = response_steps(t, y, r)
    assert [(s["t_step"], s["to"], s["from"]) for s in steps] == [(2.0, 2.0, 1.0), (4.0, 4.0, 2.0)]
    assert steps[0] == step_info(t[2:4], y[2:4], 2.0)
    (first, *rest) = response_steps(t, y, r, start_is_step=True)  # r[0] = 1 != y[0] = 0
    assert (first["t_step"], first["to"], first["final"]) == (0.0, 1.0, 1.0) and rest == steps
    assert response_steps(t, y, r, band=0.3)[0]["settling_band"] == 0.3
    assert response_steps(t, y, r, rise=(0.5, 0.6))[1]["rise_time"] == 6.0 - 5.0
    # a reference that moves at the very first sample is starting up: no step unless declared
    r0 = np.array([0.0, 1.0, 1.0, 1.0])
    assert response_steps(t[:4], y[:4], r0) == []
    assert len(response_steps(t[:4], y[:4], r0, start_is_step=True)) == 1


def test_declared_start_steps():
    assert declares_start_step({"y": 1}, "y", 3.0)
    assert declares_start_step({"y": 2.5}, "y", 3.0)
    assert not declares_start_step({"y": 2.5}, "z", 3.0)
    assert not declares_start_step([("y", 1.0)], "y", 0.0)
    assert declares_start_step({"y": [(3.0, 1.0)]}, "y", 3.0)
    assert declares_start_step({"y": [[3.0 + 5e-10, 1.0]]}, "y", 3.0)  # within 1e-9
    assert not declares_start_step({"y": [(3.0 + 2e-9, 1.0)]}, "y", 3.0)
    assert declares_start_step({"y": ((1.0, 1.0), (5.0, 0.0))}, "y", 3.0)
    assert not declares_start_step({"y": []}, "y", 0.0)
    assert not declares_start_step({"y": [1.0, 2.0]}, "y", 0.0)  # not a schedule of (t, level)
    assert not declares_start_step({"y": "1.0"}, "y", 0.0)


def _s(rise, settle, over, under, err, band=0.02):
    return {
        "rise_time": rise,
        "settling_time": settle,
        "overshoot_pct": over,
        "undershoot_pct": under,
        "steady_state_error": err,
        "settling_band": band,
    }


def test_summary_is_the_worst_step():
    steps = [
        _s(1.0, 4.0, 10.0, 0.0, 0.5, 0.05),
        _s(2.0, 3.0, 5.0, 7.0, -0.75, 0.05),
        _s(0.5, 6.0, 0.0, 1.0, 0.25, 0.05),
    ]
    assert step_summary(steps) == {
        "steps": 3,
        "rise_time_max": 2.0,
        "settling_time_max": 6.0,
        "overshoot_pct_max": 10.0,
        "undershoot_pct_max": 7.0,
        "steady_state_error_max": -0.75,  # the largest in size, with its sign
        "settling_band": 0.05,
    }
    s = step_summary([_s(1.0, None, 2.0, 0.0, 0.1), _s(3.0, 2.0, 1.0, 0.0, 0.2)])
    assert s["settling_time_max"] is None and s["rise_time_max"] == 3.0 and s["steady_state_error_max"] == 0.2
    assert step_summary([]) == {"steps": 0}
