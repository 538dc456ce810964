"""boundary_layer_solution deep in its tail, against the closed form in 50-digit arithmetic.

S(t) = w asinh(sinh(|s0|/w) e^{-K t/w}) sign(s0) (the solution of S' = -K tanh(S/w)). Past
K t/w = 708.4 the factor e^{-K t/w} is a subnormal number (0 past 745), while the product
sinh(|s0|/w) e^{-K t/w} is still a normal one for |s0|/w up to the 700 where the function
switches to its log-space form: the value must follow the closed form there too, not fall to 0.
"""

from __future__ import annotations

import warnings

import mpmath
import numpy as np
import pytest

from looplab.plants.birotor.smc import boundary_layer_solution


def _exact(s0: float, t: float, k: float, w: float) -> float:
    """The closed form with 50 digits (the float t converted exactly)."""
    mpmath.mp.dps = 50
    a = mpmath.mpf(s0) / w
    return float(mpmath.mpf(w) * mpmath.asinh(mpmath.sinh(a) * mpmath.exp(-mpmath.mpf(k) * mpmath.mpf(t) / w)))


@pytest.mark.parametrize(
    ("s0", "k", "w", "x"),
    [
        # a = |s0|/w = 699 (just below the switch to the log form), K t/w = 720: e^{-720} is
        # subnormal, the value 1.9e-10
        (349.5, 2.0, 0.5, 720.0),
        # K t/w = 760: e^{-760} is 0 in double, the value 8.05e-28
        (349.5, 2.0, 0.5, 760.0),
        (-349.5, 2.0, 0.5, 760.0),
        # a = 699.5, K t/w = 1000: 9.4e-131
        (4197.0, 60.0, 6.0, 1000.0),
        # a = 400, K t/w = 800
        (400.0, 100.0, 1.0, 800.0),
    ],
)
def test_the_tail_past_the_subnormal_decay_is_the_closed_form(s0, k, w, x):
    t = x * w / k
    want = _exact(s0, t, k, w)
    assert abs(want) > 1e-300  # a normal number: nothing forces the result to underflow
    got = float(boundary_layer_solution(s0, np.array([t]), k, w)[0])
    assert got == pytest.approx(want, rel=1e-12, abs=0.0)  # no absolute floor: the values are tiny


def test_one_array_across_the_subnormal_decay_follows_the_closed_form():
    # a = 699 and K t/w from 0 through 708.4 (where e^{-K t/w} goes subnormal) to 1300
    s0, k, w = 699.0 * 0.5, 2.0, 0.5
    x = np.array([0.0, 100.0, 650.0, 699.0, 705.0, 708.0, 708.5, 709.0, 730.0, 745.5, 900.0, 1300.0])
    t = x * w / k
    got = boundary_layer_solution(s0, t, k, w)
    want = np.array([_exact(s0, float(tk), k, w) for tk in t])
    np.testing.assert_allclose(got, want, rtol=1e-12)


def test_a_zero_start_stays_zero_deep_in_the_tail_without_warnings():
    # S(0) = 0 is the sliding surface: S(t) = 0 for every t, also where e^{-K t/w} is 0
    t = np.array([0.0, 1.0, 400.0, 1000.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = boundary_layer_solution(0.0, t, 2.0, 1.0)
    np.testing.assert_array_equal(got, np.zeros(4))
