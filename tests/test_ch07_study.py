"""``looplab reproduce ch07``: the claims table under the one rule (docs/claims.md), the
report, the figures and the JSON keys of issue 12."""

import copy
import json

import pytest

from looplab.cli.main import main
from looplab.report.claims import ORIGINS, VERDICTS, score
from looplab.studies.ch07 import study as S
from looplab.studies.ch07.experiment import EQ54, EQ55

#: Eqs. 54 and 55 as the seed text prints them (Sect. 5; Eq. 55's "0.0798s" is K_I = 0.0798)
SEED_EQ54 = {"k_p": ("0.279", "0.0698"), "k_i": ("0.0368", "0.00834")}
SEED_EQ55 = {"k_p": ("0.383", "0.118"), "k_i": ("0.0798", "0.0246"), "k_d": ("0.477", "0.247")}
#: Luyben (1986), Table 1, Wood-Berry: K_c and tau_I of the BLT tuning
LUYBEN_BLT = {"k_c": ("0.375", "-0.075"), "tau_i": ("8.29", "23.6")}


def test_the_printed_gains_are_the_seed_texts():
    assert S.EQ54_TEXT == SEED_EQ54 and S.EQ55_TEXT == SEED_EQ55 and S.BLT_TEXT == LUYBEN_BLT
    for text, num in ((SEED_EQ54, EQ54), (SEED_EQ55, EQ55)):
        for k, v in text.items():
            assert tuple(float(x) for x in v) == tuple(num[k])


def _res(sd=0.01, n=20):
    """A result with every gain's noisy mean and noise-free design at the printed value."""
    names = {"pi": ("k_p", "k_i"), "pid": ("k_p", "k_i", "k_d")}
    text = {"pi": SEED_EQ54, "pid": SEED_EQ55}
    res = {"seeds": {}, "near_optimal": {}, "designs": {}, "evaluation": {}, "steps": {}, "T_step": 200.0}
    res["quick"] = False
    step = {o: {"status": "ok", "final_error_xD": 1e-5, "final_error_xB": 1e-5} for o in ("xD", "xB")}
    for v in ("pi", "pid"):
        p = {k: [float(x) for x in text[v][k]] for k in names[v]}
        stats = {
            k: {"mean": list(p[k]), "std": None if sd is None else [sd * x for x in p[k]], "min": p[k], "max": p[k]}
            for k in names[v]
        }
        rows = [{"seed": s, "stable": True, "max_sigma_S_I": 2.4} for s in range(n)]
        res["seeds"][v] = {"seeds": n, "rows": rows, "stats": stats, "n_stable": n, "n_failed": 0}
        res["near_optimal"][v] = {k: [[0.9 * x, 1.1 * x] for x in p[k]] for k in names[v]}
        res["designs"][v] = copy.deepcopy(p)
        res["evaluation"][v] = res["evaluation"][f"{v}_printed"] = {"max_sigma_S_I": 2.4, "stable": True}
        res["steps"][v] = res["steps"][f"{v}_noisy0"] = step
    res["blt"] = {"k_c": [0.37502, -0.0754], "tau_i": [8.2857, 23.606]}
    return res


def _row(rows, claim, reading):
    return next(r for r in rows if r["claim"] == claim and r["reading"] == reading)


def test_the_noise_band_and_the_printed_digits():
    res = _res(sd=0.01)
    # Eq. 54 k_p[1] = 0.279: the band is 2 sd (2 x 0.00279) + 0.0005
    band = 2 * 0.01 * 0.279 + 0.0005
    res["seeds"]["pi"]["stats"]["k_p"]["mean"][0] = 0.279 - 0.999 * band
    res["designs"]["pi"]["k_p"][0] = 0.279 + 0.0004  # rounds to 0.279
    res["designs"]["pi"]["k_i"][0] = 0.0368 + 0.00006  # 0.03686: does not round to 0.0368
    rows = S.claims(res)
    assert _row(rows, "Eq. 54 k_p[1]", "noisy")["verdict"] == "reproduced"
    assert _row(rows, "Eq. 54 k_p[1]", "noise-free")["verdict"] == "reproduced"
    assert _row(rows, "Eq. 54 k_i[1]", "noise-free")["verdict"] == "not reproduced"
    assert _row(rows, "Eq. 54 k_p[1]", "noise-free")["tolerance"] == "+-0.0005 (printed digits)"
    res["seeds"]["pi"]["stats"]["k_p"]["mean"][0] = 0.279 - 1.001 * band
    res["designs"]["pi"]["k_p"][0] = 0.279 - 0.0006
    rows = S.claims(res)
    assert _row(rows, "Eq. 54 k_p[1]", "noisy")["verdict"] == "not reproduced"
    assert _row(rows, "Eq. 54 k_p[1]", "noise-free")["verdict"] == "not reproduced"
    # the chapter's own case: k_p[1] 17.7 % low with a spread of 0.007 is outside the band
    res["seeds"]["pi"]["stats"]["k_p"]["mean"][0], res["seeds"]["pi"]["stats"]["k_p"]["std"][0] = 0.2284, 0.0071
    assert _row(S.claims(res), "Eq. 54 k_p[1]", "noisy")["verdict"] == "not reproduced"
    # one seed has no spread: the noisy rows are not judged (never reproduced)
    rows = S.claims(_res(sd=None, n=1))
    assert _row(rows, "Eq. 55 k_d[2]", "noisy")["verdict"] == "not testable"


def test_the_headline_counts_the_noisy_source_rows_only():
    res = _res()
    rows = S.claims(res)
    for r in rows:
        assert r["verdict"] in VERDICTS and r["origin"] in ORIGINS and r["reading"] in S.READINGS
        assert r["tolerance"].strip()
    blt = [r for r in rows if r["claim"].startswith("BLT")]
    assert len(blt) == 4 and all(r["origin"] == "looplab" for r in blt)
    sc = score(rows, S.DEFAULT_READING)
    assert S.DEFAULT_READING == "noisy" and sc["matched"] == sc["total"] == 16 and sc["additions"]["total"] == 4
    # a wrong BLT moves looplab's additions, never the headline
    res["blt"]["k_c"][0] = 0.38
    sc2 = score(S.claims(res), S.DEFAULT_READING)
    assert (sc2["matched"], sc2["total"]) == (16, 16) and sc2["additions"]["matched"] == 3
    # an unstable seed design fails the noise-robustness and the step rows of the noisy reading only
    res["seeds"]["pid"]["rows"][3]["stable"] = False
    res["seeds"]["pid"]["n_stable"] -= 1
    rows = S.claims(res)
    bad = {(r["claim"], r["reading"]) for r in rows if r["verdict"] == "not reproduced"}
    assert (
        "Sect. 7: the method is considerably robust against the noise of the closed-loop data, PID + lowpass (Eq. 55)",
        "noisy",
    ) in bad
    assert all(reading == "noisy" for claim, reading in bad if not claim.startswith("BLT"))


def test_the_quick_modes_few_seeds_judge_no_band_and_no_pass_for_every_seed():
    res = _res()
    res["quick"] = True
    res["seeds"]["pi"]["rows"][0]["stable"] = False  # a counterexample is one even among few seeds
    res["seeds"]["pi"]["n_stable"] -= 1
    rows = S.claims(res)
    noisy = {r["claim"]: r["verdict"] for r in rows if r["reading"] == "noisy" and r["origin"] == "source"}
    assert all(noisy[f"Eq. 5{n} {k}"] == "not run (--quick)" for n, k in (("4", "k_p[1]"), ("5", "k_d[2]")))
    assert noisy[
        "Sect. 7: the method is considerably robust against the noise of the closed-loop data, PI (Eq. 54)"
    ] == ("not reproduced")
    assert (
        noisy[
            "Sect. 7: the method is considerably robust against the noise of the closed-loop data, PID + lowpass "
            "(Eq. 55)"
        ]
        == "not run (--quick)"
    )
    # the noise-free reading does not depend on the seeds
    assert all(r["verdict"] != "not run (--quick)" for r in rows if r["reading"] == "noise-free")
    sc = score(rows, S.DEFAULT_READING)
    assert sc["matched"] == 0 and sc["untested"] == sum(v == "not run (--quick)" for v in noisy.values())


def test_reproduce_ch07_quick(tmp_path, capsys):
    out = tmp_path / "ch07"
    assert (
        main(["reproduce", "ch07", "--out", str(out), "--quick", "--seeds", "2", "--backend", "python", "--json"]) == 0
    )
    d = json.loads(capsys.readouterr().out)
    assert set(d["pi"]) == {"k_p", "k_i"} and len(d["pi"]["k_p"]) == 2
    assert {"k_p", "k_i", "k_d"} <= set(d["pid"])
    assert d["blt"]["k_c"] == pytest.approx([0.375, -0.075], rel=0.01)
    assert d["blt"]["tau_i"] == pytest.approx([8.29, 23.6], rel=0.01)
    assert d["noisy"]["pi"]["seeds"] == 2
    for name in (
        "report.md",
        "report.html",
        "comparison.csv",
        "ch07.json",
        "fig10_sigma_pi.png",
        "fig_compare_steps.png",
        "fig05_db10.png",
        "fig19_22_hover_data.png",
        "fig23_26_hover_steps.png",
    ):
        assert (out / name).is_file(), name
    # one scoring path: the payload's score is report.claims.score over the default reading
    assert d["default_reading"] == "noisy" and d["claims_score"] == score(d["claims"], "noisy")
    assert d["readings"]["noisy"]["default"] and not d["readings"]["noise-free"]["default"]
    for c in d["claims"]:
        assert c["verdict"] in VERDICTS and c["tolerance"] and c["reading"] in ("noisy", "noise-free")
    # the noise-free k_p[1] (0.2295 against the printed 0.279) is judged on the printed digits and fails
    kp1 = _row(d["claims"], "Eq. 54 k_p[1]", "noise-free")
    assert kp1["verdict"] == "not reproduced" and kp1["ours"] == pytest.approx(0.2295, abs=5e-4)
    text = (out / "report.md").read_text()
    assert "## The chapter's claims" in text and "## looplab's additions" in text and "BLT (Luyben)" in text
    assert "| claim | where | reading | source | ours | tolerance / margin | verdict | why |" in text
    assert d["claims_score"]["text"] in text
    # Sect. 4.2's db10 (Figs. 4-5) and Section 6's hovering experiment: their rows, in both readings
    for reading in ("noisy", "noise-free"):
        e60 = _row(d["claims"], "Eq. 60 k_i[2]", reading)
        assert e60["verdict"] == "not testable" and e60["source_value"] == "0.1309" and e60["origin"] == "source"
        alpha = _row(d["claims"], "alpha = 0.5 is the value with which psi(t) can be close to -phi_db10(-t)", reading)
        assert alpha["verdict"] == "reproduced"
    assert d["hover"]["noise_free"]["evaluation"]["stable"] and 0.4 <= d["wavelet"]["best"]["alpha"] <= 0.6
    assert "## Sect. 4.2: the filters against the db10 wavelet (Figs. 4-5)" in text
    assert "## Section 6: the hovering experiment (Eqs. 56-60) on a stand-in" in text
