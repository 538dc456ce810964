"""Bad input is refused with a message naming the field, the value and what is allowed;
a diverging run stops early and says when, with no NaN or overflowing metrics."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from looplab.core.kernel import kernel
from looplab.engine.mimo import simulate_system
from looplab.engine.references import steps
from looplab.engine.system import Run, Sensors, SystemController, SystemPlant
from looplab.plants.birotor.model import TABLE2, BirotorParams
from looplab.plants.birotor.setup import BirotorScenario, simulate

NAN, INF = float("nan"), float("inf")


@pytest.mark.parametrize(
    "kw,needle",
    [
        (dict(theta=0.0), "theta=0.0"),
        (dict(theta=-0.03), "theta=-0.03"),
        (dict(theta=NAN), "theta=nan"),
        (dict(tau=-0.01), "tau=-0.01"),
        (dict(d=INF), "d=inf"),
        (dict(A=0.0), "A=0.0"),
        (dict(u_max=0.0), "u_max=0.0"),
        (dict(actuator="spring"), "actuator='spring'"),
        (dict(actuator="lag", t_rise=0.0), "t_rise"),
        (dict(c3=NAN), "c3=nan"),
    ],
)
def test_plant_parameters_are_checked(kw, needle):
    with pytest.raises(ValueError, match=needle.replace("(", r"\(")) as exc:
        BirotorParams(**kw)
    assert "must" in str(exc.value) or "allowed" in str(exc.value) or "needs" in str(exc.value)


@pytest.mark.parametrize(
    "kw,needle",
    [
        (dict(Ts=0.0), "Ts=0.0"),
        (dict(Ts=-0.016), "Ts=-0.016"),
        (dict(duration=0.0), "duration=0.0"),
        (dict(duration=NAN), "duration=nan"),
        (dict(lam=0.0), "lam=0.0"),
        (dict(lam=INF), "lam=inf"),
        (dict(sigma=-1.0), "sigma=-1.0"),
        (dict(alpha0=NAN), "alpha0=nan"),
        (dict(t_control=90.0), "t_control=90.0"),
        (dict(controller="lqr"), "controller='lqr'"),
    ],
)
def test_scenario_is_checked(kw, needle):
    with pytest.raises(ValueError, match=needle):
        BirotorScenario(**kw)


@pytest.mark.parametrize(
    "kw",
    [
        dict(duration=0.0),
        dict(duration=-1.0),
        dict(duration=NAN),
        dict(duration=1.0, substeps=0),
        dict(duration=1.0, integrator="rk45"),
        dict(duration=1.0, t_control=-1.0),
    ],
)
def test_loop_is_checked(kw):
    with pytest.raises(ValueError, match=next(iter(kw)) if len(kw) == 1 else list(kw)[1]):
        Run(**kw)


def test_negative_delay_and_bad_sensor_are_refused():
    with pytest.raises(ValueError, match="dead time >= 0"):
        SystemPlant(None, None, np.zeros(1), np.zeros(1), ("x",), ("u",), ("y",), channels=((0, -0.1),))
    with pytest.raises(ValueError, match="oversample=0"):
        Sensors(oversample=0)


def test_ctc_with_tau_0_2_diverges_early_and_says_when():
    # the paper's Fig. 16 extra case: the CTC loses stability at tau = 2.5 x 0.08 s
    # pinned to the lag reading, under which it leaves the sensor range (the delay reading's
    # loss of stability at tau x 2.5 is a bounded oscillation: studies/birotor/fig16_robustness.py)
    lag = TABLE2.replace(actuator="lag")
    s = BirotorScenario(plant=lag.scaled(tau=2.5), model=lag, duration=40.0, metric_window=(5.0, 40.0))
    r = simulate(s, seed=0, backend="numba")
    assert r.status == "diverged"
    t_div = r.metrics["t_stop"]
    assert s.t_control < t_div < 20.0  # measured: 9.888 s (seed 0)
    # stopped there: the trace ends at the first MEASUREMENT beyond the sensor's range (the
    # controller frame's rule, docs/rig.md), the measured angle inside it until then
    assert r.time[-1] <= t_div and np.all(np.isfinite(r["alpha"])) and np.max(np.abs(r["alpha_meas"])) <= 90.0
    # metrics are undefined, not NaN or overflowed numbers
    assert r.metrics["iae"] is None
    for k in ("iae", "ise", "itae", "max_abs_error"):
        assert r.metrics["outputs"]["alpha"][k] is None


def test_same_plant_with_the_nominal_delay_stays_stable():
    s = BirotorScenario(duration=40.0, metric_window=(5.0, 40.0))
    assert simulate(s, seed=0, backend="numba").status == "ok"


@kernel
def unstable_deriv(x, uc, w, p, dx):
    dx[0] = 50.0 * x[0]  # e-folds every 20 ms: overflows a float in ~14 s


@kernel
def unstable_output(x, uc, p, y):
    y[0] = x[0]


@kernel
def zero_step(s, p, frame, u):
    u[0] = 0.0


@pytest.mark.parametrize("backend", ["python", "numba"])
def test_exploding_plant_stops_without_overflow(backend):
    plant = SystemPlant(unstable_deriv, unstable_output, np.zeros(1), np.ones(1), ("x",), ("u",), ("y",))
    ctrl = SystemController(zero_step, np.zeros(1), np.zeros(1), 0.01)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an overflow warning would fail here
        r = simulate_system(plant, ctrl, steps(plant.outputs, {}), Run(duration=100.0), backend=backend)
    assert r.status == "diverged"
    # the engine's state limit (1e12) is crossed at ln(1e12)/50 = 0.55 s
    assert r.metrics["t_stop"] == pytest.approx(math.log(1e12) / 50, abs=0.02)
    assert r.metrics["iae"] is None
    assert all(r.metrics["outputs"]["y"][k] is None for k in ("iae", "ise", "itae"))
