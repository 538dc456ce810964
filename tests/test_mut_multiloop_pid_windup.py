"""The multi-loop PID's conditional integration (controllers/multiloop_pid.py), worked by hand:
at the upper limit, an error that pulls the command back down is integrated (only an error that
pushes further into the limit is held), however small; and the gain record is frozen."""

import dataclasses

import numpy as np
import pytest

from looplab.controllers.multiloop_pid import MultiLoopPID, S, multiloop_pid
from looplab.engine.frame import F_R, F_Y


@pytest.mark.parametrize("e", [-0.1, -0.9, 0.2])
def test_at_the_upper_limit_only_a_pushing_error_is_held(e):
    ts, ki, i0 = 0.5, 1.0, 5.0
    c = multiloop_pid(MultiLoopPID(kp=(0.0,), ki=(ki,)), ts, ("y",), ("u",), (-1.0,), (1.0,))
    s = c.state0.copy()
    s[S.on], s[S.i] = 1.0, i0  # running, the integral far above the limit: v = i0 + ki ts e > 1
    frame = np.zeros((5, 1))
    frame[F_R, 0], frame[F_Y, 0] = e, 0.0
    u = np.zeros(1)
    c.step(s, c.params, frame, u)
    # push = ki e: a negative one (back out of the limit) is integrated, a positive one held
    assert s[S.i] == (i0 + ki * ts * e if e < 0 else i0)
    assert u[0] == 1.0


def test_the_gain_record_is_frozen():
    g = MultiLoopPID(kp=(1.0,), ki=(0.5,))
    with pytest.raises(dataclasses.FrozenInstanceError):
        g.kp = (2.0,)  # type: ignore[misc]
