"""The birotor comparison's pieces, and the two reviewed claim predicates (S12 of the CTC
paper, chapter 6's "the Kalman filter barely helps LQG")."""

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
    assert s["static +25%"].plant.A == pytest.approx(1.25 * 2296.2) and s["static +25%"].model.A == 2296.2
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
    mc = {"CTC": {"nominal": _st(40.0), "static +25%": _st(47.0), "static -25%": _st(33.0)}}
    assert K.static_claim(mc, "CTC")["matched"]
    mc["CTC"]["static -25%"] = _st(100.0)
    assert not K.static_claim(mc, "CTC")["matched"]


def test_a_short_monte_carlo_runs_every_kind_of_contender():
    base = BirotorScenario(duration=12.0, metric_window=(5.0, 12.0))
    conts = C.paper_contenders()
    mc = K.monte_carlo(conts, [("nominal", base)], [0], "python")
    for c in conts:
        st = mc[c.label]["nominal"]
        assert st["n"] == 1 and st["n_diverged"] == 0 and st["mean"] > 0 and st["tv_u"] > 0


# -- S12 (birotor claims): "PID-FF still remains stable with very low quality tracking" ----
def _fig16(nominal_mean, tau_mean, tau_std=2.0, stable=True, n=20, div=0):
    def summ(mean, std):
        return {"mean": mean, "std": std, "n": n, "n_diverged": div if mean == tau_mean else 0}

    nom = summ(nominal_mean, 2.0)
    tau = summ(tau_mean, tau_std)
    se = math.hypot(tau_std / math.sqrt(n), 2.0 / math.sqrt(n))
    tau["rel_change"], tau["z"] = tau_mean / nominal_mean - 1, (tau_mean - nominal_mean) / se
    settle = {
        "case": "tau x2.5",
        "controller": "pid-ff",
        "stable": stable,
        "late_max_e_n_diverged": div,
        "late_max_e_n": n,
        "late_max_e_mean": 1.0,
    }
    return {
        "fig16": {
            "cases": [{"case": "nominal", "pid-ff": nom, "ctc": nom}, {"case": "tau x2.5", "pid-ff": tau, "ctc": tau}],
            "settling": [settle],
            "seeds": n,
        }
    }


def test_s12_needs_quality_lost_to_the_dead_time_not_the_nominal_level():
    s12 = next(c for c in birotor_claims.CLAIMS if c.id == "S12")
    # the Table 3 PID-FF is already poor on the nominal plant (~254 deg s): unchanged is not a match
    assert s12.check(_fig16(254.4, 256.8))[1] is False
    assert s12.check(_fig16(254.4, 600.0))[1] is True
    assert s12.check(_fig16(254.4, 600.0, stable=False))[1] is False
    assert s12.check(_fig16(254.4, 600.0, tau_std=2000.0))[1] is False  # not significant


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
    from looplab.engine.batch import run_results
    from looplab.plants.birotor.one_loop import any_step

    for c, direct, shared in _one_loop_pairs():
        assert shared[1].step is any_step and direct[1].step is not any_step
        a, b = run_results([(*direct, 3), (*shared, 3)], backend="python")
        assert a.metrics["iae"] == b.metrics["iae"], c.label
        assert np.array_equal(a["u"], b["u"]), c.label


def test_one_loop_compiled_gives_the_interpreted_bits():
    """The study's numbers on numba are those of each controller's own kernel interpreted
    (one compile: the shared loop; single runs, so no batch kernel is compiled)."""
    from looplab.engine.batch import run_results

    base = BirotorScenario(duration=12.0, metric_window=(5.0, 12.0))
    for c, direct, shared in _one_loop_pairs():
        (a,) = run_results([(*direct, 3)], backend="python")
        b = c.simulate(base, seed=3, backend="numba")
        assert a.metrics["iae"] == b.metrics["iae"], c.label
        assert np.array_equal(a["y"], b["y"]) and np.array_equal(a["u"], b["u"]), c.label


def test_one_loop_refuses_a_foreign_controller():
    from looplab.engine.spec import Controller
    from looplab.plants.birotor.one_loop import shared
    from looplab.plants.birotor.ctc import ctc_step

    ok = Controller(ctc_step, np.zeros(3), np.zeros(1), 0.016, name="ctc")
    assert shared(shared(ok)).params.tolist() == [0.0, 0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="not one of the birotor's controllers"):
        shared(Controller(lambda *a: 0.0, np.zeros(1), np.zeros(1), 0.016, name="mine"))
