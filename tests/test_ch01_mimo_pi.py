"""controllers.mimo_pi: the kernel against the law written out in numpy (saturation and
back-calculation included), and through the registry on the Wood-Berry column."""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.controllers.mimo_pi import MimoPI, constant_command, mimo_pi, mimo_pi_step
from looplab.engine.frame import F_R, F_Y


def test_kernel_is_the_law_with_saturation_and_back_calculation():
    rng = np.random.default_rng(5)
    kp = rng.normal(size=(2, 3))
    ki = rng.normal(size=(2, 3))
    g = MimoPI(kp, ki, [0.5, -0.2], [-1.0, -1.0], [1.0, 1.0], [0.3, math.inf])
    Ts = 0.1
    c = mimo_pi(g, Ts, ("a", "b", "c"), ("u", "v"))
    s = c.state0.copy()
    I = np.zeros(2)
    aw = np.array([1 - math.exp(-Ts / 0.3), 0.0])
    for _ in range(30):
        frame = np.zeros((5, 3))
        frame[F_Y] = rng.normal(size=3)
        frame[F_R] = rng.normal(size=3)
        u = np.zeros(2)
        mimo_pi_step(s, c.params, frame, u)
        e = frame[F_R] - frame[F_Y]
        v = g.u0 + kp @ e + I
        uu = np.clip(v, -1.0, 1.0)
        I = I + Ts * (ki @ e) + aw * (uu - v)
        np.testing.assert_allclose(u, uu, atol=1e-12)
        np.testing.assert_allclose(s, I, atol=1e-12)


def test_constant_command_and_bad_shapes():
    c = constant_command([1.0, 2.0], 4, 0.5)
    u = np.zeros(2)
    mimo_pi_step(c.state0.copy(), c.params, np.ones((5, 4)), u)
    assert u.tolist() == [1.0, 2.0]
    with pytest.raises(ValueError, match="same shape"):
        MimoPI(np.ones((2, 2)), np.ones((2, 3)), 0, -1, 1, 1)
    with pytest.raises(ValueError, match="tracking"):
        MimoPI(np.ones((1, 1)), np.ones((1, 1)), 0, -1, 1, 0.0)


def test_mimo_pi_controller_model_on_wood_berry_reaches_the_set_point():
    # the registered class (the registry finds the module by its @register_controller);
    # diagonal BLT PI as matrices
    from looplab.controllers.mimo_pi import MimoPIController, MimoPIParams
    from looplab.engine.mimo import simulate_system
    from looplab.engine.references import steps
    from looplab.engine.system import Run
    from looplab.plants.wood_berry import wood_berry

    plant = wood_berry()
    prm = MimoPIParams(kp=(0.375, 0.0, 0.0, -0.075), ki=(0.375 / 8.29, 0.0, 0.0, -0.075 / 23.6))
    ctrl = MimoPIController().build(prm, plant, 1.0)
    r = simulate_system(
        plant, ctrl, steps(plant.outputs, {"xD": 1.0}), Run(duration=300.0, substeps=5), backend="python"
    )
    assert r.status == "ok"
    assert r.signals["xD"][-1] == pytest.approx(1.0, abs=1e-2)
    assert r.signals["xB"][-1] == pytest.approx(0.0, abs=1e-2)
