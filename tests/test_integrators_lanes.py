"""The integrator kernels on several lanes, against closed forms.

* a discrete plant's sample is its map applied once per lane: ``x_k = A^k x_0`` here;
* RK4 on ``x' = lambda x`` is the Taylor polynomial of ``e^{lambda dt}`` to degree 4, per
  live lane; a stopped lane keeps its state even when the scratch holds its old slopes;
  explicit Euler is ``1 + lambda dt``; the explicit pair in one kernel (``explicit_lanes``)
  is each of them by its ``method``, bit for bit;
* ROS2 with gamma = 1 + 1/sqrt(2) is L-stable (Verwer et al. 1999): its stability function
  ``R(z) = (1 + (1 - 2 g) z + (g^2 - 2 g + 1/2) z^2) / (1 - g z)^2`` has ``g^2 - 2 g + 1/2 = 0``,
  so a stiff mode is damped to ~ (1 - 2 g) / (g^2 z) in one step; a kept Jacobian
  (``jacobian_every``) is renewed every that many steps (nx + 1 slope evaluations each);
* the LU kernels on the pattern of a plant's Jacobian solve as numpy does, an entry of -1
  included; a singular matrix gives no plausible number.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.core.kernel import kernel
from looplab.engine import integrators as I

G = 1.0 + 1.0 / math.sqrt(2.0)


@kernel
def linear_map(x, uc, w, p, dx):
    """x+ = [[0.5, 0.2], [-0.1, 0.9]] x + [u, 0]."""
    dx[0] = 0.5 * x[0] + 0.2 * x[1] + uc[0]
    dx[1] = -0.1 * x[0] + 0.9 * x[1]


@kernel
def decay(x, uc, w, p, dx):
    """x_i' = -p[0] (x_i - p[1]); p[2] counts the slope evaluations."""
    p[2] += 1.0
    for i in range(x.shape[0]):
        dx[i] = -p[0] * (x[i] - p[1])


def _args(nl, nx, jevery=1, groups=None):
    ws, jac, piv = I.integrator_scratch_grouped(nl, nx, jevery, np.zeros(0, np.int64) if groups is None else groups)
    return ws, jac, piv


def test_discrete_lanes_apply_the_map_once_per_sample():
    A = np.array([[0.5, 0.2], [-0.1, 0.9]])
    x0 = np.array([[1.0, -2.0], [0.5, 3.0], [-1.0, 1.0]])  # 3 lanes of 2 states
    x = x0.copy()
    live = np.array([True, True, False])
    uc, w, pp = np.zeros((3, 1)), np.zeros((3, 1)), np.zeros((3, 1))
    ws, jac, piv = _args(3, 2)
    for _ in range(5):
        I.discrete_lanes(linear_map, x, uc, w, pp, 0.1, live, ws, jac, piv, I.M_DISCRETE)
    A5 = np.linalg.matrix_power(A, 5)
    np.testing.assert_allclose(x[:2], x0[:2] @ A5.T, rtol=1e-12)
    np.testing.assert_array_equal(x[2], x0[2])


def test_rk4_with_a_stopped_lane():
    lam, dt = -1.5, 0.2
    z = lam * dt
    taylor = 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24
    x0 = np.array([[1.0], [2.0], [-3.0]])
    x = x0.copy()
    uc, w = np.zeros((3, 1)), np.zeros((3, 1))
    pp = np.tile([-lam, 0.0, 0.0], (3, 1))
    ws, jac, piv = _args(3, 1)
    I.rk4_lanes(decay, x, uc, w, pp, dt, np.ones(3, bool), ws, jac, piv, I.M_RK4)  # the scratch now holds slopes
    np.testing.assert_allclose(x, x0 * taylor, rtol=1e-13)
    after_one = x.copy()
    live = np.array([True, False, True])
    I.rk4_lanes(decay, x, uc, w, pp, dt, live, ws, jac, piv, I.M_RK4)
    np.testing.assert_allclose(x[[0, 2]], x0[[0, 2]] * taylor**2, rtol=1e-13)
    assert x[1, 0] == after_one[1, 0]  # the stopped lane kept its state, bit for bit


@pytest.mark.parametrize("method", [I.M_EULER, I.M_RK4], ids=["euler", "rk4"])
def test_explicit_lanes_is_euler_or_rk4_by_its_method_bit_for_bit(method):
    lam, dt, steps = -1.5, 0.2, 7
    z = lam * dt
    factor = 1 + z if method == I.M_EULER else 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24
    alone_fn = I.euler_lanes if method == I.M_EULER else I.rk4_lanes
    x0 = np.array([[1.0], [2.0], [-3.0]])
    uc, w = np.zeros((3, 1)), np.zeros((3, 1))
    live = np.array([True, False, True])
    out = {}
    for name, fn in (("explicit", I.explicit_lanes), ("alone", alone_fn)):
        x = x0.copy()
        pp = np.tile([-lam, 0.0, 0.0], (3, 1))
        ws, jac, piv = _args(3, 1)
        for _ in range(steps):
            fn(decay, x, uc, w, pp, dt, live, ws, jac, piv, method)
        out[name] = (x, pp[:, 2].copy())
    x, evals = out["explicit"]
    assert x.tobytes() == out["alone"][0].tobytes()
    np.testing.assert_array_equal(evals, out["alone"][1])
    np.testing.assert_allclose(x[[0, 2]], x0[[0, 2]] * factor**steps, rtol=1e-13)
    assert x[1, 0] == x0[1, 0]  # the stopped lane
    # one slope per step and lane for Euler, four for RK4
    assert evals[0] == steps * (1 if method == I.M_EULER else 4)


def _ros_step(x, p, dt, steps=1, jevery=1, groups=None):
    nl, nx = x.shape
    ws, jac, piv = _args(nl, nx, jevery, groups)
    uc, w = np.zeros((nl, 1)), np.zeros((nl, 1))
    for _ in range(steps):
        I.rosenbrock_lanes(decay, x, uc, w, p, dt, np.ones(nl, bool), ws, jac, piv, I.M_ROS)
    return x


def _R(z, g=G):
    return (1 + (1 - 2 * g) * z + (g * g - 2 * g + 0.5) * z * z) / (1 - g * z) ** 2


@pytest.mark.parametrize("z", [-0.3, -2.0])
def test_ros2_step_is_its_stability_function(z):
    x = _ros_step(np.array([[1.0]]), np.array([[-z, 0.0, 0.0]]), 1.0)
    assert x[0, 0] == pytest.approx(_R(z), rel=1e-6)  # the Jacobian by differences: ~1e-8


def test_ros2_damps_a_stiff_mode_in_one_step():
    """z = -1e8: R(z) ~ (1 - 2 g) / (g^2 z) ~ -8e-9 (L-stable); a gamma of 2 would leave 1/8."""
    x = _ros_step(np.array([[1.0]]), np.array([[1e8, 0.0, 0.0]]), 1.0)
    assert abs(x[0, 0]) < 1e-7
    assert abs(_R(-1e8, 2.0)) == pytest.approx(0.125, rel=1e-6)


@pytest.mark.parametrize(("every", "steps", "jacobians"), [(3, 7, 3), (2, 5, 3), (1, 4, 4)])
def test_a_kept_jacobian_is_renewed_every_jacobian_every_steps(every, steps, jacobians):
    """Per step two slopes (the stages), and nx = 1 more for each Jacobian made."""
    p = np.array([[2.0, 0.0, 0.0]])
    _ros_step(np.array([[1.0]]), p, 0.1, steps=steps, jevery=every)
    assert p[0, 2] == 2 * steps + jacobians


def test_grouped_jacobian_of_large_states_keeps_the_stiff_mode_damped():
    """x_i' = -1e8 (x_i - 1e6) from 3e6: the difference step scales with |x| (1.5e-8 |x|),
    so the Jacobian is right at 1e6 and one step lands on 1e6 (to ~1e-8 of the distance)."""
    pattern = np.eye(2, dtype=bool)
    p = np.array([[1e8, 1e6, 0.0]])
    x = _ros_step(np.array([[3e6, -1e6]]), p, 1.0, groups=I.jacobian_groups(pattern))
    np.testing.assert_allclose(x[0], [1e6, 1e6], rtol=1e-6)


def _symbolic_solve(a, b, pattern):
    n = len(b)
    sym = I.jacobian_groups(pattern)
    m, piv, z = a.copy(), np.zeros((n + 2) ** 2, dtype=np.int64), b.copy()
    I.lu_factor_symbolic(m, piv, sym, 3 * n + 3 + sym[3 * n + 2])
    I.lu_apply_sparse(m, piv, z)
    return z


def test_symbolic_lu_keeps_an_entry_of_minus_one():
    a = np.array([[4.0, -1.0, 0.0], [0.0, 3.0, -1.0], [0.5, 0.0, 2.0]])
    b = np.array([1.0, 2.0, 3.0])
    z = _symbolic_solve(a, b, a != 0.0)
    np.testing.assert_allclose(z, np.linalg.solve(a, b), rtol=1e-13)


@pytest.mark.parametrize("sparse", [False, True])
def test_a_singular_matrix_gives_no_plausible_solution(sparse):
    """[[1, 1], [1, 1]]: the second pivot is 0; the solve divides by a vanishing number
    instead of inventing a finite answer (the loop's state check then stops the run)."""
    a = np.array([[1.0, 1.0], [1.0, 1.0]])
    n = 2
    m, piv, z = a.copy(), np.zeros((n + 2) ** 2 if sparse else n + 2, dtype=np.int64), np.array([1.0, 2.0])
    (I.lu_factor_sparse if sparse else I.lu_factor)(m, piv)
    (I.lu_apply_sparse if sparse else I.lu_apply)(m, piv, z)
    assert not (np.all(np.isfinite(z)) and np.max(np.abs(z)) < 1e200)
