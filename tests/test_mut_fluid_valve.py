"""The valve kernels of :mod:`looplab.plants.fluid_power.valve` at their edges: the spool's clip at
+-1, each edge opening exactly at its lap, the laminar band of the orifice passed through, the data
sheet's coefficient ``C_v = Q_N / ((1 + lap) sqrt(dp_N))``, Eq. 1's dead zone of the book's ch. 10
(typed from the seed: ``m (u - d)`` above ``d``, 0 on ``[-d, d]``, ``m (u + d)`` below) and its
inverse, and Merritt's ``K_q``, ``K_c`` typed from the docstring. Each reference is the formula
written again here."""

from __future__ import annotations

import math

import pytest

from looplab.plants.fluid_power.valve import (
    critical_flow_coefficients,
    dead_zone,
    dead_zone_inverse,
    edge_coefficient,
    valve_flow_a,
    valve_flow_a_edges,
    valve_flow_b,
    valve_flow_b_edges,
)

LPM = 1e-3 / 60.0
BAR = 1e5


def test_edge_coefficient_is_the_nominal_flow_over_the_full_opening():
    assert edge_coefficient(2.0, 4.0) == 1.0  # Q_N / sqrt(dp_N), critical lap
    assert edge_coefficient(3.0, 4.0, 0.5) == pytest.approx(3.0 / (1.5 * 2.0), rel=1e-15)
    assert edge_coefficient(1.6, 4.0, -0.2) == pytest.approx(1.6 / (0.8 * 2.0), rel=1e-15)
    # Table 3 of ch. 10: 1.5 l/min at 5 bar, overlapped 20 %
    assert edge_coefficient(1.5 * LPM, 5 * BAR, -0.2) == pytest.approx(
        1.5 * LPM / (0.8 * math.sqrt(5 * BAR)), rel=1e-14
    )


@pytest.mark.parametrize(
    "q, dp, lap",
    [
        (0.0, 1.0, 0.0),
        (-1.0, 1.0, 0.0),
        (1.0, 0.0, 0.0),
        (1.0, -1.0, 0.0),
        (1.0, 1.0, 1.0),
        (1.0, 1.0, -1.0),
        (1.0, 1.0, 1.5),
        (1.0, 1.0, -1.5),
    ],
)
def test_edge_coefficient_refuses_what_is_not_a_valve(q, dp, lap):
    with pytest.raises(ValueError, match="valve: q_nom="):
        edge_coefficient(q, dp, lap)


@pytest.mark.parametrize("lap", [0.999, -0.999, 0.5, -0.5])
def test_edge_coefficient_accepts_laps_inside_the_stroke(lap):
    assert edge_coefficient(1.0, 1.0, lap) == pytest.approx(1.0 / (1.0 + lap), rel=1e-15)


def _qa(x, l_pa, l_at, cv, ps, pt, pa):
    x = min(max(x, -1.0), 1.0)
    return cv * (
        max(x + l_pa, 0.0) * math.copysign(math.sqrt(abs(ps - pa)), ps - pa)
        - max(-x + l_at, 0.0) * math.copysign(math.sqrt(abs(pa - pt)), pa - pt)
    )


def _qb(x, l_pb, l_bt, cv, ps, pt, pb):
    x = min(max(x, -1.0), 1.0)
    return cv * (
        max(-x + l_pb, 0.0) * math.copysign(math.sqrt(abs(ps - pb)), ps - pb)
        - max(x + l_bt, 0.0) * math.copysign(math.sqrt(abs(pb - pt)), pb - pt)
    )


@pytest.mark.parametrize("x", [1.0, 1.5, 3.0, -1.0, -1.5, -3.0, 0.99, -0.99])
def test_spool_is_clipped_to_its_stroke(x):
    # tank at 4 bar, chambers at 36 / 16 bar (no drop in the laminar band), one lap per edge
    cv, ps, pt, pa, pb = 2.0, 100.0 * BAR, 4.0 * BAR, 36.0 * BAR, 16.0 * BAR
    laps = (0.1, 0.2, 0.3, 0.4)
    assert valve_flow_a_edges(x, laps[0], laps[1], cv, ps, pt, pa, 1e3) == pytest.approx(
        _qa(x, laps[0], laps[1], cv, ps, pt, pa), rel=1e-14
    )
    assert valve_flow_b_edges(x, laps[2], laps[3], cv, ps, pt, pb, 1e3) == pytest.approx(
        _qb(x, laps[2], laps[3], cv, ps, pt, pb), rel=1e-14
    )
    # the one-lap kernels clip too, with the full flow of 1 + lap at |x| >= 1
    qa = valve_flow_a(x, 0.1, cv, ps, pt, pa, 1e3)
    assert qa == pytest.approx(_qa(x, 0.1, 0.1, cv, ps, pt, pa), rel=1e-14)
    qb = valve_flow_b(x, 0.1, cv, ps, pt, pb, 1e3)
    assert qb == pytest.approx(_qb(x, 0.1, 0.1, cv, ps, pt, pb), rel=1e-14)


def test_pass_through_the_laminar_band_uses_dp_lin():
    # every edge's drop inside the band (d = 1 bar): the flow is the cubic of the orifice's
    # docstring, x (3 - |x|/d) / (2 sqrt(d)), per edge
    d = 1.0 * BAR

    def lam(dp):
        return dp * (3.0 - abs(dp) / d) / (2.0 * math.sqrt(d))

    cv, ps, pt = 1.0, 1.0 * BAR, 0.4 * BAR
    pa, pb = 0.7 * BAR, 0.5 * BAR
    x = 0.3
    qa = valve_flow_a_edges(x, 0.1, 0.5, cv, ps, pt, pa, d)
    assert qa == pytest.approx(cv * (0.4 * lam(ps - pa) - 0.2 * lam(pa - pt)), rel=1e-13)
    qb = valve_flow_b_edges(x, 0.5, 0.1, cv, ps, pt, pb, d)
    assert qb == pytest.approx(cv * (0.2 * lam(ps - pb) - 0.4 * lam(pb - pt)), rel=1e-13)
    assert valve_flow_a(x, 0.1, cv, ps, pt, pa, d) == pytest.approx(cv * (0.4 * lam(ps - pa) - 0.0), rel=1e-13)
    assert valve_flow_b(x, 0.1, cv, ps, pt, pb, d) == pytest.approx(cv * (0.0 - 0.4 * lam(pb - pt)), rel=1e-13)


def test_each_edge_opens_at_its_own_lap():
    cv, ps, pt, pa, pb = 1.0, 9.0, 0.0, 4.0, 1.0  # drops: P->A 5, A->T 4, P->B 8, B->T 1
    # just inside / outside each overlap (laps -0.25), x = +-0.25 exactly closes both edges
    for x, qa, qb in (
        (0.25, 0.0, 0.0),
        (-0.25, 0.0, 0.0),
        (0.5, 0.25 * math.sqrt(5.0), -0.25 * 1.0),
        (-0.5, -0.25 * 2.0, 0.25 * math.sqrt(8.0)),
    ):
        assert valve_flow_a(x, -0.25, cv, ps, pt, pa, 0.0) == pytest.approx(qa, rel=1e-15, abs=0)
        assert valve_flow_b(x, -0.25, cv, ps, pt, pb, 0.0) == pytest.approx(qb, rel=1e-15, abs=0)
    # underlapped 0.25 at the centre: all four edges pass 0.25
    assert valve_flow_a(0.0, 0.25, cv, ps, pt, pa, 0.0) == pytest.approx(0.25 * (math.sqrt(5.0) - 2.0), rel=1e-14)
    assert valve_flow_b(0.0, 0.25, cv, ps, pt, pb, 0.0) == pytest.approx(0.25 * (math.sqrt(8.0) - 1.0), rel=1e-14)
    # reverse flow: chamber above supply flows back through P->A, below tank draws through A->T
    assert valve_flow_a(0.5, 0.0, 1.0, 4.0, 0.0, 13.0, 0.0) == pytest.approx(-0.5 * 3.0, rel=1e-15)
    assert valve_flow_a(-0.5, 0.0, 1.0, 4.0, 1.0, -8.0, 0.0) == pytest.approx(0.5 * 3.0, rel=1e-15)


@pytest.mark.parametrize("d, m", [(2.0, 1.25), (0.5, 2.0), (0.0, 0.8)])
def test_dead_zone_is_eq1(d, m):
    for u in (-10.0, -d - 1.0, -d - 1e-9, -d, -0.5 * d, 0.0, 0.5 * d, d, d + 1e-9, d + 1.0, 10.0):
        want = m * (u - d) if u > d else (m * (u + d) if u < -d else 0.0)
        assert dead_zone(u, d, m) == pytest.approx(want, rel=1e-15, abs=0)
    # the band's edges themselves are in the band; just past them the slope is m
    assert dead_zone(d, d, m) == 0.0 and dead_zone(-d, d, m) == 0.0
    assert dead_zone(d + 0.5, d, m) == pytest.approx(0.5 * m, rel=1e-14)
    assert dead_zone(-d - 0.5, d, m) == pytest.approx(-0.5 * m, rel=1e-14)


@pytest.mark.parametrize("d, m", [(2.0, 1.25), (0.5, 2.0)])
def test_dead_zone_inverse(d, m):
    assert dead_zone_inverse(0.0, d, m) == 0.0
    for v in (0.25, 1.0, 7.5, 1e-9):
        assert dead_zone_inverse(v, d, m) == pytest.approx(v / m + d, rel=1e-15)
        assert dead_zone_inverse(-v, d, m) == pytest.approx(-v / m - d, rel=1e-15)


def test_flow_coefficients_are_merritts_typed():
    # K_q = C_v sqrt((p_S - p_L0)/2), K_c = C_v a / (4 sqrt((p_S - p_L0)/2)), a = x0 + lap
    cv, ps, pl0 = 2.0, 90.0, 18.0  # (p_S - p_L0)/2 = 36
    kq, kc = critical_flow_coefficients(cv, 0.5, ps, pl0)
    assert kq == pytest.approx(2.0 * 6.0, rel=1e-15)
    assert kc == pytest.approx(2.0 * 0.5 / 24.0, rel=1e-15)
    kq, kc = critical_flow_coefficients(cv, 0.5, ps, pl0, -0.2)
    assert kq == pytest.approx(12.0, rel=1e-15)
    assert kc == pytest.approx(2.0 * 0.3 / 24.0, rel=1e-15)
    kq, kc = critical_flow_coefficients(cv, 0.0, ps, 0.0, 0.1)  # an underlapped valve at centre
    assert kc == pytest.approx(2.0 * 0.1 / (4.0 * math.sqrt(45.0)), rel=1e-15)


@pytest.mark.parametrize(
    "x0, ps, pl0, lap",
    [
        (0.5, 10.0, 10.0, 0.0),
        (0.5, 10.0, 11.0, 0.0),
        (0.2, 10.0, 0.0, -0.2),
        (0.1, 10.0, 0.0, -0.2),
        (0.0, 10.0, 0.0, 0.0),
    ],
)
def test_flow_coefficients_refuse_a_closed_edge_or_no_drop(x0, ps, pl0, lap):
    with pytest.raises(ValueError, match="flow coefficients"):
        critical_flow_coefficients(1.0, x0, ps, pl0, lap)
