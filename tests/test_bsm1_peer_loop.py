"""The like-for-like closed loop on bsm2-python's plant, the W-method's Jacobian reuse
against LSODA, and the readings of the chapter's Benchmark row (the long runs are in
benchmarks/bench_bsm1.py)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from looplab.plants.bsm1 import model as M
from looplab.plants.bsm1.benchmark import open_loop_steady_state
from looplab.plants.bsm1.simulate import DefaultControl, closed_loop_steady_state, run_default_control, run_open_loop

pytest.importorskip("bsm2_python")

TS = 1 / 2880


@pytest.fixture(scope="module")
def x_ol():
    return open_loop_steady_state()


@pytest.fixture(scope="module")
def x_cl(x_ol):
    return closed_loop_steady_state(x_ol, DefaultControl())


def test_bsm2_python_pid_does_not_integrate():
    """Why bsm2-python's BSM1CL is not the default strategy: its PID (0.0.16) sets its
    integral to ``e dt / T_i`` each call instead of adding it, so a constant error gives a
    constant command (a proportional controller), where a PI ramps."""
    from bsm2_python.bsm2.aerationcontrol import PID

    pid = PID(k=1.0, t_i=0.01, t_d=0.0, t_t=1.0, offset=0.0, min_value=-1e9, max_value=1e9, setpoint=1.0)
    u = [pid.output(0.0, 0.001) for _ in range(50)]  # error 1 for 0.05 d = 5 T_i
    assert u[-1] == pytest.approx(u[1], rel=1e-12)  # flat: no integral action
    assert u[-1] == pytest.approx(1.0 + 0.001 / 0.01, rel=1e-12)  # K e + K e dt / T_i, once
    # a PI would have reached K e (1 + t / T_i) = 6 by then


#: the loops' measured variables on both plants over 0.2 d agree to these (g/m3; measured:
#: S_O,5 1.1e-5, S_NO,2 2.7e-3: bsm2-python's splitting at 30 s), and a 10 % change of one
#: controller constant on bsm2-python's side breaks them (measured: K_O 8.9e-5, K_N 3.1e-2,
#: T_i,N 1.8e-2)
TOL_SO5, TOL_SNO2 = 3e-5, 6e-3
DAYS = 0.2


@pytest.fixture(scope="module")
def ours(x_cl):
    r = run_default_control(*x_cl, "dry", DAYS, TS, DefaultControl())
    assert r.status == "ok"
    return r


def _theirs(x_cl, control=DefaultControl()):
    from looplab.plants.bsm1.peer import bsm2_python_default_control

    return bsm2_python_default_control(*x_cl, "dry", DAYS, TS, control)


def _diffs(ours, theirs):
    # looplab's tick j applies the command computed from the state at j Ts; bsm2-python's
    # step j too (its rows are the states after the step: at (j + 1) Ts)
    n = min(ours.time.size - 1, theirs["kla5"].size)
    m = theirs["m"]
    return n, {
        "S_O5": float(np.max(np.abs(ours.states[4 * 13 + 7, 1 : n + 1] - m.y_out5_all[:n, 7]))),
        "S_NO2": float(np.max(np.abs(ours.states[1 * 13 + 8, 1 : n + 1] - m.y_out2_all[:n, 8]))),
    }


def test_default_strategy_on_bsm2_python_plant_follows_looplab(x_cl, ours):
    """The same PI loops on both plants for 0.2 d of the dry influent: the controlled
    variables, the commands and the effluent agree to bsm2-python's splitting error, while
    the loops moved K_La5 and Q_intr far more than that."""
    theirs = _theirs(x_cl)
    n, d = _diffs(ours, theirs)
    assert d["S_O5"] < TOL_SO5 and d["S_NO2"] < TOL_SNO2, d
    kla_o, q_o = ours.signals["KLa5_applied"][:n], ours.signals["Q_intr_applied"][:n]
    assert np.max(np.abs(kla_o - theirs["kla5"][:n])) < 0.01 * np.ptp(kla_o)
    assert np.max(np.abs(q_o - theirs["q_intr"][:n])) < 0.01 * np.ptp(q_o)
    assert np.ptp(kla_o) > 20.0 and np.ptp(q_o) > 2000.0  # the loops did work
    eff = M.effluent(ours.states[:, 1 : n + 1].T)
    for name, c in (("S_NH", 9), ("S_NO", 8), ("TSS", 13)):
        a, b = eff[name], theirs["effluent"][:n, c]
        assert np.max(np.abs(a - b)) < 3e-3 * np.max(np.abs(b)), name


@pytest.mark.parametrize(
    "field,value,var", [("k_o", 550.0, "S_O5"), ("k_n", 16500.0, "S_NO2"), ("ti_n", 0.055, "S_NO2")]
)
def test_like_for_like_loop_sees_a_ten_percent_controller_change(x_cl, ours, field, value, var):
    _, d = _diffs(ours, _theirs(x_cl, replace(DefaultControl(), **{field: value})))
    assert d[var] > {"S_O5": TOL_SO5, "S_NO2": TOL_SNO2}[var], d


def test_peer_loop_refuses_a_sensor_it_does_not_model(x_cl):
    from looplab.plants.bsm1.peer import bsm2_python_default_control

    with pytest.raises(ValueError, match="ideal sensors"):
        bsm2_python_default_control(*x_cl, "dry", 0.01, TS, replace(DefaultControl(), no3_sensor_delay=0.007))


def test_jacobian_reuse_chosen_by_convergence_against_lsoda(x_ol):
    """The dynamic runs' ``jacobian_every`` (10, benchmarks/bench_bsm1.py) against LSODA
    (rtol 1e-8) on the open loop over 0.25 d of the dry influent: as close to it as the
    every-step Jacobian (measured: S_NH 2.9e-4 against 3.0e-4, TSS 9.0e-4 against 1.2e-3),
    where k = 20 strays (S_NH 1.4e-2, TSS 6.0e-2)."""
    from looplab.plants.bsm1.lsoda import lsoda_open_loop

    days = 0.25
    ref = M.effluent(lsoda_open_loop(x_ol, days, "dry")["states"].T)
    err = {}
    for k in (1, 10, 20):
        r = run_open_loop(x_ol, days, TS, "dry", jacobian_every=k)
        e = M.effluent(r.states[:, : ref["S_NH"].size].T)
        err[k] = {c: float(np.max(np.abs(e[c] - ref[c])) / np.max(np.abs(ref[c]))) for c in ("S_NH", "S_NO", "TSS")}
    for c in ("S_NH", "S_NO", "TSS"):
        assert err[1][c] < 5e-3, (c, err[1])
        assert err[10][c] < 1.5 * err[1][c], (c, err)
    assert min(err[20][c] / err[1][c] for c in err[1]) > 5.0, err


def test_readings_reject_an_unknown_name(x_ol):
    from looplab.plants.bsm1.readings import benchmark_readings

    with pytest.raises(ValueError, match="allowed"):
        benchmark_readings(x_ol, names=("ideal", "made-up"))


def test_cli_refuses_a_bad_jacobian_reuse(cli):
    rc, _, err = cli("bsm1", "simulate", "--jacobian-every", "0")
    assert rc == 2 and "--jacobian-every=0" in err and len(err.strip().splitlines()) == 1


def test_cli_refuses_the_protocol_start_for_the_open_loop(cli):
    rc, _, err = cli("bsm1", "simulate", "--control", "open-loop", "--start", "dry-after-dry")
    assert rc == 2 and "--start='dry-after-dry'" in err and len(err.strip().splitlines()) == 1


def test_a_run_continues_where_the_last_one_ended(x_cl):
    """``end_of_run`` (the protocol's dry-after-dry start): two runs of 60 periods, the second
    from the first's final plant state and PI integrals, end where one run of 120 ends
    (constant influent, so the file's restart at row 0 changes nothing; the loop starts off
    its equilibrium, so it moves)."""
    from looplab.plants.bsm1.simulate import end_of_run

    x, kla5, q_intr = x_cl
    half = 60.5 * TS  # a run has floor(duration / Ts) periods
    one = run_default_control(x, kla5 + 30.0, q_intr, "constant", 120.5 * TS, TS)
    first = run_default_control(x, kla5 + 30.0, q_intr, "constant", half, TS)
    second = run_default_control(*end_of_run(first), "constant", half, TS)
    assert one.final_time == pytest.approx(120 * TS) and first.final_time == pytest.approx(60 * TS)
    x_one, k_one, q_one = end_of_run(one)
    x_two, k_two, q_two = end_of_run(second)
    assert np.ptp(one.signals["KLa5_applied"]) > 10.0
    np.testing.assert_allclose(x_two, x_one, rtol=1e-12, atol=1e-12)
    assert (k_two, q_two) == pytest.approx((k_one, q_one), rel=1e-12)
