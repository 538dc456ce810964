"""The multivariable PI against its module docstring's matrix recurrence in numpy (v = u0 + Kp e
+ I, u = clamp(v), I += Ts Ki e + (1 - exp(-Ts/Tt)) (u - v)), a non-square plant, each limit,
with and without back-calculation, a given initial integral; the open-loop and feedforward
controllers; the registered mimo-pi's scalar gains; the refusals."""

from __future__ import annotations

import math
import re

import control as ct
import numpy as np
import pytest

from looplab.controllers.mimo_pi import (
    MimoPI,
    MimoPIController,
    MimoPIParams,
    constant_command,
    mimo_pi,
    reference_feedforward,
)
from looplab.engine.frame import F_R, F_Y
from looplab.plants.lti import from_lti

RNG = np.random.default_rng(11)
KP = RNG.normal(0, 1, (2, 3))
KI = RNG.normal(0, 1, (2, 3))
U0 = np.array([0.5, -0.25])
LO, HI = np.array([-1.0, -2.0]), np.array([1.5, 2.0])


def frames(n=40, ny=3, seed=5):
    rng = np.random.default_rng(seed)
    fr = np.zeros((n, 5, ny))
    fr[:, F_R] = np.repeat(rng.normal(0, 2, (4, ny)), -(-n // 4), axis=0)[:n]
    fr[:, F_Y] = np.cumsum(rng.normal(0, 0.3, (n, ny)), axis=0)
    return fr


def run(ctrl, fr):
    s = ctrl.state0.copy()
    out = []
    for f in fr:
        u = np.full(len(ctrl.state0), 9.0)
        ctrl.step(s, ctrl.params, f, u)
        out.append(u.copy())
    return np.array(out), s


def reference(kp, ki, u0, lo, hi, tt, ts, fr, i0=None):
    a = np.array([1.0 - math.exp(-ts / t) if math.isfinite(t) else 0.0 for t in tt])
    integ = np.zeros(len(u0)) if i0 is None else np.array(i0, float)
    out = []
    for f in fr:
        e = f[F_R] - f[F_Y]
        v = u0 + kp @ e + integ
        u = np.clip(v, lo, hi)
        integ = integ + ts * (ki @ e) + a * (u - v)
        out.append(u)
    return np.array(out), integ


@pytest.mark.parametrize("tt", [(0.3, math.inf), (math.inf, 2.0), (0.05, 0.05)])
def test_matrix_recurrence_with_limits_and_back_calculation(tt):
    ts = 0.1
    fr = frames()
    g = MimoPI(KP, KI, U0, LO, HI, np.array(tt))
    u, s = run(mimo_pi(g, ts, ["a", "b", "c"], ["p", "q"]), fr)
    ref, integ = reference(KP, KI, U0, LO, HI, tt, ts, fr)
    np.testing.assert_allclose(u, ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(s, integ, rtol=1e-12, atol=1e-12)
    assert np.any(ref == LO) and np.any(ref == HI)  # lower and upper limits were reached


def test_initial_integral_and_scalar_vectors():
    ts = 0.2
    fr = frames(12)
    g = MimoPI(KP, KI, 0.3, -math.inf, math.inf, math.inf)
    u, _ = run(mimo_pi(g, ts, ["a", "b", "c"], ["p", "q"], integral0=[1.0, -2.0]), fr)
    ref, _ = reference(KP, KI, np.full(2, 0.3), -np.inf, np.inf, (math.inf, math.inf), ts, fr, i0=[1.0, -2.0])
    np.testing.assert_allclose(u, ref, rtol=1e-12, atol=1e-12)


def test_constant_command_holds_u():
    u, _ = run(constant_command([1.5, -3.0], ny=3, Ts=0.1), frames(5))
    assert u.tolist() == [[1.5, -3.0]] * 5


def test_reference_feedforward_is_u0_plus_f_r():
    F = np.array([[1.0, 0.0, 2.0], [-0.5, 0.25, 0.0]])
    fr = frames(6)
    ctrl = reference_feedforward(F, [0.1, -0.2], 0.1)
    s = ctrl.state0.copy()
    for f in fr:
        u = np.full(2, 9.0)
        ctrl.step(s, ctrl.params, f, u)
        np.testing.assert_allclose(u, [0.1, -0.2] + F @ f[F_R], rtol=0, atol=1e-14)
    with pytest.raises(ValueError, match=r"^u0: need 2 values, one per command$"):
        reference_feedforward(F, [0.1], 0.1)


def plant(ny, nu, lo=-5.0, hi=5.0):
    n = max(ny, nu)
    return from_lti(
        ct.ss(-np.eye(n), np.eye(n)[:, :nu], np.eye(n)[:ny], np.zeros((ny, nu))), u_min=[lo] * nu, u_max=[hi] * nu
    )


def test_registered_scalar_gains_are_that_value_times_the_identity():
    ts = 0.1
    fr = frames(20, ny=2)
    ctrl = MimoPIController().build(MimoPIParams(kp=(2.0,), ki=(0.5,), u0=(0.1, 0.2), tt=(1.0,)), plant(2, 2), ts)
    u, _ = run(ctrl, fr)
    ref, _ = reference(2.0 * np.eye(2), 0.5 * np.eye(2), np.array([0.1, 0.2]), -5.0, 5.0, (1.0, 1.0), ts, fr)
    np.testing.assert_allclose(u, ref, rtol=1e-12, atol=1e-12)


def test_registered_full_matrices_on_a_non_square_plant():
    ts = 0.1
    fr = frames(20, ny=3)
    prm = MimoPIParams(kp=tuple(map(tuple, KP)), ki=tuple(map(tuple, KI)))
    u, _ = run(MimoPIController().build(prm, plant(3, 2), ts), fr)
    ref, _ = reference(KP, KI, np.zeros(2), -5.0, 5.0, (math.inf, math.inf), ts, fr)
    np.testing.assert_allclose(u, ref, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize(
    ("prm", "message"),
    [
        (MimoPIParams(kp=(1.0,)), r"^kp=\(1.0,\): a single value needs a square plant \(2 inputs, 3 outputs\)$"),
        (MimoPIParams(kp=((1.0, 2.0), (3.0, 4.0))), r"^kp: 4 values for a 2 x 3 matrix \(inputs x outputs\)$"),
    ],
)
def test_registered_refusals(prm, message):
    with pytest.raises(ValueError, match=message):
        MimoPIController().build(prm, plant(3, 2), 0.1)


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        (dict(ki=np.zeros((3, 2))), r"^kp \(2, 3\) and ki \(3, 2\): need the same shape"),
        (dict(ki=np.zeros((2, 2))), r"^kp \(2, 3\) and ki \(2, 2\): need the same shape"),
        (dict(u0=[1.0, 2.0, 3.0]), r"^u0=\[1.0, 2.0, 3.0\]: need 2 values, one per command$"),
        (dict(u0=[]), r"^u0=\[\]: need 2 values, one per command$"),
        (dict(u_min=[2.0, -2.0]), r"^u_min=\[2.0, -2.0\], u_max=\[1.5, 2.0\]: need u_min < u_max$"),
        (dict(kp=np.full((2, 3), np.nan)), r"^kp, ki, u0: must be finite$"),
        (dict(ki=np.full((2, 3), np.inf)), r"^kp, ki, u0: must be finite$"),
        (dict(u0=[0.0, np.inf]), r"^kp, ki, u0: must be finite$"),
        (dict(tt=[1.0, 0.0]), r"^tt=\[1.0, 0.0\]: tracking times must be > 0 \(inf: no anti-windup\)$"),
        (dict(tt=[-1.0, 1.0]), r"^tt=\[-1.0, 1.0\]: tracking times must be > 0"),
        (dict(tt=[np.nan, 1.0]), r"^tt=\[nan, 1.0\]: tracking times must be > 0"),
        (dict(u_min=[1.5, -2.0]), r"^u_min=\[1.5, -2.0\], u_max=\[1.5, 2.0\]: need u_min < u_max$"),
    ],
)
def test_bad_gains_are_refused(kw, message):
    args = dict(kp=KP, ki=KI, u0=U0, u_min=LO, u_max=HI, tt=[1.0, 1.0]) | kw
    with pytest.raises(ValueError, match=message):
        MimoPI(**args)


@pytest.mark.parametrize("ts", [0.0, -0.1, math.nan, math.inf])
def test_bad_period_is_refused(ts):
    with pytest.raises(
        ValueError, match=f"^Ts={re.escape(repr(ts))}: the controller period must be a finite number > 0$"
    ):
        mimo_pi(MimoPI(KP, KI, U0, LO, HI, [1.0, 1.0]), ts, ["a", "b", "c"], ["p", "q"])


def test_gains_must_match_the_plant():
    with pytest.raises(ValueError, match=r"^gains \(2, 3\): the plant has 3 inputs and 2 outputs"):
        mimo_pi(MimoPI(KP, KI, U0, LO, HI, [1.0, 1.0]), 0.1, ["a", "b"], ["p", "q", "r"])


def test_registered_default_is_the_open_loop_at_zero():
    # zero gains give a constant command u0 (module docstring); the default u0 is 0
    u, _ = run(MimoPIController().build(MimoPIParams(), plant(2, 2), 0.1), frames(6, ny=2))
    assert u.tolist() == [[0.0, 0.0]] * 6
