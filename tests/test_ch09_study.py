"""``looplab reproduce ch09 --quick --json``: the report files, the JSON's fields, and the claims
rows judged by the one rule (docs/claims.md) -- margins, readings, ``not run (--quick)``."""

import json
import subprocess
import sys

import pytest

from looplab.studies.ch09 import study


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("ch09")
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "looplab",
            "reproduce",
            "ch09",
            "--out",
            str(out),
            "--quick",
            "--json",
            "--backend",
            "python",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    return out, json.loads(p.stdout)


def test_reproduce_ch09_quick_json(quick):
    out, payload = quick
    assert (out / "report.md").is_file() and (out / "report.html").is_file()
    assert (out / "fig_missile.png").is_file() and (out / "fig_unstable.png").is_file()
    for name in ("missile", "unstable"):
        ex = payload["examples"][name]
        assert ex["assumptions"] == {"1": True, "2": True, "3": True, "4": True}
        assert len(ex["abs_e_y_final"]) == 2 and ex["max_abs_u"] > 0 and ex["duration"] == 1.0
    assert payload["examples"]["missile"]["case"] == "A" and payload["examples"]["unstable"]["case"] == "B"
    md = (out / "report.md").read_text()
    assert "Fig. 2 reproduced" in md and "Fig. 3 reproduced" in md and "OCR readings" in md


def test_quick_claims_follow_the_rule(quick):
    out, payload = quick
    rows = payload["claims"]
    default = payload["default_reading"]
    assert default == study.DEFAULT_READING and payload["default_reading_why"]
    for r in rows:
        assert r["tolerance"].strip() and r["reading"] and r["origin"] in ("source", "looplab")
        assert r["verdict"] in ("reproduced", "not reproduced", "not testable", "not run (--quick)")
    by = {(r["claim"], r["reading"]): r for r in rows}
    # the criteria of the 100 s run are not judged on 1 s runs
    for name in ("missile", "unstable"):
        for claim in (f"{name}: asymptotic output tracking, e_y -> 0", f"{name}: the adaptive gains stay bounded"):
            assert by[(claim, default)]["verdict"] == "not run (--quick)"
        assert by[(f"{name}: Assumptions 1-4 hold, Case {'A' if name == 'missile' else 'B'}", default)]["verdict"] == (
            "reproduced"
        )
    rem = by[("missile: Remark 1, larger h_ij -> larger input overshoot at first", default)]
    assert rem["verdict"] == "not run (--quick)" and "increases with" in rem["tolerance"]
    # Corollary 1 ("any h_1j > 0") fails at H1 = 2 I within the quick sweep: a row with its verdict
    cor = by[("unstable: Corollary 1, stable with bounded gains for any h_1j > 0", default)]
    assert cor["verdict"] == "not reproduced" and "H1 = 2 I" in cor["why"] and "'stable'" in cor["tolerance"]
    # the one score: the source's rows of the default reading, counted here by hand
    mine = [r for r in rows if r["reading"] == default and r["origin"] == "source"]
    k = sum(r["verdict"] == "reproduced" for r in mine)
    n = sum(r["verdict"] in ("reproduced", "not reproduced") for r in mine)
    s = payload["claims_score"]
    assert (s["matched"], s["total"], s["untested"]) == (k, n, len(mine) - n) == (2, 3, 5)
    assert s["reading"] == default and s["text"].startswith("2/3 claims reproduced")
    # the report: two claims tables, each with tolerance and reading columns; no raw dicts
    md = (out / "report.md").read_text()
    assert "### The chapter's claims" in md and "### looplab's additions" in md
    header = "| claim | where | reading | source says | ours | tolerance / margin | verdict | why |"
    assert md.count(header) == 2
    assert "{'1': True" not in md and "0.0, 0.0" not in md


def _remark(peaks, quick=False):
    res = {"quick": quick, "side_duration": 30.0, "remark1": []}
    for h, u in peaks:
        res["remark1"].append(
            {
                "example": "missile",
                "h_scale": h,
                "status": "ok",
                "t_stop": 30.0,
                "max_abs_u_first_1s": u,
                "max_abs_u_minus_u_star_first_1s": u,
            }
        )
    return {r["reading"]: r for r in study._remark1_rows(res)}


def test_remark1_is_judged_by_the_monotone_margin():
    d = study.DEFAULT_READING
    # the sweep docs/ch09.md measured: flat from 0.25x to 4x the chapter's h, then rising (Spearman 0.45)
    flat = [(0.25, 2.61), (0.5, 2.54), (1.0, 2.47), (2.0, 2.44), (4.0, 2.54), (8.0, 4.03), (16.0, 8.03)]
    rows = _remark(flat)
    assert rows[d]["verdict"] == "not reproduced" and "Spearman 0.4" in rows[d]["why"]
    assert rows["Remark 1: h from the chapter's up"]["verdict"] == "reproduced"  # Spearman 0.9 exactly: at the margin
    rising = [(0.25, 1.0), (0.5, 1.1), (1.0, 1.3), (2.0, 1.2), (4.0, 2.0), (8.0, 4.0)]  # one swap: 0.94
    assert _remark(rising)[d]["verdict"] == "reproduced"
    assert _remark([(h, 5.0 - h / 10) for h, _ in flat])[d]["verdict"] == "not reproduced"  # falling
    assert _remark(flat, quick=True)[d]["verdict"] == "not run (--quick)"


def test_tracking_uses_the_zero_error_margin():
    base = {"status": "ok", "t_stop": 100.0, "duration": 100.0, "y_M_range": [1.0, 2.0]}
    falling = [[10.0 * i, 1.0 / (i + 1), 1.0 / (i + 1)] for i in range(10)]
    ok, _ = study._zero_error(base | {"max_abs_e_y_last_tenth": [0.0099, 0.0199], "windows": falling}, 100.0)
    assert ok is True
    ok, text = study._zero_error(base | {"max_abs_e_y_last_tenth": [0.0099, 0.0201], "windows": falling}, 100.0)
    assert ok is False and "0.02" in text  # 1 % of channel 2's range 2
    rising = [*falling[:-1], [90.0, 0.5, 0.5]]
    assert study._zero_error(base | {"max_abs_e_y_last_tenth": [1e-3, 1e-3], "windows": rising}, 100.0)[0] is False
    assert study._zero_error(base | {"status": "diverged", "t_stop": 0.5}, 100.0)[0] is False
    assert study._zero_error(base | {"duration": 30.0}, 100.0)[0] is None


def test_corollary1_row():
    ok = {"h_scale": 1.0, "duration": 1.0, "success": True, "t_end": 1.0, "min_det": 0.42, "max_abs_u": 14.0}
    bad = {"h_scale": 2.0, "duration": 1.0, "success": False, "t_end": 0.114, "min_det": 2e-8, "max_abs_u": 1.8e8}
    assert study._corollary1_row({"quick": False, "well_posed": [ok]})["verdict"] == "reproduced"
    assert study._corollary1_row({"quick": True, "well_posed": [ok]})["verdict"] == "not run (--quick)"
    row = study._corollary1_row({"quick": True, "well_posed": [ok, bad]})
    assert row["verdict"] == "not reproduced" and "0.114 s" in row["why"] and row["origin"] == "source"
