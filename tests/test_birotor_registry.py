"""The birotor's controllers beyond the paper through the registry (``looplab simulate
birotor --controller smc|ctc-rfpt --set ...``, ``looplab.registry.simulate``), and the
named PID-FF gain sets of ``looplab birotor simulate --controller pid-ff --gains NAME``.

Interpreted backend throughout (no numba compile); test_smc/test_rfpt check the backends
give the same bits."""

from __future__ import annotations

import json

import pytest

from looplab import registry as R
from looplab.cli.main import main
from looplab.engine.result import read_trace_csv
from looplab.plants.birotor.pid_ff import TABLE3
from looplab.plants.birotor.presets import PID_FF_GAINS
from looplab.studies.birotor.fig15_pid_ff import overshoots
from looplab.studies.birotor_compare import contenders as C

PY = ["--backend", "python", "--json"]


def _run(argv, capsys) -> dict:
    assert main(argv + PY) == 0
    return json.loads(capsys.readouterr().out)


def test_smc_through_the_registry_is_the_birotor_command_bit_for_bit(capsys):
    reg = _run(
        ["simulate", "birotor", "--controller", "smc", "--set", "k=520", "--set", "w=193", "--set", "lam=2.53"]
        + ["--set", "tau=0.1", "--seed", "1"],
        capsys,
    )
    own = _run(
        ["birotor", "simulate", "--controller", "smc", "--k", "520", "--w", "193", "--lambda", "2.53"]
        + ["--set", "tau=0.1", "--seed", "1"],
        capsys,
    )
    assert reg["controller"] == "smc" and reg["status"] == "ok"
    assert reg["iae"] == own["iae_5_85"]
    assert reg["settings"] == {"lam": 2.53, "k": 520.0, "w": 193.0, "inverse_gain": "consistent"}
    api = R.simulate("birotor", "smc", seed=1, backend="python", k=520, w=193, lam=2.53, tau=0.1)
    assert api.metrics["iae"] == own["iae_5_85"]


def test_the_printed_eq23_reading_through_the_registry(capsys):
    argv = ["simulate", "birotor", "--controller", "smc", "--set", "k=520", "--set", "inverse_gain=printed"]
    reg = _run(argv + ["--seed", "1"], capsys)
    argv = ["birotor", "simulate", "--controller", "smc", "--k", "520", "--inverse-gain", "printed"]
    own = _run(argv + ["--seed", "1"], capsys)
    dflt = R.simulate("birotor", "smc", seed=1, backend="python", k=520)
    assert reg["iae"] == own["iae_5_85"] != dflt.metrics["iae"]


def test_ctc_rfpt_through_the_registry_is_the_birotor_command_bit_for_bit(capsys):
    reg = _run(
        ["simulate", "birotor", "--controller", "ctc-rfpt", "--set", "a_c=2.5e-8", "--set", "t_acc=0.175"]
        + ["--set", "lag=12", "--seed", "2"],
        capsys,
    )
    own = _run(
        ["birotor", "simulate", "--controller", "ctc-rfpt", "--rfpt-ac", "2.5e-8", "--rfpt-t-acc", "0.175"]
        + ["--rfpt-lag", "12", "--seed", "2"],
        capsys,
    )
    assert reg["status"] == "ok" and reg["iae"] == own["iae_5_85"]
    assert reg["settings"]["lag"] == 12 and own["controller_params"]["lag"] == 12


def test_a_registry_sweep_runs_the_same_loop(capsys):
    sw = _run(["sweep", "birotor", "--controller", "smc", "--vary", "k=520", "--seeds", "1"], capsys)
    one = R.simulate("birotor", "smc", seed=1, backend="python", k=520)
    assert sw["rows"][0]["iae_mean"] == one.metrics["iae"] and sw["rows"][0]["diverged"] == 0


def test_list_names_the_new_own_controllers(capsys):
    assert main(["list", "--json"]) == 0
    own = json.loads(capsys.readouterr().out)["plants"]["birotor"]["own_controllers"]
    assert {"ctc", "pid-ff", "smc", "ctc-rfpt"} <= set(own)


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["simulate", "birotor", "--controller", "smc", "--set", "k=-1"], "k=-1.0: must be a finite number > 0"),
        (["simulate", "birotor", "--controller", "smc", "--set", "w=abc"], "w='abc': must be a number"),
        (["simulate", "birotor", "--controller", "smc", "--set", "a_c=1"], "--set a_c: unknown setting"),
        (["simulate", "birotor", "--controller", "ctc-rfpt", "--set", "sigmoid=relu"], "allowed tanh, linear"),
        (["simulate", "birotor", "--controller", "ctc-rfpt", "--set", "lag=2.5"], "lag=2.5: a whole number"),
        (["simulate", "birotor", "--controller", "ctc-rfpt", "--set", "b_c=0.5"], "b_c=0.5: allowed +1 or -1"),
        (["simulate", "birotor", "--controller", "smcx"], "controller 'smcx': not registered"),
        (["simulate", "birotor", "--controller", "smc", "--set", "inverse_gain=x"], "allowed consistent, printed"),
        (["birotor", "simulate", "--controller", "pid-ff", "--gains", "nope"], "--gains 'nope': allowed table3"),
        (["birotor", "simulate", "--controller", "ctc", "--gains", "no-peaks"], "only for --controller pid-ff"),
    ],
)
def test_bad_names_and_values_are_one_line_and_exit_2(argv, needle, capsys):
    assert main(argv + ["--backend", "python"]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1


def test_the_default_gains_are_table3(capsys):
    short = ["--seed", "1", "--duration", "10"]
    dflt = _run(["birotor", "simulate", "--controller", "pid-ff"] + short, capsys)
    named = _run(["birotor", "simulate", "--controller", "pid-ff", "--gains", "table3"] + short, capsys)
    assert dflt["gains"] == "table3" and dflt["iae_5_85"] == named["iae_5_85"]
    assert dflt["pid_gains"] == {"kp": TABLE3.kp, "ki": TABLE3.ki, "kd": TABLE3.kd, "td": TABLE3.td, "Ts": TABLE3.Ts}


def test_the_tuned_sets_are_the_studys_presets(capsys):
    for name in ("tuned-nominal", "tuned-box"):
        argv = ["birotor", "simulate", "--controller", "pid-ff", "--gains", name, "--duration", "10"]
        out = _run(argv, capsys)
        want = C.PRESETS[f"pid-ff-{name}"]
        assert {k: out["pid_gains"][k] for k in want} == want
        assert (out["pid_gains"]["td"], out["pid_gains"]["Ts"]) == (TABLE3.td, TABLE3.Ts)
        assert out["gains"] == name


def test_no_peaks_has_no_overshoot_peaks(capsys, tmp_path):
    """The criterion that chose the set: the largest overshoot at the trajectory's steps
    <= 2 % of the step, noise free; Table 3 has peaks on the same run."""
    g = PID_FF_GAINS["no-peaks"]
    assert (g.kp, g.ki, g.kd) == (TABLE3.kp * 4.0, TABLE3.ki * 0.02, TABLE3.kd)
    worst = {}
    for name in ("no-peaks", "table3"):
        trace = tmp_path / f"{name}.csv"
        argv = ["birotor", "simulate", "--controller", "pid-ff", "--gains", name, "--no-noise"]
        _run(argv + ["--save-trace", str(trace)], capsys)
        df = read_trace_csv(trace).reset_index()  # headers carry units: "y [deg]"
        worst[name] = max(o["overshoot_rel"] for o in overshoots(df["time"].to_numpy(), df["y"].to_numpy()))
    assert worst["no-peaks"] <= 0.02 < worst["table3"]
