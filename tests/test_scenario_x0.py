"""A scenario's named initial state (``Scenario.x0``, ``--set scenario.x0.NAME=VALUE``): the run
starts where it says, checked against the closed-form free response of a first-order lag; bad
names and values are refused before any work with one line naming them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab import registry as R
from looplab.plants.function import from_function

T_LAG, K_LAG = 2.0, 1.5


def lag(x, u, T=T_LAG, k=K_LAG):
    # two independent first-order lags: only the first is set by the scenario
    return ((k * u[0] - x[0]) / T, (k * u[0] - x[1]) / T)


def _plant():
    return from_function(lag, states=("y", "z"), inputs=("u",), outputs=("y",), x0=(0.25, 0.5), name="lag")


def _scenario(**kw):
    # the PI with kp = ki = 0 (below) holds u = 0: the free response from x0
    return R.Scenario(Ts=0.05, duration=4.0, reference={"y": 0.0}, substeps=4, **kw)


def _run(scenario, **settings):
    model = R.SystemModel(_plant(), scenario)
    return R.simulate(model, "pi", backend="python", kp=0.0, ki=0.0, **settings)


def test_lag_starts_from_the_scenario_x0():
    res = _run(_scenario(x0={"y": 2.0}))
    t = np.asarray(res.time)
    y, z = np.asarray(res.signals["y"]), np.asarray(res.signals["z"])
    # u = 0: y = y0 exp(-t/T) from the scenario's 2.0; z from the plant's own 0.5
    np.testing.assert_allclose(y, 2.0 * np.exp(-t / T_LAG), rtol=0, atol=1e-7)
    np.testing.assert_allclose(z, 0.5 * np.exp(-t / T_LAG), rtol=0, atol=1e-7)
    assert y[0] == 2.0


def test_without_x0_the_plant_keeps_its_own():
    res = _run(_scenario())
    t, y = np.asarray(res.time), np.asarray(res.signals["y"])
    np.testing.assert_allclose(y, 0.25 * np.exp(-t / T_LAG), rtol=0, atol=1e-7)


def test_set_scenario_x0_by_name():
    # as the CLI's --set takes it: text, qualified by role
    res = _run(_scenario(x0={"y": 2.0}), **{"scenario.x0.z": "-1.0"})
    t = np.asarray(res.time)
    np.testing.assert_allclose(np.asarray(res.signals["z"]), -np.exp(-t / T_LAG), rtol=0, atol=1e-7)
    np.testing.assert_allclose(np.asarray(res.signals["y"]), 2.0 * np.exp(-t / T_LAG), rtol=0, atol=1e-7)
    assert res.meta["scenario"]["x0"] == {"y": 2.0, "z": -1.0}


def test_records_carry_the_initial_state_and_leave_the_plant_alone():
    plant = _plant()
    model = R.SystemModel(plant, _scenario(x0={"z": 3.0}))
    p, c, s = R.split_settings({"kp": 0.0, "ki": 0.0}, model, R.get_controller("pi", model), model.scenario())
    rec_plant = model.records(p, R.get_controller("pi", model), c, s)[0]
    assert list(rec_plant.x0) == [0.25, 3.0]
    assert list(plant.x0) == [0.25, 0.5]


@pytest.mark.parametrize(
    ("x0", "words"),
    [
        ({"q": 1.0}, ("x0.q=1.0", "no such state", "allowed: y, z")),
        ({"y": math.nan}, ("x0.y=nan", "finite")),
        ({"y": math.inf}, ("x0.y=inf", "finite")),
        ({"y": "one"}, ("x0.y='one'", "must be a number")),
        ([1.0, 2.0], ("x0=[1.0, 2.0]", "mapping")),
    ],
)
def test_bad_x0_is_one_line_before_any_work(x0, words, monkeypatch):
    from looplab.engine import mimo

    def no_run(*a, **k):  # the refusal must come before the engine is asked
        raise AssertionError("the run started")

    monkeypatch.setattr(mimo, "simulate_system", no_run)
    with pytest.raises(ValueError) as exc:
        _run(_scenario(x0=x0))
    msg = str(exc.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, msg


def test_cli_refuses_an_unknown_state_with_exit_2(cli):
    rc, _out, err = cli("simulate", "vehicle", "--backend", "python", "--set", "scenario.x0.speed=20")
    assert rc == 2
    line = err.strip()
    assert "\n" not in line and "Traceback" not in err
    assert "scenario.x0.speed" in line and "allowed:" in line and "v_y" in line, line
    rc, _out, err = cli("simulate", "vehicle", "--backend", "python", "--set", "scenario.x0.v_y=inf")
    assert rc == 2 and "scenario.x0.v_y='inf'" in err and "finite" in err, err


def test_vehicle_runs_at_the_speed_the_scenario_sets():
    # the vehicle's speed is its initial state v_x (the DLC scenario's 80 km/h, or --set): going
    # straight before the DLC's steer (t < 1 s) the free-rolling car holds it, X = v t
    for settings, v in (({}, 80 / 3.6), ({"scenario.x0.v_x": "20"}, 20.0)):
        res = R.simulate(
            "vehicle", "passive", scenario="dlc", backend="python", **{"scenario.duration": 0.9, **settings}
        )
        t, x = np.asarray(res.time), np.asarray(res.signals["X"])
        np.testing.assert_allclose(x, v * t, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(np.asarray(res.signals["v_x"]), v, rtol=1e-12)
        assert res.meta["scenario"]["x0"] == {"v_x": v}
