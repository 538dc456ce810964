"""The adaptive PID kernel of chapter 9: with every Gamma = 0 it is the fixed PI loop
(checked against an exact discretisation written here), Case B's algebraic loop is solved,
the sampled loop follows the continuous one of the chapter, both backends give the same
bits, the engine's traced gains equal a replay written here (decimated and saturated runs
too; batches trace them as single runs do), the generic registry entry reads CB from a linear plant, and bad settings are
one-line errors."""

import dataclasses

import control
import numpy as np
import pytest
from scipy.linalg import expm

from looplab.controllers.adaptive_pid import (
    AdaptivePIDParams,
    _offsets,
    adaptive_pid,
    adaptive_pid_step,
    gain_matrices,
    gain_names,
    plant_cb,
)
from looplab.engine.frame import F_R, F_RD, F_V, F_Y
from looplab.engine.mimo import simulate_system
from looplab.engine.system import Run
from looplab.plants.ch09 import chapter_params, controller_of, reference_of, system_of
from looplab.plants.ch09.model import missile, unstable
from looplab.plants.lti import from_lti
from looplab.studies.ch09.continuous import simulate_continuous

TS = 1e-3


def _discrete_plant(ex, Ts):
    """The example's plant, exactly discretised (ZOH) by python-control, as an engine plant."""
    n, m = ex.B.shape
    Aa = np.block([[ex.A, ex.d_i[:, None]], [np.zeros((1, n + 1))]])
    Ba = np.vstack([ex.B, np.zeros((1, m))])
    Ca = np.hstack([ex.C, ex.d_o[:, None]])
    sysd = control.c2d(control.ss(Aa, Ba, Ca, np.zeros((m, m))), Ts, "zoh")
    x0 = np.zeros(n + 1)
    x0[n] = 1.0
    return from_lti(sysd, inputs=["u1", "u2"], outputs=["y1", "y2"], x0=x0)


def _fixed_pi_by_hand(ex, Ts, nper, KI0, KP0):
    """u_k = KI0 I_k + KP0 e_k, I_k = I_{k-1} + Ts e_k on the ZOH plant (expm here)."""
    n, m = ex.B.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = ex.A, ex.B
    E = expm(big * Ts)
    Ad, Bd = E[:n, :n], E[:n, n:]
    dd = (expm(np.block([[ex.A, ex.d_i[:, None]], [np.zeros((1, n + 1))]]) * Ts))[:n, n]
    nm = ex.A_M.shape[0]
    bm = ex.B_M @ ex.u_M if ex.u_M.size else np.zeros(nm)
    refbig = np.zeros((nm + 1, nm + 1))
    refbig[:nm, :nm], refbig[:nm, nm] = ex.A_M, bm
    x, integ = np.zeros(n), np.zeros(m)
    Y, U = [], []
    Eref = expm(refbig * Ts)  # the reference model's exact one-period map
    zm = np.concatenate([ex.x_M0, [1.0]])
    for _k in range(nper):
        xm = zm[:nm]
        zm = Eref @ zm
        y = ex.C @ x + ex.d_o
        e = ex.C_M @ xm - y
        integ = integ + Ts * e
        u = KI0 @ integ + KP0 @ e
        Y.append(y)
        U.append(u)
        x = Ad @ x + Bd @ u + dd
    return np.array(Y).T, np.array(U).T


@pytest.mark.parametrize("ex", [missile(), unstable()], ids=lambda e: e.name)
def test_zero_gammas_give_the_fixed_pi_loop(ex):
    nper = 400
    zero = (0.0,)
    params = chapter_params(ex, loop="delay", Gamma_P1=zero, Gamma_D1=zero, Gamma_P2=zero, Gamma_D2=zero)
    ctrl = adaptive_pid(params, 2, TS)
    plant = _discrete_plant(ex, TS)
    ref = reference_of(ex, plant.outputs, TS)
    r = simulate_system(plant, ctrl, ref, Run(duration=nper * TS), backend="python")
    Y, U = _fixed_pi_by_hand(ex, TS, nper, ex.gamma_I * ex.H1, ex.gamma_I * ex.H2)
    assert r.status == "ok"
    assert np.abs(r.outputs - Y).max() < 1e-9 * max(1.0, np.abs(Y).max())
    assert np.abs(r.inputs - U).max() < 1e-9 * max(1.0, np.abs(U).max())
    assert all(np.all(r[f"K_D1[{i},{j}]"] == 0.0) for i in range(2) for j in range(2))


def _one_step(params, m, frame, s_init, **limits):
    ctrl = adaptive_pid(params, m, TS, **limits)
    s = ctrl.state0.copy()
    o = _offsets(m)
    s[: o["sUP"] + m] = s_init[: o["sUP"] + m]  # the gains, the integral and the previous command
    u = np.zeros(m)
    adaptive_pid_step(s, ctrl.params, frame, u)
    return u, s, o


def test_case_b_algebraic_loop_is_solved():
    """u_k = w_k + K_D1 e_y'_k with e_y'_k = y_M' - z_k - CB u_k, z_k = rate - CB u_{k-1}."""
    rng = np.random.default_rng(3)
    m = 2
    CB = np.array([[1.0, 0.3], [0.3, 2.0]])
    params = AdaptivePIDParams(case="B", H1=(1.0, 0.7), H2=(0.0,), loop="solve", cb=tuple(CB.ravel()))
    o = _offsets(m)
    s_init = rng.normal(size=o["ns"])
    frame = rng.normal(size=(5, m))
    u, s, _ = _one_step(params, m, frame, s_init)
    mm = m * m
    I = s_init[o["sI"] : o["sI"] + m] + TS * (frame[F_R] - frame[F_Y])
    K = s_init[o["sKP1"] : o["sKP1"] + 4 * mm].reshape(4, m, m)
    e = frame[F_R] - frame[F_Y]
    z = frame[F_V] - CB @ s_init[o["sUP"] : o["sUP"] + m]
    ed = frame[F_RD] - z - CB @ u
    w = 1.0 * np.diag([1.0, 0.7]) @ I + K[0] @ e + K[2] @ frame[F_R] + K[3] @ frame[F_RD]
    assert np.abs(u - (w + K[1] @ ed)).max() < 1e-12
    # the adaptive law used the solved e_y': K_D1 += Ts G s e_y'^T with s = H1 e_y
    sv = np.diag([1.0, 0.7]) @ e
    assert np.allclose(s[o["sKD1"] : o["sKD1"] + mm].reshape(m, m), K[1] + TS * np.outer(sv, ed), atol=1e-14)
    # ignoring the loop gives another command
    u2, _, _ = _one_step(AdaptivePIDParams(case="B", H1=(1.0, 0.7), H2=(0.0,), loop="delay"), m, frame, s_init)
    assert np.abs(u2 - u).max() > 1e-3


def test_case_b_subtracts_the_command_the_plant_got():
    """Saturated, the last period's rate holds CB sat(u_{k-1}), so the kernel keeps the command
    clipped to the plant's limits for the next period's z (the algebraic-loop test checks that z
    subtracts CB times what is kept); the command it writes is the same (the engine clips it)."""
    rng = np.random.default_rng(5)
    m = 2
    CB = np.array([[1.0, 0.3], [0.3, 2.0]])
    params = AdaptivePIDParams(case="B", H1=(1.0, 0.7), H2=(0.0,), loop="solve", cb=tuple(CB.ravel()))
    o = _offsets(m)
    s_init = rng.normal(size=o["ns"])
    frame = rng.normal(size=(5, m))
    frame[F_R] += [30.0, -30.0]  # a large error: a large command
    lo, hi = (-1.0, -2.0), (1.0, 2.0)
    u, s, _ = _one_step(params, m, frame, s_init, u_min=lo, u_max=hi)
    u_free, s_free, _ = _one_step(params, m, frame, s_init)
    assert np.abs(u).min() > 2.0  # both saturate
    assert np.array_equal(u, u_free) and np.array_equal(s[: o["sUP"]], s_free[: o["sUP"]])
    assert np.array_equal(s[o["sUP"] : o["sUP"] + m], np.clip(u, lo, hi))
    assert np.array_equal(s_free[o["sUP"] : o["sUP"] + m], u_free)
    with pytest.raises(ValueError, match="u_min"):
        adaptive_pid(params, m, TS, u_min=(1.0, 1.0), u_max=(1.0, 2.0))


def test_sampled_loop_follows_the_continuous_chapter_loop():
    ex = unstable()
    dur = 3.0
    plant = system_of(ex, "u")
    ref = reference_of(ex, plant.outputs, TS)
    cont = simulate_continuous(ex, dur, t_eval=np.arange(0, int(dur / TS)) * TS, max_step=1e-3)
    out = {}
    for loop in ("solve", "delay"):
        ctrl = controller_of(ex, TS, loop=loop)
        r = simulate_system(plant, ctrl, ref, Run(duration=dur, substeps=2), backend="python")
        out[loop] = (r.status, r.metrics["t_stop"])
        if loop == "solve":
            out["dy"] = np.abs(r.outputs - cont.y).max()
            g = gain_matrices(r, 2)
            kc = cont.gains["K_P1"][-1]
            assert np.abs(g["K_P1"][-1] - kc).max() < 0.02 * np.abs(kc).max()
    assert out["solve"][0] == "ok" and out["dy"] < 0.02, out
    # the loop ignored (e_y' from the previous command) is not harmless: u_k + K_D1 CB u_{k-1}
    # has a sampled pole at -eig(K_D1 CB), which leaves the unit circle as K_D1 adapts
    assert out["delay"][0] != "ok", out


@pytest.mark.parametrize("ex, ts, dur", [(unstable(), TS, 0.25), (missile(), 1e-4, 0.03)], ids=["case-B", "case-A"])
def test_backends_are_bit_identical(ex, ts, dur):
    plant = system_of(ex, "u")
    ref = reference_of(ex, plant.outputs, ts)
    ctrl = controller_of(ex, ts, loop="solve", Tf=0.002) if ex.case == "B" else controller_of(ex, ts, Tf=0.002)
    run = Run(duration=dur, substeps=2)
    a = simulate_system(plant, ctrl, ref, run, backend="python")
    b = simulate_system(plant, ctrl, ref, run, backend="numba")
    assert set(gain_names(2)) <= set(a.signals)  # the gains are traces of both
    for k in a.signals:
        assert np.array_equal(a.signals[k], b.signals[k]), k


def _replay(r, ctrl, ref):
    """The kernel stepped by hand over the run's own measurements with the engine's frame
    rule (backward-difference rate, 0 at the first period): the state after each step and
    the command, per period (an independent check of the engine's traces)."""
    ym = np.vstack([r[f"{n}_meas"] for n in r.output_names]).T
    m, ts = ym.shape[1], ctrl.Ts
    cs, rs = ctrl.state0.copy(), ref.state0.copy()
    frame, u = np.zeros((5, m)), np.zeros(m)
    states, cmds = [], []
    for k in range(len(ym)):
        frame[F_Y] = ym[k]
        frame[F_V] = (ym[k] - ym[k - 1]) / ts if k else 0.0
        ref.kernel(rs, ref.params, k * ts, True, frame)  # rows F_R, F_RD, F_RDD
        adaptive_pid_step(cs, ctrl.params, frame, u)
        states.append(cs.copy())
        cmds.append(u.copy())
    return np.array(states), np.array(cmds)


def test_traced_gains_equal_a_replay_also_decimated_and_saturated():
    """The replay needs every period's measurement (decimate = 1), so the saturated run is
    recorded at every period and again decimated by 3: the decimated traces are every third
    row of the full ones. Case A (no loop), so saturation leaves the kernel's own state
    recursion alone and the replayed command, clipped, is the recorded one."""
    ex, ts = missile(), 1e-4
    plant = system_of(ex, "u", u_limit=1.0)  # max |u| ~ 2.5 unsaturated
    ref = reference_of(ex, plant.outputs, ts)
    ctrl = controller_of(ex, ts)
    full = simulate_system(plant, ctrl, ref, Run(duration=0.03), backend="python")
    dec = simulate_system(plant, ctrl, ref, Run(duration=0.03, decimate=3), backend="python")
    assert full.status == "ok" and np.abs(full.inputs).max() == 1.0
    states, cmds = _replay(full, ctrl, ref)
    assert np.array_equal(np.clip(cmds, -1.0, 1.0).T, full.inputs)
    assert np.abs(cmds).max() > 1.5  # it did saturate
    for j, nm in enumerate(gain_names(2)):
        assert np.array_equal(full[nm], states[:, j]), nm
        assert np.array_equal(dec[nm], full[nm][::3]), nm
    assert np.abs(full["K_D1[0,0]"]).max() > 1e-3  # the gains moved


def _square_plant(**kw):
    """A stable 2 x 2 plant, C = I, CB = B = [[1, 0.5], [0, 2]] (Case B), by python-control."""
    A = np.array([[-1.0, 0.2], [0.0, -2.0]])
    B = np.array([[1.0, 0.5], [0.0, 2.0]])
    return from_lti(control.ss(A, B, np.eye(2), np.zeros((2, 2))), **kw), B


def test_generic_registration_reads_cb_of_a_linear_plant_and_tracks():
    from looplab import registry
    from looplab.engine.references import steps

    plant, CB = _square_plant()
    c = registry.controller("adaptive-pid")  # no plant model: the generic entry
    params = AdaptivePIDParams(case="B", H1=(0.5,), H2=(0.0,), loop="solve")  # every Gamma = I
    ctrl = c.build(params, plant, 0.01)
    o = _offsets(2)
    assert np.array_equal(ctrl.params[o["CB"] : o["CB"] + 4], CB.ravel())
    assert np.array_equal(plant_cb(plant), CB)
    ref = steps(plant.outputs, {plant.outputs[0]: 1.0, plant.outputs[1]: -0.5})
    r = simulate_system(plant, ctrl, ref, Run(duration=20.0), backend="python")
    e = np.vstack([r[f"{n}_ref"] for n in plant.outputs]) - r.outputs
    assert r.status == "ok" and np.abs(e[:, -1]).max() < 0.02 < np.abs(e[:, 0]).max(), np.abs(e[:, -1])
    assert np.abs(r["K_P1[0,0]"][-1]) > 1e-2  # adapted, recorded as a trace


def test_generic_registration_refuses_a_plant_whose_cb_it_cannot_read():
    from looplab import registry

    c = registry.controller("adaptive-pid")
    params = AdaptivePIDParams(case="B", H2=(0.0,), loop="solve")
    delayed, CB = _square_plant(input_delay=[0.1, 0.0])
    with pytest.raises(ValueError, match=r"^cb: plant .* has dead time.*set cb="):
        c.build(params, delayed, TS)
    given = dataclasses.replace(params, cb=tuple(CB.ravel()))  # set by the user: accepted
    assert c.build(given, delayed, TS).params[0] == 2.0
    sys_d = control.c2d(control.ss(-np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2))), 0.1)
    with pytest.raises(ValueError, match="is discrete"):
        c.build(params, from_lti(sys_d), TS)


def test_registered_plants_run_the_chapter_loop():
    from looplab import registry

    for name in ("ch09-missile", "ch09-unstable"):
        pm = registry.plant(name)
        c = registry.controller("adaptive-pid", pm)
        sc = pm.scenario()
        from dataclasses import replace

        r = pm.simulate(pm.params(), c, c.Params(), replace(sc, duration=0.05), backend="python")
        assert r.status == "ok"
        assert np.isclose(r["y1_ref"][0], 0.5)  # y_M(0) = [q_M3, 0]


@pytest.mark.parametrize(
    "change, msg",
    [
        (dict(case="C"), "case='C'"),
        (dict(H1=(0.5, -1.0)), r"H1=\(0.5, -1.0\): must be a finite number > 0"),
        (dict(H2=(0.0,)), "Case A"),
        (dict(case="B", H2=(0.5,)), "Case B"),
        (dict(case="B", H2=(0.0,), loop="solve"), "cb="),
        (dict(loop="solve"), "only Case B"),
        (dict(Gamma_P1=(1.0, 2.0, 3.0, 1.0)), "symmetric"),
        (dict(gamma_I=0.0), "gamma_I"),
        (dict(Tf=-1.0), "Tf"),
        (dict(H1=(1.0, 2.0, 3.0)), "need 1 or 2"),
    ],
)
def test_bad_settings_are_one_line_errors(change, msg):
    with pytest.raises(ValueError, match=msg):
        adaptive_pid(AdaptivePIDParams(**change), 2, TS)


def test_generic_entry_needs_a_square_plant():
    from looplab.controllers.adaptive_pid import AdaptivePID

    sq = from_lti(control.ss(-np.eye(3), np.ones((3, 3)), np.eye(3), np.zeros((3, 3))))
    assert AdaptivePID().build(AdaptivePIDParams(), sq, TS).params[0] == 3
    wide = from_lti(control.ss(-np.eye(2), np.ones((2, 2)), np.ones((1, 2)), np.zeros((1, 2))))
    with pytest.raises(ValueError, match="as many inputs as outputs"):
        AdaptivePID().build(AdaptivePIDParams(), wide, TS)


def test_batch_runs_trace_the_gains_as_single_runs_do():
    from looplab.engine.mimo import run_system_batch
    from looplab.engine.system import Disturbances, Sensors

    ex = unstable()
    plant = system_of(ex, "u")
    ref = reference_of(ex, plant.outputs, TS)
    ctrl = controller_of(ex, TS)
    run = Run(duration=0.05, substeps=2)
    sens = Sensors(sigma=1e-3)
    jobs = [(plant, ctrl, ref, run, sens, Disturbances(), seed) for seed in (1, 2)]
    batch = run_system_batch(jobs, backend="python", record=True)
    for seed, b in zip((1, 2), batch):
        one = simulate_system(plant, ctrl, ref, run, sens, seed=seed, backend="python")
        for nm in gain_names(2):
            assert np.array_equal(b[nm], one[nm]), nm
    assert not np.array_equal(batch[0]["K_P1[0,0]"], batch[1]["K_P1[0,0]"])  # the noise differs
