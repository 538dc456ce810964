"""Chapter 5's platform in the registry (``stewart``: ideal force legs as an engine kernel):
the kernel against the numpy model (itself held to Pinocchio and the energy balance in
tests/test_ch05_dynamics.py), and a short run through the registry, interpreted."""

from __future__ import annotations

import numpy as np
import pytest

from looplab.plants.stewart import Dynamics, StewartParams, heave_lengths
from looplab.plants.stewart.engine_plant import force_leg_deriv, force_leg_output, pack
from looplab.plants.stewart.kinematics import rates_from_twist


@pytest.mark.parametrize("seed", [1, 2])
def test_kernel_equals_the_numpy_dynamics(seed):
    p = StewartParams()
    d = Dynamics(p)
    rng = np.random.default_rng(seed)
    q = rng.uniform(-0.1, 0.1, 6)
    nu = rng.uniform(-0.5, 0.5, 6)
    F = rng.uniform(4000.0, 7000.0, 6)
    dx = np.zeros(12)
    force_leg_deriv(np.concatenate([q, nu]), F, np.zeros(0), pack(p), dx)
    ref = np.concatenate([rates_from_twist(q, nu), d.accel(q, nu, F)])
    np.testing.assert_allclose(dx, ref, rtol=1e-12, atol=1e-12)
    y = np.zeros(6)
    force_leg_output(np.concatenate([q, nu]), F, pack(p), y)
    np.testing.assert_allclose(y, d.geo.lengths(q), rtol=1e-14)


def test_heave_lengths_are_the_inverse_kinematics_of_a_heave():
    g = Dynamics().geo
    np.testing.assert_allclose(heave_lengths(0.02), g.lengths(np.array([0, 0, 0.02, 0, 0, 0])), rtol=1e-14)


def test_registry_runs_the_generic_pid_on_the_legs():
    from looplab.registry import simulate

    res = simulate("stewart", "pid", backend="python", **{"scenario.duration": 0.05})
    assert res.metrics["status"] == "ok"
    legs = np.asarray(res.signals["l1"])
    # the legs start pushing nothing: the platform drops, the PID catches it
    assert legs.min() < 1.83 - 2e-4 and np.all(np.isfinite(legs))


def test_bad_parameter_is_refused_by_the_registry():
    from looplab.registry import plant

    with pytest.raises(ValueError, match="R_u"):
        plant("stewart").params(R_u=-1.0)
