"""The general discrete PID against python-control, and its anti-windup and bumpless switch."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from looplab.controllers.pid import PID, PIDController

TS = 0.05


def continuous_ideal_pid(kp, ki, kd, tf):
    s = ct.tf("s")
    return kp * (1 + ki / s + kd * s / (tf * s + 1))


def freq_points(sys, w, Ts):
    z = np.exp(1j * w * Ts)
    return np.array([complex(sys(zi)) for zi in z])


@pytest.mark.parametrize("tf", [0.005, 0.02, 0.2])  # Tf = 0 is improper in continuous time
def test_transfer_function_is_python_controls_backward_difference(tf):
    pid = PID(kp=2.0, ki=0.8, kd=0.3, Ts=TS, Tf=tf, form="ideal", dfilter="backward")
    ours = pid.transfer_function()
    theirs = ct.sample_system(continuous_ideal_pid(2.0, 0.8, 0.3, tf), TS, method="backward_diff")
    w = np.logspace(-2, np.log10(np.pi / TS) - 0.01, 40)
    np.testing.assert_allclose(freq_points(ours, w, TS), freq_points(theirs, w, TS), rtol=1e-9)


def test_parallel_and_ideal_forms_agree():
    ideal = PID(kp=2.0, ki=0.8, kd=0.3, Ts=TS, Tf=0.1, form="ideal")
    par = PID(kp=2.0, ki=1.6, kd=0.6, Ts=TS, Tf=0.1, form="parallel")
    w = np.logspace(-2, 1.5, 20)
    np.testing.assert_allclose(
        freq_points(ideal.transfer_function(), w, TS), freq_points(par.transfer_function(), w, TS), rtol=1e-12
    )


def plant_d():
    g = ct.tf([1.0], [0.5, 1.5, 1.0])  # 1 / ((s + 1)(0.5 s + 1))
    return ct.ss(ct.sample_system(g, TS, method="zoh"))


def closed_loop_by_steps(pid, r):
    """PIDController period by period against the ZOH-discretised plant."""
    g = plant_d()
    A, B, C = np.asarray(g.A), np.asarray(g.B), np.asarray(g.C)
    x = np.zeros((A.shape[0], 1))
    c = PIDController(pid)
    y = np.zeros(len(r))
    u = np.zeros(len(r))
    for k, rk in enumerate(r):
        y[k] = (C @ x).item()
        u[k] = c(rk, y[k])
        x = A @ x + B * u[k]
    return y, u


def test_closed_loop_matches_python_control():
    pid = PID(kp=2.0, ki=0.8, kd=0.3, Ts=TS, Tf=0.1, form="ideal", dfilter="backward")
    t = np.arange(0, 20.0, TS)
    r = np.where(t > 0, 1.0, 0.0)  # e(0) = 0: no derivative kick from the zero initial state
    y, _ = closed_loop_by_steps(pid, r)
    cd = ct.sample_system(continuous_ideal_pid(2.0, 0.8, 0.3, 0.1), TS, method="backward_diff")
    loop = ct.feedback(cd * plant_d(), 1)
    ref = ct.forced_response(loop, T=t, U=r).outputs
    np.testing.assert_allclose(y, ref, rtol=0, atol=1e-9)
    assert abs(y[-1] - 1.0) < 1e-3  # integral action: no steady-state error


def saturating_run(anti_windup, n_sat=100):
    """A large error for n_sat periods against u_max = 1, then zero error."""
    pid = PID(kp=0.5, ki=2.0, Ts=TS, u_min=-1.0, u_max=1.0, anti_windup=anti_windup, Tt=0.2)
    c = PIDController(pid)
    us, ints = [], []
    for _ in range(n_sat):
        us.append(c(10.0, 0.0))
        ints.append(c.integral)
    return c, np.array(us), np.array(ints)


def test_no_anti_windup_integrates_through_saturation():
    _, u, i = saturating_run("none")
    assert np.all(u == 1.0)
    np.testing.assert_allclose(np.diff(i), 2.0 * TS * 10.0)  # ki Ts e each period


def test_clamping_freezes_the_integral_in_saturation():
    _, u, i = saturating_run("clamp")
    assert np.all(u == 1.0)
    # kp e = 5 > u_max from the first period: the integral never moves while it would push on
    assert np.all(i == 0.0)
    # the integral moves again once its error sign pulls out of the limit
    c = PIDController(PID(kp=0.5, ki=2.0, Ts=TS, u_min=-1.0, u_max=1.0, anti_windup="clamp"))
    c(10.0, 0.0)
    c(0.0, 1.0)  # e = -1, v = -0.5 - 0.1 inside the limits
    assert c.integral == pytest.approx(-2.0 * TS)


def test_back_calculation_settles_at_its_fixed_point():
    _, u, i = saturating_run("backcalc", n_sat=400)
    kp, ki, e, tt = 0.5, 2.0, 10.0, 0.2
    # I = I + ki Ts e + (Ts/Tt)(u_max - (kp e + I + ki Ts e)) has the fixed point below
    fixed = tt * ki * e + 1.0 - kp * e - ki * TS * e
    assert i[-1] == pytest.approx(fixed, rel=1e-9)
    assert np.all(u == 1.0)


def test_anti_windup_shortens_the_overshoot():
    def overshoot(aw):
        pid = PID(kp=2.0, ki=1.0, Ts=TS, u_min=-1.5, u_max=1.5, anti_windup=aw)
        t = np.arange(0, 30, TS)
        y, _ = closed_loop_by_steps(pid, np.where(t > 0, 1.0, 0.0))
        return y.max() - 1.0

    none, clamp, back = overshoot("none"), overshoot("clamp"), overshoot("backcalc")
    assert clamp < none and back < none


def test_manual_auto_switch_is_bumpless():
    c = PIDController(PID(kp=1.5, ki=0.7, kd=0.2, Ts=TS, Tf=0.05))
    for _ in range(20):
        u_auto = c(1.0, 0.4)
    c.set_manual(u_auto)
    u_man = [c(1.0, 0.4) for _ in range(10)]
    assert u_man == [u_auto] * 10  # manual holds the operator's value
    c.set_manual(0.3)  # the operator moves the output
    for _ in range(10):
        c(1.0, 0.4)
    c.set_auto()
    u_back = c(1.0, 0.4)
    # back in auto the output continues from 0.3: the only change is one period of integral
    assert abs(u_back - 0.3) == pytest.approx(0.7 * TS * 0.6, rel=1e-9)  # parallel: ki Ts e
    # without tracking (a reset controller) the same step would jump far more
    fresh = PIDController(PID(kp=1.5, ki=0.7, kd=0.2, Ts=TS, Tf=0.05))
    assert abs(fresh(1.0, 0.4) - 0.3) > 10 * abs(u_back - 0.3)


def test_derivative_on_measurement_has_no_setpoint_kick():
    kick = PIDController(PID(kp=1.0, kd=1.0, Ts=TS, derivative_on="error"))
    calm = PIDController(PID(kp=1.0, kd=1.0, Ts=TS, derivative_on="measurement"))
    kick(0.0, 0.0)
    calm(0.0, 0.0)
    assert kick(1.0, 0.0) == pytest.approx(1.0 + 1.0 / TS)
    assert calm(1.0, 0.0) == pytest.approx(1.0)


@pytest.mark.parametrize(
    "kw",
    [
        dict(Ts=0.0),
        dict(Ts=-0.1),
        dict(kp=float("nan")),
        dict(Tf=-1.0),
        dict(form="series"),
        dict(anti_windup="magic"),
        dict(u_min=1.0, u_max=0.0),
    ],
)
def test_bad_settings_are_refused(kw):
    args = dict(kp=1.0, Ts=0.1)
    args.update(kw)
    with pytest.raises(ValueError):
        PID(**args)
