"""Rig to microcontroller, end to end, as a user runs it (issue 4's round trip).

A rig with known parameters (not Table 2) is simulated; its ramp and step logs are
identified; the CTC is exported with the identified model; the exported program runs
in MicroPython and, over a pseudo-terminal, against the virtual rig (the true plant).
Each leg is checked against an independent figure: the true parameters, CPython's
step, and the simulator's Eq. 24.
"""

import json
import subprocess
import sys

import pytest

from looplab.cli.main import main
from looplab.deploy.export.micropython import unavailable_reason
from looplab.plants.birotor.model import TABLE2
from looplab.plants.birotor.params_io import load_params
from looplab.plants.birotor.setup import BirotorScenario, simulate

TRUE = {"theta": 0.0323, "d": 1.06e-6, "tau": 0.085}


def cli_json(capsys, *argv):
    rc = main([*argv, "--json"])
    out = capsys.readouterr().out
    assert rc == 0, out
    return json.loads(out)


@pytest.mark.skipif(unavailable_reason() is not None, reason=str(unavailable_reason()))
def test_simulate_identify_export_micropython_and_serial_rig(tmp_path, capsys):
    true_toml = tmp_path / "true.toml"
    true_toml.write_text("[birotor]\n" + "".join(f"{k} = {v!r}\n" for k, v in TRUE.items()))
    ramp, steps = tmp_path / "ramp.csv", tmp_path / "steps.csv"
    static, rig = tmp_path / "static.toml", tmp_path / "rig.toml"
    cli_json(capsys, "identify", "synthetic", "ramp", "-o", str(ramp), "--params", str(true_toml), "--seed", "1")
    cli_json(capsys, "identify", "synthetic", "steps", "-o", str(steps), "--params", str(true_toml), "--seed", "2")
    cli_json(capsys, "identify", "static", str(ramp), "-o", str(static))
    cli_json(capsys, "identify", "dynamic", str(steps), "--static", str(static), "--fit", "theta,d,tau", "-o", str(rig))
    ident = load_params(rig)
    # Theta and tau are what the closed loop is sensitive to; the weakly damped arm
    # lets d absorb the static curve's error (docs/rig.md), so d is not asserted.
    assert ident.theta == pytest.approx(TRUE["theta"], rel=0.02)
    assert ident.tau == pytest.approx(TRUE["tau"], rel=0.10)
    assert ident.theta != TABLE2.theta

    code = tmp_path / "code.py"
    rep = cli_json(
        capsys,
        "export",
        "micropython",
        "--controller",
        "ctc",
        "--lambda",
        "2.25",
        "--params",
        str(rig),
        "-o",
        str(code),
        "--check",
        "--check-plant",
        str(true_toml),
    )
    chk = rep["check"]
    assert chk["micropython_steps"] > 4000
    assert chk["micropython_max_rel_diff"] <= 1e-9  # the board's arithmetic is the simulator's
    assert chk["iae_board_float64"] == pytest.approx(chk["iae_simulator"], rel=1e-9)
    assert chk["iae_board_float30"] == pytest.approx(chk["iae_simulator"], rel=5e-4)
    # control with the identified model is as good as with the exact one
    assert chk["iae_simulator"] == pytest.approx(chk["iae_exact_model"], rel=0.05)

    # the same controller over a serial link against the virtual rig (true plant)
    serve = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "looplab",
            "hil",
            "serve",
            "--params",
            str(true_toml),
            "--seed",
            "1",
            "--no-realtime",
            "--once",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        port = serve.stdout.readline().strip()
        assert port.startswith("/dev/"), serve.stderr.read()
        hil = cli_json(
            capsys,
            "hil",
            "run",
            "--port",
            port,
            "--controller",
            "ctc",
            "--lambda",
            "2.25",
            "--params",
            str(rig),
            "--save",
            "--store",
            str(tmp_path / "store"),
        )
    finally:
        try:
            serve.wait(timeout=30)
        except subprocess.TimeoutExpired:
            serve.kill()
    assert hil["status"] == "ok" and hil["metrics"]["coverage"] == 1.0
    true_plant = TABLE2.replace(**TRUE)
    sim = simulate(BirotorScenario(plant=true_plant, model=ident, lam=2.25), seed=1)
    # lock-step HIL runs the same kernels with the same noise seed: the same run
    assert hil["iae"] == pytest.approx(sim.metrics["iae"], rel=1e-9)
    assert hil["iae"] == pytest.approx(chk["iae_simulator"], rel=1e-9)
    listed = cli_json(capsys, "runs", "list", "--store", str(tmp_path / "store"))
    assert hil["run_id"] in json.dumps(listed)
