"""Book chapter 6's reaction-curve rule and variance-optimal search on plants worked by hand.

Two-point fit (Eq. 20): at the exact levels ``1 - e^-1`` and ``1 - e^-1/3`` a first-order lag
``k/(T s + 1)`` gives ``t1 = T``, ``t2 = T/3`` and back ``T``, ``tau = 0`` exactly; Table 1's QDR
settings with ``L = tau + h/2`` (Eq. 21): P ``T/(k L)``; PI ``0.9 T/(k L)``, ``T_I = 3.33 L``; PID
``1.2 T/(k L)``, ``T_I = 2 L``, ``T_D = 0.5 L``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from looplab.tuning.reaction_curve import LagDelayFit, qdr_settings, step_response, two_point_fit
from looplab.tuning.variance_optimal import optimal_pid

A1, B1, C1 = [[-1 / 3]], [1.0], [2 / 3]  # 2/(3 s + 1)
A2 = [[-2.0, -1.0], [1.0, 0.0]]  # 1/(s + 1)^2 in controllable form
B2, C2 = [1.0, 0.0], [0.0, 1.0]


def test_step_responses_are_the_analytic_ones():
    for t in (0.0, 0.4, 3.0, 11.0):
        assert step_response(A1, B1, C1, t) == pytest.approx(2 * (1 - math.exp(-t / 3)), rel=1e-12, abs=1e-15)
        assert step_response(A2, B2, C2, t) == pytest.approx(1 - (1 + t) * math.exp(-t), rel=1e-12, abs=1e-15)


def test_two_point_fit_of_a_first_order_lag_is_exact():
    f = two_point_fit(A1, B1, C1, "exact")
    assert (f.k, f.t1, f.t2, f.T) == pytest.approx((2.0, 3.0, 1.0, 3.0), rel=1e-10)
    assert abs(f.tau) < 1e-9
    g = two_point_fit(A1, B1, C1)  # the printed levels 0.632 and 0.283
    t1, t2 = -3 * math.log(1 - 0.632), -3 * math.log(1 - 0.283)
    assert (g.t1, g.t2, g.T, g.tau) == pytest.approx((t1, t2, 1.5 * (t1 - t2), t1 - 1.5 * (t1 - t2)), rel=1e-10)


def test_two_point_fit_of_a_double_lag_solves_the_level_equations():
    f = two_point_fit(A2, B2, C2, "exact")
    t1 = brentq(lambda t: (1 + t) * math.exp(-t) - math.exp(-1.0), 0.1, 10)
    t2 = brentq(lambda t: (1 + t) * math.exp(-t) - math.exp(-1 / 3), 0.01, 10)
    assert (f.k, f.t1, f.t2) == pytest.approx((1.0, t1, t2), rel=1e-10)
    assert (f.T, f.tau) == pytest.approx((1.5 * (t1 - t2), t1 - 1.5 * (t1 - t2)), rel=1e-10)


def test_two_point_fit_refusals():
    with pytest.raises(ValueError, match="levels"):
        two_point_fit(A1, B1, C1, "exactly")
    with pytest.raises(ValueError, match="stable"):
        two_point_fit([[0.0]], [1.0], [1.0])
    with pytest.raises(ValueError, match="stable"):
        two_point_fit([[0.5]], [1.0], [1.0])
    with pytest.raises(ValueError, match="static gain"):
        two_point_fit(A1, B1, [-1.0])


@pytest.mark.parametrize("h", [0.1, 0.5])
def test_qdr_settings_are_table1(h):
    fit = LagDelayFit(k=2.0, T=3.0, tau=0.4, t1=3.4, t2=1.4)
    L = 0.4 + h / 2
    p = qdr_settings(fit, h, "P")
    assert p == {"k_P": pytest.approx(3.0 / (2.0 * L), rel=1e-12), "T_I": math.inf, "T_D": 0.0, "L": pytest.approx(L)}
    pi = qdr_settings(fit, h, "PI")
    assert (pi["k_P"], pi["T_I"], pi["T_D"]) == (pytest.approx(0.9 * 3.0 / (2.0 * L)), pytest.approx(3.33 * L), 0.0)
    pid = qdr_settings(fit, h)
    assert (pid["k_P"], pid["T_I"], pid["T_D"]) == pytest.approx((1.2 * 3.0 / (2.0 * L), 2.0 * L, 0.5 * L), rel=1e-12)


def test_qdr_refusals():
    fit = LagDelayFit(k=2.0, T=3.0, tau=-0.2, t1=2.8, t2=1.0)
    with pytest.raises(ValueError, match="rule"):
        qdr_settings(fit, 0.2, "PD")
    for h in (0.0, -0.1):
        with pytest.raises(ValueError, match="h="):
            qdr_settings(fit, h)
    with pytest.raises(ValueError, match="L="):
        qdr_settings(fit, 0.2)  # tau + h/2 = -0.1
    with pytest.raises(ValueError, match="L="):
        qdr_settings(fit, 0.4)  # tau + h/2 = 0
    assert qdr_settings(fit, 0.6)["L"] == pytest.approx(0.1)


def test_optimal_pid_finds_a_known_minimum_and_respects_the_bounds():
    r = optimal_pid(lambda kp, ti, td: (kp - 1) ** 2 + (ti - 2) ** 2 + (td - 0.5) ** 2 + 3.0, (0.5, 1.0, 0.1))
    assert (r.k_P, r.T_I, r.T_D) == pytest.approx((1.0, 2.0, 0.5), abs=1e-4)
    assert r.value == pytest.approx(3.0, abs=1e-8) and r.converged and r.n_evaluations > 0
    # the minimum of the function at negative gains: the search stays at k_P >= 0, T_D >= 0
    r = optimal_pid(lambda kp, ti, td: (kp + 1) ** 2 + (ti - 2) ** 2 + (td + 1) ** 2, (0.5, 1.0, 0.1))
    assert r.k_P == pytest.approx(0.0, abs=1e-3) and pytest.approx(0.0, abs=1e-3) == r.T_D
    assert pytest.approx(2.0, abs=1e-3) == r.T_I

    # an "unstable" region (inf) above k_P = 2 keeps the optimum at its edge
    def var(kp, ti, td):
        return math.inf if kp > 2 else (kp - 3) ** 2 + (ti - 1) ** 2 + td**2

    r = optimal_pid(var, (1.0, 1.0, 0.0))
    assert r.k_P == pytest.approx(2.0, abs=1e-3) and r.value < 1e6


def test_optimal_pid_refusals():
    f = lambda kp, ti, td: kp**2  # noqa: E731
    for start in ((1.0, 2.0), (1.0, math.nan, 0.0), np.ones((3, 1))):
        with pytest.raises(ValueError, match="start"):
            optimal_pid(f, start)
    with pytest.raises(ValueError, match="unstable"):
        optimal_pid(lambda kp, ti, td: math.inf, (1.0, 1.0, 0.0))
    with pytest.raises(ValueError, match="unstable"):
        optimal_pid(lambda kp, ti, td: math.nan, (1.0, 1.0, 0.0))
