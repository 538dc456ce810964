"""The PID's modes that tests/test_pid.py does not run, each against a recurrence worked by hand:
derivative on the measurement, the forward integrator, the first period, feedforward, the manual
mode with a derivative term, clamping at each limit, back-calculation's tracking time, reset and
the refusals. Gains and periods are binary fractions, so the hand values are exact."""

from __future__ import annotations

import dataclasses
import math

import control as ct
import numpy as np
import pytest

from looplab.controllers.pid import PID, PIDController


def run(settings, r, y, ff=None):
    c = PIDController(settings)
    ff = np.zeros(len(r)) if ff is None else ff
    return np.array([c(a, b, f) for a, b, f in zip(r, y, ff)]), c


# -- derivative source and the first period ------------------------------------------------------


def test_derivative_on_measurement_has_no_setpoint_kick_and_opposes_the_measurement():
    # PD, Tf = 0: u = kp (r - y) - kd (y_k - y_{k-1}) / Ts; a setpoint step adds kp only
    ts, kp, kd = 0.25, 2.0, 0.5
    r = np.array([0.0, 0.0, 1.0, 1.0, 1.0])
    y = np.array([0.0, 0.5, 1.0, 1.0, 2.0])
    u, _ = run(PID(kp=kp, kd=kd, Ts=ts, derivative_on="measurement"), r, y)
    dy = np.diff(y, prepend=y[0])
    np.testing.assert_allclose(u, kp * (r - y) - kd * dy / ts, rtol=0, atol=1e-15)
    # on the error the setpoint step at k = 2 gives the kick kd * 1 / Ts besides
    ue, _ = run(PID(kp=kp, kd=kd, Ts=ts), r, y)
    de = np.diff(r - y, prepend=(r - y)[0])
    np.testing.assert_allclose(ue, kp * (r - y) + kd * de / ts, rtol=0, atol=1e-15)
    assert ue[2] - u[2] == pytest.approx(kd / ts)


def test_first_period_with_a_nonzero_error_has_no_derivative_kick():
    # from rest, a constant error 1: the derivative sees no change at the start, u = kp forever
    u, _ = run(PID(kp=3.0, kd=0.5, Ts=0.125), np.ones(4), np.zeros(4))
    np.testing.assert_allclose(u, 3.0, rtol=0, atol=0)
    # a ramp e_k = k + 1: no kick at k = 0, then the slope kd * 1 / Ts from k = 1
    e = np.arange(1.0, 6.0)
    u, _ = run(PID(kp=1.0, kd=0.5, Ts=0.125), e, np.zeros(5))
    np.testing.assert_allclose(u, e + np.r_[0.0, np.full(4, 4.0)], rtol=0, atol=0)


def test_filtered_derivative_on_measurement_follows_the_exact_first_order_filter():
    # y a ramp of slope c per period: raw derivative -c/Ts from k = 1, D_k = -c/Ts (1 - (1-a)^k)
    ts, tf, kd, c = 0.1, 0.3, 2.0, 0.5
    y = c * np.arange(8.0)
    u, _ = run(PID(kp=0.0, kd=kd, Ts=ts, Tf=tf, derivative_on="measurement"), np.zeros(8), y)
    a = 1.0 - math.exp(-ts / tf)
    k = np.arange(8.0)
    np.testing.assert_allclose(u, kd * (-c / ts) * (1.0 - (1.0 - a) ** k), rtol=1e-12, atol=1e-15)


# -- the forward integrator ----------------------------------------------------------------------


def test_forward_integral_uses_only_past_errors_and_counts_each_once():
    # I_k = ki Ts (e_0 + ... + e_{k-1}): u_0 is kp e_0 alone, as Ts/(z - 1) from rest
    ts, kp, ki = 0.5, 1.0, 2.0
    e = np.array([1.0, 3.0, -2.0, 0.5, 4.0])
    u, c = run(PID(kp=kp, ki=ki, Ts=ts, integrator="forward"), e, np.zeros(5))
    past = np.r_[0.0, np.cumsum(e)[:-1]]
    np.testing.assert_allclose(u, kp * e + ki * ts * past, rtol=0, atol=1e-15)
    assert c.integral == pytest.approx(ki * ts * e[:-1].sum(), abs=1e-15)
    # the backward integral includes the current error
    ub, _ = run(PID(kp=kp, ki=ki, Ts=ts), e, np.zeros(5))
    np.testing.assert_allclose(ub, kp * e + ki * ts * np.cumsum(e), rtol=0, atol=1e-15)


def test_forward_integrator_kernel_equals_its_transfer_function_from_rest():
    ts = 0.1
    pid = PID(kp=1.5, ki=0.8, Ts=ts, integrator="forward")
    e = np.sin(0.7 * np.arange(30)) + 0.3
    u, _ = run(pid, e, np.zeros(30))
    # built here from the textbook form, not from the module: kp + ki Ts/(z - 1)
    ref = ct.tf([1.5, 0.8 * ts - 1.5], [1.0, -1.0], ts)
    _, yref = ct.forced_response(ref, T=ts * np.arange(30), U=e)
    np.testing.assert_allclose(u, yref, rtol=1e-12, atol=1e-12)


def test_forward_integrator_transfer_function_is_ts_over_z_minus_1():
    ts = 0.05
    ours = PID(kp=2.0, ki=3.0, kd=0.1, Ts=ts, Tf=0.2, integrator="forward").transfer_function()
    back = PID(kp=2.0, ki=3.0, kd=0.1, Ts=ts, Tf=0.2).transfer_function()
    # forward - backward = ki Ts (1 - z)/(z - 1) = -ki Ts at every frequency
    for w in (0.1, 1.0, 10.0, 50.0):
        z = np.exp(1j * w * ts)
        assert complex(ours(z)) - complex(back(z)) == pytest.approx(-3.0 * ts, rel=1e-9)


# -- feedforward and the manual mode -------------------------------------------------------------


def test_feedforward_is_added_before_the_limits():
    u, _ = run(PID(kp=2.0, Ts=0.5, u_max=3.0), np.ones(3), np.zeros(3), ff=np.array([0.5, -1.5, 2.0]))
    np.testing.assert_allclose(u, [2.5, 0.5, 3.0], rtol=0, atol=0)


def test_manual_to_auto_is_bumpless_with_feedforward_and_a_derivative_term():
    # y a ramp (slope c per period), r = 0: e_k = -c k, D = -c/Ts from k = 1 (Tf = 0).
    # Manual U until period m, auto from m + 1: u_{m+1} = U + kp (e_{m+1} - e_m) + ki Ts e_{m+1}
    ts, kp, ki, kd, c, ff, U = 0.5, 2.0, 1.0, 0.25, 0.5, 0.75, 4.0
    ctl = PIDController(PID(kp=kp, ki=ki, kd=kd, Ts=ts))
    ctl.set_manual(U)
    out = [ctl(0.0, c * k, ff) for k in range(4)]
    assert out == [U] * 4
    # the integral tracks U - p - d - ff at the last manual period
    e3, d3 = -c * 3, kd * (-c / ts)
    assert ctl.integral == pytest.approx(U - kp * e3 - d3 - ff, abs=1e-15)
    ctl.set_auto()
    e4 = -c * 4
    assert ctl(0.0, c * 4, ff) == pytest.approx(U + kp * (e4 - e3) + ki * ts * e4, abs=1e-15)


# -- clamping at each limit ----------------------------------------------------------------------

CLAMP = dict(kp=1.0, ki=1.0, Ts=0.5, anti_windup="clamp")


@pytest.mark.parametrize(
    ("limits", "e", "ff", "integral"),
    [
        # v = e + 0.5 e + ff; the integral after one period: 0.5 e, or 0 where it is frozen
        ({"u_max": 1.0}, 1.0, 0.0, 0.0),  # above u_max, pushing up: frozen
        ({"u_max": 1.0}, -0.5, 3.0, -0.25),  # above u_max (feedforward), error down: unwinds
        ({"u_max": 1.5}, 1.0, 0.0, 0.5),  # exactly at u_max: not beyond, integrates
        ({"u_max": 10.0, "u_min": -10.0}, 1.0, 0.0, 0.5),  # inside: integrates
        ({"u_min": -0.5}, -0.5, 0.0, 0.0),  # below u_min, pushing down: frozen
        ({"u_min": -1.5}, -1.0, 0.0, -0.5),  # exactly at u_min: integrates
        ({"u_min": -1.0}, 0.5, -3.0, 0.25),  # below u_min (feedforward), error up: unwinds
        ({"u_min": -1.0}, -0.5, -3.0, 0.0),  # below u_min, pushing down a little: frozen
        ({"u_max": 1.0}, -0.5, -3.0, -0.25),  # below, with only an upper limit: integrates
    ],
)
def test_clamping_freezes_the_integral_only_while_it_pushes_into_the_limit(limits, e, ff, integral):
    _, c = run(PID(**CLAMP, **limits), [e], [0.0], ff=[ff])
    assert c.integral == integral


# -- back-calculation ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("gains", "tt"),
    [
        ({"ki": 1.0, "Tt": 2.0}, 2.0),  # given
        ({"ki": 4.0, "kd": 1.0}, 0.5),  # default sqrt(Kd/Ki)
        ({"ki": 0.5, "kd": 2.0}, 2.0),  # ki < 1
        ({"ki": 2.0, "kd": 0.5}, 0.5),  # kd < 1
        ({"ki": 1.0}, 0.25),  # no derivative: Ts
        ({"ki": 1.0, "kd": -0.5}, 0.25),  # a derivative of the other sign: Ts (no sqrt of a negative)
    ],
)
def test_back_calculation_tracks_with_tt(gains, tt):
    # one period from rest, e = 1 constant (no derivative kick): v = kp + ki Ts, u = u_max,
    # I = ki Ts + (Ts/Tt)(u - v)
    ts, umax = 0.25, 1.0
    _, c = run(PID(kp=1.0, Ts=ts, u_max=umax, anti_windup="backcalc", **gains), [1.0], [0.0])
    v = 1.0 + gains["ki"] * ts
    assert c.integral == pytest.approx(gains["ki"] * ts + ts / tt * (umax - v), abs=1e-15)


def test_back_calculation_with_a_negative_integral_gain_falls_back_to_ts():
    # reverse-acting integral with a positive derivative: no sqrt of a negative ratio
    ts = 0.25
    _, c = run(PID(kp=1.0, ki=-1.0, kd=0.5, Ts=ts, u_max=0.5, anti_windup="backcalc"), [1.0], [0.0])
    v = 1.0 - ts
    assert c.integral == pytest.approx(-ts + (0.5 - v), abs=1e-15)


# -- the handle: defaults, reset, refusals -------------------------------------------------------


def test_default_period_is_10_ms():
    _, c = run(PID(kp=2.0, ki=1.0), [1.0, 1.0], [0.0, 0.0])
    assert c.integral == pytest.approx(0.02, abs=1e-15)


def test_reset_returns_to_a_fresh_controller():
    pid = PID(kp=1.0, ki=2.0, kd=0.5, Ts=0.25)
    c = PIDController(pid)
    c.set_manual(3.0)
    for k in range(3):
        c(1.0, 0.2 * k)
    c.reset()
    fresh = PIDController(pid)
    assert [c(1.0, 0.1 * k) for k in range(4)] == [fresh(1.0, 0.1 * k) for k in range(4)]


@pytest.mark.parametrize("name", ["setpoint", "measurement", "feedforward"])
@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_inputs_are_refused_by_name(name, bad):
    c = PIDController(PID(kp=1.0, ki=1.0))
    args = {"setpoint": 1.0, "measurement": 0.0, "feedforward": 0.0, name: bad}
    with pytest.raises(ValueError, match=f"^{name}="):
        c(**args)
    assert c.integral == 0.0  # nothing was integrated


@pytest.mark.parametrize(
    "kw",
    [{"Tt": -0.5}, {"Tf": -0.5}, {"u_min": 1.0, "u_max": 1.0}, {"u_min": 2.0, "u_max": 1.0}],
)
def test_bad_settings_are_refused(kw):
    with pytest.raises(ValueError, match=r"must be >= 0|need u_min < u_max"):
        PID(kp=1.0, **kw)


@pytest.mark.parametrize("ti", [0.0, -0.5, -2.0])
def test_standard_form_refuses_a_nonpositive_ti(ti):
    with pytest.raises(ValueError, match=r"^Ti="):
        PID.standard(1.0, Ti=ti, Td=0.0)


def test_settings_are_immutable():
    # a controller packs its settings once: a changed field would silently not apply
    pid = PID(kp=1.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        pid.kp = 2.0
