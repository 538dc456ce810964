"""Chapter 4's plants and controllers against independent truths: the SRM loop against its
exact zero-order-hold discretisation (scipy), the ARX recursion by hand, Eq. 10 against the
Control Tutorials motor's transfer function (python-control), the FPID's FLC against
scikit-fuzzy, the NN-PID's update against a numpy matrix implementation; compiled steps
equal interpreted ones bit for bit. The offline tuning: differential evolution on test
functions of known optimum, its criterion against the plain loop; the chapter's own BLDC
motor: Eq. 10 stepped by semi-implicit Euler by hand against Eq. 25 typed from the seed."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg

from looplab.controllers import fpid as FP
from looplab.controllers import nnpid as NN
from looplab.engine.frame import F_R, F_Y
from looplab.engine.mimo import simulate_system
from looplab.plants.bldc import BLDC, ARXParams, StateSpaceParams, state_space_plant
from looplab.plants.srm import SRM, SRMParams, srm_plant


def _srm_run(inverter="literal", kick=True, duration=3.0, Ts=1e-3, substeps=20, fuzzy=False, t_load=1.5):
    srm = SRM()
    sc = replace(
        srm.scenario(), Ts=Ts, duration=duration, substeps=substeps, disturbances=((t_load, 99.0, 50.0, "T_L"),)
    )
    ctrl = FP.FPID() if fuzzy else FP.CPID()
    rec = srm.records(SRMParams(inverter=inverter), ctrl, FP.FPIDParams(kick=kick), sc)
    return simulate_system(*rec, backend="python")


def _zoh_loop(params: SRMParams, kick: bool, duration: float, Ts: float, t_load: float):
    """The same sampled loop with the plant discretised exactly (matrix exponential)."""
    kc = params.kc * (params.T if params.inverter == "literal" else 1.0)
    A = np.array(
        [
            [-1 / params.T, 0, 0],
            [params.ku / params.J, -(params.B + params.kw) / params.J, 0],
            [0, params.kn / params.Tw, -1 / params.Tw],
        ]
    )
    B = np.array([[kc / params.T, 0], [0, -1 / params.J], [0, 0]])
    M = scipy.linalg.expm(np.block([[A, B], [np.zeros((2, 5))]]) * Ts)
    Ad, Bd = M[:3, :3], M[:3, 3:]
    x = np.zeros(3)
    n = int(round(duration / Ts))
    om = np.zeros(n)
    i_acc, e_prev = 0.0, None
    for k in range(n):
        om[k] = x[1]
        e = 100.0 - x[2]
        if e_prev is None:
            e_prev = 0.0 if kick else e
        d = (e - e_prev) / Ts
        e_prev = e
        i_acc += 7.0 * Ts * e
        u = 5.0 * e + i_acc + 2.0 * d
        w = 50.0 if k * Ts >= t_load - 1e-12 else 0.0
        x = Ad @ x + Bd @ np.array([u, w])
    return om


@pytest.mark.parametrize("kick", [False, True])
def test_srm_cpid_equals_exact_discretisation(kick):
    r = _srm_run(kick=kick)
    ref = _zoh_loop(SRMParams(), kick, 3.0, 1e-3, 1.5)
    np.testing.assert_allclose(r["omega"], ref, rtol=0, atol=2e-4 * 100)


def test_srm_literal_reading_matches_the_continuous_loop_and_python_control():
    """With the derivative kick (a continuous PID's impulse) the 1 ms loop peaks as the
    continuous loop of python-control does (103.68 rad/s at 2.61 s, the digest's check)."""
    import control

    Gu, _, Gw = SRMParams().transfer()
    s = control.tf("s")
    T = control.feedback((5 + 7 / s + 2 * s) * Gu, Gw)
    t = np.linspace(0, 6, 6001)
    y = control.step_response(100 * T, t).outputs
    r = _srm_run(kick=True, duration=6.0, substeps=4, t_load=50.0)
    assert float(r["omega"].max()) == pytest.approx(float(np.max(y)), abs=0.05)
    # after the first 50 ms (the kick's impulse, sampled) the traces agree to 0.1 rad/s ...
    late = r.time > 0.05
    assert np.max(np.abs(np.interp(r.time, t, y) - r["omega"])[late]) < 0.1
    # ... and a 10 % error in k_u is seen
    Gu2, _, _ = replace(SRMParams(), ku=1.1 * 22.45).transfer()
    y2 = control.step_response(100 * control.feedback((5 + 7 / s + 2 * s) * Gu2, Gw), t).outputs
    assert np.max(np.abs(np.interp(r.time, t, y2) - r["omega"])[late]) > 1.0


def test_srm_window_reading_has_the_literal_dc_gain():
    r = _srm_run(inverter="window", kick=False, duration=3.0, substeps=4)
    lit = _srm_run(inverter="literal", kick=False, duration=3.0, substeps=4)
    # same DC gain, an inverter lag of the same order: the two speeds stay within 1 rad/s
    assert np.max(np.abs(r["omega"] - lit["omega"])) < 1.0


def test_bldc_arx_is_eq25():
    b = BLDC()
    sc = b.scenario()
    r = b.simulate(ARXParams(), FP.CPID(), FP.FPIDParams(kp0=0.1, ki0=20.0, kd0=0.0, fuzzy=False), sc, backend="python")
    y, u = r["omega"], r["u"]
    pred = 0.417 * y[1:-1] + 0.102 * y[:-2] + 3.058 * u[1:-1]
    np.testing.assert_allclose(y[2:], pred, rtol=1e-12, atol=1e-12)
    assert ARXParams().dc_gain() == pytest.approx(6.358, abs=1e-3)


def test_bldc_state_space_is_the_tutorial_motor():
    import control

    p = StateSpaceParams()
    A, B, C, D = p.matrices()
    G = control.ss2tf(control.ss(A, B[:, :1], C, D[:, :1]))
    s = control.tf("s")
    ref = 0.01 / ((0.01 * s + 0.1) * (0.5 * s + 1) + 0.01**2)  # K / ((J s + b)(L s + R) + K^2)
    np.testing.assert_allclose(G.num[0][0] / G.den[0][0][0], ref.num[0][0] / ref.den[0][0][0], rtol=1e-12)
    np.testing.assert_allclose(G.den[0][0] / G.den[0][0][0], ref.den[0][0] / ref.den[0][0][0], rtol=1e-12)
    plant = state_space_plant(p)
    x, dx = np.array([0.3, -2.0]), np.zeros(2)
    plant.deriv(x, np.array([1.5]), np.array([0.2]), plant.params, dx)
    np.testing.assert_allclose(dx, A @ x + B @ [1.5, 0.2], rtol=1e-14)


def _frames(n, seed, ref=100.0):
    rng = np.random.default_rng(seed)
    y = np.cumsum(rng.normal(0, 3, n)) + np.linspace(0, ref, n)
    out = np.zeros((n, 5, 2))
    out[:, F_Y, 0] = y
    out[:, F_R, 0] = ref
    return out


def test_fpid_flc_equals_skfuzzy_and_returns_to_k0():
    pytest.importorskip("skfuzzy.control")
    from looplab.controllers.fuzzy.reference import to_skfuzzy

    prm = FP.FPIDParams()
    ctrl = FP.fpid(prm, 1e-3, srm_plant())
    fs = replace(prm.flc(), fuzzify="sampled")  # scikit-fuzzy interpolates; triangles on the grid agree
    sim, _, _ = to_skfuzzy(fs)
    s = ctrl.state0.copy()
    u = np.zeros(1)
    frames = _frames(200, 1)
    es, ecs, ks = [], [], []
    for fr in frames:
        e_prev = s[FP.S.ep] if s[FP.S.on] else fr[F_R, 0] - fr[F_Y, 0]
        ctrl.step(s, ctrl.params, fr, u)
        e = fr[F_R, 0] - fr[F_Y, 0]
        es.append(e * prm.ke)
        ecs.append((e - e_prev) / 1e-3 * prm.kec)
        ks.append([s[FP.S.kp] - 5.0, s[FP.S.ki] - 7.0, s[FP.S.kd] - 2.0])
    sim.input["e"] = np.array(es)
    sim.input["ec"] = np.array(ecs)
    sim.compute()
    ref = np.column_stack([sim.output[n] for n in ("dKp", "dKi", "dKd")])
    np.testing.assert_allclose(np.array(ks), ref, rtol=0, atol=1e-9)
    # at rest (e = ec = 0): Table 1's ZO/ZO and Liu's Delta-Ki ZO give K0 back; Liu's Delta-Kd has NS there
    s = ctrl.state0.copy()
    fr = np.zeros((5, 2))
    ctrl.step(s, ctrl.params, fr, u)
    ctrl.step(s, ctrl.params, fr, u)
    assert abs(s[FP.S.kp] - 5.0) < 1e-12 and abs(s[FP.S.ki] - 7.0) < 1e-12
    assert s[FP.S.kd] == pytest.approx(2.0 - 0.2, abs=1e-9)


def test_fpid_and_nnpid_compiled_equal_interpreted_bit_for_bit():
    from looplab.core.kernel import compiled

    plant = srm_plant()
    for ctrl in (
        FP.fpid(FP.FPIDParams(mf="gauss", tables="liu", kick=True), 1e-3, plant),
        NN.nnpid(NN.NNPIDParams(bias=True, gain_scale=(0.2, 0.05, 0.1), seed=3), 1e-3, plant),
    ):
        fn = compiled(ctrl.step)
        s1, s2 = ctrl.state0.copy(), ctrl.state0.copy()
        u1, u2 = np.zeros(1), np.zeros(1)
        for fr in _frames(300, 2):
            ctrl.step(s1, ctrl.params, fr, u1)
            fn(s2, ctrl.params, fr, u2)
            assert u1.tobytes() == u2.tobytes()
        assert s1.tobytes() == s2.tobytes()


def _nn_reference(p: NN.NNPIDParams, frames, Ts):
    """The NN-PID's equations in numpy matrices (incremental form, sign Jacobian, exact g')."""
    W, V = p.initial_weights()
    dW, dV = np.zeros_like(W), np.zeros_like(V)
    sc = np.array(p.gain_scale)
    e1 = e2 = u1 = u2 = 0.0
    y1 = None
    us = []
    for fr in frames:
        r, y = fr[F_R, 0], fr[F_Y, 0]
        e = r - y
        y1 = y if y1 is None else y1
        x = np.array([r, y, e, 1.0][: W.shape[1]])
        O = np.tanh(W @ x)
        N = V @ O
        K = sc * (1 + np.tanh(N)) / 2
        epid = np.array([e - e1, e, e - 2 * e1 + e2])
        u = u1 + K @ epid
        q = (y - y1) / (u1 - u2 + 1e-7)
        jac = math.copysign(1.0, q) if q != 0 else 0.0
        d3 = e * jac * epid * sc * (1 - np.tanh(N) ** 2) / 2
        d2 = (1 - O**2) * (V.T @ d3)
        dW = p.eta * np.outer(d2, x) + p.alpha * dW
        dV = p.eta * np.outer(d3, O) + p.alpha * dV
        W, V = W + dW, V + dV
        e2, e1, u2, u1, y1 = e1, e, u1, u, y
        us.append(u)
    return np.array(us), W, V


@pytest.mark.parametrize("bias", [False, True])
def test_nnpid_equals_numpy_matrix_implementation(bias):
    p = NN.NNPIDParams(
        bias=bias, gain_scale=(0.2, 0.05, 0.1), eta=0.05, alpha=0.3, seed=5
    )  # large eta: visible learning
    frames = _frames(200, 4, ref=10.0)
    ctrl = NN.nnpid(p, 1e-3, srm_plant())
    s, u = ctrl.state0.copy(), np.zeros(1)
    ours = []
    for fr in frames:
        ctrl.step(s, ctrl.params, fr, u)
        ours.append(u[0])
    ref, W, V = _nn_reference(p, frames, 1e-3)
    np.testing.assert_allclose(ours, ref, rtol=1e-10, atol=1e-10)
    nin = 4 if bias else 3
    ow, _, ov, *_ = NN.nn_offsets(nin, 5)
    np.testing.assert_allclose(s[ow : ow + 5 * nin].reshape(5, nin), W, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(s[ov : ov + 15].reshape(3, 5), V, rtol=1e-10, atol=1e-12)
    W0, _V0 = p.initial_weights()
    assert np.abs(W - W0).max() > 1e-4  # it learned


def test_literal_nnpid_diverges_and_scaled_settles():
    """The digest's check: gains in (0, 1) near 0.5 destabilise Eq. 25 (P alone needs Kp < 0.43)."""
    b = BLDC()
    sc = b.scenario()
    lit = b.simulate(ARXParams(), NN.NNPID(), NN.NNPIDParams(seed=2), sc, backend="python")
    assert lit.status == "diverged" or np.max(np.abs(lit["omega"])) > 50
    ok = b.simulate(ARXParams(), NN.NNPID(), NN.NNPIDParams(seed=2, gain_scale=(0.2, 0.05, 0.1)), sc, backend="python")
    assert ok.status == "ok" and abs(ok["omega"][-1] - 10.0) < 0.05


def test_bad_settings_are_one_line():
    with pytest.raises(ValueError, match="inverter='lit'"):
        SRMParams(inverter="lit")
    with pytest.raises(ValueError, match="tables='x'"):
        FP.FPIDParams(tables="x")
    with pytest.raises(ValueError, match="jacobian='exact'"):
        NN.NNPIDParams(jacobian="exact")
    with pytest.raises(ValueError, match="gain_scale"):
        NN.NNPIDParams(gain_scale=(1.0, 0.0, 1.0))
    with pytest.raises(ValueError, match="sample_time"):
        ARXParams(sample_time=0.0)


# -- the offline tuning (studies/ch04/tuning.py): DE as the GA's stand-in, the exact criterion ---


def test_de_finds_the_known_optimum_of_test_functions():
    from looplab.studies.ch04 import tuning as T

    def rosen(x):  # Rosenbrock: minimum 0 at (1, 1, 1)
        x = np.asarray(x)
        return float(np.sum(100.0 * (x[1:] - x[:-1] ** 2) ** 2 + (1 - x[:-1]) ** 2))

    r = T.tune(rosen, [(-2.0, 2.0)] * 3, seed=0)
    np.testing.assert_allclose(r["x"], [1.0, 1.0, 1.0], atol=1e-5)
    assert r["fun"] < 1e-10 and r["history"] and r["history"][-1] >= r["fun"] - 1e-12

    # a bowl whose minimum is the chapter's printed gains: DE would find them if they were the optimum
    def bowl(x):
        return float((x[0] - 5) ** 2 + 3 * (x[1] - 7) ** 2 + 10 * (x[2] - 2) ** 2 + 0.5 * (x[0] - 5) * (x[1] - 7))

    r = T.tune(bowl, [(0.0, 5000.0)] * 3, seed=1)
    np.testing.assert_allclose(r["x"], [5.0, 7.0, 2.0], atol=1e-4)


@pytest.mark.parametrize("kick", [False, True])
def test_tuning_criterion_is_the_sum_of_eq23_over_fig16s_run(kick):
    """The doubling formula against the plain loop of _zoh_loop (the exact discretisation the
    engine is checked against above) over Fig. 16's 20 s with the load at 10 s."""
    from looplab.studies.ch04 import tuning as T

    crit = T.Criterion(kick=kick)
    om = _zoh_loop(SRMParams(), kick, 20.0, 1e-3, 10.0)
    ref = 0.5 * np.sum((100.0 - om) ** 2)
    assert crit((5.0, 7.0, 2.0)) == pytest.approx(ref, rel=1e-9)
    _t, w = crit.response((5.0, 7.0, 2.0))
    np.testing.assert_allclose(w, om, rtol=0, atol=1e-9)
    # other gains, and an unstable set (the penalty: above every stable value)
    assert crit((20.0, 3.0, 0.5)) < crit((5.0, 7.0, 2.0)) < T.CAP
    assert crit((1.0, 1.0, 3000.0)) >= T.CAP
    assert np.max(np.abs(crit.poles((1.0, 1.0, 3000.0)))) >= 1.0


def test_tuning_rows_judge_each_printed_gain_on_its_digits():
    from looplab.report.claims import NOT_REPRODUCED, REPRODUCED
    from looplab.studies.ch04 import tuning as T

    res = {
        "rows": [
            {
                "reading": T.DEFAULT,
                "gains": [5.4, 7.6, 2.2],
                "J": 1.0,
                "J_printed": 2.0,
                "at_bound": [],
            }
        ]
    }
    rows = {r["key"]: r for r in T.claim_rows(res)}
    assert rows["tuned_Kp"]["verdict"] == REPRODUCED and rows["tuned_Ki"]["verdict"] == NOT_REPRODUCED
    assert rows["tuned_Kd"]["verdict"] == REPRODUCED and rows["tuned_Kp"]["tolerance"] == "+-0.5 (printed digits)"
    assert all(r["origin"] == "source" and r["reading"] == "default" for r in rows.values())
    assert [r["source_value"] for r in rows.values()] == ["5", "7", "2"]  # Sect. 6.1, as printed


# -- the chapter's own BLDC motor (plants/bldc: Eq. 10 whose Euler form is Eq. 25) --------------


def _euler_eq10(p: StateSpaceParams, u, T=1e-3):
    """Eq. 10 stepped by semi-implicit Euler by hand: the current first, the speed with the new current."""
    i = w = 0.0
    out = []
    for uk in u:
        out.append(w)
        i = i + T * (-p.R * i - p.kv * w + uk) / p.L
        w = w + T * (p.kt * i - p.B * w) / p.J
    return np.array(out)


def _eq25(u):
    """Eq. 25 typed from the seed: y(k) = 0.417 y(k-1) + 0.102 y(k-2) + 3.058 u(k-1)."""
    y = np.zeros(len(u))
    for k in range(1, len(u)):
        y[k] = 0.417 * y[k - 1] + (0.102 * y[k - 2] if k >= 2 else 0.0) + 3.058 * u[k - 1]
    return y


def test_chapter_motor_euler_form_is_eq25():
    import control

    from looplab.plants.bldc import ChapterMotorParams, chapter_motor, semi_implicit_euler

    p = chapter_motor()
    assert all(getattr(ChapterMotorParams(), k) == getattr(p, k) for k in ("R", "L", "kv", "kt", "J", "B"))
    assert p.kv == p.kt and pytest.approx(10.0) == p.B / p.J and p.L == 1e-3
    u = np.random.default_rng(3).normal(0, 1, 400)
    np.testing.assert_allclose(_euler_eq10(p, u), _eq25(u), rtol=1e-10, atol=1e-10)
    assert semi_implicit_euler(p, 1e-3) == pytest.approx((0.417, 0.102, 3.058), rel=1e-12)
    # a 10 % error in a parameter breaks the match
    for k in ("R", "kv", "J"):
        bad = replace(p, **{k: 1.1 * getattr(p, k)})
        assert np.max(np.abs(_euler_eq10(bad, u) - _eq25(u))) > 0.05
    # the continuous motor has Eq. 25's DC gain (3.058 / (1 - 0.417 - 0.102) = 6.358)
    A, B, C, D = p.matrices()
    G = control.ss(A, B[:, :1], C, D[:, :1])
    assert float(control.dcgain(G)) == pytest.approx(3.058 / (1 - 0.417 - 0.102), rel=1e-9)
    # ... and no negative pole: Eq. 25's -0.173 is the Euler step's, not the motor's
    assert np.all(np.linalg.eigvals(A).real < 0) and np.roots([1, -0.417, -0.102]).min() == pytest.approx(
        -0.173, abs=1e-3
    )
