"""The paper's studies on short runs: shapes, and the facts physics or arithmetic fix."""

import math

import numpy as np
import pytest

from looplab.plants.birotor.model import TABLE2
from looplab.plants.birotor.setup import BirotorScenario
from looplab.studies.birotor import (
    claims,
    fig09_ranking,
    fig11_chirp,
    fig12_disturbance,
    fig15_pid_ff,
    fig16_robustness,
    readings,
)
from looplab.studies.birotor.reproduce import measure

SHORT = dict(duration=30.0, metric_window=(5.0, 30.0))


def test_readings_are_the_six_combinations_and_set_both_options():
    assert len(readings.READINGS) == 6 and len(set(readings.READINGS)) == 6
    s = readings.scenario("taylor/printed", BirotorScenario(model=TABLE2))
    assert s.plant.actuator == "taylor" and s.model.actuator == "taylor" and s.inverse_gain == "printed"
    e = readings.scenario("lag/consistent", integration="euler-16ms")
    assert (e.integrator, e.inner_step) == ("euler", 0.016)
    # the default reading is stated in code before any run, and the package's defaults select it
    assert readings.default_reading() == readings.DEFAULT_READING == "delay/consistent"
    assert readings.package_reading() == f"{BirotorScenario().plant.actuator}/{BirotorScenario().inverse_gain}"
    assert readings.package_reading() == readings.DEFAULT_READING
    with pytest.raises(ValueError, match=r"reading='delay'.*allowed delay/consistent"):
        readings.parse("delay")


def test_disturbance_is_a_third_of_the_largest_torque_and_is_recovered_from():
    base = readings.scenario("delay/consistent", BirotorScenario(sigma=0.0, **SHORT))
    res = fig12_disturbance.run(base, seed=None, onset=10.0, durations=(8.0, 1.0), threshold=1.0)
    # A L / 2 * u_max / 3 with Table 2: 2296.2 * 0.6 / 2 * 6e-4 / 3
    assert res["torque_nm"] == pytest.approx(2296.2 * 0.3 * 6e-4 / 3, rel=1e-12)
    for c in res["cases"]:
        assert c["status"] == "ok"
        assert c["peak_deviation_deg"] > 1.0
        assert 0 < c["recovery_onset_s"] < math.inf and 0 < c["recovery_removal_s"] < math.inf
        dev = c["run"]["alpha"] - res["nominal"]["alpha"]
        t = c["run"].time
        # no deviation before the onset (same seed, same run); a + torque pushes alpha up first
        assert np.max(np.abs(dev[t < c["t_on"]])) == 0.0
        first = dev[(t >= c["t_on"]) & (np.abs(dev) > 0.1)][0]
        assert first > 0
    neg = fig12_disturbance.run(base, seed=None, onset=10.0, durations=(1.0,), sign=-1)
    assert neg["torque_nm"] == pytest.approx(-res["torque_nm"])
    with pytest.raises(ValueError, match=r"onset=25.0"):
        fig12_disturbance.run(base, onset=25.0, durations=(10.0,))


def test_free_oscillation_matches_the_linearised_natural_frequency():
    r = fig11_chirp.free_oscillation(readings.scenario("delay/consistent"), duration=40.0)
    # small swing (about 4 deg about the rest angle): the linearisation is the truth to ~1 %
    assert r["amplitude_deg"] < 6
    assert r["measured_hz"] == pytest.approx(TABLE2.natural_frequency(), rel=0.02)


def test_chirp_sweeps_share_one_rate_and_bins_cover_the_sweep():
    a, b = fig11_chirp.sweep_chirp(0.57), fig11_chirp.sweep_chirp(0.8)
    assert a.duration == pytest.approx(120.0)
    assert (a.f1 - a.f0) / a.duration == pytest.approx((b.f1 - b.f0) / b.duration)
    res = fig11_chirp.run(readings.scenario("delay/consistent"), f1s=(0.2,))
    sw = res["sweeps"][0]
    assert sw["bins"][0]["band_hz"][0] == 0.0 and sw["bins"][-1]["band_hz"][1] == pytest.approx(0.2, abs=1e-6)
    assert sum(bn["n"] for bn in sw["bins"]) == int(np.sum(sw["run"].time >= 5.0 - 1e-9))
    assert all(bn["class"] in fig11_chirp.CLASSES for bn in sw["bins"])


def test_chirp_classes_follow_the_stated_thresholds():
    c = fig11_chirp.classify
    assert c(1.5, 3.0, 30.0, False) == "almost perfect"
    assert c(1.51, 3.0, 30.0, False) == "acceptable"
    assert c(4.51, 10.0, 30.0, False) == "low-grade"
    assert c(4.0, 30.0, 30.0, False) == "stability loss"
    assert c(0.1, 0.2, 30.0, True) == "stability loss"


def test_overshoot_of_a_hand_made_step():
    t = np.arange(0, 30, 0.01)
    y = np.where(t < 15, 0.0, 40.0 + 4.0 * np.exp(-(t - 15)) * (t >= 15))
    out = fig15_pid_ff.overshoots(t, y, steps=((0.0, 0.0), (15.0, 40.0)))
    assert len(out) == 1 and out[0]["overshoot_deg"] == pytest.approx(4.0) and out[0]["overshoot_rel"] == 0.1
    # a downward step: undershoot below the new level counts, excursions the other way do not
    out = fig15_pid_ff.overshoots(t, -y, steps=((0.0, 0.0), (15.0, -40.0)))
    assert out[0]["overshoot_deg"] == pytest.approx(4.0)


def test_ranking_rows_and_standard_errors():
    base = readings.scenario("delay/consistent", BirotorScenario(**SHORT))
    res = fig09_ranking.run(base, seeds=3, lambdas=(2.0, 2.25, 2.5))
    assert [r["lambda"] for r in res["rows"]] == [2.0, 2.25, 2.5]
    assert sorted(r["rank"] for r in res["rows"]) == [1, 2, 3]
    assert res["ranking"][0] == res["best_lambda"]
    for r in res["rows"]:
        assert r["n"] == 3 and r["sem"] == pytest.approx(r["std"] / math.sqrt(3))
    assert list(fig09_ranking.table(res).columns)[:2] == ["lambda_1_per_s", "eq24_mean_deg_s"]


def test_robustness_damping_is_immaterial_and_settling_is_reported():
    base = readings.scenario("delay/consistent", BirotorScenario(**SHORT))
    res = fig16_robustness.run(base, seeds=2, settle_seeds=2)
    names = [c["case"] for c in res["cases"]]
    assert names[0] == "nominal" and len(names) == 10 and "tau x2.5" in names
    # d = 5.3e-7 N m s/deg: at 100 deg/s that is 5e-5 N m against a 0.41 N m actuator,
    # so +-25 % of it cannot change Eq. 24 by even 1 %
    for c in res["cases"]:
        if c["case"].startswith("d "):
            assert abs(c["ctc"]["rel_change"]) < 0.01 and abs(c["pid-ff"]["rel_change"]) < 0.01
    assert {(s["case"], s["controller"]) for s in res["settling"]} == {
        ("nominal", "ctc"),
        ("nominal", "pid-ff"),
        ("tau x2.5", "ctc"),
        ("tau x2.5", "pid-ff"),
    }
    nominal_ctc = next(s for s in res["settling"] if s["case"] == "nominal" and s["controller"] == "ctc")
    assert nominal_ctc["stable"]


def _fake(onset, removal, best=2.25):
    return {
        "fig12": {
            "threshold_deg": 1.0,
            "cases": [
                {
                    "duration_s": 10.0,
                    "recovery_onset_s": onset,
                    "recovery_removal_s": removal,
                    "peak_deviation_deg": 15.0,
                    "status": "ok",
                }
            ],
        },
        "fig09": {"best_lambda": best, "ranking": [best], "runner_up": None, "separated": None, "seeds": 3},
    }


def _claim(cid, contrast=None):
    return next(c for c in claims.CLAIMS if c.id == cid and c.variant == contrast)


def test_claim_predicates_use_the_rules_margins():
    """The margins of docs/claims.md, typed here: 'about' is within 20 % (about 10 s: 8-12 s),
    a printed 2.25 is +-0.005."""
    s6 = _claim("S6")
    assert s6.check(_fake(10.0, 9.0))[1] is True
    assert s6.check(_fake(8.0, 12.0))[1] is True
    assert s6.check(_fake(7.9, 10.0))[1] is False  # inside the old 5-15 s, outside 'about 10 s'
    assert s6.check(_fake(10.0, 12.1))[1] is False
    assert s6.check(_fake(math.inf, 9.0))[1] is False
    s5 = _claim("S5")
    assert s5.check(_fake(1, 1, best=2.25))[1] is True and s5.check(_fake(1, 1, best=2.5))[1] is False
    rows = claims.evaluate({"a": _fake(10.0, 9.0), "b": _fake(3.0, 9.0)})
    r6 = {r["reading"]: r for r in rows if r["id"] == "S6"}
    assert r6["a"]["verdict"] == "reproduced" and r6["a"]["why"] == ""
    assert r6["b"]["verdict"] == "not reproduced" and r6["b"]["why"] == "onset outside 8-12 s"
    assert "20 %" in r6["a"]["tolerance"]
    # every row: the rule's fields; S11 and S12 once per variant, the other variant its own reading
    for r in rows:
        assert r["origin"] == "source" and r["tolerance"] and r["reading"]
    s12 = sorted(r["reading"] for r in rows if r["id"] == "S12" and r["paper_reading"] == "a")
    assert s12 == ["a", "a; S12 vs-own-nominal"]
    s11 = sorted(r["reading"] for r in rows if r["id"] == "S11" and r["paper_reading"] == "a")
    assert s11 == ["a", "a; S11 no-longer-settles"]
    # a claim whose study is missing is reported as such, never as reproduced
    r1 = [r for r in rows if r["id"] == "S1"]
    assert [r["verdict"] for r in r1] == ["not testable"] * 2 and r1[0]["ours"].startswith("not measured")
    # experiment claims are the rig's: not testable, whatever our simulation gives
    assert {r["verdict"] for r in rows if r["kind"] == "experiment"} == {"not testable"}
    e1 = next(r for r in rows if r["id"] == "E1" and r["reading"] == "a")
    assert "our simulation differs from it" in e1["why"]  # _fake's optimum is 2.25, the rig's 2.75


def _fig16_cases(ctc_changes, pid_changes=None, n=100):
    pid_changes = pid_changes or {}

    def summ(rel, z=50.0):
        return {"mean": 40.0 * (1 + rel), "std": 1.0, "n": n, "n_diverged": 0, "rel_change": rel, "z": z}

    cases = [{"case": "nominal", "ctc": summ(0.0), "pid-ff": summ(0.0)}]
    for name, rel in ctc_changes.items():
        cases.append({"case": name, "ctc": summ(rel), "pid-ff": summ(pid_changes.get(name, 0.0))})
    return {"fig16": {"cases": cases, "seeds": n}}


def test_unaffected_and_significantly_use_five_and_ten_percent():
    s8, s9 = _claim("S8"), _claim("S9")
    ok = _fig16_cases({"theta +25%": 0.049, "theta -25%": -0.049, "static +25%": 0.0})
    assert s8.check(ok)[1] is True
    bad = _fig16_cases({"theta +25%": 0.06, "theta -25%": 0.0})  # passed the old 20 %
    assert s8.check(bad)[1] is False and "theta +25%" in s8.check(bad)[2]
    # 'significantly different': |change| >= 10 % and beyond 3 standard errors
    assert s9.check(_fig16_cases({"theta +25%": 0.0}, {"theta +25%": 0.11}))[1] is True
    assert s9.check(_fig16_cases({"theta +25%": 0.0}, {"theta +25%": 0.09}))[1] is False
    weak = _fig16_cases({"theta +25%": 0.0}, {"theta +25%": 0.5})
    weak["fig16"]["cases"][1]["pid-ff"]["z"] = 2.9
    assert s9.check(weak)[1] is False


@pytest.fixture(scope="module")
def measured():
    return measure("delay/consistent", seeds=2, quick=True)


def test_measure_gives_every_study_and_every_claim_a_verdict(measured):
    for key in ("fig08", "fig09", "fig11", "free", "fig12", "fig15", "fig16"):
        assert key in measured
    assert len(measured["fig08"]["rows"]) == 6 and len(measured["fig08"]["runs"]) == 6
    from looplab.report.claims import score
    from looplab.studies.birotor.reproduce import paper_readings_scores

    rows = claims.evaluate({"delay/consistent": measured, "again": measured})
    assert len(rows) == 2 * len(claims.CLAIMS)
    by = {(r["id"], r["variant"], r["paper_reading"]): r for r in rows}
    for r in rows:
        assert r["verdict"] in ("reproduced", "not reproduced", "not testable")
        assert "not measured" not in r["ours"]
        twin = by[(r["id"], r["variant"], "again" if r["paper_reading"] == "delay/consistent" else "delay/consistent")]
        assert (r["verdict"], r["ours"]) == (twin["verdict"], twin["ours"])
    per, best = paper_readings_scores(rows, ["delay/consistent", "again"], "delay/consistent")
    assert best["reading"] == "delay/consistent" and best["label"] == "best of 2 readings"  # the tie: the default
    sc = score(rows, "delay/consistent")
    assert per["delay/consistent"]["matched"] == sc["matched"]
    # judged: the simulation and model claims (S11, S12 once: their default variants), less S15
    assert sc["total"] == sum(1 for c in claims.CLAIMS if c.kind in ("simulation", "model") and c.default) - 1
    assert sc["untested"] == 1 + sum(1 for c in claims.CLAIMS if c.kind == "experiment")
