"""The fluid-power layer's valve, orifice and dead zone against independent formulas.

The valve's reference is Jelali & Kroll's Eqs. 4.2-4.3 as marthoch/EngineeringTools writes them
(``fluidpower_eng/proportionalValve.py``, BSD-3; typed here, not imported): per edge
``C_v sg(+-x + underlap) sqrtSigned(dp)`` with ``C_v = Q_N / (sqrt(dp_tot / 2) (1 + underlap))``,
and its doctest's published points (20 l/min at 70 bar total, underlap 0.1: Q_A = 3.64 l/min at
x = 0.1, -3.64 at -0.1, 0 at 0).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.plants.fluid_power import (
    critical_flow_coefficients,
    dead_zone,
    dead_zone_inverse,
    edge_coefficient,
    sqrt_signed,
    sqrt_signed_smooth,
    valve_flow_a,
    valve_flow_b,
)

LPM = 1e-3 / 60.0
BAR = 1e5


def jelali_flow(x, q_nom, dp_tot, underlap, ps, pt, pa, pb):
    """EngineeringTools' ProportionalValve.flow, written again (independent of looplab)."""

    def sg(v):
        return v if v >= 0 else 0.0

    def sqs(v):
        return math.copysign(math.sqrt(abs(v)), v)

    cv1 = q_nom / (math.sqrt(dp_tot / 2) * (1.0 + underlap))
    x = min(max(x, -1.0), 1.0)
    q1 = cv1 * sg(x + underlap) * sqs(ps - pa)
    q2 = cv1 * sg(-x + underlap) * sqs(pa - pt)
    q3 = cv1 * sg(-x + underlap) * sqs(ps - pb)
    q4 = cv1 * sg(x + underlap) * sqs(pb - pt)
    return q1 - q2, q3 - q4


def ours(x, q_nom, dp_tot, underlap, ps, pt, pa, pb):
    cv = edge_coefficient(q_nom, dp_tot / 2, underlap)
    return valve_flow_a(x, underlap, cv, ps, pt, pa, 0.0), valve_flow_b(x, underlap, cv, ps, pt, pb, 0.0)


@pytest.mark.parametrize("x, printed", [(0.0, "0"), (0.1, "3.64"), (-0.1, "-3.64")])
def test_valve_flow_at_the_published_doctest_points(x, printed):
    # pL = 0 at pS = 70 bar, pT = 0: pA = pB = 35 bar (the doctest's own split)
    qa, qb = ours(x, 20 * LPM, 70 * BAR, 0.1, 70 * BAR, 0.0, 35 * BAR, 35 * BAR)
    assert abs(qa / LPM - float(printed)) <= 0.005
    assert abs(qb / LPM + float(printed)) <= 0.005


def test_valve_flow_equals_the_independent_formula_on_a_grid():
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(400):
        x = rng.uniform(-1.2, 1.2)
        lap = rng.uniform(-0.3, 0.3)
        ps = rng.uniform(20, 200) * BAR
        pa, pb = rng.uniform(-0.1, 1.1, 2) * ps
        want = jelali_flow(x, 12 * LPM, 10 * BAR, lap, ps, 0.0, pa, pb)
        got = ours(x, 12 * LPM, 10 * BAR, lap, ps, 0.0, pa, pb)
        for g, w in zip(got, want):
            worst = max(worst, abs(g - w) / (12 * LPM))
    assert worst < 1e-12


def test_a_ten_percent_error_in_the_nominal_flow_fails_the_published_point():
    qa, _ = ours(0.1, 1.1 * 20 * LPM, 70 * BAR, 0.1, 70 * BAR, 0.0, 35 * BAR, 35 * BAR)
    assert abs(qa / LPM - 3.64) > 0.005


def test_overlap_is_the_dead_zone_of_eq1_at_no_load():
    # an overlapped valve (lap = -0.2) at equal edge drops: Q_A = m (x - 0.2) outside the band
    cv = edge_coefficient(1.5 * LPM, 5 * BAR, -0.2)
    ps = 60 * BAR
    for x in np.linspace(-1, 1, 41):
        qa = valve_flow_a(x, -0.2, cv, ps, 0.0, ps / 2, 0.0)
        want = cv * math.sqrt(ps / 2) * dead_zone(x, 0.2, 1.0)
        assert qa == pytest.approx(want, rel=1e-12, abs=1e-18)
    # full signal at 5 bar per edge is the nominal flow (the data sheet's rating)
    assert valve_flow_a(1.0, -0.2, cv, 10 * BAR, 0.0, 5 * BAR, 0.0) == pytest.approx(1.5 * LPM, rel=1e-12)


def test_smooth_orifice_is_the_root_beyond_its_band_and_c1_at_its_edge():
    d = 1e4
    for dp in (-5e5, -d, d, 2 * d, 6e6):
        assert sqrt_signed_smooth(dp, d) == sqrt_signed(dp)
    h = 1e-3
    slope_in = (sqrt_signed_smooth(d, d) - sqrt_signed_smooth(d - h, d)) / h
    assert slope_in == pytest.approx(0.5 / math.sqrt(d), rel=1e-5)  # the root's slope at d
    assert sqrt_signed_smooth(0.0, d) == 0.0
    assert sqrt_signed_smooth(-300.0, d) == -sqrt_signed_smooth(300.0, d)
    assert (sqrt_signed_smooth(1.0, d) - 0.0) / 1.0 == pytest.approx(1.5 / math.sqrt(d), rel=1e-4)


def test_dead_zone_and_its_inverse():
    d, m = 2.0, 1.25
    # Eq. 1 typed from the text
    for u, want in ((3.0, m * 1.0), (-3.5, m * -1.5), (1.9, 0.0), (-2.0, 0.0), (2.0, 0.0)):
        assert dead_zone(u, d, m) == want
    v = np.linspace(-10, 10, 2001)
    v = v[v != 0]
    err = max(abs(dead_zone(dead_zone_inverse(x, d, m), d, m) - x) for x in v)
    assert err <= 1e-12 * 10
    u = np.concatenate([np.linspace(-10, -2.001, 300), np.linspace(2.001, 10, 300)])
    err2 = max(abs(dead_zone_inverse(dead_zone(x, d, m), d, m) - x) for x in u)
    assert err2 <= 1e-12 * 10


def test_flow_coefficients_equal_the_valves_slopes():
    cv = edge_coefficient(1.5 * LPM, 5 * BAR, -0.2)
    ps, x0, pl0 = 60 * BAR, 0.7, 10 * BAR
    kq, kc = critical_flow_coefficients(cv, x0, ps, pl0, -0.2)

    def ql(x, pl):  # symmetric load: p_A = (p_S + p_L)/2, and Q_L = Q_A
        return valve_flow_a(x, -0.2, cv, ps, 0.0, (ps + pl) / 2, 0.0)

    hx, hp = 1e-6, 1.0
    assert (ql(x0 + hx, pl0) - ql(x0 - hx, pl0)) / (2 * hx) == pytest.approx(kq, rel=1e-7)
    assert -(ql(x0, pl0 + hp) - ql(x0, pl0 - hp)) / (2 * hp) == pytest.approx(kc, rel=1e-7)
