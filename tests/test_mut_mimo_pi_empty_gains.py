"""The registered mimo-pi given an empty gain (``--set controller.kp=`` with nothing after it, or
``kp=()``): MimoPIParams' docstring allows rows, flat row major or a single value (times I), so
no values at all is refused when the controller is built, in one line naming the field, the
count given (0) and the matrix needed (inputs x outputs), on a square plant (where a single
value would have been taken as times I) and on a non-square one alike."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from looplab.controllers.mimo_pi import MimoPIController, MimoPIParams
from looplab.plants.lti import from_lti


def plant(ny, nu):
    n = max(ny, nu)
    return from_lti(ct.ss(-np.eye(n), np.eye(n)[:, :nu], np.eye(n)[:ny], np.zeros((ny, nu))))


@pytest.mark.parametrize("field", ["kp", "ki"])
@pytest.mark.parametrize(("ny", "nu"), [(2, 2), (1, 1), (2, 3)])
def test_no_gain_values_are_refused_naming_the_count_and_the_shape(field, ny, nu):
    other = "ki" if field == "kp" else "kp"
    prm = MimoPIParams(**{field: (), other: np.zeros((nu, ny)).tolist()})
    message = rf"^{field}: 0 values for a {nu} x {ny} matrix \(inputs x outputs\)$"
    with pytest.raises(ValueError, match=message):
        MimoPIController().build(prm, plant(ny, nu), 0.1)
