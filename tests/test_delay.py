"""The dead-time line is exact, also for delays that are not whole periods or inner steps.

An integrator plant dx/dt = u integrates the delayed zero-order-held command exactly with
any integrator (the input is constant on every piece the engine integrates), so x(t) must
equal the analytic integral of the staircase u(t - tau) to rounding. A command applied
a fraction of an inner step too early or too late would change x by (u_k - u_{k-1}) times
that fraction, which a random staircase makes visible.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.core.kernel import kernel
from looplab.engine.mimo import simulate_system
from looplab.engine.references import steps
from looplab.engine.system import Run, SystemController, SystemPlant

TS = 0.016
N = 200


@kernel
def integrator_deriv(x, uc, w, p, dx):
    dx[0] = uc[0]


@kernel
def integrator_output(x, uc, p, y):
    y[0] = x[0]


@kernel
def sequence_step(s, p, frame, u):
    """Plays back the command sequence ``p`` (one value per period)."""
    k = int(s[0])
    s[0] += 1.0
    u[0] = p[k] if k < p.shape[0] else 0.0


def staircase_integral(t, u, tau, Ts):
    """Integral over [0, t] of the ZOH staircase u held from k Ts, delayed by tau."""
    out = np.zeros_like(t)
    cum = np.concatenate([[0.0], np.cumsum(u) * Ts])
    for i, ti in enumerate(t):
        s = ti - tau
        if s <= 0:
            continue
        m = min(int(math.floor(s / Ts + 1e-9)), len(u) - 1)
        out[i] = cum[m] + (s - m * Ts) * u[m]
    return out


def staircase_at(t, u, tau, Ts):
    m = np.floor((t - tau) / Ts + 1e-9).astype(int)
    return np.where(m < 0, 0.0, u[np.clip(m, 0, len(u) - 1)])


@pytest.mark.parametrize("backend", ["python", "numba"])
@pytest.mark.parametrize("tau", [0.0, 0.006, 0.06, 0.1, 0.2])
@pytest.mark.parametrize("substeps,integrator", [(3, "euler"), (4, "rk4")])
def test_integrator_sees_the_exactly_delayed_command(tau, substeps, integrator, backend):
    rng = np.random.default_rng(7)
    u = rng.uniform(-1.0, 1.0, N)
    plant = SystemPlant(
        integrator_deriv,
        integrator_output,
        np.zeros(1),
        np.zeros(1),
        states=("x",),
        inputs=("u",),
        outputs=("y",),
        channels=((0, tau),),
    )
    ctrl = SystemController(sequence_step, u, np.zeros(1), TS)
    run = Run(duration=N * TS, substeps=substeps, integrator=integrator)
    r = simulate_system(plant, ctrl, steps(plant.outputs, {}), run, seed=None, backend=backend)
    t = r.time
    np.testing.assert_allclose(r["u"], u)  # nothing saturates
    np.testing.assert_allclose(r["u_applied"], staircase_at(t, u, tau, TS), rtol=0, atol=1e-15)
    np.testing.assert_allclose(r["x"], staircase_integral(t, u, tau, TS), rtol=0, atol=1e-12)


def test_a_wrong_delay_is_detected():
    # the comparison above is sharp: 1 ms of delay error (1/16 period) is 1e9 x its tolerance
    rng = np.random.default_rng(7)
    u = rng.uniform(-1.0, 1.0, N)
    t = np.arange(N) * TS
    exact = staircase_integral(t, u, 0.06, TS)
    off = staircase_integral(t, u, 0.06 + TS / 16, TS)
    assert np.max(np.abs(exact - off)) > 1e-4
