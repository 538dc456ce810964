"""AdaptivePID.build (the registry's adaptive-pid for any square plant): its refusals.

The docstring: the plant must be square (as many inputs as outputs); Case B with
loop="solve" and no cb takes the plant's CB (plant_cb: from_lti plants only); Case A has no
algebraic loop, so loop="solve" is refused for Case A whatever the plant.
"""

from __future__ import annotations

import numpy as np
import pytest

from looplab.controllers.adaptive_pid import AdaptivePID, AdaptivePIDParams
from looplab.core.kernel import kernel
from looplab.engine.system import SystemPlant


@kernel
def _lag2(x, uc, w, p, dx):
    dx[0] = -x[0] + uc[0]
    dx[1] = -x[1] + uc[-1]


@kernel
def _states(x, uc, p, y):
    y[0] = x[0]
    y[1] = x[1]


def _plant(inputs):
    return SystemPlant(_lag2, _states, np.zeros(1), np.zeros(2), ("a", "b"), inputs, ("ya", "yb"), name="lags")


def test_a_plant_with_fewer_inputs_than_outputs_is_refused():
    with pytest.raises(
        ValueError, match=r"^controller adaptive-pid: needs as many inputs as outputs, plant 'lags' has 1 and 2$"
    ):
        AdaptivePID().build(AdaptivePIDParams(), _plant(("u",)), 0.01)


def test_case_a_with_the_solved_loop_is_refused_as_case_a_not_for_its_cb():
    # not a from_lti plant: plant_cb would refuse it; Case A must not get that far
    with pytest.raises(ValueError, match=r"^loop='solve': only Case B has the algebraic loop"):
        AdaptivePID().build(AdaptivePIDParams(case="A", loop="solve"), _plant(("u1", "u2")), 0.01)


def test_a_square_plant_builds():
    ctrl = AdaptivePID().build(AdaptivePIDParams(), _plant(("u1", "u2")), 0.01)
    assert ctrl.Ts == 0.01
