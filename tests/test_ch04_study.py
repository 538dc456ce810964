"""``looplab reproduce ch04``: the claims under the one rule (docs/claims.md), the predicates on
synthetic inputs, the files, the two claims tables, the default reading and the score."""

from __future__ import annotations

import json
import re
from types import SimpleNamespace

import pytest

from looplab import registry
from looplab.report.claims import NOT_REPRODUCED, NOT_TESTABLE, REPRODUCED, VERDICTS, score
from looplab.report.index import claims_score
from looplab.studies.ch04 import bldc as B
from looplab.studies.ch04 import srm as S
from looplab.studies.ch04 import srm_nl as N
from looplab.studies.ch04 import tuning as T

# -- the margins, as docs/claims.md prints them (typed here, not imported) -----------------


def test_the_margins_are_the_rules():
    # docs/claims.md: 'significantly' >= 10 %; 'zero_error' (no offset) at most 1 % of the step;
    # 'about' within 20 %
    assert pytest.approx(0.10) == S.SIGNIFICANT and pytest.approx(0.10) == B.SIGNIFICANT
    assert pytest.approx(1.0) == S.NO_OVERSHOOT_PCT and pytest.approx(0.01) == S.GAIN_RETURN
    assert pytest.approx(1.0) == B.NEARLY_NO_OVERSHOOT_PCT and pytest.approx(0.20) == B.SAME_SETTLING


# -- the SRM's predicates on synthetic inputs -----------------------------------------------


@pytest.mark.parametrize(
    "ours, theirs, holds",
    [
        (0.95, 1.0, False),  # 5 % shorter: not 'significantly'
        (0.88, 1.0, True),  # 12 % shorter: 'significantly'
        (0.90, 1.0, True),  # exactly the margin
        (0.91, 1.0, False),
        (0.98 * 3.82, 3.82, False),  # the 1-2 % the old table called reproduced
        (1.05, 1.0, False),  # longer
        (None, 1.0, False),  # the FPID never gets there
        (1.0, None, True),  # the C-PID never does
        (None, None, False),
    ],
)
def test_significantly_less(ours, theirs, holds):
    assert S.significantly_less(ours, theirs) is holds


def _srm_pair(settling=(3.0, 3.8), dip=(7.0, 8.8), recovery=(2.0, 2.7), overshoot=(0.0, 12.4)):
    k = ("Kp", "Ki", "Kd")
    f = {
        "reading": "synthetic",
        "status": "ok",
        "overshoot_pct": overshoot[0],
        "settling_s": settling[0],
        "dip": dip[0],
        "recovery_s": recovery[0],
        "gain_dev": dict.fromkeys(k, 0.001),
        "gain_moved": dict.fromkeys(k, 0.2),
    }
    c = {
        "status": "ok",
        "overshoot_pct": overshoot[1],
        "settling_s": settling[1],
        "dip": dip[1],
        "recovery_s": recovery[1],
    }
    return f, c


def test_srm_claims_need_ten_percent():
    f, c = _srm_pair(settling=(0.95, 1.0), dip=(0.95, 1.0), recovery=(0.95, 1.0))
    got = S.claims(f, c)
    assert not got["shorter_settling"] and not got["smaller_dip"] and not got["shorter_recovery"]
    f, c = _srm_pair(settling=(0.88, 1.0), dip=(8.8 * 0.88, 8.8), recovery=(0.88, 1.0))
    got = S.claims(f, c)
    assert got["shorter_settling"] and got["smaller_dip"] and got["shorter_recovery"]
    f["claims"] = got
    rows = S.claim_rows(f, c, "synthetic")
    assert {r["key"] for r in rows} == set(S.CLAIMS) and "cpid_overshoots" not in S.CLAIMS
    for r in rows:
        assert r["verdict"] in VERDICTS and r["tolerance"] and r["reading"] == "synthetic" and r["origin"] == "source"
    dip = next(r for r in rows if r["key"] == "smaller_dip")
    assert "-12.0 %" in dip["ours"] and "significantly" in dip["tolerance"]


def test_srm_no_overshoot_margin():
    assert S.no_overshoot(0.0) and S.no_overshoot(0.9) and S.no_overshoot(1.0)
    assert not S.no_overshoot(1.2) and not S.no_overshoot(3.7)


def test_gains_return_judges_only_the_gains_that_move():
    # the table1+zero reading: Ki and Kd never move, so only Kp can be judged, and Kp can fail
    still = {"Kp": 0.2, "Ki": 0.0, "Kd": 0.0}
    assert S.gains_return({"Kp": 0.001, "Ki": 0.0, "Kd": 0.0}, still) is True
    assert S.gains_return({"Kp": 0.05, "Ki": 0.0, "Kd": 0.0}, still) is False
    assert S.gains_return({"Kp": 0.0, "Ki": 0.0, "Kd": 0.0}, {"Kp": 0.005, "Ki": 0.0, "Kd": 0.0}) is None
    # ... and "the three parameters are tuned dynamically" fails there
    assert S.gains_tuned(still) is False and S.gains_tuned({"Kp": 0.2, "Ki": 0.1, "Kd": 0.4}) is True
    # Liu's Delta-Kd table (NS at ZO, ZO): Kd ends 10 % off K_d0
    assert S.gains_return({"Kp": 0.0, "Ki": 0.0, "Kd": 0.10}, {"Kp": 0.19, "Ki": 0.1, "Kd": 0.4}) is False
    f, c = _srm_pair()
    f["gain_moved"], f["gain_dev"] = dict(still), {"Kp": 0.001, "Ki": 0.0, "Kd": 0.0}
    f["claims"] = S.claims(f, c)
    row = next(r for r in S.claim_rows(f, c, "x") if r["key"] == "gains_return")
    assert row["verdict"] == REPRODUCED and "Ki, Kd never move" in row["why"] and "Kp alone" in row["why"]
    f["gain_moved"] = dict.fromkeys(still, 0.0)
    f["claims"] = S.claims(f, c)
    row = next(r for r in S.claim_rows(f, c, "x") if r["key"] == "gains_return")
    assert row["verdict"] == NOT_TESTABLE


# -- the BLDC's predicates on synthetic inputs ----------------------------------------------


def test_bldc_predicates():
    assert B.nearly_eliminated(0.5, 5.0) and B.nearly_eliminated(0.0, 0.3)
    assert not B.nearly_eliminated(0.5, 0.52)  # 4 % below the C-PID's: not 'significantly'
    assert not B.nearly_eliminated(1.5, 10.0)  # not 'nearly eliminated'
    assert not B.nearly_eliminated(0.0, 0.0) and not B.nearly_eliminated(0.0, None)  # nothing to eliminate
    assert B.almost_same(1.15, 1.0) and B.almost_same(0.85, 1.0)
    assert not B.almost_same(1.25, 1.0) and not B.almost_same(None, 1.0) and not B.almost_same(1.0, None)


def _bldc_row(seed, ok):
    nn = {"overshoot_pct": 0.0 if ok else 5.0, "settling_s": 0.02}
    cp = {"overshoot_pct": 4.0, "settling_s": 0.02}
    row = {"reading": "r", "seed": seed, "status": "ok", "nn": nn, "cpid": cp, "tail_error_pct": 0.0}
    row.update(gain_moved=0.2, gain_drift=0.0)
    row["claims"] = B.claims(row)
    return row


@pytest.mark.parametrize("k, verdict", [(2, NOT_REPRODUCED), (3, REPRODUCED)])
def test_bldc_reading_needs_more_than_half_its_seeds(k, verdict):
    rows = [_bldc_row(i, i < k) for i in range(5)]
    got = {r["key"]: r for r in B.claim_rows(rows, default="r")}
    assert got["nearly_no_overshoot"]["verdict"] == verdict
    assert got["nearly_no_overshoot"]["seeds_reproducing"] == k and got["nearly_no_overshoot"]["reading"] == "default"
    assert got["same_settling"]["verdict"] == REPRODUCED


# -- the study, --quick ----------------------------------------------------------------------

CHAR_PX, CELL_PX = 9.0, 13.0  # report.html: 0.85 em of 16 px (~8.5 px a glyph, bold); 2 x 6 px padding + border


def _tables(md: str) -> dict[str, list[list[str]]]:
    """The pipe tables of a report.md, by the heading above each."""
    out, lines, title = {}, md.splitlines(), ""
    i = 0
    while i < len(lines):
        if lines[i].startswith("#"):
            title = lines[i].lstrip("# ")
        if lines[i].startswith("|") and i + 1 < len(lines) and re.match(r"^\|[-| :]+\|$", lines[i + 1]):
            rows, j = [lines[i]], i + 2
            while j < len(lines) and lines[j].startswith("|"):
                rows.append(lines[j])
                j += 1
            out[title] = [[c.strip() for c in re.split(r"(?<!\\)\|", r.strip()[1:-1])] for r in rows]
            i = j
            continue
        i += 1
    return out


def min_content_px(rows: list[list[str]]) -> float:
    """A table's narrowest width when its cells wrap at spaces: its longest word per column."""
    tot = 0.0
    for c in range(len(rows[0])):
        word = max((len(w) for r in rows for w in re.sub(r"[*`\\]", "", r[c]).split()), default=0)
        tot += word * CHAR_PX + CELL_PX
    return tot


def test_min_content_estimate_flags_the_old_table():
    # the old 'Every FPID reading' table: 13 columns, six snake_case claim keys as headers
    head = ["reading", "status", "overshoot %", "settling s", "dip rad/s", "recovery s", "gain dev %"]
    head += ["cpid_overshoots", "no_overshoot", "shorter_settling", "smaller_dip", "shorter_recovery", "gains_return"]
    row = ["FPID tables=table1+liu, mf=tri, integral=integrated-gain; kick=no", "ok", *["12.45"] * 5, *["yes"] * 6]
    assert min_content_px([head, row]) > 1200


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    registry.load_all()
    import looplab.studies.ch04.entry  # noqa: F401  (registers the study)

    out = tmp_path_factory.mktemp("ch04")
    study = registry._STUDIES["ch04"]
    payload, text = study.run(SimpleNamespace(out=str(out), quick=True, backend="numba", json=False, seeds=None))
    return out, payload, text


def test_reproduce_ch04_quick_files_and_models(quick):
    out, payload, _text = quick
    for f in payload["files"]:
        assert (out / f).is_file(), f
    srm = payload["srm"]
    assert srm["counts"]["readings"] == 4
    # the C-PID (no kick) overshoots 12.4 % on the literal reading; the digest's kick-free check
    base = next(r for r in srm["rows"] if not r["fpid"] and not r["kick"])
    assert 12.0 < base["overshoot_pct"] < 13.0
    assert all(r["replay_mismatch"] == 0.0 for r in srm["rows"] if r["fpid"])
    bl = {d["reading"]: d for d in payload["bldc"]["per_reading"]}
    assert bl["literal (gains in (0, 1))"]["steady"] == 0  # the digest: the literal NN-PID diverges
    assert bl["scaled gains"]["steady"] == bl["scaled gains"]["seeds"]
    assert json.loads((out / "results.json").read_text())["claims_score"] == payload["claims_score"]


def test_reproduce_ch04_quick_claims_follow_the_rule(quick):
    _out, payload, text = quick
    rows = payload["claims"]
    assert payload["default_reading"] == "default"
    assert payload["default_reading_is"]["srm"] == S.DEFAULT.name and payload["default_reading_is"]["bldc"] == B.DEFAULT
    for r in rows:
        assert (
            r["verdict"] in VERDICTS
            and r["tolerance"].strip()
            and r["reading"]
            and r["origin"] in ("source", "looplab")
        )
    assert not any(r["key"] == "cpid_overshoots" for r in rows)  # a premise, not a claim
    # one scoring path: the payload's score is report.claims.score, and the index prints it
    sc = payload["claims_score"]
    assert sc == score(rows, "default")
    assert claims_score(payload)["text"] == sc["text"] and sc["text"] in text.splitlines()[1]
    default = [r for r in rows if r["reading"] == "default"]
    src = [r for r in default if r["origin"] == "source"]
    # Figs. 16-17 (6), Figs. 18-19 (5), k_w of Eq. 12 (1), the three printed initial gains (3)
    assert len(src) == len(S.CLAIMS) + len(B.CLAIMS) + 1 + 3 == sc["total"] + sc["untested"]
    # the default SRM reading: settling -0.2 %, recovery -1.2 %: not 'significantly' shorter
    got = {(r["plant"], r["key"]): r for r in default}
    assert got[("SRM", "shorter_settling")]["verdict"] == NOT_REPRODUCED
    assert got[("SRM", "shorter_recovery")]["verdict"] == NOT_REPRODUCED
    assert got[("SRM", "gains_tuned")]["verdict"] == REPRODUCED
    # table1+zero: Ki and Kd never move: judged on Kp alone, and 'tuned dynamically' fails
    zero = [r for r in rows if r["plant"] == "SRM" and "table1+zero" in r["reading"]]
    assert zero and all("Ki, Kd never move" in r["why"] for r in zero if r["key"] == "gains_return")
    assert all(r["verdict"] == NOT_REPRODUCED for r in zero if r["key"] == "gains_tuned")
    # the best of N is labelled, never the headline
    best = payload["readings_summary"]["srm"]["best_of_n"]
    assert best["label"] == "best of 4 readings"
    assert "best of 4 readings" in text and "not the headline" in text


def test_reproduce_ch04_quick_report(quick):
    out, payload, _text = quick
    md = (out / "report.md").read_text()
    html = (out / "report.html").read_text()
    assert "<table>" in html
    tables = _tables(md)
    src = tables["The source's claims (default reading)"]
    assert "tolerance / margin" in src[0] and "reading" in src[0]
    assert len(src) - 1 == len(S.CLAIMS) + len(B.CLAIMS) + 1 + 3
    assert "## looplab's additions" in md.replace("### ", "## ")
    assert payload["claims_score"]["text"] in md
    # every table fits the report's 1200 px column (the page at 1280 px), wrapping at spaces
    for title, rows in tables.items():
        assert min_content_px(rows) <= 1200, title


# -- issue 31: the nonlinear SRM, the offline tuning, the chapter's own BLDC motor ---------------


def test_reproduce_ch04_quick_nonlinear_srm_rows(quick):
    _out, payload, _text = quick
    rows = payload["claims"]
    kw = [r for r in rows if r["key"] == "kw_from_eq12"]
    assert len(kw) == 1 and kw[0]["origin"] == "source" and kw[0]["reading"] == "default"
    assert kw[0]["source_value"] == "0.05" and kw[0]["ours"].startswith("2.00") and kw[0]["verdict"] == NOT_REPRODUCED
    nl = [r for r in rows if r["plant"] == N.PLANT]
    assert nl and all(r["origin"] == "looplab" for r in nl)
    assert {r["reading"] for r in nl} == {"default", N.LABELS["ku-kw"]}
    assert {r["key"] for r in nl} == set(S.CLAIMS)
    runs = payload["srm_nonlinear"]["rows"]
    assert len(runs) == 4 and all(r["status"] == "ok" for r in runs)
    assert all(r["replay_mismatch"] == 0.0 for r in runs if r["fpid"])
    cal = payload["srm_nonlinear"]["calibrations"]["ku"]
    assert cal["steady_noload"]["ku"] == pytest.approx(22.45) and cal["steady_noload"]["kw"] == pytest.approx(2.0)
    assert payload["default_reading_is"]["srm_nonlinear"] == N.DEFAULT == "ku"


def test_reproduce_ch04_quick_tuning_rows(quick):
    _out, payload, _text = quick
    rows = [r for r in payload["claims"] if r["key"].startswith("tuned_")]
    default = {r["key"]: r for r in rows if r["reading"] == "default"}
    assert set(default) == {"tuned_Kp", "tuned_Ki", "tuned_Kd"}
    assert [default[k]["source_value"] for k in ("tuned_Kp", "tuned_Ki", "tuned_Kd")] == ["5", "7", "2"]
    assert {r["reading"] for r in rows} == {"default", *[t.name for t in T.TUNINGS[1:]]}
    tun = {r["reading"]: r for r in payload["tuning"]["rows"]}
    d = tun[T.DEFAULT]
    # the criterion's own optimum: no bound binds, it beats the printed gains, the loop is stable
    assert d["at_bound"] == [] and d["J"] < d["J_printed"] and d["stable"]
    assert "stand-in" in payload["tuning"]["optimiser"]
    # in the box [0, 2 K0] the optimum sits on the box (the printed gains are not its minimum)
    assert tun["ISE, no kick, box [0, 2 K0]"]["at_bound"]


def test_reproduce_ch04_quick_bldc_plant_readings(quick):
    _out, payload, _text = quick
    per = {d["reading"]: d for d in payload["bldc"]["per_reading"]}
    chapter = B.reading_name(B.DEFAULT, "eq10-chapter")
    tutorial = B.reading_name(B.DEFAULT, "eq10-tutorial")
    assert chapter in per and tutorial in per and payload["bldc"]["default_plant"] == "eq25"
    rows = [r for r in payload["claims"] if r["plant"] == "BLDC"]
    assert {r["reading"] for r in rows} >= {"default", chapter, tutorial}
    # the chapter's motor (Eq. 25's continuous original) settles as Eq. 25 does; the tutorial
    # motor (seconds of time constant) does not settle in its 5 s run
    assert per[chapter]["steady"] == per[chapter]["seeds"]
    assert per[tutorial]["steady"] == 0


def test_reproduce_ch04_quick_new_figures_in_the_report(quick):
    out, payload, _text = quick
    md = (out / "report.md").read_text()
    for f in (
        "srm_nonlinear_characteristics.png",
        "fig16_srm_nonlinear.png",
        "tuning_de.png",
        "fig18_bldc_plants.png",
    ):
        assert (
            f"figures/{f}" in payload["files"] and f"figures/{f}" in md and (out / "figures" / f).stat().st_size > 1000
        )
    assert "differential_evolution" in md and "stand-in" in md
