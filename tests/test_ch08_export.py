"""``looplab export micropython --plant flexible-arm --controller mpid --check``: the board
program's step (the controller frame around Eq. 10's kernel) in the real MicroPython issues the
engine's commands bit for bit, with the exact and the smoothed sign."""

from __future__ import annotations

import pytest

from looplab.deploy.export.micropython import unavailable_reason


@pytest.mark.skipif(unavailable_reason() is not None, reason=str(unavailable_reason()))
@pytest.mark.parametrize("sign", ["sign", "tanh"])
def test_mpid_program_steps_as_the_engine(tmp_path, sign):
    from looplab.deploy.export.generic import export_plant

    out = tmp_path / "code.py"
    payload, _ = export_plant(
        "flexible-arm",
        "mpid",
        {"controller.sign": sign, "controller.kvc": 3e5},
        "micropython",
        str(out),
        check=True,
        steps=100,
    )
    assert payload["check"]["steps"] == 100
    assert payload["check"]["max_rel_diff"] == 0.0
    assert payload["check"]["equal_to_engine"] and payload["check"]["engine_max_abs_diff"] == 0.0
    src = out.read_text()
    assert "def mpid_step(" in src and "import numpy" not in src
