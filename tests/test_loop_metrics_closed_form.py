"""The general loop's run metrics, stops and records against sums worked by hand.

The plant is an integrator ``x' = u``, ``y = x``; the controller applies its recorded
reference (``u_k = r_k``, saturated at the plant's limits), so each period's error, command
and state are known: with ``r = 1`` from t = 0, ``x(k Ts) = k Ts`` and ``e_k = 1 - k Ts``.
Metric definitions (SystemResult.metrics): over the window's periods ``t_k`` in [m0, m1),
IAE = sum |e| Ts, ISE = sum e^2 Ts, ITAE = sum (t_k - m0) |e| Ts, the largest |e|; over
every controlled period the IAE ``iae_control``; per input the fraction of controlled
periods whose command was clipped and the total variation sum |u_k - u_{k-1}| after the
first controlled period.
"""

from __future__ import annotations

import numpy as np
import pytest

from looplab.core.kernel import kernel
from looplab.engine.frame import F_R
from looplab.engine.mimo import run_system_batch, simulate_system
from looplab.engine.references import recorded
from looplab.engine.system import Disturbances, Run, Sensors, SystemController, SystemPlant

TS = 0.25


@kernel
def integrator(x, uc, w, p, dx):
    dx[0] = uc[0]


@kernel
def unstable(x, uc, w, p, dx):
    dx[0] = x[0] + uc[0]


@kernel
def first_state(x, uc, p, y):
    y[0] = x[0]


@kernel
def apply_reference(s, p, frame, u):
    u[0] = frame[F_R, 0]


def _plant(deriv=integrator, x0=0.0, **kw):
    return SystemPlant(deriv, first_state, np.zeros(1), np.array([x0]), ("x",), ("u",), ("y",), **kw)


CTRL = SystemController(apply_reference, np.zeros(1), np.zeros(1), TS)


def _run(plant, r, **run):
    r = np.asarray(r, float)
    return simulate_system(plant, CTRL, recorded(("y",), r, TS), Run(**run), backend="python")


def test_window_metrics_of_a_ramp_toward_its_reference():
    res = _run(_plant(), np.ones(8), duration=8 * TS, metric_window=(0.5, 1.5))
    m = res.metrics["outputs"]["y"]
    tk = np.arange(8) * TS
    e = 1.0 - tk
    win = (tk >= 0.5) & (tk < 1.5)  # t = 0.5, 0.75, 1.0, 1.25
    assert m["iae"] == pytest.approx(np.sum(np.abs(e[win])) * TS, rel=1e-12)  # 0.25
    assert m["ise"] == pytest.approx(np.sum(e[win] ** 2) * TS, rel=1e-12)  # 0.09375
    assert m["itae"] == pytest.approx(np.sum((tk[win] - 0.5) * np.abs(e[win])) * TS, rel=1e-12)  # 0.0625
    assert m["max_abs_error"] == 0.5
    assert m["iae_control"] == pytest.approx(np.sum(np.abs(e)) * TS, rel=1e-12)  # 1.0
    assert (m["iae"], m["ise"], m["itae"], m["iae_control"]) == pytest.approx((0.25, 0.09375, 0.0625, 1.0), rel=1e-12)


def test_saturated_fraction_and_total_variation_from_the_second_controlled_period():
    r = [1.0, 3.0, 3.0, 1.0, -1.0, 0.5, 2.5, 0.0]
    res = _run(_plant(u_min=[-0.5], u_max=[2.0]), r, duration=8 * TS, t_control=TS)
    applied = [0.0, 2.0, 2.0, 1.0, -0.5, 0.5, 2.0, 0.0]  # period 0 before control: 0
    np.testing.assert_array_equal(res["u"], applied)
    mi = res.metrics["inputs"]["u"]
    assert mi["saturated_fraction"] == pytest.approx(4 / 7, rel=1e-12)  # 3, 3, -1, 2.5 of 7 controlled
    tv = sum(abs(applied[k] - applied[k - 1]) for k in range(2, 8))
    assert mi["total_variation"] == pytest.approx(tv, rel=1e-12)  # 7.0
    assert tv == 7.0


def test_a_diverging_state_stops_the_run_after_that_period():
    """Commands 5 clipped to 2: x = 2 t passes the state limit 1.2 in period 2 (x(0.75) = 1.5);
    every controlled period so far was saturated."""
    res = _run(_plant(u_max=[2.0]), np.full(8, 5.0), duration=8 * TS, x_limit=1.2)
    assert res.status == "diverged"
    assert res.metrics["t_stop"] == pytest.approx(3 * TS, rel=1e-12)
    assert res.final_time == pytest.approx(0.75, rel=1e-12)
    assert res.metrics["inputs"]["u"]["saturated_fraction"] == 1.0
    assert res.final_state["x"] == pytest.approx(1.5, rel=1e-12)


def test_a_run_that_diverges_before_control_starts_saturated_nothing():
    """x' = x from 1 with no command yet: e^t passes 2 in period 2 (e^0.75 = 2.117)."""
    res = _run(_plant(unstable, x0=1.0, u_max=[0.1]), np.full(8, 5.0), duration=8 * TS, x_limit=2.0, t_control=1.0)
    assert res.status == "diverged"
    assert res.metrics["t_stop"] == pytest.approx(0.75, rel=1e-12)
    assert res.metrics["inputs"]["u"]["saturated_fraction"] == 0.0


def test_a_run_that_never_controls_saturated_nothing():
    """Control would start at period ceil(0.9 / 0.25) = 4, after the run's 4 periods."""
    res = _run(_plant(u_max=[0.1]), np.full(4, 5.0), duration=4 * TS, t_control=0.9)
    assert res.status == "ok"
    np.testing.assert_array_equal(res["u"], np.zeros(4))
    assert res.metrics["inputs"]["u"]["saturated_fraction"] == 0.0


@pytest.mark.parametrize(("n", "decimate", "times"), [(4, 4, [0.0]), (8, 3, [0.0, 0.75, 1.5])])
def test_decimated_records(n, decimate, times):
    """Every decimate-th period is recorded, a single record included (x(t) = t)."""
    res = _run(_plant(), np.ones(n), duration=n * TS, decimate=decimate)
    np.testing.assert_allclose(res.time, times, rtol=1e-12)
    np.testing.assert_allclose(res["x"], times, rtol=1e-12)


def test_a_batch_of_more_runs_than_metrics_runs_every_one():
    """16 runs in one call of the batch kernel (more runs than the 10 metrics of a run):
    each integrates x' = 1 to x(2) = 2."""
    plant = _plant()
    ref = recorded(("y",), np.ones(8), TS)
    job = (plant, CTRL, ref, Run(duration=8 * TS), Sensors(), Disturbances())
    out = run_system_batch([(*job, s) for s in range(16)], backend="python", chunk=16, progress=False)
    assert [r.final_state["x"] for r in out] == pytest.approx([2.0] * 16, rel=1e-12)
    assert all(r.status == "ok" and r.metrics["t_stop"] == pytest.approx(2.0) for r in out)
