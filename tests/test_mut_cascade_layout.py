"""Survivors of the cascade composite's mutation run after its head was packed through a layout
(session 38): an outer or an inner controller with a single state entry (a sum of the two state sizes
that is not their product), with probe controllers that report what they see, as in
tests/test_cascade_frames.py: the outer runs on calls 0, N, 2N, ... on the engine's frame, the inner every
call on a copy whose fed output's reference is the outer command (its derivatives 0)."""

from __future__ import annotations

import numpy as np
import pytest

from looplab.controllers.cascade import cascade
from looplab.core.kernel import kernel
from looplab.engine.frame import F_R, F_RD, F_RDD, F_Y, N_FRAME
from looplab.engine.system import SystemController

NY = 3


@kernel
def outer_probe(s, p, frame, u):
    # command 0: p[0] times output 0's error; command 1: how often it ran (its state's last entry)
    s[s.shape[0] - 1] += 1.0
    u[0] = p[0] * (frame[F_R, 0] - frame[F_Y, 0])
    u[1] = s[s.shape[0] - 1]


@kernel
def inner_probe(s, p, frame, u):
    # the frame it is given, row by row, then how often it ran (its state's last entry)
    for r in range(N_FRAME):
        for i in range(NY):
            u[NY * r + i] = frame[r, i]
    s[s.shape[0] - 1] += 1.0
    u[N_FRAME * NY] = s[s.shape[0] - 1]


def frame_at(k):
    return np.arange(N_FRAME * NY, dtype=float).reshape(N_FRAME, NY) * 0.5 + 10.0 * k + 1.0


@pytest.mark.parametrize(("nso", "nsi"), [(1, 3), (3, 1), (1, 1)])
def test_single_entry_states_see_the_fed_frame(nso, nsi):
    n, ts, start = 2, 0.01, 5.0
    outer = SystemController(outer_probe, np.array([2.0]), np.r_[np.zeros(nso - 1), start], n * ts, name="out")
    inner = SystemController(inner_probe, np.array([0.0]), np.r_[np.zeros(nsi - 1), 100.0], ts, name="in")
    c = cascade(outer, inner, feeds=[1, 2], ny=NY)
    s = c.state0.copy()
    for k in range(7):
        fr = frame_at(k)
        u = np.zeros(N_FRAME * NY + 1)
        c.step(s, c.params, fr, u)
        assert u[-1] == 101.0 + k  # the inner state, from its initial value
        last = n * (k // n)  # the outer's last call
        want = fr.copy()
        want[F_R, 1] = 2.0 * (frame_at(last)[F_R, 0] - frame_at(last)[F_Y, 0])
        want[F_R, 2] = start + k // n + 1
        want[F_RD, 1:] = 0.0
        want[F_RDD, 1:] = 0.0
        np.testing.assert_array_equal(u[:-1].reshape(N_FRAME, NY), want)
