"""Book chapter 6 on the general engine: the registered plant ``ch06`` and its own
controllers (the chapter's PID and MV LQG) against independent references: the loop with the
plant discretised exactly (zero-order hold, scipy's matrix exponential), the exact sampled-data
variances, the python-control matrices; and the same bits on both backends."""

import json

import numpy as np
import pytest

from looplab import registry as R
from looplab.analysis.sampled_variance import SampledPlant, pid_closed_loop, pid_variance
from looplab.cli.main import main
from looplab.controllers.pid import pid_step
from looplab.engine.lti import zoh_noise_covariance
from looplab.engine.mimo import run_system_batch, simulate_system
from looplab.engine.references import steps
from looplab.engine.system import Disturbances, Run, Sensors
from looplab.plants.ch06 import Ch06PlantParams
from looplab.plants.ch06.model import Ch06Params, build_system
from looplab.plants.ch06.system import NOISE, ch06_plant, design_lqg, lqg_controller, pid_controller
from looplab.plants.lti import lti_matrices
from looplab.studies.ch06.cases import lqg_for
from looplab.studies.ch06.simulation import MCSettings, monte_carlo, pid_monte_carlo

OPT_NONE = (0.9383, 0.9647, 0.2199)  # Table 2's printed optimum without a filter
H = 0.2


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
def test_pid_loop_without_noise_is_the_exactly_discretised_loop(filt):
    """A unit set-point step on z under the chapter's PID: the engine's loop (RK4, 40 inner
    steps a period: its truncation error near 1e-10 here, 3e-8 at ten) against the same loop with the plant discretised exactly (zero-order hold,
    ``expm`` of the augmented matrix) and the PID's own step called once a period on the
    measured z and its difference quotient."""
    from scipy.linalg import expm

    sys = build_system(Ch06Params(), filt, H)
    n = int(round(20.0 / H))
    plant = ch06_plant(sys)
    ctrl = pid_controller(*OPT_NONE, H)
    new = simulate_system(plant, ctrl, steps(plant.outputs, {"z": 1.0}), Run(duration=20.0, substeps=40))
    M = np.zeros((sys.n + 1, sys.n + 1))
    M[: sys.n, : sys.n], M[: sys.n, sys.n] = sys.A, sys.b
    E = expm(M * H)
    Ad, bd = E[: sys.n, : sys.n], E[: sys.n, sys.n]
    x, s, z_prev = np.zeros(sys.n), ctrl.state0.copy(), 0.0
    z_ref, u_ref = [], []
    for _ in range(n):
        z = float(sys.d @ x)
        u = pid_step(s, ctrl.params, z, (z - z_prev) / H, 1.0, 0.0, 0.0)
        z_ref.append(z)
        u_ref.append(u)
        x, z_prev = Ad @ x + bd * u, z
    assert new.status == "ok" and len(new.time) == n
    np.testing.assert_allclose(new.time, np.arange(n) * H, rtol=0, atol=1e-12)
    np.testing.assert_allclose(new["z"], z_ref, rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(new["u"], u_ref, rtol=1e-8, atol=1e-9)
    assert abs(new["u"]).max() > 0.5  # the step does reach the loop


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
