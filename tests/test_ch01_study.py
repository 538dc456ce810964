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
    ki = next(r for r in pl["claims"] if r["claim"].startswith("Table 3's constant K_i"))
    assert ki["origin"] == "looplab" and ki["verdict"] == "reproduced"
    ss = next(r for r in pl["claims"] if r["claim"].startswith("BSM1 open-loop steady state"))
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


def _case2(low, peak, reading=DEFAULT_READING):
    from looplab.studies.ch01.study import case2_rows

    t6 = {m: {"status": "ok", "ae": 7000.0, "nh4": 2.4, "no3": 12.0, "q_intr_avg": 18000.0} for m in ("M2", "M3", "M4")}
    sens = {m: {"low": low[m], "peak": peak[m]} for m in low}
    c2 = {
        "vaf": [90.0, 90.0],
        "rga": [[0.682, 0.318], [0.318, 0.682]],
        "G0": [[2.5e-4, 0.037], [-2.4e-5, 0.024]],
        "CB": [[0.003, 2.4], [-0.0003, 1.4]],
        "table6_runs": {"printed": t6},
        # the default reading's loop measures are the printed gains', the re-tuned reading's ours
        "sensitivity": {"printed": sens, "lyapunov": {m: {"low": 1.0, "peak": 1.0} for m in low}},
        "fig11_db": {k: {"M2": 52.0, "M4": 42.0, "M3": 32.0} for k in ("printed", "lyapunov")},
    }
    bench = {"evaluation": {"ae": 7241.0, "effluent_avg": {"S_NH": 2.5, "S_NO": 12.4}, "q_intr_avg": 18000.0}}
    return {r["claim"]: r for r in case2_rows(c2, bench) if r["reading"] == reading}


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
    assert (
        next(r for r in benchmark_rows(bench) if r["claim"].startswith("Table 6 benchmark row: AE"))["verdict"]
        == "not reproduced"
    )


def test_the_issue_31_rows_are_listed_under_their_readings(quick):
    """Table 2's dry row, Eqs. 13, 15, 16, Table 4, Table 6's dry figures under the printed
    gains (the default) and both re-tunings, Figs. 5, 7 and 12: each a row of its own."""
    from looplab.studies.ch01.readings import RETUNED, RETUNED_CONSTANT

    pl, _ = quick
    have = {(r["claim"], r["reading"]) for r in pl["claims"]}
    for claim in (
        "Table 2 dry: a good Case-2 model, VAF (Eq. 7) on average around 85 % and above (order 4)",
        "Case 2 at u1: the steady-state RGA (Eq. 9) of our identified model is Eq. 13",
        "Case 2 at u3: the steady-state RGA (Eq. 9) of our identified model is Eq. 15",
        "Case 2 dry: the steady-state RGA (Eq. 9) of our identified dry model is Eq. 16",
        "Table 4 dry: the printed scalars minimise ||P|| (Eq. 34) for each method",
        "Fig. 5a (Case 2): M4 better than the others for set-point tracking",
        "Fig. 5b (Case 2): M4 better than the others for disturbance rejection",
        "Fig. 12 dry: the DO of the effluent and of the underflow the same as the DO of the last tank",
        "Fig. 12 rain: the DO of the effluent and of the underflow the same as the DO of the last tank",
    ):
        assert (claim, DEFAULT_READING) in have, claim
    for reading in (DEFAULT_READING, RETUNED, RETUNED_CONSTANT):
        for m in ("M2", "M3", "M4"):
            assert (f"Table 6 {m}: AE (kWh/d), average NH4-N and NO3-N (mg/l)", reading) in have
        assert ("Fig. 7: M4 the best disturbance rejection under the dry influent (Case 2)", reading) in have
    # the printed Table 4 gains are the default's Case-2 loops (readings.DEFAULT_CHOICES)
    assert "Table 4's" in pl["default_choices"]["gains"]["choice"]
    t4 = [r for r in pl["claims"] if r["claim"].startswith("Table 4 dry: the printed K_i")]
    assert t4 and t4[0]["origin"] == "looplab"


def test_fig12_row_judges_every_sample_against_do5():
    """Fig. 12's 'the same output of DO ... as the last tank' under the rule's 'unaffected'
    (every sample within 5 % of S_O,5), from day 7.5 on (the start transient excluded)."""
    from looplab.studies.ch01.case1_study import _fig12_rows, fig12_measures

    t = np.linspace(7.0, 10.0, 3001)
    do5 = 2.0 + 0.05 * np.sin(2 * np.pi * t)

    def traces(eff_factor):
        tr = {"t": t, "r5.S_O": do5, "settler.S_O[10]": do5 * 1.02}
        tr["settler.S_O[1]"] = np.where(t < 7.5, 0.7, do5 * eff_factor)  # the start (before 7.5) is not judged
        return {f"{k}/printed": {"M4": tr} for k in ("dry", "rain")}

    m = fig12_measures(traces(0.97))
    assert m["dry"]["effluent"]["max_rel"] == pytest.approx(0.03, rel=1e-9)
    assert {r["verdict"] for r in _fig12_rows(m)} == {"reproduced"}
    assert {r["verdict"] for r in _fig12_rows(fig12_measures(traces(0.94)))} == {"not reproduced"}
    assert {r["verdict"] for r in _fig12_rows(None)} == {"not run (--quick)"}


def test_quick_draws_the_issue_31_figures_from_shortened_runs_and_says_so(quick):
    """Issue 31: Figs. 2, 5, 7 and 12 in the --quick report too, each caption naming its
    shortening; no claims row reads those runs (the rows still say not run)."""
    pl, out = quick
    md = (out / "report.md").read_text().splitlines()
    for name in ("fig2_identification.png", "fig5_case2_constant.png", "fig7_case2_dry.png", "fig12_case1_do.png"):
        line = next((ln for ln in md if ln.startswith("![") and ln.endswith(f"]({name})")), None)
        assert line is not None and "(--quick: " in line, name
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    fig12 = [r for r in pl["claims"] if r["claim"].startswith("Fig. 12 ")]
    assert len(fig12) == 2 and {r["verdict"] for r in fig12} == {NOT_RUN_QUICK}
