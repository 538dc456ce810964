"""Survivors of the NN-PID's mutation run after its kernel read its vectors through layouts
(session 38): the sign Jacobian is the sign of dy / du even where the output's step is the smallest
subnormal (a product in its place underflows to 0 and stops the learning), and an output index past
the plant's last is refused by name like the first one past it."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from looplab.controllers import nnpid as NN
from looplab.engine.frame import F_R, F_Y
from looplab.plants.lti import from_lti


def plant():
    return from_lti(ct.ss(-np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2))), outputs=["y0", "y1"])


def one_period(jacobian, dy):
    """The weights after one period from a started state with y(k-1) = 0 and u(k-1) = u(k-2) = 0
    (so du = 1e-7, the estimate's guard), r = 1 and y = dy."""
    p = NN.NNPIDParams(jacobian=jacobian, eta=0.05, seed=3)
    ctrl = NN.nnpid(p, 0.01, plant())
    s = ctrl.state0.copy()
    s[NN.S.on] = 1.0
    fr = np.zeros((5, 2))
    fr[F_R, 0], fr[F_Y, 0] = 1.0, dy
    ctrl.step(s, ctrl.params, fr, np.zeros(2))
    ow, _, ov, *_ = NN.nn_offsets(3, 5)
    return s[ow : ow + 15].copy(), s[ov : ov + 15].copy(), ctrl.state0[ow : ov + 15].copy()


@pytest.mark.parametrize("dy", [5e-324, 1e-300])
def test_sign_jacobian_of_a_positive_step_learns_as_the_jacobian_one(dy):
    # sgn(dy / du) = +1 for dy > 0, du = 1e-7 > 0: the docstring's sign estimate is then the
    # "one" estimate, and the two runs differ only in that word; 5e-324 * 1e-7 is 0.0 in floats
    w, v, w0 = one_period("sign", dy)
    w1, v1, _ = one_period("one", dy)
    np.testing.assert_array_equal(w, w1)
    np.testing.assert_array_equal(v, v1)
    assert np.abs(v - w0[-15:]).max() > 1e-6  # it learned


@pytest.mark.parametrize("out", [3, 7])
def test_an_output_index_well_past_the_last_is_refused_by_name(out):
    with pytest.raises(ValueError, match=rf"^output={out}: allowed 0\.\.1 \(y0, y1\)$"):
        NN.nnpid(NN.NNPIDParams(output=out), 0.01, plant())
