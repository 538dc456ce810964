"""``looplab export micropython --plant pam-arm --controller dnn-pid --check``: the board
program's step (the controller frame around the DNN-PID kernel) in the real MicroPython issues
the engine's commands bit for bit, learning on (the weights move every period)."""

from __future__ import annotations

import pytest

from looplab.deploy.export.micropython import unavailable_reason


@pytest.mark.skipif(unavailable_reason() is not None, reason=str(unavailable_reason()))
@pytest.mark.parametrize("activation", ["hyp", "sig"])
def test_dnn_pid_program_steps_as_the_engine(tmp_path, activation):
    from looplab.deploy.export.generic import export_plant

    out = tmp_path / "code.py"
    settings = {"controller.activation": activation, "controller.jacobian": "ratio"}
    payload, _ = export_plant("pam-arm", "dnn-pid", settings, "micropython", str(out), check=True, steps=120)
    assert payload["check"]["steps"] == 120
    assert payload["check"]["max_rel_diff"] == 0.0
    assert payload["check"]["equal_to_engine"] and payload["check"]["engine_max_abs_diff"] == 0.0
    src = out.read_text()
    assert "def dnn_pid_step(" in src and "def bipolar_sigmoid(" in src and "import numpy" not in src


def test_the_board_program_learns():
    """The exported step moves the weights (so the check above compares a learning controller)."""
    import numpy as np

    from looplab import registry as R
    from looplab.controllers import dnn_pid as D

    res = R.simulate("pam-arm", "dnn-pid", backend="python", **{"scenario.duration": 0.5})
    u = np.asarray(res.signals["u"])
    fixed = R.simulate(
        "pam-arm", "dnn-pid", backend="python", **{"scenario.duration": 0.5, "controller.learning": False}
    )
    assert not np.array_equal(u, np.asarray(fixed.signals["u"]))
    assert D.DNNPIDParams().learning
