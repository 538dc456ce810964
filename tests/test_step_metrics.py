"""Step metrics (issue 16) against python-control's step_info, and in the results."""

from __future__ import annotations

import control
import numpy as np
import pytest

from looplab.analysis.step_metrics import (
    declares_start_step,
    response_steps,
    step_info,
    step_segments,
    step_summary,
)
from pinned import EQ24_SEED1, close_across_machines


@pytest.mark.parametrize("zeta", [0.2, 0.5, 1.2])
def test_step_info_equals_python_control(zeta):
    sys = control.tf([4.0], [1, 4 * zeta, 4.0])
    t = np.linspace(0, 15, 3001)
    t, y = control.step_response(sys, T=t)
    ref = control.step_info(y, t, yfinal=float(y[-1]))
    ours = step_info(t, y, setpoint=1.0)
    assert ours["rise_time"] == pytest.approx(ref["RiseTime"], abs=1e-12)
    assert ours["settling_time"] == pytest.approx(ref["SettlingTime"], abs=1e-12)
    assert ours["overshoot_pct"] == pytest.approx(ref["Overshoot"], abs=1e-9)
    assert ours["undershoot_pct"] == pytest.approx(ref["Undershoot"], abs=1e-9)
    assert ours["peak"] == pytest.approx(ref["Peak"], abs=1e-12)
    assert ours["steady_state_error"] == pytest.approx(1.0 - y[-1], abs=1e-12)


def test_step_info_is_relative_to_the_step():
    sys = control.tf([4.0], [1, 1.6, 4.0])
    t, y = control.step_response(sys, T=np.linspace(0, 15, 1501))
    a = step_info(t, y, 1.0)
    b = step_info(t + 7.0, 10.0 - 3.0 * y, 7.0)  # from 10 down to 7, at t = 7
    for k in ("rise_time", "settling_time", "overshoot_pct", "undershoot_pct", "peak_time"):
        assert b[k] == pytest.approx(a[k], rel=1e-9, abs=1e-12), k
    assert b["t_step"] == 7.0 and b["from"] == 10.0


def test_non_minimum_phase_undershoot_and_segments():
    sys = control.tf([-1.0, 1.0], [1, 2, 1])
    t, y = control.step_response(sys, T=np.linspace(0, 20, 2001))
    ref = control.step_info(y, t, yfinal=float(y[-1]))
    assert step_info(t, y, 1.0)["undershoot_pct"] == pytest.approx(ref["Undershoot"], rel=1e-9)
    r = np.where(t < 5, 0.0, 1.0)
    assert step_segments(t, r) == [(np.searchsorted(t, 5.0) - 1, len(t))]
    assert step_summary([]) == {"steps": 0}


def test_results_carry_step_metrics_and_units():
    from looplab import registry as R

    res = R.simulate("wood-berry", "pi", backend="python", duration=80.0)
    sm = res.step_metrics()
    assert set(sm) == {"xD", "xB"} and sm["xD"]["unit"] == "mol %"
    (step,) = sm["xD"]["steps"]
    ref = step_info(res.time, res["xD"], 1.0)
    assert step == ref
    assert res.to_pandas().attrs["units"]["R"] == "lb/min"
    steps = response_steps(res.time, res["xD"], res["xD_ref"], start_is_step=True)  # {"xD": 1.0}: from t = 0
    assert steps == sm["xD"]["steps"]


def test_simresult_units_and_step_metrics_in_the_cli(cli_json):
    out = cli_json("birotor", "simulate", "--seed", "1", "--backend", "python")
    assert close_across_machines(out["iae_5_85"], EQ24_SEED1)  # Eq. 24 unchanged by the additions
    sm = out["step_metrics"]["y"]
    # the 7 set-point changes of the paper's schedule; the start of control at 5 s is no step
    assert sm["unit"] == "deg" and sm["summary"]["steps"] == 7
    assert [round(s["to"]) for s in sm["steps"]] == [40, -40, 20, -20, 30, -30, 0]
    assert [round(s["t_step"]) for s in sm["steps"]] == [15, 25, 35, 45, 55, 65, 75]
    from looplab.plants.birotor.setup import BirotorScenario, simulate

    df = simulate(BirotorScenario(duration=6.0, metric_window=(5.0, 6.0)), seed=1).to_pandas()
    u = df.attrs["units"]
    assert u["alpha"] == "deg" and u["u"] == "s" and u["alpha_meas_rate"] == "deg/s" and u["time"] == "s"


def test_wood_berry_simulate_json_has_step_metrics(cli_json):
    out = cli_json("simulate", "wood-berry", "--backend", "python")
    s = out["step_metrics"]["xD"]["summary"]
    assert s["steps"] == 1 and s["overshoot_pct_max"] > 0 and s["settling_time_max"] is not None


def test_only_declared_steps_count():
    """The start of control and a disturbance under a constant reference are no steps; a set
    point given from t = 0 is one (issue: 1690 % 'overshoot' of the start of control)."""
    t = np.linspace(0.0, 10.0, 1001)
    y = 0.5 + 0.1 * np.sin(t)  # an output that a disturbance moves
    r = np.zeros_like(t)
    assert response_steps(t, y, r) == []
    r_start = np.where(t < 0.5, np.linspace(0.5, 0.0, len(t)), 0.0)  # a reference starting up from y
    assert response_steps(t, y, r_start) == []
    y1 = 1.0 - np.exp(-t)
    (step,) = response_steps(t, y1, np.ones_like(t), start_is_step=True)
    assert step["t_step"] == 0.0 and step["to"] == 1.0
    assert declares_start_step({"xD": 1.0}, "xD", 0.0) and not declares_start_step({"xD": 1.0}, "xB", 0.0)
    assert declares_start_step({"y": [(0.0, 2.0), (5.0, 1.0)]}, "y", 0.0)
    assert not declares_start_step({"y": [(3.0, 2.0)]}, "y", 0.0)
