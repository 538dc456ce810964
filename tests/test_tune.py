"""Robust tuning: the uncertainty set, the optimum against a brute-force scan, the CLI."""

import json

import numpy as np
import pytest

from looplab.cli.main import main
from looplab.plants.birotor.monte_carlo import monte_carlo
from looplab.plants.birotor.setup import BirotorScenario
from looplab.studies.birotor.robust_tuning import DIVERGED_PENALTY, tune, uncertainty_set

BASE = BirotorScenario(duration=12.0, metric_window=(5.0, 12.0))


def test_uncertainty_set_corners_and_axes():
    corners = uncertainty_set(0.2, "corners")
    assert corners[0] == ("nominal", {})
    assert len(corners) == 17
    seen = {tuple(sorted(f.items())) for _, f in corners[1:]}
    assert len(seen) == 16
    for _, f in corners[1:]:
        assert set(f) == {"theta", "d", "tau", "static"}
        assert all(v in (pytest.approx(1.2), pytest.approx(0.8)) for v in f.values())
    axes = uncertainty_set(0.2, "axes")
    assert len(axes) == 9 and all(len(f) == 1 for _, f in axes[1:])
    assert uncertainty_set(0.0) == [("nominal", {})]
    for bad in (-0.1, 1.0, float("nan")):
        with pytest.raises(ValueError, match="uncertainty="):
            uncertainty_set(bad)
    with pytest.raises(ValueError, match="set='box'"):
        uncertainty_set(0.1, "box")


def _objective(lam, cases, seeds, objective="mean"):
    """The objective recomputed from plain monte_carlo runs (independent of the tuner)."""
    nominal = BASE.plant
    scen = [BASE.replace(plant=nominal.scaled(**f), model=nominal, lam=lam) for _, f in cases]
    res = monte_carlo(scen, seeds)
    per_case = [
        np.mean(
            [m["iae"] if m["status"] == "ok" else DIVERGED_PENALTY * (2 - m["t_stop"] / BASE.duration) for m in row]
        )
        for row in res
    ]
    return float(np.mean(per_case) if objective == "mean" else np.max(per_case))


@pytest.mark.parametrize("objective", ["mean", "worst"])
def test_ctc_tuning_finds_the_minimum_of_a_brute_force_scan(objective):
    out = tune("ctc", uncertainty=0.2, seeds=2, objective=objective, kind="axes", base=BASE, lambda_bounds=(1.2, 3.5))
    cases = uncertainty_set(0.2, "axes")
    lam = out["gains"]["lambda"]
    assert 1.2 <= lam <= 3.5
    # the reported value is the objective of the chosen gain (same seeds: common random numbers)
    assert out["value"] == pytest.approx(_objective(lam, cases, [0, 1], objective), rel=1e-12)
    scan = [_objective(x, cases, [0, 1], objective) for x in np.linspace(1.2, 3.5, 24)]
    assert out["value"] <= min(scan) + 1e-9
    assert out["value"] <= out["reference"]["value"]
    per_case = [c["mean"] for c in out["distribution"]["per_case"]]
    agg = np.mean(per_case) if objective == "mean" else np.max(per_case)
    assert out["value"] == pytest.approx(agg, rel=1e-12)
    assert out["distribution"]["overall"]["n"] == 2 * len(cases)


def test_pid_ff_tuning_is_reproducible_and_not_worse_than_table3():
    kw = dict(uncertainty=0.1, seeds=2, kind="axes", base=BASE, maxfev=10)
    a = tune("pid-ff", **kw)
    b = tune("pid-ff", **kw)
    assert a["gains"] == b["gains"] and a["value"] == b["value"]
    assert all(v > 0 for v in a["gains"].values())
    assert a["value"] <= a["reference"]["value"]
    assert len(a["evaluations"]) >= 4


def test_tune_cli_json_and_bad_input(capsys):
    rc = main(
        ["birotor", "tune", "--seeds", "2", "--duration", "10", "--set", "axes", "--uncertainty", "0.1", "--json"]
    )
    out = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert set(out["gains"]) == {"lambda"} and out["seeds"] == 2 and len(out["set"]["cases"]) == 9
    for argv, word in (
        (["--uncertainty", "1.5"], "1.5"),
        (["--objective", "best"], "best"),
        (["--lambda-bounds", "3,1"], "3,1"),
        (["--seeds", "0"], "0"),
    ):
        rc = main(["birotor", "tune", *argv])
        err = capsys.readouterr().err
        assert rc == 2 and err.count("\n") == 1 and err.startswith("looplab: error:") and word in err


def test_diverged_runs_score_above_any_stable_run_and_later_is_better():
    from looplab.studies.birotor.robust_tuning import run_score

    ok = {"status": "ok", "iae": 300.0, "t_stop": 85.0}
    early = {"status": "diverged", "iae": None, "t_stop": 10.0}
    late = {"status": "diverged", "iae": None, "t_stop": 80.0}
    assert run_score(ok, 85.0) == 300.0
    assert run_score(ok, 85.0) < run_score(late, 85.0) < run_score(early, 85.0)
    assert run_score(late, 85.0) > DIVERGED_PENALTY
