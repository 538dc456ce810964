"""tuning/ddls/solve.py's row scaling and its refusal words, on LPs solved by hand: a row written
1e-9 times smaller is the same constraint (the filtered data span decades of amplitude, and
HiGHS's absolute feasibility tolerance of 1e-7 would see an unscaled one as 0 >= 0)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.tuning.ddls import solve as S
from looplab.tuning.ddls.constraints import Cone, Linear


def _row(a, b):
    return Linear(np.asarray(a, float), float(b))


def test_a_tiny_row_binds_like_its_unit_multiple():
    # max x1 s.t. 1e-9 (1 - x1) >= 0 (x1 <= 1), x1 <= 5, 0 <= x2 <= 1
    rows = [_row([-1e-9, 0.0], -1e-9), _row([-1.0, 0.0], -5.0), _row([0.0, 1.0], 0.0), _row([0.0, -1.0], -1.0)]
    r = S.solve_lp(np.array([1.0, 0.0]), rows, tol=0.0)
    assert r["x"][0] == pytest.approx(1.0, abs=1e-9) and r["J"] == pytest.approx(1.0, abs=1e-9)
    out = S.near_optimal_ranges(np.array([1.0, 0.0]), rows, J=1.0, rel=0.5, tol=0.0)
    assert out[0] == pytest.approx([0.5, 1.0], abs=1e-9)
    assert S.solve_conic(np.array([1.0, 0.0]), rows, [], tol=0.0)["J"] == pytest.approx(1.0, abs=1e-6)


def test_the_unbounded_refusal_says_what_to_add():
    with pytest.raises(
        ValueError, match=r"LP: unbounded \(the data's constraints do not bound J; add filters or data, or bounds\)"
    ):
        S.solve_lp(np.array([1.0, 0.0]), [_row([1.0, 0.0], 0.0), _row([0.0, 1.0], 0.0), _row([0.0, -1.0], -1.0)])
    # infeasible: scipy's own message after "LP: "
    with pytest.raises(ValueError, match="LP: ") as e:
        S.solve_lp(np.array([1.0, 0.0]), [_row([1.0, 0.0], 2.0), _row([-1.0, 0.0], -1.0)])
    assert "unbounded" not in str(e.value)


BOX = [_row([-1.0, 0.0], -1.0), _row([0.0, -1.0], -2.0), _row([1.0, 0.0], 0.0), _row([0.0, 1.0], 0.0)]


def test_active_rows_with_a_zero_right_hand_side():
    # min x1 + x2 on the box 0 <= x1 <= 1, 0 <= x2 <= 2: the optimum (0, 0) lies on the two rows x >= 0,
    # whose b is 0: active within 1e-7 max(1, |b|)
    r = S.solve_lp(np.array([-1.0, -1.0]), BOX)
    assert r["active"] == 2 and np.abs(r["x"]).max() < 1e-12


def test_the_conic_solvers_default_margin():
    # the module docstring: strict inequalities a . x >= b + tol |b|, tol default 1e-9; ||x||^2 <= 2 cut by x1 <= 0.5
    disc = Cone(np.eye(2), np.zeros(2), 2.0, 1.0)
    rows = [_row([-1.0, 0.0], -0.5)]
    c = np.array([1.0, 1.0])
    r = S.solve_conic(c, rows, [disc])
    assert r["J"] == pytest.approx(0.5 + math.sqrt(1.75), abs=1e-6)
    e = S.solve_conic(c, rows, [disc], tol=1e-9)
    assert np.array_equal(r["x"], e["x"]) and r["J"] == e["J"]


def test_a_loose_upper_bound_of_the_conic_problem_stays_loose():
    # min x1 on ||x||^2 <= 2 with x1 <= 5 and 0 <= x2: the bound is not active, x = (-sqrt 2, 0)
    disc = Cone(np.eye(2), np.zeros(2), 2.0, 1.0)
    r = S.solve_conic(np.array([-1.0, 0.0]), [], [disc], bounds=[(None, 5.0), (0.0, None)])
    assert r["x"][0] == pytest.approx(-math.sqrt(2.0), abs=1e-5) and r["J"] == pytest.approx(math.sqrt(2.0), abs=1e-5)


def test_near_optimal_ranges_default_to_one_percent():
    out = S.near_optimal_ranges(np.array([1.0, 0.0]), BOX, J=1.0)
    np.testing.assert_allclose(out, [[0.99, 1.0], [0.0, 2.0]], atol=1e-7)


@pytest.mark.parametrize(
    "status, message",
    [(1, "Iteration limit reached."), (2, "The problem is infeasible."), (4, "Numerical difficulties encountered.")],
)
def test_only_linprogs_status_3_reads_as_unbounded(monkeypatch, status, message):
    # scipy's linprog documents status 0 optimal, 1 iteration limit, 2 infeasible, 3 unbounded,
    # 4 numerical difficulties; no small LP makes HiGHS report 1 or 4, so a stand-in linprog
    # returns each: every status but 3 is refused with scipy's own message after "LP: "
    import scipy.optimize
    from scipy.optimize import OptimizeResult

    def fake(*args, **kwargs):
        return OptimizeResult(status=status, message=message, x=None, fun=None, success=False)

    monkeypatch.setattr(scipy.optimize, "linprog", fake)
    with pytest.raises(ValueError) as e:
        S.solve_lp(np.array([1.0, 0.0]), BOX)
    assert str(e.value) == f"LP: {message}"
