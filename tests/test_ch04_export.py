"""``looplab export micropython --plant srm --controller fpid``: the program's step (the engine's
controller frame around the FPID kernel) in the real MicroPython issues the general engine's
commands bit for bit (as the CTC's board program does)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from looplab.deploy.export.micropython import unavailable_reason


@pytest.mark.skipif(unavailable_reason() is not None, reason=str(unavailable_reason()))
def test_fpid_program_steps_as_the_simulator_in_micropython(tmp_path):
    from looplab.deploy.export.generic import export_plant

    out = tmp_path / "code.py"
    payload, _text = export_plant(
        "srm", "fpid", {"mf": "gauss", "tables": "liu"}, "micropython", str(out), check=True, steps=200
    )
    assert payload["check"]["steps"] == 200
    assert payload["check"]["max_rel_diff"] == 0.0  # the same doubles, the same operations
    # the engine's applied commands of the simulated run, bit for bit: one frame for both
    assert payload["check"]["equal_to_engine"] and payload["check"]["engine_max_abs_diff"] == 0.0
    src = out.read_text()
    assert "def fuzzy_eval(" in src and "def fpid_step(" in src and "import numpy" not in src
    assert "def controller_frame(" in src and "def held_setpoint_ref(" in src


def test_cli_export_plant_and_bad_controller(tmp_path):
    out = tmp_path / "code.py"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "looplab",
            "export",
            "micropython",
            "--plant",
            "srm",
            "--controller",
            "fpid",
            "-o",
            str(out),
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert "fpid on srm" in r.stdout and out.is_file()
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "looplab",
            "export",
            "micropython",
            "--controller",
            "fpid",
            "-o",
            str(tmp_path / "x.py"),
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "--plant" in r.stderr
