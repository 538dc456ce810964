"""The general engine against independent solutions: scipy's exact discretisation with
integer delay lines (Wood-Berry), the exact solution of a fractionally delayed integrator,
numpy's linear solver, scipy's Radau on a stiff problem, numpy's noise stream; backends and
lanes bit for bit; a plant registered from a file outside the package."""

from __future__ import annotations

import json
from pathlib import Path

import control
import numpy as np
import pytest
import scipy.signal

from looplab import registry as R
from looplab.cli.main import main
from looplab.controllers.multiloop_pid import MultiLoopPID, multiloop_pid
from looplab.engine.mimo import run_system_batch, simulate_system
from looplab.engine.references import steps
from looplab.engine.system import Disturbances, Run, Sensors
from looplab.plants.lti import from_lti
from looplab.plants.wood_berry import BLT_PI
from pinned import EQ24_SEED1, close_across_machines

PLUGIN = str(Path(__file__).parent / "plugins" / "two_tank.py")
WB = {"k": [[12.8, -18.9], [6.6, -19.4]], "T": [[16.7, 21.0], [10.9, 14.4]], "theta": [[1, 3], [7, 3]]}


def wood_berry_by_hand(kp, ki, r, n, Ts=1.0):
    """Wood-Berry under diagonal PI, written independently: each element discretised
    exactly (ZOH, scipy.signal.cont2discrete), its dead time an integer delay line, the
    PI a backward rectangle; y sampled before the period's command."""
    ad, bd = np.zeros((2, 2)), np.zeros((2, 2))
    for i in range(2):
        for j in range(2):
            T, k = WB["T"][i][j], WB["k"][i][j]
            ss = tuple(np.array([[v]]) for v in (-1.0 / T, k / T, 1.0, 0.0))
            A, B, _, _, _ = scipy.signal.cont2discrete(ss, Ts, method="zoh")
            ad[i, j], bd[i, j] = A[0, 0], B[0, 0]
    z = np.zeros((2, 2))  # element outputs
    u_hist = np.zeros((n + 10, 2))
    integ = np.zeros(2)
    ys = np.zeros((n, 2))
    for k in range(n):
        y = z.sum(axis=1)
        ys[k] = y
        e = np.asarray(r) - y
        integ += np.asarray(ki) * Ts * e
        u_hist[k] = np.asarray(kp) * e + integ
        for i in range(2):
            for j in range(2):
                m = k - WB["theta"][i][j]
                z[i, j] = ad[i, j] * z[i, j] + bd[i, j] * (u_hist[m, j] if m >= 0 else 0.0)
    return ys, u_hist[:n]


@pytest.mark.parametrize("backend", ["python", "numba"])
def test_wood_berry_under_pi_equals_the_exact_discrete_solution(backend, capsys):
    kp = BLT_PI["kc"]
    ki = tuple(k / t for k, t in zip(BLT_PI["kc"], BLT_PI["tau_i"]))
    ys, us = wood_berry_by_hand(kp, ki, (1.0, 0.0), 100)
    # from Python
    res = R.simulate("wood-berry", "pi", backend=backend)
    assert res.status == "ok"
    np.testing.assert_allclose(res["xD"], ys[:, 0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(res["xB"], ys[:, 1], rtol=0, atol=1e-9)
    np.testing.assert_allclose(res["R"], us[:, 0], rtol=0, atol=1e-9)
    # from the command line: the IAE of each loop, by hand
    assert main(["simulate", "wood-berry", "--controller", "pi", "--json", "--backend", backend]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["outputs"]["xD"]["iae"] == pytest.approx(np.sum(np.abs(1.0 - ys[:, 0])), abs=1e-8)
    assert out["outputs"]["xB"]["iae"] == pytest.approx(np.sum(np.abs(ys[:, 1])), abs=1e-8)


def test_a_ten_percent_gain_error_is_seen():
    ys, _ = wood_berry_by_hand(BLT_PI["kc"], (0.0452, -0.00318), (1.0, 0.0), 60)
    res = R.simulate("wood-berry", "pi", k21=6.6 * 1.1, ki=(0.0452, -0.00318), duration=60.0)
    assert np.max(np.abs(res["xB"] - ys[:, 1])) > 1e-3


def test_fractional_input_delay_is_exact():
    """dx/dt = u(t - 0.35) under u_k = 1 - x_k: x_{k+1} = x_k + 0.35 u_{k-1} + 0.65 u_k."""
    plant = from_lti(control.tf([1.0], [1.0, 0.0]), input_delay=0.35)
    ctrl = multiloop_pid(MultiLoopPID(kp=1.0, ki=0.0), 1.0, plant.outputs, plant.inputs, plant.u_min, plant.u_max)
    for integ in ("euler", "rk4"):
        res = simulate_system(
            plant,
            ctrl,
            steps(plant.outputs, {plant.outputs[0]: 1.0}),
            Run(duration=20.0, substeps=1, integrator=integ),
            backend="python",
        )
        x, u_prev, xs = 0.0, 0.0, []
        for _ in range(20):
            xs.append(x)
            u = 1.0 - x
            x = x + 0.35 * u_prev + 0.65 * u
            u_prev = u
        np.testing.assert_allclose(res[plant.outputs[0]], xs, rtol=0, atol=1e-12)


def test_backends_and_lanes_give_the_same_bits_with_both_noises():
    import dataclasses

    base = R.plant("wood-berry").system(R.plant("wood-berry").Params())
    plant = dataclasses.replace(base, disturbances=("feed",), params=base.params)
    # a disturbance input on the first state (a copy of the matrices with G = e_1)
    from looplab.plants.lti import lti_matrices, pack_lti

    A, B, _, C, D = lti_matrices(base)
    G = np.zeros((A.shape[0], 1))
    G[0, 0] = 0.05
    plant = dataclasses.replace(plant, params=pack_lti(A, B, G, C, D))
    ctrl = R.get_controller("pi").build(
        R.get_controller("pi").Params(kp=(0.375, -0.075), ki=(0.045, -0.003)), plant, 1.0
    )
    ref = steps(plant.outputs, {"xD": [(0, 0.0), (5, 1.0)]})
    run = Run(duration=40.0, substeps=4)
    sens = Sensors(sigma=(0.01, 0.02), oversample=2)
    dist = Disturbances(windows=((10.0, 20.0, 0.3, "feed"),), noise={"feed": 0.5})
    jobs = [(plant, ctrl, ref, run, sens, dist, s) for s in range(1, 12)]
    one = [simulate_system(*j[:6], seed=j[6], backend="python") for j in jobs[:3]]
    for lanes in (1, 8):
        batch = run_system_batch(jobs, backend="numba", record=True, lanes=lanes)
        for a, b in zip(one, batch):
            for name in ("xD", "xB", "xD_meas", "R", "S", "feed"):
                assert np.array_equal(a[name], b[name]), (lanes, name)
            assert a.metrics == b.metrics
            assert a.final_state == b.final_state and a.final_time == b.final_time == 40.0
            assert np.array_equal(a.final_controller_state, b.final_controller_state)
    # the sensor noise is numpy's default_rng(seed) stream, output after output, 2 readings
    r = one[0]
    z = np.random.default_rng(1).standard_normal((40, 2, 2))
    np.testing.assert_allclose(r["xD_meas"] - r["xD"], 0.01 * z[:, 0].mean(axis=1), atol=1e-13)
    np.testing.assert_allclose(r["xB_meas"] - r["xB"], 0.02 * z[:, 1].mean(axis=1), atol=1e-13)
    assert np.all(r["feed"][10:20] != 0.0)


def test_plant_from_a_file_outside_the_package_runs_through_simulate_and_sweep(capsys):
    assert main(["simulate", "two-tank", "--plugin", PLUGIN, "--json", "--backend", "python"]) == 0
    py = json.loads(capsys.readouterr().out)
    assert main(["simulate", "two-tank", "--plugin", PLUGIN, "--json"]) == 0
    nb = json.loads(capsys.readouterr().out)
    assert py["status"] == "ok" and py["iae"] == nb["iae"]
    assert (
        main(
            [
                "sweep",
                "two-tank",
                "--plugin",
                PLUGIN,
                "--vary",
                "kp=2,5",
                "--seeds",
                "3",
                "--set",
                "sigma=0.05",
                "--json",
            ]
        )
        == 0
    )
    sw = json.loads(capsys.readouterr().out)
    assert [r["kp"] for r in sw["rows"]] == ["2", "5"] and all(r["diverged"] == 0 for r in sw["rows"])
    assert sw["rows"][0]["iae_mean"] != sw["rows"][1]["iae_mean"]


def test_list_names_plants_controllers_and_studies(capsys):
    assert main(["list", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"wood-berry", "birotor"} <= set(out["plants"])
    assert {"pi", "pid"} <= set(out["controllers"]) and {"birotor", "ch06"} <= set(out["studies"])
    assert out["plants"]["birotor"]["own_controllers"] == ["ctc", "ctc-rfpt", "pid-ff", "smc"]
    # every module of looplab.controllers that registers a controller is found, and no other
    import pathlib

    import looplab.controllers as C

    registering = {p.stem for p in pathlib.Path(C.__path__[0]).glob("*.py") if "@register_controller" in p.read_text()}
    assert {"registered", "fpid", "nnpid", "mimo_pi", "diagonal_lti"} <= registering
    import sys

    assert all(f"looplab.controllers.{m}" in sys.modules for m in registering)
    assert {"fpid", "cpid", "nnpid", "mimo-pi", "pid-lowpass"} <= set(out["controllers"])


def test_birotor_through_the_registry_keeps_eq24(capsys):
    assert main(["simulate", "birotor", "--controller", "ctc", "--set", "lam=2.25", "--json"]) == 0
    assert close_across_machines(json.loads(capsys.readouterr().out)["iae"], EQ24_SEED1)


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["simulate", "wood-berry", "--set", "nosuch=1"], "--set nosuch: unknown setting"),
        (["simulate", "wood-berry", "--set", "kp=1,2,3"], "kp=[1.0, 2.0, 3.0]: need 2 value(s)"),
        (["simulate", "wood-berry", "--set", "T11=-1"], "T11=-1.0: a time constant must be > 0 min"),
        (["simulate", "nosuch"], "plant 'nosuch': not registered"),
        (["simulate", "wood-berry", "--controller", "ctc"], "controller 'ctc': not registered"),
        (["sweep", "wood-berry", "--vary", "Ts=1,1"], "a value is listed twice"),
        (["simulate", "wood-berry", "--plot", "/nonexistent/dir/p.png"], "--plot '/nonexistent/dir/p.png'"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(argv, needle, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1


def test_a_diverging_loop_stops_says_when_and_exits_3(capsys):
    code = main(["simulate", "wood-berry", "--set", "kp=40,-40", "--set", "ki=0,0", "--json", "--backend", "python"])
    out = json.loads(capsys.readouterr().out)
    assert code == 3 and out["status"] == "diverged" and 0 < out["t_stop"] < 100


EXAMPLE = str(Path(__file__).parent.parent / "examples" / "wood_berry.toml")


def test_a_plant_file_gives_the_registered_plant_bit_for_bit(capsys):
    from looplab.plants.from_file import load_plant

    a = R.simulate(load_plant(EXAMPLE), "pi", backend="python")
    b = R.simulate("wood-berry", "pi", backend="python")
    for name in ("xD", "xB", "R", "S"):
        assert np.array_equal(a[name], b[name])
    assert main(["simulate", EXAMPLE, "--controller", "pi", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["iae"] == b.metrics["iae"]


@pytest.mark.parametrize(
    "text, needle",
    [
        ("[plant]\nnum = [[[1.0]]]\n", "[plant] den: a transfer matrix needs both num and den"),
        ("[plant]\nnum = [[[1.0]]]\nden = [[[1.0, 1.0]]]\nbogus = 1\n", "[plant] bogus: unknown key"),
        (
            "[plant]\nnum = [[[1.0]]]\nden = [[[1.0, 1.0]]]\ninput_delay = [-1.0]\n",
            "dead times must be finite and >= 0",
        ),
        ("[plant]\nA = [[-1.0]]\nB = [[1.0]]\nC = [[1.0]]\n", "[plant] D: a state space needs A, B, C and D"),
        ("[plant\n", "Expected"),
        (
            "[plant]\nnum = [[[1.0]]]\nden = [[[1.0, 1.0]]]\n[scenario]\nTs = 1\nwhat = 2\n",
            "[scenario] what: unknown key",
        ),
    ],
)
def test_a_bad_plant_file_is_named_with_its_key(text, needle, tmp_path, capsys):
    f = tmp_path / "p.toml"
    f.write_text(text)
    assert main(["simulate", str(f)]) == 2
    err = capsys.readouterr().err.strip()
    assert str(f) in err and needle in err and len(err.splitlines()) == 1


def test_the_flagships_eq24_is_the_pinned_value_on_both_backends():
    """The paper's CTC run in the birotor's general records (smoothed steps, dead-time
    channel, the CTC behind the frame signature): Eq. 24 of seed 1 is the pinned value, and the
    interpreted and the compiled backend give the same run to the last bit."""
    from looplab.plants.birotor.setup import BirotorScenario
    from looplab.plants.birotor.system import general_engine_run

    s = BirotorScenario()
    a = general_engine_run(s, seed=1, backend="python")
    b = general_engine_run(s, seed=1, backend="numba")
    assert close_across_machines(a.metrics["iae"], EQ24_SEED1)
    assert b.metrics == a.metrics  # bit for bit: one machine, two backends
    for name in a.signals:
        assert np.array_equal(a.signals[name], b.signals[name]), name


def test_reference_model_and_chirp_against_independent_solutions():
    from looplab.engine.references import chirps, reference_model, smoothed_steps

    # a second-order reference model x_M under a unit step, against python-control's step response
    wn, z = 2.0, 0.7
    A = [[0.0, 1.0], [-wn * wn, -2 * z * wn]]
    B = [[0.0], [wn * wn]]
    plant = from_lti(control.tf([1.0], [1.0, 0.0]))
    ctrl = multiloop_pid(MultiLoopPID(kp=0.0, ki=0.0), 0.05, plant.outputs, plant.inputs, plant.u_min, plant.u_max)
    ref = reference_model(plant.outputs, A, B, [[1.0, 0.0]], [1.0], 0.05)
    res = simulate_system(plant, ctrl, ref, Run(duration=5.0), backend="python")
    t = res.time
    step = control.step_response(control.tf([wn * wn], [1.0, 2 * z * wn, wn * wn]), T=t)
    np.testing.assert_allclose(res[f"{plant.outputs[0]}_ref"], np.ravel(step.outputs), atol=1e-10)
    # chirp: its derivatives are those of its own samples (central differences)
    ch = chirps(plant.outputs, {plant.outputs[0]: {"f0": 0.1, "f1": 1.0, "duration": 4.0, "amplitude": 2.0}})
    from looplab.engine.frame import F_R, N_FRAME

    fr = np.zeros((N_FRAME, 1))
    vals = []
    for tt in (1.0 - 1e-5, 1.0, 1.0 + 1e-5):
        ch.kernel(ch.state0, ch.params, tt, True, fr)
        vals.append(fr[F_R:].copy())  # rows r, r', r
    assert (vals[2][0, 0] - vals[0][0, 0]) / 2e-5 == pytest.approx(vals[1][1, 0], rel=1e-6)
    assert (vals[2][1, 0] - vals[0][1, 0]) / 2e-5 == pytest.approx(vals[1][2, 0], rel=1e-5)
    # a reference discretised for another period is refused before any work
    with pytest.raises(ValueError, match=r"discretised for Ts=0.1"):
        simulate_system(plant, ctrl, smoothed_steps(plant.outputs, {}, 0.1), Run(duration=1.0))


@pytest.mark.parametrize("backend", ["python", "numba"])
def test_a_cascade_runs_its_outer_loop_every_nth_period(backend):
    """Position P every 5 periods around a velocity PI on a double integrator, against
    the exact ZOH solution written here (RK4 is exact on a double integrator)."""
    from looplab.controllers.cascade import cascade

    A, B, C = [[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], np.eye(2)
    plant = from_lti(control.ss(A, B, C, np.zeros((2, 1))), outputs=("pos", "vel"), inputs=("force",))
    h = 0.01
    outer = multiloop_pid(MultiLoopPID(kp=2.0, ki=0.0), 5 * h, plant.outputs, ("v_set",), (-1e300,), (1e300,))
    inner = multiloop_pid(
        MultiLoopPID(kp=8.0, ki=20.0, pairing=(1,)), h, plant.outputs, plant.inputs, plant.u_min, plant.u_max
    )
    ctrl = cascade(outer, inner, feeds=[1], ny=2)
    res = simulate_system(plant, ctrl, steps(plant.outputs, {"pos": 1.0}), Run(duration=3.0), backend=backend)
    x = np.zeros(2)
    vset, integ, pos = 0.0, 0.0, []
    for k in range(300):
        pos.append(x[0])
        if k % 5 == 0:
            vset = 2.0 * (1.0 - x[0])
        e = vset - x[1]
        integ += 20.0 * h * e
        u = 8.0 * e + integ
        x = np.array([x[0] + h * x[1] + 0.5 * h * h * u, x[1] + h * u])
    np.testing.assert_allclose(res["pos"], pos, rtol=0, atol=1e-12)
    assert abs(res["pos"][-1] - 1.0) < 0.05
    with pytest.raises(ValueError, match="not a whole multiple"):
        cascade(
            multiloop_pid(MultiLoopPID(kp=1.0, ki=0.0), 0.015, plant.outputs, ("v",), (-1.0,), (1.0,)),
            inner,
            feeds=[1],
            ny=2,
        )


def test_step_convergence_estimates_the_true_error_of_the_inner_step():
    """Euler at 4 inner steps per minute on Wood-Berry: the Richardson estimate against the
    error from the exact discrete solution, and the observed orders of Euler and RK4."""
    from looplab.engine.mimo import step_convergence

    pm = R.plant("wood-berry")
    cm = R.get_controller("pi", pm)
    p, c, s = R.split_settings({"substeps": "4", "integrator": "euler"}, pm, cm, pm.scenario())
    plant = pm.system(p)
    ctrl = cm.build(c, plant, s.Ts)
    ref = steps(plant.outputs, s.reference)
    chk = step_convergence(plant, ctrl, ref, s.run(), backend="python")
    res = simulate_system(plant, ctrl, ref, s.run(), backend="python")
    ys, _ = wood_berry_by_hand(c.kp, c.ki, (1.0, 0.0), 100)
    true = np.max(np.abs(res.outputs - ys.T))
    assert 0.5 * true < chk["error_estimate"] < 2.0 * true
    assert chk["observed_order"] == pytest.approx(1.0, abs=0.15) and not chk["ok"]
    rk = step_convergence(plant, ctrl, ref, replace_run(s.run(), "rk4"), backend="python")
    assert rk["observed_order"] == pytest.approx(4.0, abs=0.3) and rk["ok"]


def replace_run(run, integrator):
    import dataclasses

    return dataclasses.replace(run, integrator=integrator)


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["simulate", "wood-berry", "--set", "metric_window=5"], "metric_window=5.0: need two numbers t0,t1"),
        (["simulate", "wood-berry", "--set", "t_control=200"], "t_control=200.0: must be < the run length"),
    ],
)
def test_scenario_fields_are_checked_before_any_work(argv, needle, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1


def test_a_diverging_flagship_run_stops_at_the_first_measurement_beyond_the_sensor():
    """The controller frame's rule: the first measurement beyond the sensor's 90 deg stops
    the run before its command: that tick is not recorded, the run stops one period after the
    last recorded one."""
    from looplab.plants.birotor.model import TABLE2
    from looplab.plants.birotor.setup import BirotorScenario
    from looplab.plants.birotor.system import general_engine_run

    lag = TABLE2.replace(actuator="lag")
    for s in (BirotorScenario(plant=lag.replace(tau=0.2), model=lag), BirotorScenario(lam=10.0)):
        b = general_engine_run(s, seed=1, backend="numba")
        assert b.metrics["status"] == "diverged"
        assert b.metrics["t_stop"] < s.duration
        assert b.metrics["t_stop"] == pytest.approx(b.time[-1] + s.Ts, abs=1e-9)
        assert np.all(np.abs(b["alpha_meas"]) <= 90.0)  # the stopping tick is not recorded


@pytest.mark.parametrize("backend", ["python", "numba"])
def test_traced_controller_state_comes_back_as_a_named_trace(backend):
    """A pure integral controller: its command is its integral state, so the traced state
    (recorded after each period's step) equals the recorded command; the names are checked."""
    import dataclasses

    plant = from_lti(control.tf([1.0], [1.0, 1.0]), input_delay=0.5)
    ctrl = multiloop_pid(MultiLoopPID(kp=0.0, ki=0.3), 0.5, plant.outputs, plant.inputs, plant.u_min, plant.u_max)
    traced = dataclasses.replace(ctrl, traced=("integral",))
    ref = steps(plant.outputs, {plant.outputs[0]: 1.0})
    res = simulate_system(plant, traced, ref, Run(duration=10.0, substeps=4), backend=backend)
    plain = simulate_system(plant, ctrl, ref, Run(duration=10.0, substeps=4), backend=backend)
    assert np.array_equal(res["integral"], res[plant.inputs[0]]) and np.abs(res["integral"]).max() > 0.5
    assert np.array_equal(res[plant.outputs[0]], plain[plant.outputs[0]])  # tracing changes nothing else
    with pytest.raises(ValueError, match="traced"):
        dataclasses.replace(ctrl, traced=("a",) * 2)
    with pytest.raises(ValueError, match="plant has signals"):
        simulate_system(plant, dataclasses.replace(ctrl, traced=(plant.outputs[0],)), ref, Run(duration=1.0))


def test_final_states_are_the_exact_states_at_the_end_of_the_run():
    """A first-order lag K / (tau s + 1) under a sampled PI: the exact ZOH recursion
    (math.exp, written here) gives the state at every tick. The run's last record is the
    state at (n - 1) Ts, its final state the one at n Ts after the last period (not the last
    record), its final controller state the PI's integral after the last step; a batch
    returns the same, and a stopped run the state it stopped in."""
    import dataclasses
    import math

    K, tau, Ts, n, kp, ki = 2.0, 0.5, 0.1, 20, 0.8, 0.6
    plant = from_lti(control.ss([[-1.0 / tau]], [[K / tau]], [[1.0]], [[0.0]]))
    ctrl = dataclasses.replace(
        multiloop_pid(MultiLoopPID(kp=kp, ki=ki), Ts, plant.outputs, plant.inputs, plant.u_min, plant.u_max),
        traced=("integral",),
    )
    ref = steps(plant.outputs, {plant.outputs[0]: 1.0})
    run = Run(duration=n * Ts, substeps=20)
    res = simulate_system(plant, ctrl, ref, run, backend="python")
    a = math.exp(-Ts / tau)
    x, integ, xs = 0.0, 0.0, []
    for _ in range(n):
        xs.append(x)
        e = 1.0 - x
        integ += ki * Ts * e
        x = a * x + K * (1.0 - a) * (kp * e + integ)
    state = plant.states[0]
    np.testing.assert_allclose(res[state], xs, rtol=0, atol=1e-9)
    assert res.final_state[state] == pytest.approx(x, abs=1e-9)
    assert abs(res.final_state[state] - res[state][-1]) > 1e-3  # one period past the last record
    assert res.final_time == pytest.approx(n * Ts, abs=1e-12) and res.final_time == res.metrics["t_stop"]
    assert res.final_controller["integral"] == pytest.approx(integ, abs=1e-9)
    for b in run_system_batch([(plant, ctrl, ref, run, Sensors(), Disturbances(), s) for s in range(3)], "python"):
        assert b.final_state == res.final_state and b.final_controller == res.final_controller
    # a run stopped by its measurement limit ends in the state of the tick it stopped at
    low = dataclasses.replace(plant, y_limit=(0.7,))
    r = simulate_system(low, ctrl, ref, run, backend="python")
    k = next(i for i, v in enumerate(xs) if v > 0.7)
    assert r.status == "diverged" and r.final_time == pytest.approx(k * Ts)
    assert r.final_state[state] == pytest.approx(xs[k], abs=1e-9) and r.final_time < res.final_time
