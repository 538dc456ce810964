"""The general loop's integrators (:mod:`looplab.engine.integrators`) against scipy and
exact solutions: the LU kernels, ROS2's order on a stiff problem, and the W-method (a
Jacobian kept over steps) keeping order 2."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from looplab.core.kernel import bound, kernel
from looplab.engine import integrators as I
from looplab.engine.mimo import simulate_system
from looplab.engine.references import steps
from looplab.engine.system import Run
from looplab.controllers.multiloop_pid import MultiLoopPID, multiloop_pid
from looplab.plants.function import from_function


def test_lu_kernels_agree_with_numpy():
    rng = np.random.default_rng(3)
    for n in (1, 2, 5, 9):
        a = rng.standard_normal((n, n)) + n * np.eye(n) * (rng.random() < 0.5)
        b = rng.standard_normal(n)
        m, piv, z = a.copy(), np.zeros(n, dtype=np.int64), b.copy()
        I.lu_factor(m, piv)
        I.lu_apply(m, piv, z)
        np.testing.assert_allclose(z, np.linalg.solve(a, b), rtol=1e-10, atol=1e-12)


@kernel
def robertson(x, uc, w, p, dx):
    """Robertson's stiff chemical kinetics (Hairer and Wanner, Solving ODEs II)."""
    dx[0] = -0.04 * x[0] + 1e4 * x[1] * x[2]
    dx[1] = 0.04 * x[0] - 1e4 * x[1] * x[2] - 3e7 * x[1] * x[1]
    dx[2] = 3e7 * x[1] * x[1]


@kernel
def van_der_pol(x, uc, w, p, dx):
    """Van der Pol's oscillator with mu = 1: smooth, its Jacobian changes along the orbit."""
    dx[0] = x[1]
    dx[1] = (1.0 - x[0] * x[0]) * x[1] - x[0]


def _ros(deriv, x0, h, t_end, every=1, backend="python"):
    step = bound(I.rosenbrock_lanes, backend, deriv=deriv)
    n = len(x0)
    x = np.array([x0], dtype=float)
    ws, jac, piv = np.zeros((6, 1, n)), np.zeros((1, n + 1, n)), np.zeros((1, n + 2), dtype=np.int64)
    piv[0, n] = every
    live = np.ones(1, dtype=np.bool_)
    for _ in range(int(round(t_end / h))):
        step(x, np.zeros((1, 1)), np.zeros((1, 0)), np.zeros((1, 1)), h, live, ws, jac, piv)
    return x[0]


def test_rosenbrock_on_a_stiff_problem_against_radau_with_second_order_convergence():
    def f(t, x):
        return [-0.04 * x[0] + 1e4 * x[1] * x[2], 0.04 * x[0] - 1e4 * x[1] * x[2] - 3e7 * x[1] ** 2, 3e7 * x[1] ** 2]

    ref = solve_ivp(f, (0, 2.0), [1, 0, 0], method="Radau", rtol=1e-12, atol=1e-14).y[:, -1]
    errs = [np.max(np.abs(_ros(robertson, [1, 0, 0], h, 2.0) - ref)) for h in (0.001, 0.0005, 0.00025)]
    assert errs[0] < 1e-8
    assert 3.0 < errs[0] / errs[1] < 5.0 and 3.0 < errs[1] / errs[2] < 5.0  # order 2
    assert np.array_equal(_ros(robertson, [1, 0, 0], 0.001, 0.2), _ros(robertson, [1, 0, 0], 0.001, 0.2, 1, "numba"))


def test_a_kept_jacobian_keeps_order_two_the_w_method():
    """ROS2 with the Jacobian of the first state only (never renewed) still converges at
    order 2 (Verwer et al. 1999): the error falls by 4 per halving of the step. A wrong
    stage weight would leave order 1 here, where the exact Jacobian could hide it."""

    def f(t, x):
        return [x[1], (1 - x[0] ** 2) * x[1] - x[0]]

    ref = solve_ivp(f, (0, 2.0), [2.0, 0.0], method="DOP853", rtol=1e-13, atol=1e-13).y[:, -1]
    never = 10**9
    errs = [np.max(np.abs(_ros(van_der_pol, [2.0, 0.0], h, 2.0, never) - ref)) for h in (0.02, 0.01, 0.005)]
    assert 3.5 < errs[0] / errs[1] < 4.5 and 3.5 < errs[1] / errs[2] < 4.5, errs
    fresh = np.max(np.abs(_ros(van_der_pol, [2.0, 0.0], 0.01, 2.0) - ref))
    assert fresh != errs[1]  # the kept Jacobian is really kept


def test_stiff_robertson_with_a_jacobian_kept_over_ten_steps():
    def f(t, x):
        return [-0.04 * x[0] + 1e4 * x[1] * x[2], 0.04 * x[0] - 1e4 * x[1] * x[2] - 3e7 * x[1] ** 2, 3e7 * x[1] ** 2]

    ref = solve_ivp(f, (0, 2.0), [1, 0, 0], method="Radau", rtol=1e-12, atol=1e-14).y[:, -1]
    x10 = _ros(robertson, [1, 0, 0], 0.0005, 2.0, every=10)
    assert np.max(np.abs(x10 - ref)) < 1e-7
    assert np.array_equal(x10, _ros(robertson, [1, 0, 0], 0.0005, 2.0, 10, "numba"))


def two_lags(x, u, fast=2000.0, slow=1.0):
    """A stiff plant: a fast lag (time constant 0.5 ms) feeding a slow one (1 s)."""
    return fast * (u[0] - x[0]), slow * (x[0] - x[1])


def _stiff_loop(every, backend="python", delay=0.0):
    """``two_lags`` under PI; an input dead time that is not a whole number of inner
    steps splits them (a new ``dt``, so new factors)."""
    plant = from_function(two_lags, ["xf", "xs"], ["u"], ["xs"], input_delay=[delay])
    gains = MultiLoopPID(kp=2.0, ki=1.0)
    ctrl = multiloop_pid(gains, 0.05, plant.outputs, plant.inputs, plant.u_min, plant.u_max)
    run = Run(duration=5.0, substeps=4, integrator="rosenbrock", jacobian_every=every)
    return simulate_system(plant, ctrl, steps(plant.outputs, {"xs": 1.0}), run, backend=backend)


@pytest.mark.parametrize("delay", [0.0, 0.0375])
def test_kept_jacobian_in_the_loop_matches_a_fresh_one(delay):
    fresh = _stiff_loop(1, delay=delay)
    kept = _stiff_loop(8, delay=delay)
    assert fresh.status == kept.status == "ok"
    np.testing.assert_allclose(kept["xs"], fresh["xs"], atol=2e-5)
    assert not np.array_equal(kept["xs"], fresh["xs"])
    if delay:
        assert np.array_equal(kept["xs"], _stiff_loop(8, "numba", delay)["xs"])
