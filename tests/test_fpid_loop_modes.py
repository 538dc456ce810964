"""The FPID kernel's parts the chapter 4 loops do not reach, each against the module docstring's
recurrences worked by hand: both integral forms (with fixed and with fuzzy-varying gains), the
derivative term and its filter, the kick, the conditional integration at each limit, the loop's
output and input indices, the refusals; the FLC's default scaling (docs/ch04.md: ke = kec = 0.03,
the 100 rad/s step to the universe's edge) against scikit-fuzzy."""

from __future__ import annotations

import re
from dataclasses import replace

import control as ct
import numpy as np
import pytest

from looplab.controllers import fpid as FP
from looplab.engine.frame import F_R, F_Y
from looplab.plants.lti import from_lti


def plant(lim=np.inf):
    """Two inputs, two outputs (the loop's indices matter), limits +-lim on both inputs."""
    return from_lti(
        ct.ss(-np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2))),
        outputs=["y0", "y1"],
        u_min=[-lim, -lim],
        u_max=[lim, lim],
    )


def run(params, ts, errors, lim=np.inf, out=0):
    """Step the controller on errors of output ``out`` (the other output carries a decoy);
    returns the commands u[0], the other input's command and the state after each period."""
    ctrl = FP.fpid(replace(params, output=out), ts, plant(lim))
    s = ctrl.state0.copy()
    u0, u1, states = [], [], []
    for e in errors:
        fr = np.zeros((5, 2))
        fr[F_R, out], fr[F_Y, out] = 10.0 + e, 10.0
        fr[F_R, 1 - out], fr[F_Y, 1 - out] = 500.0, -300.0  # a loop on the wrong output would see it
        u = np.full(2, 7.0)  # every input but 0 must come back 0
        ctrl.step(s, ctrl.params, fr, u)
        u0.append(u[0])
        u1.append(u[1])
        states.append(s.copy())
    return np.array(u0), np.array(u1), states


def hand_cpid(kp, ki, kd, ts, tf, e, kick=False):
    d, i, ep, out = 0.0, 0.0, (0.0 if kick else e[0]), []
    for ek in e:
        d = (tf * d + ek - ep) / (tf + ts)
        ep = ek
        i += ki * ts * ek
        out.append(kp * ek + i + kd * d)
    return np.array(out)


E = np.array([1.0, 0.5, -0.25, 2.0, 2.0, -1.0, 0.125])


@pytest.mark.parametrize("integral", ["integrated-gain", "gain-times-integral"])
@pytest.mark.parametrize(("tf", "kick", "out"), [(0.0, False, 0), (0.2, False, 1), (0.0, True, 1), (0.05, True, 0)])
def test_cpid_is_eq3_by_hand(integral, tf, kick, out):
    prm = FP.FPIDParams(kp0=1.5, ki0=2.0, kd0=0.25, fuzzy=False, integral=integral, Tf=tf, kick=kick)
    u, u1, _ = run(prm, 0.1, E, out=out)
    np.testing.assert_allclose(u, hand_cpid(1.5, 2.0, 0.25, 0.1, tf, E, kick), rtol=1e-12, atol=1e-12)
    assert np.all(u1 == 0.0)


def test_derivative_alone_is_the_backward_difference_of_the_error():
    prm = FP.FPIDParams(kp0=0.0, ki0=0.0, kd0=2.0, fuzzy=False)
    u, _, _ = run(prm, 0.5, E)
    np.testing.assert_allclose(u, 2.0 * np.diff(E, prepend=E[0]) / 0.5, rtol=0, atol=1e-15)


@pytest.mark.parametrize("integral", ["integrated-gain", "gain-times-integral"])
def test_fuzzy_gains_enter_as_the_chosen_integral_form_says(integral):
    # the gains each period are the FLC's (recorded in the state; the FLC itself is checked
    # against scikit-fuzzy in test_ch04_models): I += Ki_k Ts e_k, or J += Ts e_k, u = ... Ki_k J
    ts = 1e-3
    e = 60.0 * np.sin(np.linspace(0.0, 3.0, 40)) + 20.0
    u, _, st = run(FP.FPIDParams(integral=integral), ts, e)
    kp, ki, kd = (np.array([s[k] for s in st]) for k in (FP.S.kp, FP.S.ki, FP.S.kd))
    assert np.ptp(ki) > 0.05  # the gains do vary
    d = np.diff(e, prepend=e[0]) / ts
    if integral == "integrated-gain":
        ref = kp * e + np.cumsum(ki * ts * e) + kd * d
    else:
        ref = kp * e + ki * np.cumsum(ts * e) + kd * d
    np.testing.assert_allclose(u, ref, rtol=1e-11, atol=1e-9)


def test_the_two_integral_forms_differ_when_the_gains_vary():
    e = 60.0 * np.sin(np.linspace(0.0, 3.0, 40)) + 20.0
    ua, _, _ = run(FP.FPIDParams(integral="integrated-gain"), 1e-3, e)
    ub, _, _ = run(FP.FPIDParams(integral="gain-times-integral"), 1e-3, e)
    assert np.max(np.abs(ua - ub)) > 1e-3


@pytest.mark.parametrize("integral", ["integrated-gain", "gain-times-integral"])
@pytest.mark.parametrize(
    ("kp", "ki", "errors", "integ", "u_last"),
    [
        # Ts = 0.5, limits +-1; kp e + I (I += ki Ts e, or ki J with J += Ts e: the same with ki = 1)
        (0.25, 1.0, [4.0], 0.0, 1.0),  # v = 3 above, pushing up: the integral stays
        (0.25, 1.0, [-4.0], 0.0, -1.0),  # v = -3 below, pushing down: stays
        (0.5, 1.0, [1.0], 0.5, 1.0),  # v = 1 exactly at the limit: integrates
        (0.5, 1.0, [-1.0], -0.5, -1.0),  # v = -1 exactly at the limit: integrates
        (0.25, 1.0, [0.4, 2.4], 0.2, 0.8),  # the second period stays, and u is recomputed: 0.6 + 0.2
        (0.25, 1.0, [-0.4, -2.4], -0.2, -0.8),
        (2.0, 0.5, [1.0], 0.0, 1.0),  # a push of 0.5 (< 1) into the upper limit: stays
        (2.0, 0.5, [-1.0], 0.0, -1.0),  # a push of -0.5 (> -1) into the lower limit: stays
    ],
)
def test_conditional_integration_at_the_limits(integral, kp, ki, errors, integ, u_last):
    prm = FP.FPIDParams(kp0=kp, ki0=ki, kd0=0.0, fuzzy=False, integral=integral)
    u, _, st = run(prm, 0.5, errors, lim=1.0)
    assert st[-1][FP.S.i] == pytest.approx(integ, abs=1e-15)
    assert u[-1] == pytest.approx(u_last, abs=1e-15)


@pytest.mark.parametrize(("e", "integ"), [(1.0, -0.5), (-1.0, 0.5)])
def test_a_reverse_acting_integral_beyond_the_limit_still_integrates(e, integ):
    # ki < 0: the integral pulls the command back from the limit (ki e has the other sign)
    prm = FP.FPIDParams(kp0=4.0, ki0=-1.0, kd0=0.0, fuzzy=False)
    u, _, st = run(prm, 0.5, [e], lim=1.0)
    assert st[-1][FP.S.i] == integ
    assert u[-1] == np.sign(e)


def test_default_scaling_maps_the_chapters_step_onto_the_universe():
    # docs/ch04.md: ke = kec = 0.03 (100 rad/s to the universe's edge 3): 50 rad/s is 1.5 and
    # 40 rad/s/s is 1.2 in the FLC with unit scalings
    fs = FP.FPIDParams().flc()
    unit = FP.FPIDParams(ke=1.0, kec=1.0).flc()
    for e, ec in ((50.0, 0.0), (0.0, 40.0), (-30.0, 70.0)):
        np.testing.assert_allclose(fs.evaluate(e, ec), unit.evaluate(0.03 * e, 0.03 * ec), rtol=0, atol=1e-12)


def test_input_grids_hold_the_triangles_corners():
    # the inputs' grids carry every corner of the triangles, so the sampled reading
    # (scikit-fuzzy's) equals the exact one everywhere
    fs = FP.FPIDParams().flc()
    sampled = replace(fs, fuzzify="sampled")
    for e, ec in ((13.0, -7.0), (51.7, 22.2), (-88.0, 3.3), (5.5, 61.0)):
        np.testing.assert_allclose(sampled.evaluate(e, ec), fs.evaluate(e, ec), rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    ("kw", "field"),
    [
        ({"Tf": -0.1}, "Tf"),
        ({"grid_step": 0.0}, "grid_step"),
        ({"grid_step": -0.1}, "grid_step"),
        ({"grid_step": 0.61}, "grid_step"),
    ],
)
def test_bad_params_are_refused(kw, field):
    with pytest.raises(ValueError, match=f"^{field}="):
        FP.FPIDParams(**kw)


def test_edge_params_are_accepted():
    assert FP.FPIDParams(Tf=0.1, grid_step=0.6).grid_step == 0.6


@pytest.mark.parametrize("ts", [0.0, -0.5, -1e-3, float("nan")])
def test_bad_period_is_refused(ts):
    with pytest.raises(ValueError, match=f"^Ts={re.escape(repr(ts))}: must be > 0 s$"):
        FP.fpid(FP.FPIDParams(), ts, plant())


@pytest.mark.parametrize("out", [2, 3, -1])
def test_bad_output_index_is_refused_naming_the_allowed_range(out):
    with pytest.raises(ValueError, match=r"^output=-?\d: allowed 0\.\.1 \(y0, y1\)$"):
        FP.fpid(FP.FPIDParams(output=out), 1e-3, plant())


@pytest.mark.parametrize(("out", "loop"), [(0, "y0 -> u[0]"), (1, "y1 -> u[0]")])
def test_the_loop_is_named_by_its_output_and_input_0(out, loop):
    assert FP.fpid(FP.FPIDParams(output=out), 1e-3, plant()).info["loop"] == loop
