"""Named scenarios of a registered plant, with a recorded disturbance signal: from Python
(``registry.simulate(..., scenario=NAME)``) and the CLI (``--scenario NAME``), against the
exact response of a lag to the held samples."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np
import pytest

from looplab import registry as R
from looplab.cli.main import main
from looplab.plants.function import from_function


def leaky_tank(x, u, w, tau=2.0):
    """Level of a tank (m) that leaks with time constant ``tau`` (s), filled by the valve
    ``u`` and the inflow ``w`` (m/s)."""
    return (-x[0] / tau + u[0] + w[0],)


@dataclass(frozen=True)
class TankParams:
    """tau: the leak's time constant, s."""

    tau: float = 2.0


#: a recorded inflow, held for 0.5 s a sample: 0, 1, 1, 0.25, 0.25, 0, ...
INFLOW = np.array([[0.0], [1.0], [1.0], [0.25], [0.25], [0.0]])


@R.register_plant
class LeakyTank(R.PlantModel):
    name = "leaky-tank-test"
    summary = "a leaking tank (a test plant)"
    Params = TankParams

    def system(self, p):
        return from_function(leaky_tank, ("h",), ("valve",), ("h",), disturbances=("inflow",), tau=p.tau)

    def scenario(self):
        return R.Scenario(Ts=0.05, duration=4.0, reference={"h": 0.0}, substeps=20)

    def scenarios(self):
        return {"recorded-inflow": lambda: R.Scenario(Ts=0.05, duration=4.0, substeps=20, signal=INFLOW, signal_dt=0.5)}

    def controller_defaults(self, controller):
        return {"kp": (0.0,), "ki": (0.0,)}  # open loop: the level is the inflow's response


def exact_level(t, tau=2.0):
    """The lag's exact response to the held samples of ``INFLOW`` (zero after the last)."""
    h, t0 = 0.0, 0.0
    for k, (w,) in enumerate(INFLOW):
        t1 = 0.5 * (k + 1)
        if t <= t1:
            return w * tau + (h - w * tau) * math.exp(-(t - t0) / tau)
        h = w * tau + (h - w * tau) * math.exp(-(t1 - t0) / tau)
        t0 = t1
    return h * math.exp(-(t - t0) / tau)


@pytest.mark.parametrize("backend", ["python"])  # a recorded signal on numba, same bits: tests/test_bsm1_dynamic.py
def test_a_named_scenario_runs_its_recorded_signal(backend):
    res = R.simulate("leaky-tank-test", "pi", backend=backend, scenario="recorded-inflow")
    assert res.status == "ok"
    exact = np.array([exact_level(t) for t in res.time])
    np.testing.assert_allclose(res["h"], exact, atol=1e-7)  # RK4 at 2.5 ms
    assert np.max(res["h"]) > 0.5
    # the default scenario has no inflow: the tank stays empty
    assert np.max(np.abs(R.simulate("leaky-tank-test", "pi", backend=backend)["h"])) == 0.0


def test_scenario_on_the_command_line_and_in_list(capsys):
    assert main(["simulate", "leaky-tank-test", "--scenario", "recorded-inflow", "--json", "--backend", "python"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["scenario"]["signal"] == INFLOW.tolist() and out["scenario"]["signal_dt"] == 0.5
    assert main(["list", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)["plants"]["leaky-tank-test"]
    assert listed["scenarios"] == ["default", "recorded-inflow"]


def test_an_unknown_scenario_is_one_line_and_exit_2(capsys):
    assert main(["simulate", "leaky-tank-test", "--scenario", "storm"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "looplab: error: --scenario 'storm': not a scenario of leaky-tank-test; allowed: default, recorded-inflow"
    ]


def test_a_bad_signal_is_refused_before_the_run():
    bad = R.Scenario(signal=np.array([[0.0], [math.nan]]), signal_dt=0.5)
    with pytest.raises(ValueError, match=r"signal: shape \(2, 1\), need finite"):
        bad.disturbance()
    with pytest.raises(ValueError, match=r"signal_dt=0.0"):
        R.Scenario(signal=INFLOW, signal_dt=0.0).disturbance()


def test_describe_keeps_a_long_signal_short():
    s = R.Scenario(signal=np.zeros((1000, 3)))
    assert R.describe(s)["signal"] == "array 1000 x 3"
