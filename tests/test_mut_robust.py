"""tuning/robust.py with a problem whose metric is a closed form (no simulation): the
uncertainty set's cases and names, the graded penalty of the module docstring, the summary
statistics against numpy, the mean and worst objectives, the bounded search of one gain
(start and grid included) and Nelder-Mead in log-gains for two, and every refusal."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from looplab.tuning import robust as T


class Quadratic:
    """Cases scale the optimum: the metric of gains g on case c, seed s is
    sum_n (log g_n - log(opt_n f_c))^2 + 1 + 0.1 s; diverged where any gain exceeds ``limit``."""

    def __init__(self, cases, seeds=(0, 1), opt=None, limit=math.inf, duration=10.0):
        self.cases, self.seeds, self.opt, self.limit, self.duration = cases, list(seeds), opt or {}, limit, duration
        self.calls = []

    def runs(self, gains):
        self.calls.append(dict(gains))
        out = []
        for _, factors in self.cases:
            f = float(np.prod(list(factors.values()))) if factors else 1.0
            row = []
            for s in self.seeds:
                if any(v > self.limit for v in gains.values()):
                    row.append({"status": "diverged", "iae": None, "t_stop": 2.0 + s})
                    continue
                v = sum((math.log(gains[n]) - math.log(self.opt.get(n, 1.0) * f)) ** 2 for n in gains)
                row.append({"status": "ok", "iae": v + 1.0 + 0.1 * s, "t_stop": self.duration})
            out.append(row)
        return out


def test_uncertainty_set_names_and_factors():
    c = T.uncertainty_set(0.25, "corners", ("a", "b"))
    assert c == [
        ("nominal", {}),
        ("a+ b+", {"a": 1.25, "b": 1.25}),
        ("a+ b-", {"a": 1.25, "b": 0.75}),
        ("a- b+", {"a": 0.75, "b": 1.25}),
        ("a- b-", {"a": 0.75, "b": 0.75}),
    ]
    assert T.uncertainty_set(names=("a", "b")) == c  # the defaults: 25 %, corners
    assert T.uncertainty_set(0.1, "axes", ["a", "b"]) == [
        ("nominal", {}),
        ("a +10%", {"a": 1.1}),
        ("a -10%", {"a": 0.9}),
        ("b +10%", {"b": 1.1}),
        ("b -10%", {"b": 0.9}),
    ]
    assert T.uncertainty_set(0.125, "axes", ("R",))[1][0] == "R +12.5%"
    assert T.uncertainty_set(0.0, "corners", ("a",)) == [("nominal", {})]
    assert T.uncertainty_set(0.3, "axes", ()) == [("nominal", {})]
    assert T.uncertainty_set(0, "axes", ("a",)) == [("nominal", {})]  # an int 0 is allowed
    assert len(T.uncertainty_set(0.999, "corners", ("a", "b", "c"))) == 9
    for bad in (-1e-9, 1.0, 1.5, math.nan, math.inf, "0.2", None):
        with pytest.raises(ValueError, match=r"uncertainty=.*must be a number in"):
            T.uncertainty_set(bad, "corners", ("a",))
    with pytest.raises(ValueError, match="set='box': allowed corners, axes"):
        T.uncertainty_set(0.1, "box", ("a",))


def test_run_score_is_the_graded_penalty():
    assert T.DIVERGED_PENALTY == 1e4
    assert T.run_score({"status": "ok", "iae": 3.5, "t_stop": 10.0}, 10.0) == 3.5
    assert T.run_score({"status": "diverged", "iae": None, "t_stop": 2.5}, 10.0) == 1e4 * 1.75
    assert T.run_score({"status": "diverged", "iae": None, "t_stop": 0.0}, 10.0) == 2e4
    assert T.run_score({"status": "diverged", "iae": None, "t_stop": 10.0}, 10.0) == 1e4


def test_summarize_against_numpy():
    ms = [
        {"status": "ok", "iae": 1.0, "ise": 5.0},
        {"status": "ok", "iae": 4.0, "ise": None},
        {"status": "diverged", "iae": None, "ise": None},
        {"status": "ok", "iae": 2.5, "ise": 1.0},
    ]
    s = T.summarize(ms)
    a = np.array([1.0, 4.0, 2.5])
    assert s == {
        "n": 4,
        "n_diverged": 1,
        "mean": 2.5,
        "std": pytest.approx(np.std(a, ddof=1), rel=1e-12),
        "min": 1.0,
        "max": 4.0,
    }
    e = T.summarize(ms, "ise")  # a metric missing on a run that did not diverge is left out
    assert (e["n"], e["mean"], e["std"], e["min"], e["max"]) == (4, 3.0, pytest.approx(math.sqrt(8.0)), 1.0, 5.0)
    one = T.summarize([{"status": "ok", "iae": 7.0}])
    assert one["std"] == 0.0 and one["mean"] == 7.0
    none = T.summarize([{"status": "diverged", "iae": None}] * 2)
    assert none == {"n": 2, "n_diverged": 2, "mean": None, "std": None, "min": None, "max": None}


def test_score_mean_and_worst_and_the_history():
    cases = [("nominal", {}), ("k+", {"k": 2.0})]
    prob = Quadratic(cases, opt={"kp": 1.0})
    ev = T.Evaluator(prob)
    assert ev.cases is cases
    # kp = 1: case 0: 0 + 1 (+0.1 for seed 1), case 1: log(2)^2 + 1
    c0 = 1.05
    c1 = math.log(2.0) ** 2 + 1.05
    assert ev.score({"kp": 1.0}, "mean") == pytest.approx((c0 + c1) / 2, rel=1e-12)
    assert ev.score({"kp": 1.0}, "worst") == pytest.approx(c1, rel=1e-12)
    assert [h["objective"] for h in ev.history] == [pytest.approx((c0 + c1) / 2), pytest.approx(c1)]
    assert ev.history[0] == {"kp": 1.0, "objective": pytest.approx((c0 + c1) / 2), "n_diverged": 0}
    # every run diverged: the graded penalty averaged, counted
    big = Quadratic(cases, limit=0.5)
    ev2 = T.Evaluator(big)
    v = ev2.score({"kp": 1.0}, "mean")
    assert v == pytest.approx(np.mean([1e4 * (2 - 2.0 / 10), 1e4 * (2 - 3.0 / 10)]), rel=1e-12)
    assert ev2.history[-1]["n_diverged"] == 4


def test_distribution_per_case_and_the_worst():
    cases = [("nominal", {}), ("k+", {"k": 2.0}), ("k-", {"k": 0.5})]
    ev = T.Evaluator(Quadratic(cases, opt={"kp": 1.0}))
    d = T.distribution(ev, {"kp": 1.5})
    per = d["per_case"]
    assert [c["case"] for c in per] == ["nominal", "k+", "k-"] and per[1]["factors"] == {"k": 2.0}
    means = [np.mean([(math.log(1.5) - math.log(f)) ** 2 + 1 + 0.1 * s for s in (0, 1)]) for f in (1.0, 2.0, 0.5)]
    assert [c["mean"] for c in per] == pytest.approx(means, rel=1e-12)
    assert d["overall"]["worst_case"] == "k-" and d["overall"]["worst_case_mean"] == pytest.approx(max(means))
    assert d["overall"]["n"] == 6 and d["overall"]["mean"] == pytest.approx(np.mean(means), rel=1e-12)
    dead = T.distribution(T.Evaluator(Quadratic(cases, limit=0.1)), {"kp": 1.0})
    assert dead["overall"]["worst_case"] is None and dead["overall"]["worst_case_mean"] is None


def test_space_refusals():
    with pytest.raises(ValueError, match="name at least one gain"):
        T.Space((), {})
    with pytest.raises(ValueError, match="no start value for 'ki'"):
        T.Space(("kp", "ki"), {"kp": 1.0})
    with pytest.raises(ValueError, match="one gain needs its search interval"):
        T.Space(("kp",), {"kp": 1.0})
    for b in ((0.0, 1.0), (-1.0, 1.0), (2.0, 1.0), (1.0, 1.0), (1.0, math.inf), (math.nan, 1.0)):
        with pytest.raises(ValueError, match="need 0 < low < high"):
            T.Space(("kp",), {"kp": 1.0}, bounds=b)
    for v in (0.0, -1.0, math.inf, math.nan, "1"):
        with pytest.raises(ValueError, match="the search runs in log-gains"):
            T.Space(("kp", "ki"), {"kp": 1.0, "ki": v})
    s = T.Space(("kp",), {"kp": 1.0}, bounds=(1e-3, 2.0))
    assert (s.grid, s.reference, s.start_label, s.grid_label) == ((), None, "the start", "the grid")


def test_search_of_one_gain_finds_the_minimum_and_keeps_the_best():
    cases = [("nominal", {})]
    ev = T.Evaluator(Quadratic(cases, seeds=(0,), opt={"kp": 2.0}))
    out = T.search(ev, T.Space(("kp",), {"kp": 0.7}, bounds=(0.5, 5.0)))
    assert out["gains"]["kp"] == pytest.approx(2.0, abs=2e-3)
    assert out["value"] == min(h["objective"] for h in ev.history) == pytest.approx(1.0, abs=1e-5)
    # the start is a candidate (evaluated after the search), then the reference = the start
    kps = [h["kp"] for h in ev.history]
    assert kps.count(0.7) == 2 and kps[-1] == 0.7
    assert out["reference"]["gains"] == {"kp": 0.7} and out["reference"]["value"] == pytest.approx(
        math.log(0.7 / 2) ** 2 + 1
    )
    assert "xatol=1e-3" in out["optimizer"] and "[0.5, 5]" in out["optimizer"] and "then the start" in out["optimizer"]
    assert out["n_diverged"] == 0 and out["distribution"]["overall"]["n"] == 1
    assert out["reference"]["overall"]["mean"] == pytest.approx(math.log(0.7 / 2) ** 2 + 1)


def test_one_gains_grid_is_searched_and_can_win():
    # a narrow dip the bounded search cannot see from its golden-section points: only the grid has it
    class Dip(Quadratic):
        def runs(self, gains):
            v = 0.0 if gains["kp"] == 3.3 else 5.0 + (gains["kp"] - 1.0) ** 2
            return [[{"status": "ok", "iae": v, "t_stop": 10.0}]]

    ev = T.Evaluator(Dip([("nominal", {})], seeds=(0,)))
    sp = T.Space(
        ("kp",), {"kp": 2.0}, bounds=(0.5, 4.0), grid=(0.1, 3.3, 9.0), grid_label="the 3 points", reference={"kp": 1.0}
    )
    out = T.search(ev, sp, maxfev=4)
    assert out["gains"] == {"kp": 3.3} and out["value"] == 0.0
    kps = [h["kp"] for h in ev.history]
    assert 0.1 not in kps and 9.0 not in kps and 3.3 in kps  # only the grid's points inside the bounds
    assert 2.0 in kps  # the start, not on the grid
    assert "then the 3 points" in out["optimizer"] and out["reference"]["gains"] == {"kp": 1.0}
    # a start on the grid, or outside the bounds, is not evaluated twice / at all
    ev2 = T.Evaluator(Dip([("nominal", {})], seeds=(0,)))
    T.search(ev2, T.Space(("kp",), {"kp": 3.3}, bounds=(0.5, 4.0), grid=(3.3,), reference={"kp": 1.0}), maxfev=4)
    assert [h["kp"] for h in ev2.history].count(3.3) == 1
    ev3 = T.Evaluator(Dip([("nominal", {})], seeds=(0,)))
    T.search(ev3, T.Space(("kp",), {"kp": 4.5}, bounds=(0.5, 4.0), reference={"kp": 1.0}), maxfev=4)
    assert 4.5 not in [h["kp"] for h in ev3.history]
    # the bounded search's budget is maxfev
    ev4 = T.Evaluator(Dip([("nominal", {})], seeds=(0,)))
    T.search(ev4, T.Space(("kp",), {"kp": 3.3}, bounds=(0.5, 4.0), grid=(3.3,), reference={"kp": 3.3}), maxfev=5)
    assert len(ev4.history) <= 5 + 1 + 3


def test_two_gains_nelder_mead_in_log_gains():
    cases = [("nominal", {}), ("k+", {"k": 1.2})]
    ev = T.Evaluator(Quadratic(cases, opt={"kp": 2.0, "ki": 0.5}))
    out = T.search(
        ev, T.Space(("kp", "ki"), {"kp": 1.0, "ki": 1.0}, start_label="my start"), objective="worst", maxfev=200
    )
    # worst case: the k+ case (its optimum is 1.2 times the nominal one); the minimum of the max of
    # the two bowls lies between them: log g = log opt + log(1.2)/2
    assert out["gains"]["kp"] == pytest.approx(2.0 * math.sqrt(1.2), rel=5e-3)
    assert out["gains"]["ki"] == pytest.approx(0.5 * math.sqrt(1.2), rel=5e-3)
    # the initial simplex: the start and each log-gain 0.3 up, evaluated first
    first = [(h["kp"], h["ki"]) for h in ev.history[:3]]
    assert first[0] == (1.0, 1.0)
    assert first[1] == pytest.approx((math.exp(0.3), 1.0), rel=1e-12) and first[2] == pytest.approx(
        (1.0, math.exp(0.3)), rel=1e-12
    )
    assert out["optimizer"].startswith("Nelder-Mead in log-gains from my start: ")
    assert out["reference"]["gains"] == {"kp": 1.0, "ki": 1.0}
    # a budget: maxfev evaluations of the search, then the reference's
    ev2 = T.Evaluator(Quadratic(cases, opt={"kp": 2.0, "ki": 0.5}))
    T.search(ev2, T.Space(("kp", "ki"), {"kp": 1.0, "ki": 1.0}), maxfev=7)
    assert len(ev2.history) == 7 + 1
    # the default budget is 60 evaluations
    ev3 = T.Evaluator(Quadratic(cases, opt={"kp": 200.0, "ki": 0.005}))
    T.search(ev3, T.Space(("kp", "ki"), {"kp": 1.0, "ki": 1.0}))
    assert len(ev3.history) == 60 + 1


def test_search_refusals_and_the_diverged_count_of_the_best():
    ev = T.Evaluator(Quadratic([("nominal", {})], seeds=(0,)))
    sp = T.Space(("kp",), {"kp": 1.0}, bounds=(0.5, 2.0))
    with pytest.raises(ValueError, match="objective='best': allowed mean, worst"):
        T.search(ev, sp, "best")
    for bad in (3, 4.0, "10", -1):
        with pytest.raises(ValueError, match=r"maxfev=.*whole number >= 4"):
            T.search(ev, sp, maxfev=bad)
    assert T.search(ev, sp, maxfev=np.int64(4))["gains"]
    # the best candidate's divergences are reported (all diverge above kp = 1.5: not the best)
    ev2 = T.Evaluator(Quadratic([("nominal", {}), ("k+", {"k": 1.0})], seeds=(0,), opt={"kp": 3.0}, limit=1.5))
    out = T.search(ev2, T.Space(("kp",), {"kp": 1.0}, bounds=(0.5, 4.0)))
    assert out["gains"]["kp"] <= 1.5 and out["n_diverged"] == 0
    assert max(h["n_diverged"] for h in ev2.history) == 2


def test_seed_list():
    assert T.seed_list(3) == [0, 1, 2] and T.seed_list(np.int64(1)) == [0]
    assert T.seed_list((7, 9)) == [7, 9] and T.seed_list(range(2)) == [0, 1]
    for bad in (0, -2):
        with pytest.raises(ValueError, match="whole number >= 1"):
            T.seed_list(bad)
    with pytest.raises(ValueError, match="give at least one seed"):
        T.seed_list([])


def test_one_client_passes_a_client_through():
    with T.one_client(None) as c:
        assert c is None

    class Client:
        def gather(self, x):
            return x

    cl = Client()
    with T.one_client(cl) as c:
        assert c is cl


@dataclasses.dataclass(frozen=True)
class _P:
    a: float = 2.0
    b: tuple = (1.0, 3.0)
    c: float = 5.0


def test_scaled_and_with_gains_and_gain_value():
    p = T._scaled(_P(), {"a": 1.5, "b": 0.5})
    assert p == _P(a=3.0, b=(0.5, 1.5), c=5.0) and isinstance(p.b, tuple)
    q = T._with_gains(_P(b=(1.0,)), {"a": 4, "b": 2.5})
    assert q.a == 4.0 and isinstance(q.a, float) and q.b == (2.5,)
    assert T._with_gains(_P(b=[1.0]), {"b": 2.0}).b == (2.0,)
    assert T._gain_value(_P(b=(7.0,)), "b") == 7.0 and T._gain_value(_P(), "a") == 2.0
    with pytest.raises(ValueError, match="tune b: 2 values"):
        T._gain_value(_P(), "b")


def test_tune_plant_refuses_unknown_names_and_passes_its_set_and_seeds():
    from pathlib import Path

    from looplab import registry as R

    R.load_plugins(str(Path(__file__).parent / "plugins" / "dc_motor.py"))
    with pytest.raises(ValueError, match=r"vary 'Q': not a parameter of dc-motor \(allowed: .*R"):
        T.tune_plant("dc-motor", "pi", gains=("kp",), bounds=(0.1, 1.0), vary=("Q",), backend="python")
    with pytest.raises(ValueError, match=r"tune 'zeta': not a setting of pi \(allowed: .*kp"):
        T.tune_plant("dc-motor", "pi", gains=("zeta",), bounds=(0.1, 1.0), backend="python")
    out = T.tune_plant(
        "dc-motor", "pi", gains=("kp",), bounds=(0.2, 0.6), vary=("R",), uncertainty=0.1, seeds=[3], kind="axes",
        settings={"duration": 0.1, "sigma": 0.0}, backend="python", maxfev=4,
    )  # fmt: skip
    assert (out["plant"], out["controller"], out["objective"], out["seeds"]) == ("dc-motor", "pi", "mean", 1)
    assert out["set"] == {
        "kind": "axes",
        "uncertainty": 0.1,
        "parameters": ["R"],
        "cases": [{"case": n, "factors": f} for n, f in T.uncertainty_set(0.1, "axes", ("R",))],
    }
    assert out["evaluations"][-1]["kp"] == 0.4 and "pi's settings" not in out["optimizer"]  # one gain: no start label
    assert out["reference"]["gains"] == {"kp": 0.4} and 0.2 <= out["gains"]["kp"] <= 0.6


def test_space_is_frozen_and_names_the_first_missing_start():
    s = T.Space(("kp",), {"kp": 1.0}, bounds=(0.5, 2.0))
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.names = ("ki",)
    with pytest.raises(ValueError, match="no start value for 'ki'"):
        T.Space(("kp", "ki", "kd"), {"kp": 1.0})


def test_a_grid_point_on_the_upper_bound_is_tried():
    class Dip(Quadratic):
        def runs(self, gains):
            v = 0.0 if gains["kp"] == 4.0 else 5.0 + (gains["kp"] - 1.0) ** 2
            return [[{"status": "ok", "iae": v, "t_stop": 10.0}]]

    ev = T.Evaluator(Dip([("nominal", {})], seeds=(0,)))
    out = T.search(ev, T.Space(("kp",), {"kp": 2.0}, bounds=(0.5, 4.0), grid=(0.5, 4.0)), maxfev=4)
    assert out["gains"] == {"kp": 4.0}


def test_nelder_mead_stops_on_both_tolerances():
    # a V-shaped objective: within xatol = 1e-3 of the minimum the values still differ by ~1, so
    # only fatol = 1e-3 stops it, much closer; a smooth bowl stops well before the budget
    class Vee(Quadratic):
        def runs(self, gains):
            v = 1e3 * sum(abs(math.log(gains[n]) - math.log(self.opt[n])) for n in gains)
            return [[{"status": "ok", "iae": v, "t_stop": 10.0}]]

    ev = T.Evaluator(Vee([("nominal", {})], seeds=(0,), opt={"kp": 2.0, "ki": 0.5}))
    out = T.search(ev, T.Space(("kp", "ki"), {"kp": 1.0, "ki": 1.0}), maxfev=2000)
    assert out["gains"]["kp"] == pytest.approx(2.0, rel=1e-5) and out["gains"]["ki"] == pytest.approx(0.5, rel=1e-5)
    ev2 = T.Evaluator(Quadratic([("nominal", {})], seeds=(0,), opt={"kp": 2.0, "ki": 0.5}))
    T.search(ev2, T.Space(("kp", "ki"), {"kp": 1.0, "ki": 1.0}), maxfev=2000)
    assert len(ev2.history) < 500


def test_plant_problem_passes_a_scheduler_only_when_given():
    calls = []

    class Model:
        def batch(self, points, seeds, **kw):
            calls.append((len(points), list(seeds), kw))
            return [[{"status": "ok", "iae": 1.0, "t_stop": 1.0}] for _ in points]

    class Scen:
        duration = 2.0

    cases = T.uncertainty_set(0.1, "axes", ("a",))
    p = T.PlantProblem(Model(), "cm", _P(), _P(b=(1.0,)), Scen(), cases, [4, 5], backend="python")
    assert [q.a for q in p.plants] == [2.0, pytest.approx(2.2), pytest.approx(1.8)] and p.duration == 2.0
    p.runs({"b": 3.0})
    assert calls[-1] == (3, [4, 5], {"backend": "python"})
    q = T.PlantProblem(Model(), "cm", _P(), _P(b=(1.0,)), Scen(), cases, [4], backend="numba", scheduler="sched")
    q.runs({"b": 3.0})
    assert calls[-1] == (3, [4], {"backend": "numba", "scheduler": "sched"})


def test_tune_plants_defaults(monkeypatch):
    from pathlib import Path

    from looplab import registry as R

    R.load_plugins(str(Path(__file__).parent / "plugins" / "dc_motor.py"))
    seen = {}

    def fake(ev, space, objective, maxfev):
        seen.update(space=space, objective=objective, maxfev=maxfev, cases=ev.cases, seeds=ev.problem.seeds)
        return {"gains": dict(space.start)}

    monkeypatch.setattr(T, "search", fake)
    out = T.tune_plant("dc-motor", "pi", vary=("R",), backend="python")
    # the signature: gains kp and ki, +-20 % corners, 5 seeds, the mean, 60 evaluations
    assert seen["maxfev"] == 60 and seen["objective"] == "mean" and seen["seeds"] == [0, 1, 2, 3, 4]
    assert seen["space"].names == ("kp", "ki") and seen["space"].start_label == "pi's settings"
    assert out["set"]["uncertainty"] == 0.2 and out["set"]["kind"] == "corners"
    assert [f for _, f in seen["cases"]] == [{}, {"R": 1.2}, {"R": 0.8}]
