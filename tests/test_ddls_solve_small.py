"""Step 4's solvers (book ch. 7, tuning/ddls/solve) on problems solved by hand: a box LP, a
disc (the cone ``beta ||R x||^2 <= p . x + c`` with R = I) cut by a line, and the
near-optimal ranges of a box."""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.tuning.ddls import solve as S
from looplab.tuning.ddls.constraints import Cone, Linear


def _row(a, b):
    return Linear(np.asarray(a, float), float(b))


BOX = [_row([-1, 0], -1), _row([0, -1], -2), _row([1, 0], 0), _row([0, 1], 0)]  # 0 <= x1 <= 1, 0 <= x2 <= 2


def test_box_lp():
    r = S.solve_lp(np.array([1.0, 1.0]), BOX, tol=0.0)
    np.testing.assert_allclose(r["x"], [1.0, 2.0], atol=1e-9)
    assert r["J"] == pytest.approx(3.0, abs=1e-9) and r["active"] == 2 and "HiGHS" in r["solver"]
    # rows are scaled by their norm: a row written 1000 times larger is the same constraint
    big = [_row([-1000, 0], -1000), *BOX[1:]]
    assert S.solve_lp(np.array([1.0, 1.0]), big, tol=0.0)["J"] == pytest.approx(3.0, abs=1e-9)
    # a zero row (0 >= -1) is harmless
    assert S.solve_lp(np.array([1.0, 1.0]), [*BOX, _row([0, 0], -1)], tol=0.0)["J"] == pytest.approx(3.0, abs=1e-9)


def test_strict_margin_tol():
    r = S.solve_lp(np.array([1.0, 0.0]), BOX, tol=1e-3)  # -x1 >= -1 + 1e-3
    assert r["x"][0] == pytest.approx(0.999, abs=1e-9)
    assert S.solve_lp(np.array([1.0, 0.0]), BOX)["x"][0] == pytest.approx(1 - 1e-9, abs=1e-11)


def test_lp_refusals_and_bounds():
    with pytest.raises(ValueError, match="unbounded"):
        S.solve_lp(np.array([1.0, 0.0]), [_row([1, 0], 0)])
    with pytest.raises(ValueError, match="LP:"):
        S.solve_lp(np.array([1.0, 0.0]), [_row([1, 0], 2), _row([-1, 0], -1)])  # x >= 2 and x <= 1
    r = S.solve_lp(np.array([1.0, 1.0]), [_row([1, 0], 0), _row([0, 1], 0)], bounds=[(None, 0.5), (None, 0.25)])
    np.testing.assert_allclose(r["x"], [0.5, 0.25], atol=1e-9)


def test_disc_cut_by_a_line():
    disc = Cone(np.eye(2), np.zeros(2), 2.0, 1.0)  # ||x||^2 <= 2
    r = S.solve_conic(np.array([1.0, 1.0]), [], [disc])
    np.testing.assert_allclose(r["x"], [1.0, 1.0], atol=1e-5)
    assert r["J"] == pytest.approx(2.0, abs=1e-5) and r["solver"] == "cvxpy (Clarabel)"
    r = S.solve_conic(np.array([1.0, 1.0]), [_row([-1, 0], -0.5)], [disc], tol=0.0)  # x1 <= 0.5
    assert r["J"] == pytest.approx(0.5 + math.sqrt(1.75), abs=1e-5)
    # beta scales the disc: 4 ||x||^2 <= 2 has radius sqrt(1/2); p shifts its centre
    small = Cone(np.eye(2), np.zeros(2), 2.0, 4.0)
    assert S.solve_conic(np.array([1.0, 0.0]), [], [small])["J"] == pytest.approx(math.sqrt(0.5), abs=1e-5)
    shifted = Cone(np.eye(1), np.array([2.0]), 3.0, 1.0)  # x^2 <= 2 x + 3: x in [-1, 3]
    assert S.solve_conic(np.array([1.0]), [], [shifted])["J"] == pytest.approx(3.0, abs=1e-5)
    assert S.solve_conic(np.array([-1.0]), [], [shifted])["J"] == pytest.approx(1.0, abs=1e-5)
    r = S.solve_conic(np.array([1.0, 1.0]), [], [disc], bounds=[(None, 0.2), (-5.0, None)])
    assert r["x"][0] == pytest.approx(0.2, abs=1e-5) and r["J"] == pytest.approx(0.2 + math.sqrt(1.96), abs=1e-5)
    r = S.solve_conic(np.array([-1.0, 0.0]), [], [disc], bounds=[(0.3, None), (None, None)])
    assert r["x"][0] == pytest.approx(0.3, abs=1e-5)
    with pytest.raises(ValueError, match="conic problem"):
        S.solve_conic(np.array([1.0, 0.0]), [_row([1, 0], 5.0)], [disc])  # x1 >= 5 outside the disc


def test_near_optimal_ranges_of_a_box():
    out = S.near_optimal_ranges(np.array([1.0, 0.0]), BOX, J=1.0, rel=0.01, tol=0.0)
    np.testing.assert_allclose(out, [[0.99, 1.0], [0.0, 2.0]], atol=1e-9)
    # without x2's upper row, x2 is free upwards
    out = S.near_optimal_ranges(np.array([1.0, 0.0]), BOX[:1] + BOX[2:], J=1.0, rel=0.1, tol=0.0)
    assert out[0] == pytest.approx([0.9, 1.0], abs=1e-9)
    assert out[1, 0] == pytest.approx(0.0, abs=1e-9) and out[1, 1] == math.inf
    out = S.near_optimal_ranges(np.array([1.0, 0.0]), [_row([-1, 0], -1), _row([1, 0], 0)], J=1.0, tol=0.0)
    assert out[1, 0] == -math.inf and out[1, 1] == math.inf
