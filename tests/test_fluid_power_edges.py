"""Overlap/underlap per control edge (fluid_power.valve_flow_a_edges / _b_edges): the one-lap
kernels are its equal-laps case, bit for bit; each edge's lap acts on that edge only, against
Jelali & Kroll's Eqs. 4.2-4.3 written again here with a lap per edge, and at typed points."""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.plants.fluid_power import (
    edge_coefficient,
    valve_flow_a,
    valve_flow_a_edges,
    valve_flow_b,
    valve_flow_b_edges,
)

LPM = 1e-3 / 60.0
BAR = 1e5


def _edges_reference(x, laps, cv, ps, pt, pa, pb):
    """Eqs. 4.2-4.3 (tests/test_fluid_power_valve.py's jelali_flow) with the four edges' laps
    (P->A, A->T, P->B, B->T)."""

    def sg(v):
        return v if v >= 0 else 0.0

    def sqs(v):
        return math.copysign(math.sqrt(abs(v)), v)

    l_pa, l_at, l_pb, l_bt = laps
    x = min(max(x, -1.0), 1.0)
    qa = cv * (sg(x + l_pa) * sqs(ps - pa) - sg(-x + l_at) * sqs(pa - pt))
    qb = cv * (sg(-x + l_pb) * sqs(ps - pb) - sg(x + l_bt) * sqs(pb - pt))
    return qa, qb


def test_one_lap_is_the_equal_laps_case_bit_for_bit():
    rng = np.random.default_rng(5)
    cv = edge_coefficient(12 * LPM, 10 * BAR, 0.0)
    for _ in range(200):
        x, lap = rng.uniform(-1.2, 1.2), rng.uniform(-0.3, 0.3)
        ps = 100 * BAR
        pa, pb = rng.uniform(-0.1, 1.1, 2) * ps
        assert valve_flow_a_edges(x, lap, lap, cv, ps, 0.0, pa, 1e4) == valve_flow_a(x, lap, cv, ps, 0.0, pa, 1e4)
        assert valve_flow_b_edges(x, lap, lap, cv, ps, 0.0, pb, 1e4) == valve_flow_b(x, lap, cv, ps, 0.0, pb, 1e4)


def test_each_edge_has_its_own_lap_against_the_reference():
    rng = np.random.default_rng(11)
    cv = edge_coefficient(12 * LPM, 10 * BAR, 0.0)
    worst = 0.0
    for _ in range(400):
        x = rng.uniform(-1.2, 1.2)
        laps = rng.uniform(-0.3, 0.3, 4)
        ps = rng.uniform(20, 200) * BAR
        pa, pb = rng.uniform(-0.1, 1.1, 2) * ps
        want = _edges_reference(x, laps, cv, ps, 0.0, pa, pb)
        qa = valve_flow_a_edges(x, laps[0], laps[1], cv, ps, 0.0, pa, 0.0)
        qb = valve_flow_b_edges(x, laps[2], laps[3], cv, ps, 0.0, pb, 0.0)
        worst = max(worst, abs(qa - want[0]) / (12 * LPM), abs(qb - want[1]) / (12 * LPM))
    assert worst < 1e-12


def test_typed_points_of_a_valve_underlapped_on_p_to_a_only():
    # P->A underlapped 5 %, the other three edges overlapped 10 %; 60 bar supply, 40 / 20 bar chambers
    cv, ps, pa, pb = 1e-8, 60 * BAR, 40 * BAR, 20 * BAR
    laps = (0.05, -0.1, -0.1, -0.1)

    def q(x):
        return (
            valve_flow_a_edges(x, laps[0], laps[1], cv, ps, 0.0, pa, 0.0),
            valve_flow_b_edges(x, laps[2], laps[3], cv, ps, 0.0, pb, 0.0),
        )

    # centred: only P->A passes, 0.05 open at 20 bar
    assert q(0.0) == pytest.approx((1e-8 * 0.05 * math.sqrt(20 * BAR), 0.0), rel=1e-12, abs=0)
    # x = -0.08: P->A closed (-0.03), A->T and P->B still in their overlap (0.08 < 0.1)
    assert q(-0.08) == (0.0, 0.0)
    # x = -0.3: A->T open 0.2 at 40 bar, P->B open 0.2 at 40 bar
    qa, qb = q(-0.3)
    assert qa == pytest.approx(-1e-8 * 0.2 * math.sqrt(40 * BAR), rel=1e-12)
    assert qb == pytest.approx(1e-8 * 0.2 * math.sqrt(40 * BAR), rel=1e-12)
    # x = +0.3: P->A open 0.35 at 20 bar, B->T open 0.2 at 20 bar
    qa, qb = q(0.3)
    assert qa == pytest.approx(1e-8 * 0.35 * math.sqrt(20 * BAR), rel=1e-12)
    assert qb == pytest.approx(-1e-8 * 0.2 * math.sqrt(20 * BAR), rel=1e-12)
