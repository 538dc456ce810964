"""The cascade composite, with probe controllers that report what they see: the outer one
runs on calls 0, N, 2N, ... on the engine's frame; the inner one every call, on a copy of the
frame whose fed outputs' references are the outer commands (their derivatives 0) and whose other
entries are the engine's; the refusals of the periods, the feeds and non-finite parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.controllers.cascade import cascade
from looplab.core.kernel import kernel
from looplab.engine.frame import F_R, F_RD, F_RDD, F_Y, N_FRAME
from looplab.engine.system import SystemController

NY = 3


@kernel
def outer_probe(s, p, frame, u):
    # command 0: the error of output 0 times p[0]; command 1: how often it ran (from its state,
    # whose last entry counts)
    s[s.shape[0] - 1] += 1.0
    s[0] = s[s.shape[0] - 1]
    u[0] = p[0] * (frame[F_R, 0] - frame[F_Y, 0])
    if u.shape[0] > 1:
        u[1] = s[0]


@kernel
def inner_probe(s, p, frame, u):
    # every entry of the frame it is given, row by row, then how often it ran (its state's last entry)
    ny = int(p[0])
    for r in range(5):
        for i in range(ny):
            u[ny * r + i] = frame[r, i]
    s[s.shape[0] - 1] += 1.0
    u[5 * ny] = s[s.shape[0] - 1]


def composite(n=3, start=0.0, feeds=(1, 2), ts=0.01):
    # state sizes 2 and 3, parameter sizes 1 and 2: the composite's layout is not symmetric
    outer = SystemController(outer_probe, np.array([2.0]), np.array([0.0, start]), n * ts, name="out")
    inner = SystemController(inner_probe, np.array([float(NY), 0.0]), np.array([0.0, 0.0, 100.0]), ts, name="in")
    return cascade(outer, inner, feeds=list(feeds), ny=NY)


def frame_at(k):
    return np.arange(N_FRAME * NY, dtype=float).reshape(N_FRAME, NY) * 0.5 + 10.0 * k + 1.0


@pytest.mark.parametrize(("n", "start"), [(1, 0.0), (3, 0.0), (4, 10.0)])
def test_outer_every_nth_call_and_inner_on_the_fed_frame(n, start):
    c = composite(n, start)
    assert c.Ts == 0.01
    s = c.state0.copy()
    for k in range(10):
        fr = frame_at(k)
        u = np.zeros(N_FRAME * NY + 1)
        c.step(s, c.params, fr, u)
        assert u[-1] == 101.0 + k  # the inner state, from its initial value
        seen = u[:-1].reshape(N_FRAME, NY)
        last = n * (k // n)  # the outer's last call
        want = fr.copy()
        want[F_R, 1] = 2.0 * (frame_at(last)[F_R, 0] - frame_at(last)[F_Y, 0])
        want[F_R, 2] = start + k // n + 1
        want[F_RD, 1:] = 0.0
        want[F_RDD, 1:] = 0.0
        np.testing.assert_array_equal(seen, want)
        assert np.array_equal(fr, frame_at(k))  # the engine's frame is left alone


def test_an_output_not_fed_keeps_its_reference():
    c = composite(2, feeds=(2,))
    s = c.state0.copy()
    fr = frame_at(0)
    u = np.zeros(N_FRAME * NY + 1)
    c.step(s, c.params, fr, u)
    seen = u[:-1].reshape(N_FRAME, NY)
    np.testing.assert_array_equal(seen[:, :2], fr[:, :2])
    assert seen[F_R, 2] == 2.0 * (fr[F_R, 0] - fr[F_Y, 0])


@pytest.mark.parametrize("outer_ts", [0.015, 0.025, 0.005])
def test_outer_period_must_be_a_whole_multiple(outer_ts):
    outer = SystemController(outer_probe, np.array([1.0]), np.zeros(1), outer_ts)
    inner = SystemController(inner_probe, np.array([float(NY)]), np.zeros(1), 0.01)
    with pytest.raises(ValueError, match=r"is not a whole multiple of the inner 0.01"):
        cascade(outer, inner, feeds=[1], ny=NY)


def test_a_period_rounded_in_the_last_digit_is_a_whole_multiple():
    # 0.03 / 0.01 is 2.9999999999999996 in floating point
    outer = SystemController(outer_probe, np.array([1.0]), np.zeros(1), 0.03)
    inner = SystemController(inner_probe, np.array([float(NY)]), np.zeros(1), 0.01)
    assert cascade(outer, inner, feeds=[1], ny=NY).params[0] == 3


@pytest.mark.parametrize("rel", [3e-10, -3e-10])
def test_a_period_within_1e_9_relative_of_a_whole_multiple_is_one(rel):
    outer = SystemController(outer_probe, np.array([1.0]), np.zeros(1), 0.03 * (1.0 + rel))
    inner = SystemController(inner_probe, np.array([float(NY)]), np.zeros(1), 0.01)
    assert cascade(outer, inner, feeds=[1], ny=NY).params[0] == 3


@pytest.mark.parametrize("feeds", [[3], [-1], [1, 5]])
def test_feeds_must_name_outputs(feeds):
    with pytest.raises(ValueError, match=r"output index -?\d is not one of 0..2"):
        composite(feeds=feeds)


def test_feeding_the_last_output_is_allowed():
    assert composite(feeds=(0, 2)).info["feeds"] == [0, 2]


def test_non_finite_parameters_are_refused():
    outer = SystemController(outer_probe, np.array([math.nan]), np.zeros(1), 0.02)
    inner = SystemController(inner_probe, np.array([float(NY)]), np.zeros(1), 0.01)
    with pytest.raises(ValueError, match="parameters must be finite"):
        cascade(outer, inner, feeds=[1], ny=NY)
