"""The rig workflow on a plant the package does not know: the DC motor of docs/rig.md
(``tests/plugins/dc_motor.py``, registered as a plugin): synthetic logs, identify, robust
tuning, export, the board step in MicroPython equal to the engine's, HIL over a pty.

Each step is checked against something independent of the step itself: the identified
parameters against the ones the log was made with, the tuner's objective against plain
runs of ``PlantModel.simulate`` (a brute-force scan for the minimum), the board program's
commands against the engine's own run, the HIL traces against the engine's run of the same
records."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from looplab import registry as R
from looplab.deploy.export.generic import export_plant
from looplab.deploy.export.micropython import unavailable_reason
from looplab.deploy.hil.case import case_for
from looplab.deploy.hil.host import HostCore, run_serial
from looplab.engine.mimo import simulate_system
from looplab.engine.system import Sensors
from looplab.identification.fit import fit_parameters, read_log, synthetic_log, write_log
from looplab.tuning.robust import DIVERGED_PENALTY, tune_plant

PLUGIN = str(Path(__file__).parent / "plugins" / "dc_motor.py")
#: the motor the synthetic log comes from (the nominal one has K = 0.05, R = 1.0)
TRUE = {"K": 0.045, "R": 1.3}
SHORT = {"duration": 0.3, "sigma": 0.05}  # the tuning runs: the step response, with noise


@pytest.fixture(scope="module")
def motor():
    R.load_plugins(PLUGIN)
    return R.plant("dc-motor")


def _prbs(n, seed=0):
    """A voltage that switches between -6 V and +6 V every 10 periods, from rest."""
    u = np.repeat(np.random.default_rng(seed).choice([-6.0, 6.0], n // 10 + 1), 10)[:n]
    u[:5] = 0.0
    return u


def test_identify_recovers_the_motor_a_log_came_from(motor, tmp_path, capsys):
    true = motor.Params(**TRUE)
    log = synthetic_log(motor.system(true), 0.01, _prbs(60), substeps=2)
    path = write_log(tmp_path / "steps.csv", log)
    back = read_log(path, motor.system(motor.Params()))
    np.testing.assert_array_equal(back.outputs, log.outputs)  # repr: the doubles round-trip
    from looplab.cli.main import main

    rc = main(["identify", "fit", str(path), "--plugin", PLUGIN, "--plant", "dc-motor", "--fit", "K,R",
               "--substeps", "2", "--json"])  # fmt: skip
    fit = json.loads(capsys.readouterr().out)
    assert rc == 0 and fit["plant"] == "dc-motor" and fit["periods"] == 60
    for name, v in TRUE.items():
        assert fit["values"][name] == pytest.approx(v, rel=1e-6), name
    assert fit["rmse"]["omega"] < 1e-6 * np.std(log.outputs)
    # a noisy log (0.2 rad/s per reading) still lands near the truth
    noisy = synthetic_log(motor.system(true), 0.01, _prbs(60), sensors=Sensors(sigma=0.2), seed=3, substeps=2)
    fit = fit_parameters(motor, noisy, ("K", "R"), substeps=2)
    for name, v in TRUE.items():
        assert fit.values[name] == pytest.approx(v, rel=0.02), name
    with pytest.raises(ValueError, match="'Q' is not a parameter of dc-motor"):
        fit_parameters(motor, back, ("Q",))


def _objective(motor, kp, cases, seeds):
    """The mean IAE over the cases and seeds from plain single runs (not the tuner's batch)."""
    cm = R.controller("pi", motor)
    p, c, s = R.split_settings(dict(SHORT, kp=str(kp)), motor, cm, motor.scenario())
    per_case = []
    for _, factors in cases:
        pc = motor.Params(**{n: getattr(p, n) * f for n, f in factors.items()})
        runs = [motor.simulate(pc, cm, c, s, seed=k, backend="python").metrics for k in seeds]
        per_case.append(np.mean([m["iae"] if m["status"] == "ok" else DIVERGED_PENALTY for m in runs]))
    return float(np.mean(per_case))


def test_robust_tuning_over_the_motors_named_parameters(motor):
    out = tune_plant(
        "dc-motor", "pi", gains=("kp",), bounds=(0.05, 1.5), vary=("R",), uncertainty=0.25, seeds=1,
        kind="axes", settings=SHORT, backend="python", maxfev=16,
    )  # fmt: skip
    cases = [(c["case"], c["factors"]) for c in out["set"]["cases"]]
    assert [n for n, _ in cases] == ["nominal", "R +25%", "R -25%"]
    kp = out["gains"]["kp"]
    assert out["value"] == pytest.approx(_objective(motor, kp, cases, [0]), rel=1e-12)
    assert out["value"] <= out["reference"]["value"]  # not worse than the plant's own kp = 0.4
    scan = [_objective(motor, x, cases, [0]) for x in np.linspace(0.05, 1.5, 8)]
    assert out["value"] <= min(scan) + 1e-9


def test_export_runs_the_engines_step_in_micropython(motor, tmp_path):
    why = unavailable_reason()
    if why:
        pytest.skip(why)
    payload, text = export_plant(
        "dc-motor", "pi", {"kp": "0.43", "ki": "5.0"}, "micropython", str(tmp_path / "main.py"), check=True, steps=120
    )
    c = payload["check"]
    assert c["steps"] == 120 and c["equal_to_engine"] and c["max_rel_diff"] == 0.0
    assert "reproduced bit for bit" in text
    cm = R.controller("pi", motor)
    ctrl = motor.records(motor.Params(), cm, *R.split_settings({}, motor, cm, motor.scenario())[1:])[1]
    assert f"def {ctrl.step.__name__}(" in (tmp_path / "main.py").read_text()  # the engine's kernel


def test_an_unexportable_controller_is_one_line(motor, tmp_path, capsys):
    """The adaptive PID's kernel reshapes numpy arrays: no board has that; the CLI says so in
    one line and writes nothing."""
    from looplab.cli.main import main

    out = tmp_path / "x.py"
    rc = main(["export", "micropython", "--plugin", PLUGIN, "--plant", "dc-motor", "--controller", "adaptive-pid",
               "-o", str(out)])  # fmt: skip
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "adaptive-pid on dc-motor: not exportable" in err
    assert ".reshape" in err and not out.exists()


def test_hil_over_a_pty_equals_the_engine(motor, tmp_path, capsys):
    """``looplab hil serve --plant dc-motor`` (lock-step) against the host of the same
    records: every trace of the engine's run of those records, bit for bit; ``looplab
    compare`` of the two stored runs finds no difference."""
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    args = ["--plugin", PLUGIN, "--plant", "dc-motor", "--set", "sigma=0.05", "--seed", "3"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "looplab", "hil", "serve", "--no-realtime", "--once", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        env=env,
    )
    try:
        port = proc.stdout.readline().strip()
        assert port.startswith("/dev/"), port
        from looplab.deploy.hil.transport import SerialTransport

        case = case_for(motor, "pi", {"sigma": "0.05"})
        tr = SerialTransport(port)
        res = run_serial(HostCore(case), tr)
        tr.close()
        assert proc.wait(timeout=30) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
    nat = simulate_system(*case.records, seed=3, backend="python")
    assert res.status == "ok" and nat.status == "ok" and res.meta["lockstep"]
    for ours, theirs in (("y", "omega"), ("y_meas", "omega_meas"), ("u", "V"), ("ref", "omega_ref")):
        np.testing.assert_array_equal(res[ours], nat[theirs], err_msg=ours)
    assert res.metrics["iae"] == pytest.approx(nat.metrics["iae"], rel=1e-12)
    assert res.meta["scenario"]["plant"] == "dc-motor" and res.meta["parameters"]["R"] == 1.0
    from looplab.cli.main import main
    from looplab.store import save_result

    a, b = save_result(res, kind="hil", store=tmp_path), save_result(nat, store=tmp_path)
    rc = main(["compare", a, b, "--store", str(tmp_path), "--window", "0,1.5", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["rms_angle_difference"] == 0.0 and out["iae_difference"] == 0.0
    assert out["a"]["iae_trace"] == pytest.approx(nat.metrics["iae"], rel=1e-12)
