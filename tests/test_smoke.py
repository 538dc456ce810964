"""The engine runs both backends to the same numbers."""

import numpy as np

from looplab.plants.birotor.setup import BirotorScenario, simulate


def test_backends_agree_with_noise_delay_and_saturation():
    s = BirotorScenario(duration=20.0, metric_window=(5.0, 20.0))
    a = simulate(s, seed=3, backend="python")
    b = simulate(s, seed=3, backend="numba")
    assert a.status == b.status == "ok"
    assert a.metrics["inputs"]["u"]["saturated_fraction"] > 0
    np.testing.assert_allclose(a["alpha"], b["alpha"], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(a.metrics["iae"], b.metrics["iae"], rtol=1e-9)
