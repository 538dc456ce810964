"""Book chapter 6 on the general engine: the registered plant ``ch06`` and its own
controllers (the chapter's PID and MV LQG) against independent references: the old
single-output records' run of the same loop (the model's own LTI kernels and the PID and
LQG steps behind the engine's adapters, :mod:`looplab.engine.simulate`), the exact sampled-data variances, the
python-control matrices; and the same bits on both backends."""

import json
import math

import numpy as np
import pytest

from looplab import registry as R
from looplab.analysis.sampled_variance import SampledPlant, pid_closed_loop, pid_variance
from looplab.cli.main import main
from looplab.controllers.lqg import dss_step
from looplab.controllers.pid import PID, pid_step
from looplab.engine import spec
from looplab.engine.lti import lti_deriv, lti_output, zoh_noise_covariance
from looplab.engine.mimo import run_system_batch, simulate_system
from looplab.engine.references import steps
from looplab.engine.simulate import n_periods, simulate
from looplab.engine.system import Disturbances, Run, Sensors
from looplab.plants.ch06 import Ch06PlantParams
from looplab.plants.ch06.model import Ch06Params, build_system
from looplab.plants.ch06.system import NOISE, ch06_plant, design_lqg, lqg_controller, pid_controller
from looplab.plants.lti import lti_matrices
from looplab.studies.ch06.cases import lqg_for
from looplab.studies.ch06.simulation import MCSettings, monte_carlo, pid_monte_carlo

OPT_NONE = (0.9383, 0.9647, 0.2199)  # Table 2's printed optimum without a filter
H = 0.2


def _old_plant(sys):
    return spec.Plant(
        deriv=lti_deriv,
        output=lti_output,
        params=sys.lti().pack(),
        x0=np.zeros(sys.n),
        state_names=sys.state_names,
        name="old",
    )


def _old_pid(k_P, T_I, T_D, h):
    pid = PID.standard(k_P, T_I, T_D, Ts=h, integrator="backward", Tf=0.0)
    return spec.Controller(pid_step, pid.pack(), pid.initial_state(), h, name="pid")


def test_registered_with_its_own_controllers():
    pm = R.plant("ch06")
    assert "ch06" in R.plants()
    assert set(pm.controllers) == {"pid", "mv-lqg"} and pm.default_controller == "pid"
    assert R.controller("pid", pm) is pm.controllers["pid"]  # the chapter's, not the generic PID
    plant = pm.system(pm.Params())
    assert plant.outputs == ("z", "y") and plant.inputs == ("u",) and plant.disturbances == ("xi_d", "xi_n")
    assert pm.scenario().noise == NOISE and pm.scenario().Ts == H
    with pytest.raises(ValueError, match="filter='bessel'"):
        Ch06PlantParams(filter="bessel")
    with pytest.raises(ValueError, match="h=0"):
        Ch06PlantParams(h=0.0)


@pytest.mark.parametrize("filt", ["none", "butterworth", "kalman"])
def test_plant_matrices_are_the_models(filt):
    sys = build_system(Ch06Params(), filt, H)
    A, B, G, C, D = lti_matrices(R.plant("ch06").system(Ch06PlantParams(filter=filt)))
    np.testing.assert_array_equal(A, sys.A)
    np.testing.assert_array_equal(B[:, 0], sys.b)
    np.testing.assert_array_equal(G, sys.C)
    np.testing.assert_array_equal(C, np.vstack([sys.d, sys.d_y]))
    assert not D.any()
    # the registry's LQG, designed from the plant's own matrices, is the study's
    np.testing.assert_array_equal(design_lqg(ch06_plant(sys), H).pack(), lqg_for(sys).pack())


@pytest.mark.parametrize("filt", ["none", "kalman"])
def test_pid_loop_without_noise_is_the_old_engines_run(filt):
    """A unit set-point step on z under the chapter's PID: the adapter-run loop of the
    general engine against the single-output records' run of the same loop."""
    sys = build_system(Ch06Params(), filt, H)
    loop = spec.Loop(duration=20.0, substeps=10, integrator="rk4")
    n = n_periods(loop, H)
    vals = np.zeros((n, 3))
    vals[:, 0] = 1.0
    old = simulate(
        _old_plant(sys), _old_pid(*OPT_NONE, H), spec.Reference(kind="direct", values=vals), loop, backend="python"
    )
    plant = ch06_plant(sys)
    new = simulate_system(
        plant,
        pid_controller(*OPT_NONE, H),
        steps(plant.outputs, {"z": 1.0}),
        Run(duration=20.0, substeps=10),
        backend="numba",
    )
    assert old.status == new.status == "ok" and len(new.time) == len(old.time) == n
    np.testing.assert_array_equal(new.time, old.time)
    np.testing.assert_allclose(new["z"], old.signals["y"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(new["u"], old.signals["u"], rtol=1e-12, atol=1e-12)
    X = np.vstack([old.signals[s] for s in sys.state_names]).T
    np.testing.assert_allclose(new["y"], X @ sys.d_y, rtol=1e-12, atol=1e-12)
    assert abs(new["u"]).max() > 0.5  # the step does reach the loop


def test_the_old_monte_carlo_noise_gives_the_old_engines_run():
    """The numpy-drawn held noise of the old Monte Carlo, fed to both engines as a sampled
    disturbance, gives the same loop (PID and LQG): the engines differ only in how the
    noise is drawn."""
    sys = build_system(Ch06Params(), "butterworth", H)
    nsub, dur = 20, 30.0
    loop = spec.Loop(duration=dur, substeps=nsub, integrator="rk4")
    n = n_periods(loop, H)
    dt = H / nsub
    w = np.random.default_rng(7).standard_normal((n * nsub + 1, 2)) / math.sqrt(dt)
    ref = spec.Reference(kind="direct", values=np.zeros((n, 3)))
    plant = ch06_plant(sys)
    lq = lqg_for(sys)
    for old_ctrl, new_ctrl in (
        (_old_pid(*OPT_NONE, H), pid_controller(*OPT_NONE, H)),
        (spec.Controller(dss_step, lq.pack(), lq.initial_state(), H), lqg_controller(lq)),
    ):
        old = simulate(_old_plant(sys), old_ctrl, ref, loop, wsig=w, wdt=dt, backend="python")
        new = simulate_system(
            plant,
            new_ctrl,
            steps(plant.outputs, {}),
            Run(duration=dur, substeps=nsub),
            dist=Disturbances(signal=w, signal_dt=dt),
            backend="numba",
        )
        np.testing.assert_allclose(new["z"], old.signals["y"], rtol=1e-11, atol=1e-12)
        np.testing.assert_allclose(new["u"], old.signals["u"], rtol=1e-11, atol=1e-12)
        assert np.std(new["y"]) > 0.1


def test_backends_give_the_same_bits():
    """Interpreted and compiled: the same seed gives the same bits, one run and a batch."""
    sys = build_system(Ch06Params(), "kalman", H)
    plant = ch06_plant(sys)
    run = Run(duration=8.0, substeps=10)
    dist = Disturbances(noise=dict(NOISE))
    for ctrl in (pid_controller(1.4118, 1.5648, 0.6619, H), lqg_controller(lqg_for(sys))):
        ref = steps(plant.outputs, {})
        a = simulate_system(plant, ctrl, ref, run, dist=dist, seed=5, backend="python")
        b = simulate_system(plant, ctrl, ref, run, dist=dist, seed=5, backend="numba")
        for k in ("z", "y", "u", *sys.state_names):
            np.testing.assert_array_equal(a[k], b[k])
        jobs = [(plant, ctrl, ref, run, Sensors(), dist, s) for s in (5, 6, 7)]
        pa = run_system_batch(jobs, backend="python", record=True)
        pb = run_system_batch(jobs, backend="numba", record=True, lanes=2)
        for ra, rb in zip(pa, pb):
            np.testing.assert_array_equal(ra["y"], rb["y"])
            np.testing.assert_array_equal(ra["u"], rb["u"])
        np.testing.assert_array_equal(pa[0]["y"], a["y"])  # seed 5 in a batch is seed 5 alone
        assert not np.array_equal(pa[1]["y"], pa[0]["y"])  # and another seed is another run
    mc = dict(duration=60.0, warmup=10.0, substeps=10, seeds=(1, 2))
    r_py = pid_monte_carlo(sys, dict(zip(("k_P", "T_I", "T_D"), OPT_NONE)), MCSettings(backend="python", **mc))
    r_nb = pid_monte_carlo(sys, dict(zip(("k_P", "T_I", "T_D"), OPT_NONE)), MCSettings(backend="numba", **mc))
    for s in ("y", "u"):
        assert r_py[s]["per_seed"] == r_nb[s]["per_seed"]
        assert r_py[s]["var_mc"] == r_nb[s]["var_mc"]


def test_in_loop_noise_is_the_held_sample_model():
    """The engine's process noise against zoh_noise_covariance (a held normal of variance
    q/dt per inner step dt): the disturbance and noise states after one period, over 4000
    seeds, at two intensities. Those states are driven by the noise alone (the command
    does not reach them), so the loop's controller does not matter."""
    sys = build_system(Ch06Params(), "none", H)
    plant = ch06_plant(sys)
    nsub = 8
    q = {"xi_d": 2.0, "xi_n": 0.5}
    jobs = [
        (
            plant,
            pid_controller(*OPT_NONE, H),
            steps(plant.outputs, {}),
            Run(duration=2 * H, substeps=nsub),
            Sensors(),
            Disturbances(noise=q),
            s,
        )
        for s in range(4000)
    ]
    res = run_system_batch(jobs, record=True)
    X = np.array([[r[nm][1] for nm in sys.state_names] for r in res])  # the state at t = h
    W = zoh_noise_covariance(sys.A, sys.C * np.sqrt([q["xi_d"], q["xi_n"]]), H, nsub)
    i = np.r_[np.arange(sys.n)[sys.parts["d"]], np.arange(sys.n)[sys.parts["n"]]]
    emp = np.cov(X[:, i].T, bias=True)
    Wi = W[np.ix_(i, i)]
    # a sample covariance of 4000 Gaussian draws: relative error about sqrt(2/4000) = 2.2 %
    d = np.sqrt(np.diag(Wi))
    np.testing.assert_allclose(emp / np.outer(d, d), Wi / np.outer(d, d), rtol=0, atol=0.1)
    np.testing.assert_allclose(np.diag(emp), np.diag(Wi), rtol=0.1)


def test_monte_carlo_variance_agrees_with_sampled_variance_and_the_verdict_can_fail():
    sys = build_system(Ch06Params(), "none", H)
    mc = MCSettings(duration=1500.0, warmup=50.0, substeps=40, seeds=(21, 22, 23))
    r = pid_monte_carlo(sys, dict(zip(("k_P", "T_I", "T_D"), OPT_NONE)), mc, "none")
    exact = pid_variance(SampledPlant.build(sys.A, sys.b, sys.C, sys.d_y, sys.d, H), *OPT_NONE)
    assert r["y"]["var_exact"] == pytest.approx(exact.var_y, rel=1e-12)
    assert r["u"]["var_exact"] == pytest.approx(exact.var_u, rel=1e-12)
    for s in ("y", "u"):
        assert r[s]["ok"] and abs(r[s]["z"]) <= 4, r[s]
        assert abs(r[s]["bias_rel"]) < 2e-3 and r[s]["std_error"] < 0.03 * r[s]["var_engine_model"]
    # the same runs judged against another loop's exact variance (the QDR PID) must fail
    wrong = monte_carlo(
        sys,
        pid_controller(*OPT_NONE, H),
        lambda sp: pid_closed_loop(sp, settings=(2.8003, 0.7037, 0.1759)),
        mc,
        "wrong",
    )
    assert not wrong["ok"] and wrong["y"]["var_mc"] == r["y"]["var_mc"]


def test_simulate_command(capsys):
    assert main(["simulate", "ch06", "--controller", "pid", "--json", "--set", "duration=100"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "ok"
    # the ISE of y over the run, per second: the loop's var{y} within the sampling error
    sp = SampledPlant.build(*(lambda s: (s.A, s.b, s.C, s.d_y, s.d))(build_system(Ch06Params(), "none", H)), H)
    var_y = pid_variance(sp, *OPT_NONE).var_y
    assert 0.5 * var_y < out["outputs"]["y"]["ise"] / 100.0 < 1.5 * var_y
    assert (
        main(["simulate", "ch06", "--controller", "mv-lqg", "--json", "--set", "filter=kalman", "--set", "duration=40"])
        == 0
    )
    assert json.loads(capsys.readouterr().out)["status"] == "ok"
    assert main(["list", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)["plants"]["ch06"]
    assert listed["own_controllers"] == ["mv-lqg", "pid"]
