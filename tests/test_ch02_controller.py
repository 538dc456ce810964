"""Chapter 2's visual PID (Eqs. 40-44): Definition 1's class, the pseudo-inverse allocation,
the controller's arithmetic, and the loop's statics against W^T N_bar."""

from dataclasses import replace

import numpy as np
import pytest

from looplab.plants.rrr3 import camera
from looplab.plants.rrr3 import kinematics as kin
from looplab.plants.rrr3.controller import M_TANH, VisualPID, VisualPIDParams, f_sat
from looplab.plants.rrr3.params import Rrr3Params
from looplab.plants.rrr3.sim import SquareRef, simulate

P = Rrr3Params()
A = kin.base_points(P.d)
C0 = kin.centre(P.d)


def test_text_gains():
    c = VisualPIDParams()
    assert c.kp == (0.22, 0.22) and c.kd == (0.004, 0.004) and c.ki == (0.176, 0.156)
    assert (c.T, c.T * c.vision_every, c.T * c.abs_every) == (0.0005, 0.005, 0.015)


def test_saturation_is_in_definition_1s_class():
    eps = 3.0
    x = np.linspace(-20, 20, 4001)
    fx = f_sat(x, eps)
    inner = np.abs(x) < eps
    assert np.all(np.abs(fx[inner]) <= np.abs(x[inner]) + 1e-15)
    assert np.all(np.abs(fx[inner]) >= M_TANH * np.abs(x[inner]) - 1e-15)
    assert np.all(np.abs(fx[~inner]) <= eps) and np.all(np.abs(fx[~inner]) >= M_TANH * eps - 1e-15)
    slope = np.diff(fx) / np.diff(x)
    assert np.all(slope >= 0) and np.all(slope <= 1 + 1e-9)
    # Property 5: f(x) x >= m |x|^2 inside, >= m eps |x| outside
    assert np.all(fx[inner] * x[inner] >= M_TANH * x[inner] ** 2 - 1e-12)
    assert np.all(fx[~inner] * x[~inner] >= M_TANH * eps * np.abs(x[~inner]) - 1e-12)


def test_allocation_is_the_minimum_norm_solution_of_eq_41():
    th, al = kin.inverse(C0 + np.array([0.01, 0.02]), A, P.L)
    S = kin.jacobians(th, al, P.L)[0]
    c = VisualPIDParams(ki=(0.0, 0.0), kd=(0.0, 0.0))
    ctl = VisualPID(c, th, S)
    Y = np.array([3.0, -5.0])
    tau = ctl.step(Y, th, None)
    u = np.array(c.kp) * Y
    assert np.allclose(S.T @ tau, u, rtol=1e-12)  # Eq. 41
    assert np.allclose(tau, np.linalg.pinv(S.T) @ u, rtol=1e-10)  # Eq. 42's (S^T)^+


def test_controller_arithmetic_over_periods():
    th, al = kin.inverse(C0, A, P.L)
    S = kin.jacobians(th, al, P.L)[0]
    c = VisualPIDParams(u_max=1e9)
    ctl = VisualPID(c, th, S)
    Y = np.array([6.0, -1.0])
    xdot = np.array([0.02, -0.01])
    qa = th.copy()
    for k in range(5):
        tau = ctl.step(Y if k == 0 else None, qa, None)  # Y held between frames
        qa = qa + c.T * (S @ xdot)  # the joints move as S xdot
    # after 5 periods: the integral holds 4 T f(Y); the velocity is the last difference
    u = np.array(c.kp) * Y + np.array(c.ki) * 4 * c.T * f_sat(Y, c.eps) - np.array(c.kd) * c.kd_scale * xdot
    assert np.allclose(S.T @ tau, u, rtol=1e-9)
    clipped = VisualPID(replace(c, u_max=0.1), th, S).step(np.array([500.0, 0.0]), th, None)
    assert np.max(np.abs(clipped)) == pytest.approx(0.1)


def test_without_integral_the_error_settles_where_kp_balances_n_bar():
    # statics: k_a K_P Y = W^T N_bar at rest (no quantisation, so the balance is exact)
    p = replace(P, pixel_quantum=0.0, encoder_step=0.0, abs_encoder_step=0.0)
    c = VisualPIDParams(ki=(0.0, 0.0))
    tr = simulate(p, c, duration=0.6, ref=SquareRef(amp_x=0.0, amp_y=0.0))
    assert tr.diverged_at is None
    X = tr.X[-1]
    th, al = kin.inverse(X, A, p.L)
    W = kin.jacobians(th, al, p.L)[2]
    Y_ss = W.T @ np.array(p.n_bar) / (p.torque_per_volt * np.array(c.kp))
    assert np.linalg.norm(Y_ss) > 1.0  # a visible error: the claim's premise
    assert np.allclose(tr.Y[-1], Y_ss, rtol=2e-3)
    # the controller's Y is the camera's error 5 ms late: here at rest, the same
    assert np.allclose(camera.image_error(tr.ref[-1], tr.Xi[-1], p), Y_ss, rtol=2e-3)


def test_integral_action_removes_that_error():
    p = replace(P, pixel_quantum=0.0, encoder_step=0.0, abs_encoder_step=0.0)
    c = VisualPIDParams(ki=(2.0, 2.0), eps=20.0)  # faster than the text's, to fit a short run
    tr = simulate(p, c, duration=0.8, ref=SquareRef(amp_x=0.0, amp_y=0.0))
    assert tr.diverged_at is None
    assert np.max(np.abs(tr.Y[-200:])) < 0.02
