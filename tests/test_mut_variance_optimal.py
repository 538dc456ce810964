"""tuning/variance_optimal.py's admissible region and penalty, on quadratics whose constrained
minimum is known in closed form: k_P >= 0, T_I >= 1e-6 (the docstring's floor), T_D >= 0, every
point the search asks the variance at is admissible, and a start at the penalty level is refused."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import minimize

from looplab.tuning.variance_optimal import PENALTY, optimal_pid


def _recorded(f):
    calls = []

    def g(kp, ti, td):
        calls.append((kp, ti, td))
        return f(kp, ti, td)

    return g, calls


def test_the_integral_time_stops_at_its_floor():
    # (k_P - 1)^2 + (T_I + 1)^2 + (T_D - 0.5)^2 over T_I >= 1e-6: the minimum is (1, 1e-6, 0.5)
    f, calls = _recorded(lambda kp, ti, td: (kp - 1) ** 2 + (ti + 1) ** 2 + (td - 0.5) ** 2)
    r = optimal_pid(f, (0.5, 1.0, 0.1))
    assert 1e-6 <= r.T_I < 1.05e-6
    assert (r.k_P, r.T_D) == pytest.approx((1.0, 0.5), abs=1e-6)
    assert r.value == pytest.approx((1 + r.T_I) ** 2, rel=1e-9)
    assert min(c[1] for c in calls) >= 1e-6
    assert r.converged and r.n_evaluations >= len(calls) > 10


def test_the_result_and_every_evaluated_point_are_admissible():
    # the minimum of the quadratic at k_P = T_D = -1: the admissible one at k_P = T_D = 0 exactly reachable
    f, calls = _recorded(lambda kp, ti, td: (kp + 1) ** 2 + (ti - 2) ** 2 + (td + 1) ** 2)
    r = optimal_pid(f, (0.5, 1.0, 0.1))
    assert r.k_P >= 0.0 and r.T_D >= 0.0 and r.T_I >= 1e-6
    assert r.k_P < 1e-6 and r.T_D < 1e-6 and r.T_I == pytest.approx(2.0, abs=1e-6)
    assert min(c[0] for c in calls) >= 0.0 and min(c[2] for c in calls) >= 0.0
    assert r.value == pytest.approx(2.0, abs=1e-5) and r.value < PENALTY


def test_an_unstable_region_is_never_the_answer():
    # inf above k_P = 2 (an unstable loop), NaN below T_D = 0.25: the minimum (3, 1, 0) lies in
    # neither; the admissible stable one is (2, 1, 0.25)
    def var(kp, ti, td):
        if kp > 2:
            return math.inf
        if td < 0.25:
            return math.nan
        return (kp - 3) ** 2 + (ti - 1) ** 2 + td**2

    r = optimal_pid(var, (1.0, 2.0, 0.5))
    assert r.k_P <= 2.0 and r.T_D >= 0.25
    assert (r.k_P, r.T_I, r.T_D) == pytest.approx((2.0, 1.0, 0.25), abs=1e-4)
    assert r.value == pytest.approx(1.0 + 0.0625, abs=1e-3)


def test_the_penalty_level_is_no_stable_setting():
    assert PENALTY == 1e6
    # a finite start whose variance is the penalty itself: the search finds nothing below it
    with pytest.raises(ValueError, match="no stable settings found"):
        optimal_pid(lambda kp, ti, td: PENALTY, (1.0, 1.0, 0.0))
    # and a start above it everywhere (given the time, the search creeps up to the bounds from
    # outside and ends at PENALTY (1 + viol) = PENALTY in floating point; with one evaluation it
    # ends at the start, above the level)
    with pytest.raises(ValueError, match="no stable settings found"):
        optimal_pid(lambda kp, ti, td: 2 * PENALTY + kp**2, (1.0, 1.0, 0.0))
    with pytest.raises(ValueError, match="no stable settings found"):
        optimal_pid(lambda kp, ti, td: 2 * PENALTY, (1.0, 1.0, 0.0), maxfev=1)
    # just below it is a (flat) answer
    r = optimal_pid(lambda kp, ti, td: 0.999 * PENALTY, (1.0, 1.0, 0.0))
    assert r.value == 0.999 * PENALTY and (r.k_P, r.T_I, r.T_D) == (1.0, 1.0, 0.0)


def test_a_loose_tolerance_and_a_short_budget_reach_scipy():
    # Rosenbrock's valley in (k_P, T_I): a loose xtol stops earlier and farther from (1, 1, 0.5)
    f = lambda kp, ti, td: (1 - kp) ** 2 + 100 * (ti - kp**2) ** 2 + (td - 0.5) ** 2  # noqa: E731
    tight = optimal_pid(f, (0.5, 1.0, 0.1))
    assert (tight.k_P, tight.T_I, tight.T_D) == pytest.approx((1.0, 1.0, 0.5), abs=1e-5)
    loose = optimal_pid(f, (0.5, 1.0, 0.1), xtol=1e-1, ftol=1e-2)
    assert loose.n_evaluations < tight.n_evaluations and loose.value > tight.value
    capped = optimal_pid(f, (0.5, 1.0, 0.1), maxfev=20)
    assert not capped.converged and "evaluations" in capped.message


def test_the_signatures_defaults_are_the_ones_used():
    # optimal_pid(variance, start, xtol=1e-6, ftol=1e-12, maxfev=20000): the same run with
    # them spelled out. A Rosenbrock valley where xtol moves the answer; a steeper one that
    # does not converge within the budget, which scipy then spends exactly
    f = lambda kp, ti, td: (1 - kp) ** 2 + 100 * (ti - kp**2) ** 2 + (td - 0.5) ** 2  # noqa: E731
    start = (0.5, 0.25, 0.0625)
    assert optimal_pid(f, start) == optimal_pid(f, start, xtol=1e-6, ftol=1e-12, maxfev=20000)
    assert optimal_pid(f, start) != optimal_pid(f, start, xtol=1.1e-6)
    # a flat (power 1.5) correlated bowl on which ftol decides the last iteration
    H = np.array([[3.724, -0.449, -6.437], [-0.449, 3.297, 1.335], [-6.437, 1.335, 13.303]])
    c = np.array([0.347, 0.17, 0.864])
    flat = lambda kp, ti, td: 1e3 + float((np.array([kp, ti, td]) - c) @ H @ (np.array([kp, ti, td]) - c)) ** 1.5  # noqa: E731
    x0 = (0.138, 0.579, 0.377)
    assert optimal_pid(flat, x0) == optimal_pid(flat, x0, ftol=1e-12)
    assert optimal_pid(flat, x0) != optimal_pid(flat, x0, ftol=1.1e-12)
    steep = lambda kp, ti, td: (1 - kp) ** 2 + 1e8 * (ti - kp**2) ** 2 + 1e8 * (td - ti**2) ** 2  # noqa: E731
    r = optimal_pid(steep, start)
    assert not r.converged and r.n_evaluations == 20000


def test_the_result_is_frozen():
    r = optimal_pid(lambda kp, ti, td: (kp - 1) ** 2 + (ti - 1) ** 2 + td**2, (0.5, 0.5, 0.5))
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.k_P = 2.0


def _documented_objective(variance):
    """The module docstring's penalty, typed from it: an inadmissible point scores
    PENALTY (1 + the distance past the bounds k_P >= 0, T_I >= 1e-6, T_D >= 0), an unstable
    one (inf, NaN) PENALTY."""

    def obj(p):
        kp, ti, td = p
        viol = max(0.0, -kp) + max(0.0, 1e-6 - ti) + max(0.0, -td)
        if viol > 0:
            return PENALTY * (1.0 + viol)
        v = variance(kp, ti, td)
        return v if math.isfinite(v) else PENALTY

    return obj


@pytest.mark.parametrize("case", ["bounds", "unstable", "correlated"])
def test_the_search_is_scipys_powell_on_the_documented_penalty(case):
    # the search's path crosses the bounds (and the unstable region): the penalty's values steer
    # Brent's parabolas, so another penalty gives another path, other evaluations and other bits
    if case == "bounds":
        var = lambda kp, ti, td: (kp + 1) ** 2 + (ti + 2) ** 2 + (td + 1) ** 2  # noqa: E731
    elif case == "correlated":
        # a correlated bowl with its minimum (0.59, 0.057, 1.09) inside, started near the bounds:
        # the line searches step outside them on the way
        H = np.array([[1.0, 0.44, 0.41], [0.44, 2.82, 1.39], [0.41, 1.39, 0.86]])
        c = np.array([0.59, 0.057, 1.09])
        var = lambda kp, ti, td: float((np.array([kp, ti, td]) - c) @ H @ (np.array([kp, ti, td]) - c))  # noqa: E731
    else:
        var = lambda kp, ti, td: math.inf if kp > 2 else (kp - 3) ** 2 + (ti - 1) ** 2 + (td + 0.5) ** 2  # noqa: E731
    start = (0.05, 0.15, 0.18) if case == "correlated" else (0.5, 1.0, 0.1)
    ref = minimize(
        _documented_objective(var),
        np.asarray(start),
        method="Powell",
        options={"xtol": 1e-6, "ftol": 1e-12, "maxfev": 20000},
    )
    r = optimal_pid(var, start)
    assert (r.k_P, r.T_I, r.T_D) == pytest.approx(tuple(ref.x), rel=1e-12, abs=1e-300)
    assert r.value == pytest.approx(ref.fun, rel=1e-12) and r.n_evaluations == ref.nfev
    if case == "correlated":
        assert (r.k_P, r.T_I, r.T_D) == pytest.approx((0.59, 0.057, 1.09), abs=1e-6)
