"""core/params.py's Spec on a matrix given as rows (a tuple of tuples, as ``mimo-pi``'s kp):
every entry of every row is checked, each alone, and the refusal names the whole value."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from looplab.core.params import Spec, param, validate


def test_rows_of_numbers_are_accepted():
    # a tuple of rows is numbers, not "a row is not a number"
    assert Spec().problem(((1.0, 2.0), (3.0, 4.0)), numeric=True) is None
    assert Spec(gt=0).problem([(1.0, 2.0), [3.0, 4.0]], numeric=True) is None
    assert Spec(ge=0).problem((np.array([0.0, 1.0]), np.array([2.0, 3.0])), numeric=True) is None


@pytest.mark.parametrize(
    ("value", "spec", "why"),
    [
        (((1.0, 2.0), (3.0, math.nan)), Spec(), "must be a finite number (each value)"),
        (((1.0, 2.0), (3.0, math.inf)), Spec(), "must be a finite number (each value)"),
        (((1.0,), (-1.0,)), Spec(gt=0), "must be a finite number > 0 (each value)"),
        (((1.0, "x"),), Spec(), "must be a finite number (each value)"),
        ((np.array([1.0]), np.array([-2.0])), Spec(ge=0), "must be a finite number >= 0 (each value)"),
        (((1.0, -1.0),), Spec(gt=0, what="a gain"), "a gain must be > 0 (each value)"),
    ],
)
def test_a_bad_entry_of_any_row_is_refused(value, spec, why):
    assert spec.problem(value, numeric=True) == why


@dataclass(frozen=True)
class _Rows:
    K: tuple = param(((1.0, 0.0), (0.0, 1.0)), ge=0)

    def __post_init__(self):
        validate(self)


def test_a_record_with_rows_validates_them():
    assert _Rows().K == ((1.0, 0.0), (0.0, 1.0))
    assert _Rows(K=((2.0, 3.0),)).K == ((2.0, 3.0),)
    with pytest.raises(
        ValueError, match=r"^K=\(\(1.0, 0.0\), \(0.0, -1.0\)\): must be a finite number >= 0 \(each value\)$"
    ):
        _Rows(K=((1.0, 0.0), (0.0, -1.0)))
