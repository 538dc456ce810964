"""Chapter 1, Case 1 (DO3-5 by K_La3-5) on looplab's BSM1, against independent truths:
Newton steady states of the plant, the printed Table 3, analytic step responses, the
dry influent file, and the plant's own linearisation."""

from __future__ import annotations

import numpy as np
import pytest

from looplab.analysis.interaction import rga
from looplab.studies.ch01 import case1 as C
from looplab.studies.ch01.case1_study import KC_CONST, KI_CONST, printed_gains
from looplab.studies.ch01.setpoint_metrics import step_metrics


@pytest.fixture(scope="module")
def op():
    from looplab.plants.bsm1.benchmark import open_loop_steady_state
    from looplab.plants.bsm1.simulate import open_loop_commands

    x, u = open_loop_steady_state(), open_loop_commands()
    return x, u, C.linearise(x, u)


def test_linearised_gain_is_the_newton_steady_state_gain(op):
    # -C A^-1 B of the finite-difference Jacobian against differences of Newton equilibria
    x, u, (A, B, Cm) = op
    G_lin = -Cm @ np.linalg.solve(A, B)
    G_newton = C.newton_gain(x, u)
    assert np.allclose(G_lin, G_newton, rtol=0.02, atol=2e-5)
    assert np.diag(G_lin) == pytest.approx([0.0148, 0.0167, 0.0157], rel=0.02)


def test_table3_constant_gains_are_the_plant_at_its_open_loop_point(op):
    # Table 3's constant K_i is G(0)^-1 and M2's K_c is (C B)^-1 (study.printed_checks):
    # our plant's linearisation at K_La 240/240/84 gives both within 10 %
    _, _, (A, B, Cm) = op
    ki = np.linalg.inv(-Cm @ np.linalg.solve(A, B))
    kc = np.linalg.inv(Cm @ B)
    assert np.linalg.norm(ki - KI_CONST) / np.linalg.norm(KI_CONST) < 0.1
    assert np.linalg.norm(kc - KC_CONST) / np.linalg.norm(KC_CONST) < 0.1
    # C B is the initial slope of DO per K_La: (S_O,sat - S_O) at the point (Eq. 20)
    so = 8.0 - x_do(op)
    assert np.diag(Cm @ B) == pytest.approx(so, rel=1e-3)
    L = rga(np.linalg.inv(ki))
    assert L.sum(axis=0) == pytest.approx(np.ones(3)) and L.sum(axis=1) == pytest.approx(np.ones(3))


def x_do(op):
    x = op[0]
    return np.array([x[C.state_index(o)] for o in C.Y1])


def test_set_point_state_reaches_the_chapters_set_points(op):
    from looplab.plants.bsm1.simulate import residual

    x, u, _ = op
    xs, us = C.set_point_state(x, u)
    assert [xs[C.state_index(o)] for o in C.Y1] == pytest.approx(C.SET_POINTS, abs=1e-8)
    assert np.max(np.abs(residual(xs, us))) < 1e-6
    assert us[[0, 1, 5, 6, 7]] == pytest.approx(u[[0, 1, 5, 6, 7]])


def test_step_metrics_first_order_analytic():
    tau, y0, r = 0.002, 1.0, 2.0
    t = np.linspace(0.0, 0.1, 100001)
    y = y0 + (r - y0) * (1 - np.exp(-t / tau))
    m = step_metrics(t, y, 0.0, r, band=0.02, grid=1e-5)
    assert m.overshoot_pct == 0.0
    assert m.settling_min == pytest.approx(tau * np.log(50) * 1440, abs=0.02)
    assert m.ssq_integral == pytest.approx((r - y0) ** 2 * tau / 2, rel=0.01)
    assert m.ssq_sum == pytest.approx(m.ssq_integral / 1e-5)
    # the chapter's 0.001-d grid: T_s a multiple of 1.44 min
    g = step_metrics(t, y, 0.0, r)
    assert g.settling_min / 1.44 == pytest.approx(round(g.settling_min / 1.44))


def test_step_metrics_underdamped_overshoot_and_a_downward_step():
    zeta, wn = 0.3, 2000.0  # 1/d
    t = np.linspace(0.0, 0.05, 50001)
    wd = wn * np.sqrt(1 - zeta**2)
    s = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t))
    os_exact = 100 * np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2))
    up = step_metrics(t, 0.5 + 1.5 * s, 0.0, 2.0, grid=1e-6)
    down = step_metrics(t, 1.72 - 0.22 * s, 0.0, 1.5, grid=1e-6)
    assert up.overshoot_pct == pytest.approx(os_exact, rel=1e-3)
    assert down.overshoot_pct == pytest.approx(os_exact, rel=1e-3)
    assert up.settling_min == pytest.approx(down.settling_min)


def test_step_metrics_bad_input():
    t = np.linspace(0, 1, 11)
    with pytest.raises(ValueError, match="band"):
        step_metrics(t, t, 0.0, 2.0, band=2.0)
    with pytest.raises(ValueError, match="t0"):
        step_metrics(t, t, 5.0, 2.0)
    with pytest.raises(ValueError, match="no step"):
        step_metrics(t, np.ones(11), 0.0, 1.0)


def test_rain_file_read_as_the_bsm1_rain_influent():
    from looplab.plants.bsm1.influent import influent
    from looplab.plants.bsm1.rain_file import dry_mismatch

    sig, dt = influent("rain")
    dry, dt_dry = influent("dry")
    assert sig.shape == dry.shape and dt == pytest.approx(dt_dry)
    assert dry_mismatch() < 1e-3  # the first week is the dry week (2-decimal rounding)
    assert sig[997, -1] == pytest.approx(30044.50)  # "30.044.50" in the file
    q = sig[:, -1]
    assert q[8 * 96 : 11 * 96].max() > 1.5 * dry[:, -1].max()  # the rain events


def test_gains_on_bsm1_place_the_loops():
    kp, ki = printed_gains()["M4"]
    g = C.gains_on_bsm1(kp, ki, np.arange(8.0))
    from looplab.plants.bsm1.model import OUTPUTS

    cols = [OUTPUTS.index(o) for o in C.Y1]
    assert g.kp[np.ix_(C.U1_INDEX, cols)] == pytest.approx(kp)
    assert g.ki[np.ix_(C.U1_INDEX, cols)] == pytest.approx(ki)
    assert np.count_nonzero(g.kp) == np.count_nonzero(kp)
    assert g.u0[[0, 1, 5, 6, 7]] == pytest.approx([0, 1, 5, 6, 7]) and (g.u0[list(C.U1_INDEX)] == 0).all()


def test_identified_model_matches_the_plant_linearisation_in_band(op):
    # half a day of PRBS on the nonlinear plant (compiled), N4SID order 6: in the excited
    # band the identified frequency response is the plant's Jacobian model's
    import control

    from looplab.analysis.interaction import frequency_response

    x, u, (A, B, Cm) = op
    data = C.excite(x, u, "constant", (0.0, 0.6))
    m, v = C.identify_case1(data, 6)
    assert (v > 95).all()
    w = np.array([50.0, 100.0, 200.0])  # rad/d
    Gi = frequency_response(C.plant_part(m), w)
    Gl = frequency_response(control.ss(A, B, Cm, 0), w)
    for k in range(3):
        assert np.abs(Gi[:, k, k] / Gl[:, k, k] - 1).max() < 0.05


def test_m4_printed_gains_track_the_set_points(op):
    x, u, _ = op
    kp, ki = printed_gains()["M4"]
    sched = {o: [(0.0, float(x[C.state_index(o)])), (0.01, r)] for o, r in zip(C.Y1, C.SET_POINTS)}
    res = C.closed_loop(C.gains_on_bsm1(kp, ki, u), x, u, sched, 0.1, name="M4")
    final = [res.signals[o][-1] for o in C.Y1]
    assert final == pytest.approx(C.SET_POINTS, abs=0.02)


def test_simulated_noise_immunity_is_the_linear_loops_covariance(op):
    """The noise-immunity run's DO and K_La RMS against the stationary covariance of the
    loop linearised at the set-point state (the ZOH plant and the discrete PI, driven by
    the sensors' white noise), from scipy's discrete Lyapunov solver."""
    from scipy.linalg import expm, solve_discrete_lyapunov

    from looplab.studies.ch01.case1_study import DO_SENSOR_SD, noise_runs

    x_ol, u_ol, _ = op
    x_sp, u_sp = C.set_point_state(x_ol, u_ol)
    kp, ki = printed_gains()["M4"]
    sim = noise_runs({"M4": (kp, ki)}, x_sp, u_sp, "numba")["M4"]
    A, B, Cy = C.linearise(x_sp, u_sp)
    ts, nx = C.TS_CL, A.shape[0]
    M = expm(np.block([[A, B], [np.zeros((3, nx + 3))]]) * ts)
    Ad, Bd = M[:nx, :nx], M[:nx, nx:]
    # d = [dx; integrals]: du = s - Kp (C dx + n), s+ = s - Ts Ki (C dx + n)
    Acl = np.block([[Ad - Bd @ kp @ Cy, Bd], [-ts * ki @ Cy, np.eye(3)]])
    Bn = np.vstack([-Bd @ kp, -ts * ki])
    P = solve_discrete_lyapunov(Acl, DO_SENSOR_SD**2 * Bn @ Bn.T)
    Cd = np.hstack([Cy, np.zeros((3, 3))])
    Cu = np.hstack([-kp @ Cy, np.eye(3)])
    do_rms = np.sqrt(np.diag(Cd @ P @ Cd.T))
    kla_rms = np.sqrt(np.diag(Cu @ P @ Cu.T + DO_SENSOR_SD**2 * kp @ kp.T))
    # 1440 samples of a short-memory response: the RMS estimates are good to a few per cent
    assert sim["do_rms"] == pytest.approx(do_rms, rel=0.05)
    assert sim["kla_rms"] == pytest.approx(kla_rms, rel=0.05)
