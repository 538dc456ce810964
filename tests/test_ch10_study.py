"""``looplab reproduce ch10``: its model checks and valve figures against independent values, and
one short pair of runs through the claims rule (the whole study runs in ``reproduce all``)."""

from __future__ import annotations

import math

import pytest

from looplab import registry as R
from looplab.report.claims import VERDICTS
from looplab.studies.ch10 import study as S


def test_registered():
    R.load_studies()
    assert R.study("ch10").default_out == "results/ch10"


def test_model_checks_and_valve_figures():
    c = S.model_checks()
    assert set(c) == {"state_space_equals_tf_max_error", "eq15_equals_eq8_max_error", "dead_zone_inverse_max_error"}
    assert all(0.0 <= v < 1e-11 for v in c.values())
    v = S.valve_figures()
    # 1.5 l/min at 5 bar per edge, 30 bar per edge at no load: sqrt(6) times
    assert v["q_full_open_no_load_lpm"] == pytest.approx(1.5 * math.sqrt(6.0), rel=1e-12)
    ap = math.pi / 4 * 0.016**2
    vt = ap * 0.2 + 2e-5
    assert v["omega_h_rad_s"] == pytest.approx(math.sqrt(4 * 1e9 * ap**2 / (vt * 1.0)), rel=1e-12)


def test_a_short_pair_of_runs_through_the_claims_rule():
    runs = {"step": {}}
    for label, ctrl, settings in S.CONTROLLERS[2:]:
        runs["step"][label] = S._run(ctrl, settings, "step", False, 0.6, "python", S.DEFAULT_READING)
    for r in runs["step"].values():
        assert r["status"] == "ok"
        assert r["trace"]["y"][0] == pytest.approx(S.STEP[0], rel=1e-12)
    rows = S._claims(runs, S.DEFAULT_READING, cases=("step",))
    assert len(rows) == 3 and all(r["verdict"] in VERDICTS and r["tolerance"] for r in rows)
    assert {r["reading"] for r in rows} == {S.DEFAULT_READING}
