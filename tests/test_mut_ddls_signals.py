"""tuning/ddls/signals.py's refusals name what was given: a method name that sorts after every
allowed one ("zigzag") or between them is refused like one before them, and a one-row record
whose y is shorter than e is refused with the shapes as given."""

from __future__ import annotations

import numpy as np
import pytest

from looplab.tuning.ddls import signals as S

Y = np.arange(12.0).reshape(6, 2)


@pytest.mark.parametrize("how", ["zigzag", "simpson", "average"])
def test_unknown_integrals_and_inner_products_are_refused(how):
    with pytest.raises(ValueError, match=rf"^integral='{how}': allowed trapezoid, rectangle$"):
        S.integral(Y, 0.1, how)
    with pytest.raises(ValueError, match=rf"^inner='{how}': allowed rectangle, trapezoid$"):
        S.inner(Y, Y, 0.1, how)


@pytest.mark.parametrize("how", ["zigzag", "central", "average"])
def test_unknown_derivatives_are_refused(how):
    with pytest.raises(ValueError, match=r"^derivative=.*: allowed 'gradient', 'backward' or \('filtered', tau\)$"):
        S.derivative(Y, 0.1, how)


def test_a_one_row_record_with_a_shorter_y_is_refused_as_given():
    with pytest.raises(ValueError, match=r"^record: e \(1, 5\) and y \(1, 4\) must have the same shape \(n >= 4, m\)$"):
        S.Record(np.arange(5.0), np.arange(4.0), 0.1)
    with pytest.raises(ValueError, match=r"^record: e \(1, 4\) and y \(1, 5\) must have the same shape \(n >= 4, m\)$"):
        S.Record(np.arange(4.0), np.arange(5.0), 0.1)


@pytest.mark.parametrize("name", ["average", "zigzag", "Filtered"])
def test_a_pair_other_than_filtered_is_refused(name):
    with pytest.raises(ValueError, match=r"^derivative=.*: allowed 'gradient', 'backward' or \('filtered', tau\)$"):
        S.derivative(Y, 0.1, (name, 0.1))
