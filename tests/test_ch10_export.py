"""``looplab export micropython --plant hydraulic-cylinder --controller hybrid-fuzzy-pid --check``:
the board program's step (the controller frame around the chapter-10 kernel, both fuzzy systems)
in the real MicroPython issues the engine's commands bit for bit."""

from __future__ import annotations

import pytest

from looplab.deploy.export.micropython import unavailable_reason


@pytest.mark.skipif(unavailable_reason() is not None, reason=str(unavailable_reason()))
def test_hybrid_fuzzy_pid_program_steps_as_the_engine(tmp_path):
    from looplab.deploy.export.generic import export_plant

    out = tmp_path / "code.py"
    payload, _ = export_plant(
        "hydraulic-cylinder", "hybrid-fuzzy-pid", {}, "micropython", str(out), check=True, steps=80
    )
    assert payload["check"]["steps"] == 80
    assert payload["check"]["max_rel_diff"] == 0.0
    assert payload["check"]["equal_to_engine"] and payload["check"]["engine_max_abs_diff"] == 0.0
    src = out.read_text()
    assert "def hfpid_step(" in src and "def fuzzy_eval(" in src and "import numpy" not in src
