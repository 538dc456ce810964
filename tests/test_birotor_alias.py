"""``looplab birotor simulate`` is a thin alias of ``looplab simulate birotor`` (issue 24,
item 1): its options become the registry's settings (``--lambda`` -> ``controller.lam``,
``--gains`` -> ``controller.kp``..., ``--no-noise`` -> ``scenario.sigma=0``) and the run is
the registry's ``Birotor.simulate``, so both commands print the same Eq. 24 and metrics.

Both commands run in this process (the ``cli_json`` fixture); the interpreted backend unless
a test names the compiled one (the two give the same bits: test_smc, test_rfpt)."""

from __future__ import annotations

import pytest

from looplab.plants.birotor import Birotor
from looplab.plants.birotor import setup as birotor_setup
from looplab.plants.birotor.presets import PID_FF_GAINS

PY = ("--backend", "python")
#: Eq. 24 of the CTC at Lambda 2.25 with noise seed 1 over the paper's 85 s (deg s): the case
#: docs/birotor.md quotes (38.995), computed on this machine; compared to a relative 1e-12
EQ24_CTC_SEED1 = 38.994543122842835


def _metrics_of_alias(out: dict) -> dict:
    """The birotor command's metrics under the generic command's names."""
    return {
        "iae": out["iae_5_85"],
        "ise": out["ise"],
        "itae": out["itae"],
        "max_abs_error": out["max_abs_error"],
        "iae_control": out["iae_control"],
        "saturated_fraction": out["saturated_fraction"],
        "total_variation": out["total_variation_u"],
        "status": out["status"],
    }


def _metrics_of_generic(out: dict) -> dict:
    y, u = out["outputs"]["alpha"], out["inputs"]["u"]
    return {
        "iae": out["iae"],
        "ise": y["ise"],
        "itae": y["itae"],
        "max_abs_error": y["max_abs_error"],
        "iae_control": y["iae_control"],
        "saturated_fraction": u["saturated_fraction"],
        "total_variation": u["total_variation"],
        "status": out["status"],
    }


def _both(cli_json, alias_argv, generic_argv, backend="python"):
    alias = cli_json("birotor", "simulate", *alias_argv, "--backend", backend)
    generic = cli_json("simulate", "birotor", *generic_argv, "--backend", backend)
    return alias, generic


@pytest.mark.parametrize("backend", ["python", "numba"])
def test_ctc_at_lambda_2_25_is_the_generic_commands_eq24(cli_json, backend):
    alias, generic = _both(
        cli_json,
        ["--controller", "ctc", "--lambda", "2.25"],
        ["--controller", "ctc", "--set", "controller.lam=2.25"],
        backend,
    )
    assert alias["iae_5_85"] == generic["iae"]  # one path, one machine: the same bits
    assert alias["iae_5_85"] == pytest.approx(EQ24_CTC_SEED1, rel=1e-12)
    assert _metrics_of_alias(alias) == _metrics_of_generic(generic)
    assert alias["step_metrics"]["y"] == generic["step_metrics"]["alpha"]
    assert alias["seed"] == generic["seed"] == 1 and alias["lambda"] == generic["settings"]["lam"] == 2.25


def test_pid_ff_table3_is_the_generic_commands_eq24(cli_json):
    alias, generic = _both(cli_json, ["--controller", "pid-ff"], ["--controller", "pid-ff"])
    assert alias["iae_5_85"] == generic["iae"]
    assert _metrics_of_alias(alias) == _metrics_of_generic(generic)
    # Table 3 as typed from the paper (K_P 5.33e-6 s/deg, K_I 1.50 1/s, K_D 0.37 s, T_D 0.0079 s, 8 ms)
    assert alias["pid_gains"] == {"kp": 5.33e-6, "ki": 1.50, "kd": 0.37, "td": 0.0079, "Ts": 0.008}
    assert {k: generic["settings"][k] for k in ("kp", "ki", "kd", "td", "Ts")} == alias["pid_gains"]


def test_pid_ff_named_gains_are_the_generic_controller_settings(cli_json):
    g = PID_FF_GAINS["tuned-box"]
    alias, generic = _both(
        cli_json,
        ["--controller", "pid-ff", "--gains", "tuned-box", "--duration", "20"],
        ["--controller", "pid-ff", "--set", "scenario.duration=20", "--set", "scenario.metric_window=5,20"]
        + [a for k in ("kp", "ki", "kd") for a in ("--set", f"controller.{k}={getattr(g, k)!r}")],
    )
    assert alias["metric_window"] == [5.0, 20.0] == generic["scenario"]["metric_window"]
    assert _metrics_of_alias(alias) == _metrics_of_generic(generic)


def test_no_noise_and_a_plant_change_are_the_generic_settings(cli_json):
    alias, generic = _both(
        cli_json,
        ["--no-noise", "--set", "theta=0.035", "--duration", "20"],
        ["--set", "scenario.sigma=0", "--seed", "0", "--set", "plant.theta=0.035"]
        + ["--set", "scenario.duration=20", "--set", "scenario.metric_window=5,20"],
    )
    assert alias["seed"] is None and alias["scenario"]["sigma"] == 0.0
    assert alias["plant_changes"] == {"theta": 0.035}
    assert _metrics_of_alias(alias) == _metrics_of_generic(generic)


def test_the_alias_runs_the_registrys_simulate_not_its_own(cli_json, monkeypatch, tmp_path):
    """The alias calls ``Birotor.simulate`` once, an initial angle included; the set-up's own
    run only for what the generic path lacks (``--params``: the registry's birotor keeps Table 2
    as the controller's model)."""
    calls = []
    real = Birotor.simulate
    monkeypatch.setattr(Birotor, "simulate", lambda self, *a, **k: calls.append("registry") or real(self, *a, **k))
    from looplab.cli import birotor as cli_birotor

    own = cli_birotor.run_scenario
    monkeypatch.setattr(cli_birotor, "run_scenario", lambda *a, **k: calls.append("own") or own(*a, **k))
    cli_json("birotor", "simulate", "--controller", "pid-ff", "--duration", "10", *PY)
    assert calls == ["registry"]
    calls.clear()
    out = cli_json("birotor", "simulate", "--set", "alpha0=5", "--duration", "10", *PY)
    assert calls == ["registry"] and out["scenario"]["alpha0"] == 5.0
    calls.clear()
    f = tmp_path / "rig.toml"
    f.write_text("[birotor]\ntheta = 0.022\n")
    cli_json("birotor", "simulate", "--params", f, "--duration", "10", *PY)
    assert calls == ["own"]
    assert birotor_setup.simulate is own  # the own path is the set-up's public simulate


def test_an_initial_angle_is_the_generic_scenarios_x0(cli_json):
    """``--set alpha0=5`` is ``--set scenario.x0.angle=5`` of the generic command, and it moves
    Eq. 24 (the run starts 5 deg off the reference); the other states are refused there, the
    own controllers starting at rest."""
    alias = cli_json("birotor", "simulate", "--set", "alpha0=5", *PY)
    generic = cli_json("simulate", "birotor", "--controller", "ctc", "--set", "scenario.x0.angle=5", *PY)
    rest = cli_json("simulate", "birotor", "--controller", "ctc", *PY)
    assert _metrics_of_alias(alias) == _metrics_of_generic(generic)
    assert abs(generic["iae"] - rest["iae"]) > 1.0


def test_a_state_other_than_the_angle_is_refused_under_the_own_controllers(cli):
    rc, out, err = cli("simulate", "birotor", "--controller", "ctc", "--set", "scenario.x0.a1=5", *PY)
    assert rc == 2 and out == ""
    line = err.strip()
    assert len(line.splitlines()) == 1 and "scenario.x0.a1=5" in line and "scenario.x0.angle" in line


def test_no_noise_with_a_sigma_is_one_line_exit_2(cli):
    rc, out, err = cli("birotor", "simulate", "--no-noise", "--set", "sigma=0.2", "--duration", "10", *PY)
    assert rc == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "--set sigma=0.2" in err and "--no-noise" in err
