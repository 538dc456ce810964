"""``looplab birotor simulate | sweep | robustness``: JSON shape, agreement with the library,
and the error paths (one line, exit code 2, no traceback)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from looplab.engine.result import read_trace_csv
from looplab.plants.birotor.model import PARAM_NAMES, TABLE2
from looplab.plants.birotor.setup import BirotorScenario, simulate

SHORT = ("--duration", "20")
WINDOW = (5.0, 20.0)


def lib_iae(seed=1, **kw):  # seed 1: the CLI's default, as `looplab simulate birotor`'s
    s = BirotorScenario(duration=20.0, metric_window=WINDOW, **kw)
    return simulate(s, seed=seed, backend="numba").metrics["iae"]


def test_simulate_json_shape_and_value(cli_json):
    out = cli_json("birotor", "simulate", "--seed", "3", *SHORT)
    for key in (
        "iae_5_85",
        "ise",
        "itae",
        "max_abs_error",
        "saturated_fraction",
        "total_variation_u",
        "status",
        "seed",
        "scenario",
        "metric_window",
        "lambda",
        "controller",
    ):
        assert key in out, key
    assert out["status"] == "ok" and "t_diverged" not in out
    assert out["metric_window"] == list(WINDOW)
    assert out["iae_5_85"] == pytest.approx(lib_iae(seed=3), rel=1e-12)
    assert out["scenario"]["actuator"] == TABLE2.actuator and out["lambda"] == 2.25


def test_simulate_options_reach_the_scenario(cli_json):
    out = cli_json("birotor", "simulate", "--controller", "pid-ff", "--actuator", "lag", "--no-noise", *SHORT)
    assert out["seed"] is None and out["scenario"]["sigma"] == 0.0 and out["controller"] == "pid-ff"
    again = cli_json("birotor", "simulate", "--controller", "pid-ff", "--actuator", "lag", "--no-noise", *SHORT)
    assert again["iae_5_85"] == out["iae_5_85"]  # deterministic without noise
    p = TABLE2.replace(actuator="lag")  # not the default, so the option is seen to reach the plant
    assert out["iae_5_85"] == pytest.approx(lib_iae(plant=p, controller="pid-ff", sigma=0.0), rel=1e-12)


def test_set_alters_the_plant_but_not_the_model(cli_json):
    # pinned to the lag reading (the default was lag when this was measured)
    out = cli_json("birotor", "simulate", "--actuator", "lag", "--set", "theta=0.022", "--lambda", "2", *SHORT)
    assert out["plant_changes"] == {"theta": 0.022}
    lag = TABLE2.replace(actuator="lag")
    altered = lib_iae(plant=lag.replace(theta=0.022), model=lag, lam=2.0)
    exact = lib_iae(plant=lag.replace(theta=0.022), lam=2.0)  # the model would follow the plant
    assert out["iae_5_85"] == pytest.approx(altered, rel=1e-12)
    assert abs(altered - exact) > 1.0


def test_params_file_sets_the_nominal_model(cli_json, tmp_path):
    f = tmp_path / "rig.toml"
    f.write_text("[birotor]\ntheta = 0.022\ntau = 0.06\n")
    out = cli_json("birotor", "simulate", "--params", f, *SHORT)
    assert out["iae_5_85"] == pytest.approx(lib_iae(plant=TABLE2.replace(theta=0.022, tau=0.06)), rel=1e-12)


def test_divergence_is_reported_with_its_time(cli):
    # the lag reading leaves the sensor range at tau = 0.2 s (the delay reading oscillates, bounded);
    # a diverged run exits 3 (documented in the command's help), its JSON still on stdout
    rc, raw, _ = cli("birotor", "simulate", "--actuator", "lag", "--set", "tau=0.2", "--seed", "0", *SHORT, "--json")
    out = json.loads(raw)
    assert rc == 3 and out["exit_code"] == 3
    assert out["status"] == "diverged"
    assert 5.0 < out["t_diverged"] < 20.0  # measured: 9.888 s (seed 0), the first reading beyond 90 deg
    assert out["iae_5_85"] is None
    rc, text, _ = cli("birotor", "simulate", "--actuator", "lag", "--set", "tau=0.2", "--seed", "0", *SHORT)
    assert rc == 3 and "DIVERGED at t = 9.888 s" in text


def test_human_output_and_files(cli, tmp_path):
    trace, png = tmp_path / "t.csv", tmp_path / "p.png"
    rc, text, err = cli("birotor", "simulate", "--no-noise", *SHORT, "--save-trace", trace, "--plot", png)
    assert rc == 0, err
    assert "IAE 5-20 s (Eq. 24)" in text and "status              ok" in text
    df = read_trace_csv(trace)  # headers carry units: "alpha [deg]"
    assert df.attrs["units"]["alpha"] == "deg" and df.attrs["units"]["time"] == "s"
    assert {"ref", "y", "u", "u_applied", "alpha"} <= set(df.columns)
    assert len(df) == 1250  # 20 s / 16 ms
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_sweep_json_agrees_with_single_runs(cli_json):
    out = cli_json("birotor", "sweep", "--lambdas", "2,2.25", "--seeds", "2", *SHORT)
    assert out["lambdas"] == [2.0, 2.25] and out["seeds"] == 2 and out["metric"] == "iae_5_85"
    rows = out["rows"]
    assert [r["lambda"] for r in rows] == [2.0, 2.25]
    for r in rows:
        assert set(r) >= {"lambda", "mean", "std", "min", "max", "n", "n_diverged", "first_divergence_s"}
        vals = [lib_iae(seed=s, lam=r["lambda"]) for s in (0, 1)]
        assert r["mean"] == pytest.approx(np.mean(vals), rel=1e-12)
        assert r["std"] == pytest.approx(np.std(vals, ddof=1), rel=1e-9)
        assert r["n"] == 2 and r["n_diverged"] == 0
    assert out["best_lambda"] == min(rows, key=lambda r: r["mean"])["lambda"]


def test_robustness_json_has_the_fig16_cases(cli_json):
    out = cli_json("birotor", "robustness", "--seeds", "1", "--actuator", "lag", *SHORT)  # lag: diverges at x2.5
    names = [c["case"] for c in out["cases"]]
    assert names[0] == "nominal" and "theta +25%" in names and "static -25%" in names and names[-1] == "tau x2.5"
    assert len(names) == 10
    for c in out["cases"]:
        for ctrl in ("ctc", "pid-ff"):
            assert c[ctrl]["n"] == 1
    last = out["cases"][-1]
    assert last["factors"] == {"tau": 2.5}
    assert last["ctc"]["n_diverged"] == 1 and last["pid-ff"]["n_diverged"] == 0  # the paper's Fig. 16 claim
    nominal = out["cases"][0]["ctc"]["mean"]
    assert nominal == pytest.approx(lib_iae(seed=0, plant=TABLE2.replace(actuator="lag")), rel=1e-12)


BAD = [
    (["simulate", "--set", "foo=1"], ["foo", "theta", "t_control"]),
    (["simulate", "--set", "theta=-0.01"], ["theta=-0.01", "> 0"]),
    (["simulate", "--set", "theta=0"], ["theta=0", "> 0"]),
    (["simulate", "--set", "tau=-0.1"], ["tau=-0.1", ">= 0"]),
    (["simulate", "--set", "theta=nan"], ["theta", "nan", "finite"]),
    (["simulate", "--set", "d=inf"], ["d", "inf", "finite"]),
    (["simulate", "--set", "theta"], ["theta", "NAME=VALUE"]),
    (["simulate", "--set", "sigma=-1"], ["sigma=-1", ">= 0"]),
    (["simulate", "--set", "actuator=spring"], ["spring", "delay, lag, taylor"]),
    (["simulate", "--set", "oversample=0"], ["oversample", "0", ">= 1"]),
    (["simulate", "--set", "theta=0.03", "--set", "theta=0.04"], ["theta", "twice"]),
    (["simulate", "--duration", "0"], ["--duration", "0", "> 0"]),
    (["simulate", "--duration", "3"], ["--duration 3", "> 5"]),
    (["simulate", "--duration", "nan"], ["--duration", "nan", "finite"]),
    (["simulate", "--lambda", "-1"], ["--lambda", "-1", "> 0"]),
    (["simulate", "--controller", "lqr"], ["--controller", "lqr", "ctc"]),
    (["simulate", "--seed", "1", "--no-noise"], ["--no-noise", "--seed"]),
    (["simulate", "--params", "/nonexistent/rig.toml"], ["--params", "rig.toml", "no such file"]),
    (["sweep", "--lambdas", "1.75,two"], ["--lambdas", "two", "not a number"]),
    (["sweep", "--lambdas", "1.75,,2"], ["--lambdas", "1.75,,2", "comma-separated"]),
    (["sweep", "--lambdas", "2,-1"], ["--lambdas", "-1", "> 0"]),
    (["sweep", "--seeds", "0"], ["--seeds", "0", ">= 1"]),
    (["robustness", "--seeds", "0"], ["--seeds", "0", ">= 1"]),
    (["robustness", "--seeds", "x"], ["--seeds", "x", "whole number"]),
    (["robustness", "--factor", "1.5", "--seeds", "1"], ["factor=1.5", "< 1"]),
    (["robustness", "--backend", "cuda"], ["--backend", "cuda", "numba"]),
]


@pytest.mark.parametrize("argv,needles", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_input_is_one_line_and_exit_2(cli, argv, needles):
    rc, out, err = cli("birotor", *argv, "--duration", "20") if "--duration" not in argv else cli("birotor", *argv)
    assert rc == 2
    assert out == ""
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("looplab: error:"), err
    for n in needles:
        assert n in lines[0], (n, lines[0])


def test_unknown_name_lists_every_allowed_name(cli):
    _, _, err = cli("birotor", "simulate", "--set", "inertia=0.03")
    for name in (*PARAM_NAMES, "sigma", "oversample", "quantization", "alpha0", "t_control"):
        assert name in err


def test_entry_point_runs_as_a_program():
    exe = Path(sys.executable).with_name("looplab")
    assert exe.is_file(), f"{exe}: the console script is not installed (pip install -e .)"
    p = subprocess.run(
        [str(exe), "birotor", "simulate", "--no-noise", "--backend", "python", "--duration", "10", "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["status"] == "ok" and out["iae_5_85"] > 0
