"""``looplab reproduce ch01 --quick``: the claims table under the one rule (docs/claims.md),
both reports, and the predicates of the rows against numbers typed from the chapter."""

from __future__ import annotations

import json

import numpy as np
import pytest

from looplab.report.claims import NOT_RUN_QUICK, ORIGINS, VERDICTS, score
from looplab.studies.ch01.readings import ALPHA_REREAD, DEFAULT_READING, carried, digit_insertions

# typed from the seed text (book ch. 1): Table 3's constant and dry K_i, K_c and M4 K, Eqs. 10-11
KI_CONST = np.array([[68.11, 0.238, -6.30], [-18.7, 64.95, -16.63], [-5.09, -11.7, 62.33]])
KC_CONST = np.array([[0.164, 0.004, 0.01], [0.0, 0.183, 0.003], [0.003, 0.002, 0.144]])
K4_CONST = np.array([[37.029, 0.165, -0.860], [-6.271, 37.464, 0.004], [-1.665, -3.497, 32.878]])
EQ10 = np.array([[1.042, -0.017, -0.024], [-0.009, 1.059, -0.049], [-0.032, -0.041, 1.073]])


def _rga(G):
    return G * np.linalg.inv(G).T


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    # the cli fixture is function-scoped: one in-process run for the module
    import contextlib
    import io

    from looplab.cli.main import main

    out = tmp_path_factory.mktemp("ch01")
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["reproduce", "ch01", "--out", str(out), "--quick", "--json"])
    assert rc == 0
    return json.loads(buf.getvalue()), out


def _rows(pl, claim_start, reading=DEFAULT_READING):
    return [r for r in pl["claims"] if r["claim"].startswith(claim_start) and r["reading"] == reading]


def test_every_row_follows_the_rule_and_the_headline_is_the_one_score(quick):
    pl, out = quick
    assert pl["default_reading"] == DEFAULT_READING
    for r in pl["claims"]:
        assert r["verdict"] in VERDICTS and r["origin"] in ORIGINS, r
        assert str(r["tolerance"]).strip() and r["reading"], r
    assert pl["claims_score"] == score(pl["claims"], pl["default_reading"])
    # --quick: the rows that need the full run are counted apart, never as reproduced
    quick_rows = [r for r in pl["claims"] if r["verdict"] == NOT_RUN_QUICK]
    assert any(r["claim"].startswith("Table 1 dry") for r in quick_rows)
    assert any(r["claim"].startswith("Fig. 10 (Case 2): M2 the worst") for r in quick_rows)
    mine = [r for r in pl["claims"] if r["reading"] == DEFAULT_READING and r["origin"] == "source"]
    assert pl["claims_score"]["untested"] == sum(r["verdict"] == NOT_RUN_QUICK for r in mine) > 0
    md = (out / "report.md").read_text()
    assert "## The chapter's claims" in md and "## looplab's additions" in md
    assert md.count("| claim | where | reading | source | ours | tolerance | verdict | why |") == 2
    assert pl["claims_score"]["text"] in md
    assert (out / "report.html").exists()


def test_m4_rows_judge_the_printed_alpha_and_the_reread_apart(quick):
    pl, _ = quick
    for case, reread in (("Case 1 dry", "0.995"), ("Case 1 rain", "0.996")):
        (printed,) = _rows(pl, f"{case}: the printed M4 K")
        (alt,) = _rows(pl, f"{case}: the printed M4 K", ALPHA_REREAD)
        assert printed["verdict"] == "not reproduced" and alt["verdict"] == "reproduced"
        assert alt["alpha"] == reread
    # Case 1 constant (the row the audit found missing): 80 % off at the printed 0.98, and
    # no single restored digit gives the printed K either
    (c,) = _rows(pl, "Case 1 constant: the printed M4 K")
    Kd = np.linalg.inv(0.98 * np.linalg.inv(KI_CONST) + 0.02 * np.linalg.inv(KC_CONST))
    rel = np.linalg.norm(Kd - K4_CONST) / np.linalg.norm(K4_CONST)
    assert rel == pytest.approx(0.80, abs=0.005) and f"{100 * rel:.2f} %" in c["ours"]
    assert c["verdict"] == "not reproduced"
    assert _rows(pl, "Case 1 constant: the printed M4 K", ALPHA_REREAD)[0]["verdict"] == "not reproduced"
    # Case 2 constant: the same situation, the same two readings (0.988 -> 0.9858)
    assert _rows(pl, "Case 2 constant (u2): the printed M4 K")[0]["verdict"] == "not reproduced"
    alt = _rows(pl, "Case 2 constant (u2): the printed M4 K", ALPHA_REREAD)[0]
    assert alt["alpha"] == "0.9858" and alt["verdict"] == "reproduced"
    assert pl["printed"]["m4_alpha_best_dry"] == pytest.approx(0.995, abs=1e-3)


def test_constant_rga_row_is_in_the_table_and_judged_by_the_printed_digits(quick):
    pl, _ = quick
    (r,) = _rows(pl, "Case 1 constant: the RGA of the printed K_i^-1 is Eq. 10")
    d = np.max(np.abs(_rga(np.linalg.inv(KI_CONST)) - EQ10))
    assert d == pytest.approx(0.030, abs=0.001)
    assert r["verdict"] == "not reproduced" and "0.0005" in r["tolerance"]


def test_table6_percentages_and_the_linearisation_rows(quick):
    pl, _ = quick
    verdicts = {m: _rows(pl, f"Table 6 {m}: the printed percentages")[0]["verdict"] for m in ("M2", "M3", "M4")}
    # M3's AE: 6387.12 / 7241.27 - 1 = -11.80 %, printed -11.7 %
    assert verdicts == {"M2": "reproduced", "M3": "not reproduced", "M4": "reproduced"}
    ki = [r for r in pl["claims"] if r["claim"].startswith("Table 3's constant K_i")][0]
    assert ki["origin"] == "looplab" and ki["verdict"] == "reproduced"
    ss = [r for r in pl["claims"] if r["claim"].startswith("BSM1 open-loop steady state")][0]
    assert ss["origin"] == "looplab" and ss["verdict"] == "reproduced"


def test_carried_tolerance_and_the_dropped_digit_candidates():
    # first order, worst case: d(ab) = |b| da + |a| db
    assert float(carried(lambda a, b: a * b, [(2.0, 0.1), (3.0, 0.01)])) == pytest.approx(3 * 0.1 + 2 * 0.01)
    M = np.array([[2.0, 1.0], [0.5, 3.0]])
    h = np.full((2, 2), 1e-3)
    bound = carried(np.linalg.inv, [(M, h)])
    rng = np.random.default_rng(1)
    for _ in range(200):  # every perturbation within the half units stays within the bound (to first order)
        dM = rng.uniform(-1, 1, (2, 2)) * h
        assert (np.abs(np.linalg.inv(M + dM) - np.linalg.inv(M)) <= bound * 1.01).all()
    cands = digit_insertions("0.95")
    assert "0.995" in cands and "0.959" in cands and "0.095" in cands and len(cands) == len(set(cands)) == 28


def _case2(low, peak):
    from looplab.studies.ch01.study import case2_rows

    t6 = {m: {"ae": 7000.0, "nh4": 2.4, "no3": 12.0, "q_intr_avg": 18000.0} for m in ("M2", "M3", "M4")}
    c2 = {
        "vaf": [90.0, 90.0],
        "rga": [[0.682, 0.318], [0.318, 0.682]],
        "table6": t6,
        "sensitivity": {m: {"low": low[m], "peak": peak[m]} for m in low},
        "fig11_db": {"M2": 52.0, "M4": 42.0, "M3": 32.0},
    }
    bench = {"evaluation": {"ae": 7241.0, "effluent_avg": {"S_NH": 2.5, "S_NO": 12.4}, "q_intr_avg": 18000.0}}
    return {r["claim"]: r for r in case2_rows(c2, bench)}


def test_case2_low_frequency_row_says_what_fig10_says():
    # Fig. 10: M2 has the *highest* |S| at low frequency in Case 2 (the worst rejection)
    high = _case2({"M2": 0.05, "M3": 0.03, "M4": 0.02}, {"M2": 1.0, "M3": 1.2, "M4": 1.1})
    low = _case2({"M2": 0.01, "M3": 0.03, "M4": 0.02}, {"M2": 1.0, "M3": 1.0, "M4": 1.1})
    key = "Fig. 10 (Case 2): M2 the worst disturbance rejection, the highest |S| at low frequency"
    assert high[key]["verdict"] == "reproduced" and low[key]["verdict"] == "not reproduced"
    margin = "Fig. 10 (Case 2): M3 a lower stability margin than M4 and M2 (the highest ||S||_inf)"
    assert high[margin]["verdict"] == "reproduced" and low[margin]["verdict"] == "not reproduced"
    assert high["Case 2 at u2: RGA lambda_11 of our identified model is Eq. 14's"]["verdict"] == "reproduced"


def test_benchmark_rows_are_judged_by_the_printed_digits():
    from looplab.studies.ch01.study import benchmark_rows

    def ev(ae, nh, no):
        return {"ae": ae, "effluent_avg": {"S_NH": nh, "S_NO": no}}

    # NH4 3.2 % off (our equilibrium start) fails; 2.5284 rounds to the printed 2.528
    bench = {
        "evaluation": ev(7241.27, 2.446, 12.439),
        "protocol_cost2002": {"evaluation": ev(7241.274, 2.5284, 12.4394)},
    }
    rows = benchmark_rows(bench)
    default = {r["claim"]: r["verdict"] for r in rows if r["reading"] == DEFAULT_READING}
    other = {r["claim"]: r["verdict"] for r in rows if r["reading"] != DEFAULT_READING}
    assert set(default.values()) == {"reproduced"}
    assert other["Table 6 benchmark row: NH4 effluent average"] == "not reproduced"
    assert other["Table 6 benchmark row: AE (Eq. 35, K_La in 1/h)"] == "reproduced"
    bench["protocol_cost2002"]["evaluation"]["ae"] = 7241.22  # 0.05 kWh/d off: the printed 7241.27 is +-0.005
    assert [r for r in benchmark_rows(bench) if r["claim"].startswith("Table 6 benchmark row: AE")][0][
        "verdict"
    ] == "not reproduced"
