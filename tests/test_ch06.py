"""Book chapter 6: model, filters, tuning rule, Table 2, the claims' predicates and the
Monte Carlo check on looplab's general engine (more in test_ch06_engine.py)."""

import math

import control as ct
import numpy as np
import pandas as pd
import pytest
import scipy.signal as ssig
from scipy.integrate import quad

from looplab.plants.ch06.model import (
    Ch06Params,
    build_system,
    butterworth,
    control_path,
    disturbance_model,
    kalman_filter,
    noise_intensity,
    noise_model,
)
from looplab.report.claims import ORIGINS, VERDICTS, score
from looplab.studies.ch06.cases import TABLE2, TABLE2_TEXT, evaluate, lqg_for, open_loop_path, table2
from looplab.studies.ch06.claims import DEFAULT_READING, check_claims, table2_claims
from looplab.studies.ch06.simulation import MCSettings, engine_plant, lqg_monte_carlo, pid_controller, pid_monte_carlo
from looplab.tuning.reaction_curve import two_point_fit


def _spectral_variance(blk):
    # var = (1/pi) int_0^inf |K(jw)|^2 dw, from the frequency response (independent of Lyapunov)
    tf = blk.transfer_function()
    return quad(lambda w: abs(tf(1j * w)) ** 2, 0, np.inf, limit=400, epsabs=1e-10)[0] / math.pi


@pytest.mark.parametrize("noise", ["wide", "narrow", "mixed"])
def test_noise_and_disturbance_variances(noise):
    p = Ch06Params(sigma_n=0.7, noise=noise)
    assert _spectral_variance(noise_model(p)) == pytest.approx(0.49, rel=1e-5)
    assert _spectral_variance(disturbance_model(p)) == pytest.approx(1.0, rel=1e-6)


def test_printed_gains():
    p = Ch06Params()
    assert disturbance_model(p).dc_gain() == pytest.approx(math.sqrt(8.0), rel=1e-12)  # k_d
    assert noise_intensity(p) == pytest.approx(math.sqrt(4 * 1.0 * 0.05), rel=1e-12)  # eta = k_n^1 = 0.4472
    assert control_path(p).dc_gain() == pytest.approx(1.0)


@pytest.mark.parametrize("order", [1, 2])
def test_butterworth_is_scipys(order):
    h = 0.2
    num, den = ssig.butter(order, math.pi / h, analog=True)
    blk = butterworth(order, h)
    w = np.array([0.3, 5.0, math.pi / h, 40.0])
    ours = blk.transfer_function()(1j * w)
    np.testing.assert_allclose(ours, np.polyval(num, 1j * w) / np.polyval(den, 1j * w), rtol=1e-10)
    assert abs(blk.transfer_function()(1j * math.pi / h)) == pytest.approx(1 / math.sqrt(2), rel=1e-12)


def test_kalman_filter_is_python_controls_lqe():
    p = Ch06Params()
    d = disturbance_model(p)
    eta = noise_intensity(p)
    L, _, _ = ct.lqe(d.A, d.b.reshape(-1, 1), d.c.reshape(1, -1), np.eye(1), np.array([[eta**2]]))
    kf = kalman_filter(p)
    np.testing.assert_allclose(kf.b, np.asarray(L).ravel(), rtol=1e-8)
    np.testing.assert_allclose(kf.A, d.A - np.outer(kf.b, d.c), rtol=1e-8)


def test_two_point_fit_against_the_analytic_step_response():
    # K_c = 1/(1 + 0.5 s)^2: y(t) = 1 - (1 + t/T) e^{-t/T}, crossings by bisection on it
    from scipy.optimize import brentq

    T = 0.5
    y = lambda t: 1 - (1 + t / T) * math.exp(-t / T)  # noqa: E731
    t1, t2 = brentq(lambda t: y(t) - 0.632, 0.01, 5), brentq(lambda t: y(t) - 0.283, 0.01, 5)
    fit = two_point_fit(*open_loop_path(Ch06Params(), "none", 0.2))
    assert (fit.t1, fit.t2) == pytest.approx((t1, t2), abs=1e-10)
    assert pytest.approx(1.5 * (t1 - t2)) == fit.T and fit.tau == pytest.approx(t1 - fit.T)


@pytest.fixture(scope="module")
def rows():
    return table2()


#: Table 2 of the seed text (lines "PID $k_P = 2.8146$ 0.78 ..."), typed here: k_P, T_I, T_D, std{y_i}
SEED_TABLE2 = {
    "none": {"rule": ("2.8146", "0.7045", "0.1761", "0.78"), "optimal": ("0.9383", "0.9647", "0.2199", "0.50")},
    "butterworth": {"rule": ("2.2328", "0.8843", "0.2211", "0.71"), "optimal": ("0.9293", "0.9486", "0.2427", "0.50")},
    "kalman": {"rule": ("1.8621", "1.6319", "0.4080", "0.55"), "optimal": ("1.4118", "1.5648", "0.6619", "0.53")},
}


def test_table2_transcription_is_the_seed_texts():
    for f, halves in SEED_TABLE2.items():
        for half, cells in halves.items():
            assert tuple(TABLE2_TEXT[f][half][k] for k in ("k_P", "T_I", "T_D", "std_y")) == cells
            assert TABLE2[f][half] == tuple(float(c) for c in cells)


def test_table2_under_the_claims_rule(rows):
    t2 = table2_claims(rows)
    assert len(t2) == 24
    by = {(c["evidence"]["filter"], c["evidence"]["half"], c["evidence"]["quantity"]): c for c in t2}
    for (f, half, key), c in by.items():
        printed = SEED_TABLE2[f][half][("k_P", "T_I", "T_D", "std_y").index(key)]
        assert c["source_value"] == printed and c["origin"] == "source" and c["reading"] == DEFAULT_READING
        ours, src = c["ours"], float(printed)
        # the tolerance: half a unit of the printed digit, + the chapter's Powell stop (Eq. 23, eps = 0.01)
        # for the optimal settings only
        decimals = len(printed.split(".")[1])
        tol = 0.5 * 10.0**-decimals + (0.01 if half == "optimal" and key != "std_y" else 0.0)
        assert (c["verdict"] == "reproduced") == (abs(ours - src) <= tol * (1 + 1e-12)), c
    # every printed std{y_i} (two digits) is a rounding of ours
    for f in SEED_TABLE2:
        for half in ("rule", "optimal"):
            assert by[(f, half, "std_y")]["verdict"] == "reproduced"
            assert f"{by[(f, half, 'std_y')]['ours']:.2f}" == SEED_TABLE2[f][half][3]
    # the optimal settings within the Powell stop, but the flat Butterworth optimum's T_I (1.1 % off)
    off = {k for k, c in by.items() if k[1] == "optimal" and c["verdict"] != "reproduced"}
    assert off == {("butterworth", "optimal", "T_I")}
    # the QDR settings are 0.1-0.5 % off: within 1 %, but not within their printed digits
    for k, c in by.items():
        if k[1] == "rule" and k[2] != "std_y":
            assert c["verdict"] == "not reproduced" and abs(c["evidence"]["rel_diff"]) < 0.01


def test_table2_verdict_can_fail(rows):
    import copy

    r = copy.deepcopy(rows)
    ok = {c["id"]: c["verdict"] for c in table2_claims(r)}
    assert ok["table2-kalman-optimal-k_P"] == "reproduced"
    r[2]["optimal"]["k_P"] += 0.0102  # just beyond the Powell stop + the printed half unit
    r[0]["optimal"]["std_y"] += 0.006  # 0.5100: no longer rounds to 0.50
    bad = {c["id"]: c["verdict"] for c in table2_claims(r)}
    assert bad["table2-kalman-optimal-k_P"] == bad["table2-none-optimal-std_y"] == "not reproduced"


def test_sampled_definition_not_the_continuous_one_gives_the_printed_optimum():
    p = Ch06Params()
    s = evaluate(p, "none", 0.2, "sampled")["optimal"]
    c = evaluate(p, "none", 0.2, "continuous")["optimal"]
    assert s["T_D"] == pytest.approx(0.2199, rel=2e-3)
    assert abs(c["T_D"] / 0.2199 - 1) > 0.02


def _df(std):
    rows = []
    for (setting, h, f, c), v in std.items():
        rows.append({"setting": setting, "h": h, "filter": f, "controller": c, "std_y": v, "std_u": 1.0})
    return pd.DataFrame(rows)


def test_claim_predicates_can_fail():
    base = {("noiseless", 0.2, "none", c): 0.1 for c in ("rule", "optimal", "lqg")}
    worse = {("noiseless", 0.2, "butterworth", c): 0.2 for c in ("rule", "optimal", "lqg")}
    better = {("noiseless", 0.2, "butterworth", c): 0.05 for c in ("rule", "optimal", "lqg")}
    assert check_claims(_df({**base, **worse}))[0]["holds"]
    assert not check_claims(_df({**base, **better}))[0]["holds"]


def _wide_df(std_u_lqg, qdr_filtered=0.55, lqg=0.46, optimal=0.50, hs=(0.2,)):
    # the wide-band points of check_claims: LQG std{u} per filter, the filtered QDR std{y} and the
    # references it is contrasted with
    rows = []
    for h in hs:
        for f in ("none", "butterworth", "kalman"):
            rows.append(dict(setting="wide", h=h, filter=f, controller="lqg", std_y=lqg, std_u=std_u_lqg[f]))
            rows.append(dict(setting="wide", h=h, filter=f, controller="optimal", std_y=optimal, std_u=1.0))
            qdr = 1.0 if f == "none" else qdr_filtered
            rows.append(dict(setting="wide", h=h, filter=f, controller="rule", std_y=qdr, std_u=1.0))
    return pd.DataFrame(rows)


def _by_id(rows):
    return {c["id"]: c for c in rows}


def test_the_margins_of_the_words_are_the_rules():
    # 'do not depend on the filter' ('unaffected'): every filter's std{u} within 5 % of the no-filter one
    c = _by_id(check_claims(_wide_df({"none": 1.0, "butterworth": 1.049, "kalman": 0.951})))
    assert c["lqg-u-independent-of-filter"]["verdict"] == "reproduced"
    c = _by_id(check_claims(_wide_df({"none": 1.0, "butterworth": 1.051, "kalman": 1.0})))
    assert c["lqg-u-independent-of-filter"]["verdict"] == "not reproduced"
    # the chapter's own spread at h = 1 (0.904 / 0.995 / 1.007: 11.4 %) fails, as the 15 % limit did not
    c = _by_id(check_claims(_wide_df({"none": 0.90395, "butterworth": 0.994537, "kalman": 1.006689})))
    assert c["lqg-u-independent-of-filter"]["verdict"] == "not reproduced"
    assert "11.4%" in c["lqg-u-independent-of-filter"]["why"]
    # 'very poor' ('very_low_quality'): >= 5 x the good reference, each contrast a row
    u = {"none": 1.0, "butterworth": 1.0, "kalman": 1.0}
    c = _by_id(check_claims(_wide_df(u, qdr_filtered=0.55, lqg=0.46, optimal=0.50)))
    assert c["filters-help-qdr"]["verdict"] == "reproduced"
    assert c["filters-help-qdr-but-poor"]["verdict"] == "not reproduced"  # 1.2 x the LQG
    assert c["filters-help-qdr-but-poor-vs-optimal-pid"]["verdict"] == "not reproduced"  # 1.1 x the optimal PID
    c = _by_id(check_claims(_wide_df(u, qdr_filtered=0.9, lqg=0.17, optimal=0.181)))
    assert c["filters-help-qdr-but-poor"]["verdict"] == "reproduced"  # 5.3 x
    assert c["filters-help-qdr-but-poor-vs-optimal-pid"]["verdict"] == "not reproduced"  # 4.97 x
    # 'close to' / 'very similar' ('about'): within 20 %
    assert _by_id(check_claims(_wide_df(u, lqg=0.42, optimal=0.50)))["optimal-pid-close-to-lqg"]["holds"]  # 1.19
    assert not _by_id(check_claims(_wide_df(u, lqg=0.41, optimal=0.50)))["optimal-pid-close-to-lqg"]["holds"]  # 1.22
    c = _by_id(check_claims(_wide_df(u, lqg=0.41, optimal=0.50, hs=(0.2, 1.0))))
    assert c["optimal-pid-similar-to-lqg-over-h"]["verdict"] == "not reproduced"


def test_a_short_grid_of_periods_shows_no_claim_at_every_h():
    u = {"none": 1.0, "butterworth": 1.0, "kalman": 1.0}
    df = _wide_df(u, lqg=0.46, optimal=0.50, hs=(0.2, 1.0))
    full = _by_id(check_claims(df))
    short = _by_id(check_claims(df, complete=False))
    # holds on the two periods: 'at every h' needs the full grid
    assert full["lqg-u-independent-of-filter"]["verdict"] == "reproduced"
    assert short["lqg-u-independent-of-filter"]["verdict"] == "not run (--quick)"
    assert not short["lqg-u-independent-of-filter"]["holds"]
    # fails on the two periods: a counterexample is one on any grid
    assert short["kalman-barely-helps-lqg"]["verdict"] == "not reproduced"
    # the claims at h = 0.2 alone are judged as they are
    assert short["optimal-pid-close-to-lqg"]["verdict"] == full["optimal-pid-close-to-lqg"]["verdict"] == "reproduced"


def test_every_claim_row_follows_the_rule(rows):
    df = _wide_df({"none": 1.0, "butterworth": 1.0, "kalman": 1.0}, hs=(0.2, 1.0))
    claims = table2_claims(rows) + check_claims(df)
    for c in claims:
        assert c["verdict"] in VERDICTS and c["origin"] in ORIGINS and c["reading"] == DEFAULT_READING
        assert c["tolerance"].strip() and c["claim"] and c["where"]
        assert c["holds"] == (c["verdict"] == "reproduced") and c["note"] == c["why"]
    s = score(claims, DEFAULT_READING)
    assert s["total"] == len(claims) and s["matched"] == sum(c["holds"] for c in claims)


def test_bad_input_names_the_field():
    with pytest.raises(ValueError, match="noise='pink'"):
        Ch06Params(noise="pink")
    with pytest.raises(ValueError, match="sigma_n=-1"):
        Ch06Params(sigma_n=-1)
    with pytest.raises(ValueError, match="needs noise"):
        kalman_filter(Ch06Params(sigma_n=0.0))
    with pytest.raises(ValueError, match="filter='bessel'"):
        build_system(Ch06Params(), "bessel")


def test_engine_backends_agree_on_the_chapter_loop():
    sys = build_system(Ch06Params(), "butterworth", 0.2)
    from looplab.studies.ch06.simulation import realisation

    ctrl = pid_controller(0.93, 0.95, 0.24, 0.2)
    a = realisation(sys, ctrl, 10.0, 10, 5, "python")
    b = realisation(sys, ctrl, 10.0, 10, 5, "numba")
    # the general engine: the same seed gives the same bits on both backends
    np.testing.assert_array_equal(a[1], b[1])
    np.testing.assert_array_equal(a[2], b[2])
    assert engine_plant(sys).params[0] == sys.n
    assert np.std(a[1]) > 0.1  # the noise does reach the loop
    c = realisation(sys, ctrl, 10.0, 10, 6, "numba")
    assert not np.array_equal(c[1], b[1])  # and another seed is another realisation


@pytest.mark.parametrize("filt", ["none", "kalman"])
def test_monte_carlo_in_the_engine_agrees_with_the_exact_variance(filt):
    # 3 seeds x 1500 s at h = 0.2 on the general engine's in-loop noise: the standard error
    # of var{y} is about 1.3 % (from the exact autocovariance); the held-sample noise of the
    # engine biases var by < 0.1 %
    sys = build_system(Ch06Params(), filt, 0.2)
    mc = MCSettings(duration=1500.0, warmup=50.0, substeps=40, seeds=(11, 12, 13))
    opt = {"none": (0.9383, 0.9647, 0.2199), "kalman": (1.4118, 1.5648, 0.6619)}[filt]
    r = pid_monte_carlo(sys, dict(zip(("k_P", "T_I", "T_D"), opt)), mc, filt)
    for s in ("y", "u"):
        assert abs(r[s]["bias_rel"]) < 2e-3
        assert r[s]["std_error"] < 0.03 * r[s]["var_engine_model"]
        assert abs(r[s]["var_mc"] - r[s]["var_engine_model"]) <= 4 * r[s]["std_error"], r[s]
    q = lqg_monte_carlo(sys, lqg_for(sys), mc, filt)
    assert q["ok"], q


def test_reproduce_writes_the_report_and_the_json_shape(tmp_path):
    from looplab.studies.ch06 import reproduce

    r = reproduce(
        tmp_path,
        h_grid=(0.2,),
        settings=("wide", "noiseless"),
        mc=MCSettings(duration=200.0, warmup=20.0, substeps=20, seeds=(1,)),
        workers=1,
        figures_on=False,
    )
    assert [row["filter"] for row in r["table2"]] == ["none", "butterworth", "kalman"]
    for row in r["table2"]:
        assert set(row["rule"]) == set(row["optimal"]) == {"k_P", "T_I", "T_D", "std_y"}
    assert r["definition_check"]["reproduces"] == "sampled"
    assert {c["id"] for c in r["claims"]} >= {
        "filters-hurt-noiseless",
        "kalman-barely-helps-lqg",
        "optimal-pid-close-to-lqg",
    }
    assert r["default_reading"] == DEFAULT_READING and r["claims_score"] == score(r["claims"], DEFAULT_READING)
    # Table 2's QDR settings are off in their printed digits: Table 2 is not reproduced as a whole
    assert not r["table2_ok"] and r["table2_score"]["total"] == 24
    assert len(r["monte_carlo"]) == 9
    # Sect. 4.1 (Figs. 4-5): its sentences are source rows, exact, and the open-loop Monte Carlo agrees
    s41 = [c for c in r["claims"] if c["where"].startswith("Sect. 4.1")]
    assert len(s41) == 5 and r["sect41_score"]["total"] == 5 and all(c["origin"] == "source" for c in s41)
    assert r["open_loop"]["monte_carlo_ok"] and len(r["open_loop"]["monte_carlo"]) == 10
    text = (tmp_path / "report.md").read_text()
    assert "## Open loop: filtering against the sampling period (Sect. 4.1, Figs. 4-5)" in text
    assert f"**Claims (docs/claims.md): {r['claims_score']['text']}**" in text and (tmp_path / "result.json").exists()
    assert "### The source's claims" in text and "### looplab's additions" in text
    assert "| claim | where | reading | source | ours | tolerance / margin | verdict | why |" in text
    assert r["mode"] == "full" and "quick mode" not in text


def test_quick_mode_shortens_only_the_sweep_and_the_monte_carlo(tmp_path):
    from looplab.studies.ch06.report import write_report
    from looplab.studies.ch06.study import QUICK_H_GRID, mode_settings
    from looplab.studies.ch06.sweeps import H_GRID

    full = mode_settings(quick=False, backend="numba")
    # the full mode is reproduce()'s defaults, so its numbers are the ones the study always gave
    assert full["h_grid"] == H_GRID and full["mc"] == MCSettings() and full["shortened"] is None
    assert mode_settings(False, seeds=2)["mc"].seeds == (1, 2)
    q = mode_settings(quick=True, backend="numba")
    assert q["h_grid"] == QUICK_H_GRID and 0.2 in q["h_grid"] and max(q["h_grid"]) > 0.2  # the longer-h claims
    mc = q["mc"]
    assert len(mc.seeds) * mc.duration * mc.substeps < 0.01 * len(full["mc"].seeds) * 2000.0 * 40
    assert mc.backend == "python" and "quick mode" in q["shortened"] and "not shortened" in q["shortened"]
    with pytest.raises(ValueError, match="seeds=0"):
        mode_settings(True, seeds=0)
    # the report says it is the quick mode and what it shortens
    res = {
        "source": "s",
        "seconds": 1.0,
        "mode_note": q["shortened"],
        "table2_ok": True,
        "table2": [],
        "definition_check": {
            "printed": {"k_P": 1, "T_I": 1, "T_D": 1},
            "reproduces": "sampled",
            **{k: {"k_P": 1, "T_I": 1, "T_D": 1} for k in ("sampled", "continuous")},
            **{f"max_rel_dev_{k}": 0.0 for k in ("sampled", "continuous")},
        },
        "claims": [],
        "robustness": {k: {f: 1.0 for f in ("none", "butterworth", "kalman")} for k in ("rule", "optimal", "lqg")},
        "monte_carlo": [],
        "files": [],
    }
    text = write_report(res, tmp_path).read_text()
    assert "**This is the quick mode.**" in text and "2 sampling periods" in text
