"""tuning/reaction_curve.py's crossings are the first ones: on an underdamped path (zeta = 0.05,
omega_n = 1, whose step response 1 - e^{-zeta t}(cos w_d t + zeta/w_d sin w_d t) passes the
fit's levels several times) the two instants solve the level equations and nothing earlier does."""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.tuning.reaction_curve import LEVELS, _crossing, two_point_fit

ZETA = 0.05
WD = math.sqrt(1 - ZETA**2)
A = np.array([[0.0, 1.0], [-1.0, -2 * ZETA]])
B = np.array([0.0, 1.0])
C = np.array([1.0, 0.0])


def _y(t):
    t = np.asarray(t, float)
    return 1 - np.exp(-ZETA * t) * (np.cos(WD * t) + ZETA / WD * np.sin(WD * t))


@pytest.mark.parametrize("levels", ["printed", "exact"])
def test_the_first_crossings_of_an_underdamped_response(levels):
    fit = two_point_fit(A, B, C, levels)
    hi, lo = LEVELS[levels]
    assert fit.k == pytest.approx(1.0, rel=1e-12)
    for t, level in ((fit.t1, hi), (fit.t2, lo)):
        assert _y(t) == pytest.approx(level, abs=1e-10)
        before = np.linspace(0.0, t, 20001)[:-1]
        assert np.all(_y(before) < level)
    # the response passes 0.632 again later (it overshoots to 1.85 and swings back below it)
    later = np.linspace(fit.t1 + 0.1, 40.0, 4001)
    assert np.any(_y(later) < hi) and np.any(_y(later) > hi)
    assert fit.T == pytest.approx(1.5 * (fit.t1 - fit.t2), rel=1e-15) and fit.tau == pytest.approx(fit.t1 - fit.T)


# the first-order lag 1/(s + 1): y(t) = 1 - e^{-t}, crossing y = level at -log(1 - level)
A1, B1, C1 = np.array([[-1.0]]), np.array([1.0]), np.array([1.0])
T_MAX = 4.0
DT = T_MAX / 2000  # the bracketing grid


@pytest.mark.parametrize("t_cross", [0.5 * DT, 1.5 * DT, 0.37, T_MAX - 0.5 * DT])
def test_a_crossing_in_any_interval_of_the_grid(t_cross):
    # the first, second, an inner and the last interval of the bracketing grid
    level = 1.0 - math.exp(-t_cross)
    assert _crossing(A1, B1, C1, level, T_MAX) == pytest.approx(t_cross, rel=1e-9)


def test_a_level_not_reached_or_reached_at_the_start():
    with pytest.raises(ValueError, match=r"^step response: does not reach 0\.99 within 4 s$"):
        _crossing(A1, B1, C1, 0.99, T_MAX)  # 1 - e^-4 = 0.982
    assert _crossing(A1, B1, C1, 0.0, T_MAX) == 0.0
    assert _crossing(A1, B1, C1, -0.25, T_MAX) == 0.0  # below the start: reached at once


@pytest.mark.parametrize(("c", "shown"), [(-0.5, "-0.5"), (0.0, "0.0"), (-1e-9, "-1e-09")])
def test_a_static_gain_that_is_not_positive_is_refused(c, shown):
    with pytest.raises(ValueError, match=rf"^two_point_fit: static gain {shown} must be > 0$"):
        two_point_fit(A1, B1, np.array([c]))
