"""The registered mimo-pi's gain matrices given as rows (MimoPIParams: "matrices as row tuples,
inputs x outputs, or flat row major"): rows of the right count in the wrong shape are a slip (a
transposed matrix) and refused naming the shape given and the one needed, whichever of the two
shapes sorts first; the right rows build."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from looplab.controllers.mimo_pi import MimoPIController, MimoPIParams
from looplab.plants.lti import from_lti


def plant(ny, nu):
    n = max(ny, nu)
    return from_lti(ct.ss(-np.eye(n), np.eye(n)[:, :nu], np.eye(n)[:ny], np.zeros((ny, nu))))


ROWS_2X3 = ((1.0, 2.0, 3.0), (4.0, 5.0, 6.0))
ROWS_3X2 = ((1.0, 2.0), (3.0, 4.0), (5.0, 6.0))


@pytest.mark.parametrize(
    ("ny", "nu", "field", "rows", "message"),
    [
        # 3 inputs, 2 outputs: Kp is 3 x 2; 2 rows of 3 is its transpose ((2, 3) sorts before (3, 2))
        (2, 3, "kp", ROWS_2X3, r"^kp: 2 rows of 3 for a 3 x 2 matrix \(inputs x outputs\)$"),
        (2, 3, "ki", ROWS_2X3, r"^ki: 2 rows of 3 for a 3 x 2 matrix \(inputs x outputs\)$"),
        # 2 inputs, 3 outputs: Kp is 2 x 3; 3 rows of 2 ((3, 2) sorts after (2, 3))
        (3, 2, "kp", ROWS_3X2, r"^kp: 3 rows of 2 for a 2 x 3 matrix \(inputs x outputs\)$"),
    ],
)
def test_rows_in_the_wrong_shape_are_refused(ny, nu, field, rows, message):
    right = np.zeros((nu, ny)).tolist()  # the other gain in the right shape, so only this one is wrong
    prm = MimoPIParams(**({"kp": right, "ki": right} | {field: rows}))
    with pytest.raises(ValueError, match=message):
        MimoPIController().build(prm, plant(ny, nu), 0.1)


def test_rows_in_the_right_shape_build():
    ctrl = MimoPIController().build(MimoPIParams(kp=ROWS_3X2, ki=ROWS_3X2), plant(2, 3), 0.1)
    assert ctrl.Ts == 0.1
