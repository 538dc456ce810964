"""Data-driven loop shaping (book chapter 7): the filter bank, the constraints of Theorems
1-3 against their defining inequalities, the LP against an analytic optimum, the conic
problem against the LP, and the Section 5 designs against Eqs. 54-55."""

import json

import numpy as np
import pytest

import looplab.tuning.ddls.procedure as P
from looplab.cli.main import main
from looplab.plants.wood_berry import CH07_EQ53
from looplab.studies.ch07.experiment import EQ54, EQ55, DesignOptions, design_from_engine, simulate_pid
from looplab.tuning.ddls import DDLSOptions, FilterBank, Record, design
from looplab.tuning.ddls import constraints as C
from looplab.tuning.ddls.filters import psi_hat
from looplab.tuning.multiloop import MultiLoopGains


@pytest.fixture(scope="module")
def pi_design():
    return design_from_engine(DesignOptions(noise_var=0.0, substeps=1))


@pytest.fixture(scope="module")
def records():
    from looplab.studies.ch07.experiment import experiments

    return experiments(DesignOptions(noise_var=0.0, substeps=1))


def test_filter_peak_and_discretisation():
    from scipy.signal import sosfreqz

    a = 0.5
    w = np.linspace(0.5, 2.0, 20001)
    g = np.abs(psi_hat(1j * w, a))
    assert w[np.argmax(g)] == pytest.approx(np.sqrt(1 + a * a), rel=1e-4)  # Eq. 47's peak
    assert g.max() == pytest.approx(1.0, rel=1e-6)
    bank = FilterBank(method="bilinear")
    dt = 0.05
    for wi in (0.1, 1.0):
        ww = np.array([0.7, 1.0, 1.5]) * wi
        _, h = sosfreqz(bank.sos(wi, dt), worN=ww * dt)
        assert np.abs(h) == pytest.approx(np.abs(bank.freq(wi, ww)), rel=0.01)


def _rand_set(rng, n=400, m=2, v=2):
    e = rng.normal(size=(n, m))
    Phi = rng.normal(size=(m, n, v))
    return C.DataSet(e, Phi, np.full(n, 0.05))


def test_theorem1_plane_is_sufficient_and_contains_k_a():
    rng = np.random.default_rng(3)
    d = _rand_set(rng)
    x_a = np.array([0.3, 0.1, -0.2, 0.05])
    ok_a, _r_a = C.satisfies_17(d, x_a, 1.5)
    assert ok_a
    lin = C.theorem1(d, 1.5, x_a)
    assert lin.q0 < 1 and lin.a @ x_a > lin.b  # Lemma 3
    n_in = 0
    for _ in range(3000):
        x = x_a + rng.normal(scale=2.0, size=4)
        if lin.a @ x > lin.b:
            n_in += 1
            assert C.satisfies_17(d, x, 1.5)[0]  # Theorem 1: the plane implies (17)
    assert n_in > 300


def test_theorem2_cone_is_equivalent_and_theorem3_sufficient():
    rng = np.random.default_rng(4)
    d = _rand_set(rng)
    g2 = 0.8
    cone = C.theorem2_cone(d, g2)
    for _ in range(2000):
        x = rng.normal(scale=0.5, size=4)
        lhs = cone.beta * np.sum((cone.R @ x) ** 2)
        assert (lhs < cone.p @ x + cone.c) == (C.ratio_18(d, x) < g2)
    lin = C.theorem2_linear(d)  # gamma2 = 1
    for _ in range(500):
        x = rng.normal(scale=0.5, size=4)
        assert (lin.a @ x > lin.b) == (C.ratio_18(d, x) < 1)
    x_a = np.array([0.05, 0.0, 0.05, 0.0])
    g3 = 1.3
    assert C.ratio_18(d, x_a) < g3
    t3 = C.theorem3(d, g3, x_a)
    assert t3.a @ x_a > t3.b
    for _ in range(2000):
        x = x_a + rng.normal(scale=1.0, size=4)
        if t3.a @ x > t3.b:
            assert C.ratio_18(d, x) < g3


def test_lp_optimum_of_a_static_plant_is_analytic():
    # y = g e: (17) for a P controller is |1 + kp g| > 1/gamma1; the tangent plane through
    # u0 is exact in one dimension, so min kp = (1/gamma1 - 1)/g for any excitation
    rng = np.random.default_rng(5)
    g, gamma1 = 2.5, 1.5
    e = np.cumsum(rng.normal(size=(600, 1)), axis=0)
    rec = Record(e, g * e, 0.05)
    opt = DDLSOptions(gamma1=gamma1, bank=FilterBank(0.5, 2.0, 5), objective=(-1.0, 0.0), bounds=((None, None), (0, 0)))
    res = design([rec], opt, MultiLoopGains((0.2,), (0.0,)))
    assert res.gains.kp[0] == pytest.approx((1 / gamma1 - 1) / g, rel=1e-6)


def test_conic_equals_lp_when_gamma2_is_inactive_and_binds_when_active(records):
    lp = design(records, DDLSOptions(gamma1=1.2), MultiLoopGains((0.1, 0.1), (0.0, 0.0)))
    rho = max(C.ratio_18(d, lp.x) for d in lp.data)
    assert rho < 0.9
    conic = design(records, DDLSOptions(gamma1=1.2, gamma2=0.9), MultiLoopGains((0.1, 0.1), (0.0, 0.0)))
    assert conic.solver.startswith("cvxpy")
    assert conic.x == pytest.approx(lp.x, rel=1e-4, abs=1e-7)
    tight = design(records, DDLSOptions(gamma1=1.2, gamma2=0.6), MultiLoopGains((0.1, 0.1), (0.0, 0.0)))
    assert tight.J < lp.J
    assert max(C.ratio_18(d, tight.x) for d in tight.data) <= 0.6 * (1 + 1e-5)


def test_pi_design_against_eq54(pi_design):
    g = pi_design["gains"]
    # goal of the issue: K_I within 5 %, K_P within 25 % of the printed gains (noise-free)
    assert np.array(g.ki) == pytest.approx(EQ54["k_i"], rel=0.05)
    assert np.array(g.kp) == pytest.approx(EQ54["k_p"], rel=0.25)
    ev = pi_design["evaluation"]
    assert ev["stable"]
    assert ev["max_sigma_S_I"] > 1.5  # the text: (17) is only necessary, max sigma exceeds gamma1
    assert pi_design["lp"]["K_a_inside"]


def test_pid_design_against_eq55(records):
    out = design_from_engine(DesignOptions(variant="pid", noise_var=0.0, substeps=1), records=records)
    g = out["gains"]
    assert g.tf == EQ55["lowpass"]
    assert np.array(g.ki) == pytest.approx(EQ55["k_i"], rel=0.05)
    assert np.array(g.kp) == pytest.approx(EQ55["k_p"], rel=0.25)
    assert np.array(g.kd) == pytest.approx(EQ55["k_d"], rel=0.25)
    assert out["evaluation"]["stable"]


def test_constraint_holds_on_new_data(pi_design):
    # a third experiment the design never saw: another data controller, both set points at once
    x = pi_design["result"].x
    opt = DesignOptions(noise_var=0.0, substeps=1).ddls()
    K = MultiLoopGains((0.05, 0.05), (0.002, 0.001))
    r = simulate_pid(CH07_EQ53, K, {"xD": 1.0, "xB": -0.5}, 150.0, 0.05, 0.0, 0, 1)
    rec = Record(np.column_stack([r["R"], r["S"]]), np.column_stack([r["xD_meas"], r["xB_meas"]]), 0.05)
    for d in P.data_sets([rec], opt):
        ok, ratio = C.satisfies_17(d, x, 1.5)
        assert ok, (d.tag, ratio)


def test_bad_options_name_themselves():
    with pytest.raises(ValueError, match="gamma1"):
        DDLSOptions(gamma1=1.0)
    with pytest.raises(ValueError, match="form"):
        DDLSOptions(form="PD")
    with pytest.raises(ValueError, match="alpha"):
        FilterBank(alpha=0.0)
    with pytest.raises(ValueError, match="variant"):
        DesignOptions(variant="lqr")


def test_cli_multiloop_ddls_json(capsys):
    argv = ["tune", "multiloop", "--plant", "wood-berry-ch07", "--method", "ddls", "--noise-var", "0", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["k_i"] == pytest.approx(EQ54["k_i"], rel=0.05)
    assert main(["tune", "multiloop", "--plant", "wood-berry", "--method", "ddls"]) == 2
    assert "wood-berry-ch07" in capsys.readouterr().err


def test_near_optimal_ranges_contain_the_optimum(pi_design):
    from looplab.tuning.ddls import near_optimal

    res = pi_design["result"]
    tight = near_optimal(res, 1e-9)
    loose = near_optimal(res, 0.01)
    for k, name in enumerate(("k_p", "k_i")):
        for i in range(2):
            v = res.x[i * 2 + k]
            assert tight[name][i] == pytest.approx([v, v], rel=1e-4)
            lo, hi = loose[name][i]
            assert lo <= v + 1e-12 and v - 1e-12 <= hi


def test_diag_lti_kernel_same_bits_on_both_backends():
    from looplab.studies.ch07.closed_loop import step_run

    g = MultiLoopGains((0.383, 0.118), (0.0798, 0.0246), (0.477, 0.247), tf=0.1)
    a = step_run(CH07_EQ53, g, "xD", T=5.0, backend="python")
    b = step_run(CH07_EQ53, g, "xD", T=5.0, backend="numba")
    for k in ("xD", "xB", "R", "S"):
        assert np.array_equal(a.signals[k], b.signals[k]), k


def test_diag_lti_is_the_continuous_controller():
    # Tustin of (kp + ki/s + kd s)/(tf s + 1) against the continuous response at low frequency
    from scipy.signal import dfreqresp, dlti

    from looplab.studies.ch07.closed_loop import loop_ss

    A, B, Cc, D = loop_ss(0.383, 0.0798, 0.477, 0.1, 0.05)
    w = np.array([0.05, 0.3, 1.0])
    _, h = dfreqresp(dlti(A, B[:, None], Cc[None], [[D]], dt=0.05), w * 0.05)
    s = 1j * w
    k = (0.383 + 0.0798 / s + 0.477 * s) / (0.1 * s + 1)
    assert np.squeeze(h) == pytest.approx(k, rel=0.01)


def test_pid_lowpass_registered_controller_pairs_and_runs():
    from looplab import registry
    from looplab.controllers.diagonal_lti import PIDLowpass, PIDLowpassParams
    from looplab.engine.frame import F_R, F_Y, N_FRAME

    pm = registry.plant("wood-berry")
    plant = pm.system(pm.params())
    # P only (tf = 0, ki = 0): u = kp e exactly; loop 0 reads output 1, loop 1 output 0
    ctrl = PIDLowpass().build(PIDLowpassParams(kp=(2.0, -3.0), pairing=(1, 0)), plant, 1.0)
    frame = np.zeros((N_FRAME, 2))
    frame[F_R], frame[F_Y] = (1.0, 0.5), (0.25, 0.125)
    u = np.zeros(2)
    ctrl.step(ctrl.state0.copy(), ctrl.params, frame, u)
    assert u.tolist() == pytest.approx([2.0 * (0.5 - 0.125), -3.0 * (1.0 - 0.25)])
    with pytest.raises(ValueError, match="pairing"):
        PIDLowpass().build(PIDLowpassParams(kp=(1.0, 1.0), pairing=(0, 2)), plant, 1.0)
    with pytest.raises(ValueError, match="needs a lowpass"):
        PIDLowpass().build(PIDLowpassParams(kd=(1.0,)), plant, 1.0)
    with pytest.raises(ValueError, match="rings"):  # Eq. 55's tf = 0.1 at the scenario's Ts = 1
        PIDLowpass().build(PIDLowpassParams(kd=(0.477, -0.247), tf=(0.1,)), plant, 1.0)
    # Eq. 55's gains on the sign-changed column through the registry: a stable run, zero final error
    from dataclasses import replace

    from looplab.plants.wood_berry import CH07_EQ53

    cm = registry.get_controller("pid-lowpass", pm)
    c = PIDLowpassParams(kp=(0.383, 0.118), ki=(0.0798, 0.0246), kd=(0.477, 0.247), tf=(0.1,))
    s = replace(pm.scenario(), Ts=0.05, duration=200.0, substeps=1, reference={"xD": 1.0})
    res = pm.simulate(CH07_EQ53, cm, c, s, backend="python")
    assert res.status == "ok"
    assert abs(res.signals["xD"][-1] - 1.0) < 1e-2 and abs(res.signals["xB"][-1]) < 1e-2
