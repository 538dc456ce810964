"""The birotor comparison's pieces, and reviewed claim predicates (S11/S12 of the CTC paper
under the rule of docs/claims.md, chapter 6's "the Kalman filter barely helps LQG")."""

import math

import numpy as np
import pandas as pd
import pytest

from looplab.plants.birotor.setup import BirotorScenario
from looplab.studies.birotor import claims as birotor_claims
from looplab.studies.birotor_compare import compare as K
from looplab.studies.birotor_compare import contenders as C
from looplab.studies.ch06.claims import SMALL_GAIN, check_claims


def test_settling_times_on_a_known_first_order_step():
    """y = 1 - exp(-t/T) after a unit step at t = 1: the 2 % band is reached at T ln 50."""
    T = 0.5
    t = np.arange(0, 12, 0.001)
    y = np.where(t < 1.0, 0.0, 1.0 - np.exp(-(t - 1.0) / T))
    (st,) = C.settling_times(t, y, ((0.0, 0.0), (1.0, 1.0)), band=0.02)
    assert st == pytest.approx(T * math.log(50), abs=2e-3)
    (never,) = C.settling_times(t, 0.5 * y, ((0.0, 0.0), (1.0, 1.0)))
    assert never == math.inf


def test_cases_are_fig16_fig12_and_the_chirp():
    names = [n for n, _ in K.cases(BirotorScenario())]
    assert names[:10] == [
        "nominal",
        "theta +25%",
        "theta -25%",
        "d +25%",
        "d -25%",
        "tau +25%",
        "tau -25%",
        "static +25%",
        "static -25%",
        "tau x2.5",
    ]
    assert names[10:] == ["disturbance 10 s", "disturbance 1 s", "chirp to 0.8 Hz"]
    s = dict(K.cases(BirotorScenario()))
    assert pytest.approx(1.25 * 2296.2) == s["static +25%"].plant.A and s["static +25%"].model.A == 2296.2
    assert s["disturbance 1 s"].disturbance[0][2] == pytest.approx(2296.2 * 0.3 * 6e-4 / 3)


def _st(mean, n=10, std=1.0, div=0):
    return {"mean": mean, "std": std, "n": n, "n_diverged": div}


def _mc(worst):
    cases = ["nominal", "theta +25%", "static +25%", "tau x2.5"]
    return {name: {c: _st(w if c == "static +25%" else 10.0) for c in cases} for name, w in worst.items()}


def test_recommendation_rule_ties_and_simplicity():
    # SMC best, CTC within two standard errors: the simpler CTC is the pick
    r = K.recommend(_mc({"SMC (tuned)": 50.0, "CTC (tuned)": 50.5, "PID-FF (x)": 80.0}))
    assert r["best"]["controller"] == "SMC (tuned)"
    assert set(r["tied"]) == {"SMC (tuned)", "CTC (tuned)"} and r["pick"]["controller"] == "CTC (tuned)"
    # far apart: the best is the pick; tau x2.5 is not among the rule's cases
    r = K.recommend(_mc({"SMC (tuned)": 40.0, "CTC (tuned)": 50.5}))
    assert r["pick"]["controller"] == "SMC (tuned)"
    mc = _mc({"CTC (tuned)": 40.0, "PID-FF (x)": 30.0})
    mc["PID-FF (x)"]["theta +25%"]["n_diverged"] = 1
    assert K.recommend(mc)["pick"]["controller"] == "CTC (tuned)"


def test_static_claim_criterion():
    """'unaffected': every case within 5 % of the nominal (docs/claims.md), no divergence."""
    mc = {"CTC": {"nominal": _st(40.0), "static +25%": _st(41.9), "static -25%": _st(38.1)}}
    assert K.static_claim(mc, "CTC")["matched"]
    mc["CTC"]["static +25%"] = _st(42.1)  # +5.25 %: passed the old 20 %
    assert not K.static_claim(mc, "CTC")["matched"]
    mc["CTC"]["static +25%"] = _st(40.0, div=1)
    assert not K.static_claim(mc, "CTC")["matched"]


def test_s15_range_is_the_printed_7_to_8_s_within_its_digits():
    assert K.s15_range() == (6.5, 8.5)
    assert C.PEAKS_ELIMINATED == 0.01  # 'removes the error': 1 % of the step (docs/claims.md)


def test_a_short_monte_carlo_runs_every_kind_of_contender():
    base = BirotorScenario(duration=12.0, metric_window=(5.0, 12.0))
    conts = C.paper_contenders()
    mc = K.monte_carlo(conts, [("nominal", base)], [0], "python")
    for c in conts:
        st = mc[c.label]["nominal"]
        assert st["n"] == 1 and st["n_diverged"] == 0 and st["mean"] > 0 and st["tv_u"] > 0


# -- S11, S12 (birotor claims): "[the CTC] loses its stability when dead-time is increased by
# factor 2.5 ..., while the same time PID-FF still remains stable with very low quality
# trajectory tracking" (Sec. 4); the rule's margins typed from docs/claims.md: "very low
# quality" >= 5 x the good reference it is contrasted with, "stable" = no run diverged
def _fig16(pid_nominal, pid_tau, ctc_nominal=36.8, n=20, pid_div=0, ctc_div=0):
    def summ(mean, div=0):
        return {"mean": None if div == n else mean, "std": 2.0, "n": n, "n_diverged": div}

    def settle(ctrl, div):
        late = 28.0 if ctrl == "ctc" else 1.0  # the CTC oscillates (bounded), the PID-FF settles
        return {
            "case": "tau x2.5",
            "controller": ctrl,
            "stable": not div and late < 5.0,
            "late_max_e_n_diverged": 0,
            "late_max_e_n": 10,
            "late_max_e_mean": late,
        }

    return {
        "fig16": {
            "cases": [
                {"case": "nominal", "pid-ff": summ(pid_nominal), "ctc": summ(ctc_nominal)},
                {"case": "tau x2.5", "pid-ff": summ(pid_tau, pid_div), "ctc": summ(1055.0, ctc_div)},
            ],
            "settling": [settle("pid-ff", pid_div), settle("ctc", ctc_div)],
            "seeds": n,
        }
    }


def _s12(contrast):
    return next(c for c in birotor_claims.CLAIMS if c.id == "S12" and c.variant == contrast)


def test_s12_very_low_quality_against_the_ctcs_nominal_needs_five_times():
    s12 = _s12("vs-ctc-nominal")
    assert s12.default and birotor_claims.S12_DEFAULT_CONTRAST == "vs-ctc-nominal"
    # the paper's situation: the Table 3 PID-FF at tau x 2.5 (~257 deg s) against the CTC's 36.8: x 7
    assert s12.check(_fig16(254.4, 256.8))[1] is True
    assert s12.check(_fig16(254.4, 4.99 * 36.8))[1] is False  # below 5 x: not 'very low quality'
    assert s12.check(_fig16(254.4, 5.01 * 36.8))[1] is True
    ours, ok, why = s12.check(_fig16(254.4, 150.0))
    assert ok is False and "below x 5" in why and "x 4.08" in ours
    # 'still remains stable': a diverged run fails it, however poor the tracking
    assert s12.check(_fig16(254.4, 600.0, pid_div=1))[1] is False


def test_s12_against_its_own_nominal_is_the_other_reading():
    s12 = _s12("vs-own-nominal")
    assert not s12.default
    assert s12.check(_fig16(254.4, 256.8))[1] is False  # x 1.01: the dead time barely changes it
    assert s12.check(_fig16(254.4, 4.9 * 254.4))[1] is False
    assert s12.check(_fig16(254.4, 5.1 * 254.4))[1] is True
    rows = birotor_claims.evaluate({"r": _fig16(254.4, 256.8)})
    got = {r["reading"]: r["verdict"] for r in rows if r["id"] == "S12"}
    assert got == {"r": "reproduced", "r; S12 vs-own-nominal": "not reproduced"}


def test_s11_loses_stability_by_the_rules_margin_and_by_settling():
    def s11(variant):
        return next(c for c in birotor_claims.CLAIMS if c.id == "S11" and c.variant == variant)

    default, settles = s11("diverges"), s11("no-longer-settles")
    assert default.default and not settles.default and birotor_claims.S11_DEFAULT_READING == "diverges"
    assert default.check(_fig16(254.4, 256.8, ctc_div=3))[1] is True
    # a bounded oscillation (28 deg, saturated) is 'stable' by the rule's margin ...
    ours, ok, why = default.check(_fig16(254.4, 256.8))
    assert ok is False and "28.0 deg" in ours and "bounded" in why
    # ... and unstable when 'loses stability' is read as 'no longer settles'
    assert settles.check(_fig16(254.4, 256.8))[1] is True
    m = _fig16(254.4, 256.8)
    m["fig16"]["settling"][1]["stable"] = True
    assert settles.check(m)[1] is False


# -- chapter 6: "very small improvement ... at very high noise level and longer sampling periods"
def _wide(improvements):
    rows = []
    for h, imp in improvements.items():
        rows.append({"setting": "wide", "h": h, "filter": "none", "controller": "lqg", "std_y": 1.0, "std_u": 1.0})
        rows.append(
            {"setting": "wide", "h": h, "filter": "kalman", "controller": "lqg", "std_y": 1.0 - imp, "std_u": 1.0}
        )
        rows.append(
            {"setting": "wide", "h": h, "filter": "butterworth", "controller": "lqg", "std_y": 1.0, "std_u": 1.0}
        )
        for c in ("rule", "optimal"):
            for f in ("none", "butterworth", "kalman"):
                rows.append({"setting": "wide", "h": h, "filter": f, "controller": c, "std_y": 1.0, "std_u": 1.0})
    return pd.DataFrame(rows)


def _kalman(improvements):
    return next(c for c in check_claims(_wide(improvements)) if c["id"] == "kalman-barely-helps-lqg")


def test_kalman_claim_is_tested_at_the_longer_periods():
    small = SMALL_GAIN / 2
    assert _kalman({0.1: -0.01, 0.2: 0.01, 0.5: small, 1.0: small})["holds"]
    # the chapter's own numbers: ~12 % at long periods is not "very small"
    c = _kalman({0.1: -0.01, 0.2: 0.01, 0.5: 0.11, 1.0: 0.12})
    assert not c["holds"] and "above" in c["note"]
    # no improvement at all at the longer periods is not "a very small improvement"
    assert not _kalman({0.1: 0.0, 0.2: 0.0, 0.5: -0.01, 1.0: 0.0})["holds"]
    # only short periods on the grid: the text's condition is not tested
    c = _kalman({0.1: 0.0, 0.2: 0.01})
    assert not c["holds"] and "not tested" in c["note"]


# -- one compiled loop for every contender (plants.birotor.one_loop) --------------------
def _one_loop_pairs():
    from looplab.plants.birotor.beyond import build_with

    base = BirotorScenario(duration=12.0, metric_window=(5.0, 12.0))
    for c in C.paper_contenders():
        yield c, build_with(c.scenario(base), c.spec), c.records(base)


def test_one_loop_runs_each_contender_with_its_own_kernel():
    from looplab.engine.mimo import run_system_batch
    from looplab.plants.birotor.one_loop import any_frame

    for c, direct, shared in _one_loop_pairs():
        assert shared[1].step is any_frame and direct[1].step is not any_frame
        a, b = run_system_batch([(*direct, 3), (*shared, 3)], backend="python", record=True)
        assert a.metrics["iae"] == b.metrics["iae"], c.label
        assert np.array_equal(a["u"], b["u"]), c.label


def test_one_loop_compiled_gives_the_interpreted_bits():
    """The study's numbers on numba are those of each controller's own kernel interpreted
    (one compile: the shared loop; single runs, so no batch kernel is compiled)."""
    from looplab.engine.mimo import run_system_batch

    base = BirotorScenario(duration=12.0, metric_window=(5.0, 12.0))
    for c, direct, _shared in _one_loop_pairs():
        (a,) = run_system_batch([(*direct, 3)], backend="python", record=True)
        b = c.simulate(base, seed=3, backend="numba")
        assert a.metrics["iae"] == b.metrics["iae"], c.label
        assert np.array_equal(a["alpha"], b["alpha"]) and np.array_equal(a["u"], b["u"]), c.label


def test_one_loop_refuses_a_foreign_controller():
    from looplab.engine.system import SystemController
    from looplab.plants.birotor.one_loop import shared
    from looplab.plants.birotor.system import ctc_frame

    ok = SystemController(ctc_frame, np.zeros(3), np.zeros(1), 0.016, name="ctc")
    assert shared(shared(ok)).params.tolist() == [0.0, 0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="not one of the birotor's controllers"):
        shared(SystemController(lambda *a: None, np.zeros(1), np.zeros(1), 0.016, name="mine"))
