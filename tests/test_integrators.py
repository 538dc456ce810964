"""The general loop's integrators (:mod:`looplab.engine.integrators`) against scipy and
exact solutions: the LU kernels, ROS2's order on a stiff problem, and the W-method (a
Jacobian kept over steps) keeping order 2."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from looplab.controllers.multiloop_pid import MultiLoopPID, multiloop_pid
from looplab.core.kernel import bound, kernel
from looplab.engine import integrators as I
from looplab.engine.mimo import simulate_system
from looplab.engine.references import steps
from looplab.engine.system import Run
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


def _lu(a, b, sparse):
    n = len(b)
    m, piv, z = a.copy(), np.zeros((n + 2) ** 2 if sparse else n + 2, dtype=np.int64), b.copy()
    (I.lu_factor_sparse if sparse else I.lu_factor)(m, piv)
    (I.lu_apply_sparse if sparse else I.lu_apply)(m, piv, z)
    return m, piv[:n], z


def _sparse_cases():
    """Sparse matrices with a known pattern: a tridiagonal one (no fill-in), an arrow with
    its dense row and column first (full fill-in), one with zeros on the diagonal (every
    column pivots), and random patterns of 5-30 % density."""
    rng = np.random.default_rng(11)
    n = 12
    tri = (
        np.diag(rng.uniform(2, 3, n)) + np.diag(rng.standard_normal(n - 1), 1) + np.diag(rng.standard_normal(n - 1), -1)
    )
    yield "tridiagonal", tri, 0
    arrow = np.diag(rng.uniform(1, 2, n))
    arrow[0, :], arrow[:, 0] = rng.standard_normal(n), rng.standard_normal(n)
    yield "arrow", arrow, n * (n - 1) - 2 * (n - 1)
    perm = np.eye(n)[rng.permutation(n)]
    swapped = perm @ (tri + 0.1 * arrow)
    np.fill_diagonal(swapped, 0.0)
    yield "zero diagonal", swapped, None
    for k in range(20):
        a = rng.standard_normal((n, n)) * (rng.random((n, n)) < rng.uniform(0.05, 0.3)) + np.diag(rng.uniform(0, 2, n))
        yield f"random {k}", a, None


@pytest.mark.parametrize("name,a,fill", list(_sparse_cases()), ids=lambda v: v if isinstance(v, str) else "")
def test_the_sparse_lu_is_the_dense_one_bit_for_bit(name, a, fill):
    """The factors on their nonzero pattern (what ROS2 uses), scanned or on the structure
    of a known pattern, equal the dense kernels' bits (factors, pivots, solution) and
    numpy's solve; the pattern holds the fill-in."""
    n = a.shape[0]
    b = np.random.default_rng(n).standard_normal(n)
    md, pd, zd = _lu(a, b, sparse=False)
    ms, ps, zs = _lu(a, b, sparse=True)
    assert np.array_equal(md, ms) and np.array_equal(pd, ps)
    assert np.array_equal(zd.view(np.int64), zs.view(np.int64))
    np.testing.assert_allclose(zs, np.linalg.solve(a, b), rtol=1e-12, atol=1e-12)
    if name == "zero diagonal":
        assert (pd != np.arange(n)).sum() >= n // 2  # the pivoting case pivots
    # on the structure of the pattern's factors (ROS2 with a plant's pattern), the scan
    # taking over at the first pivot off the diagonal
    sym = I.jacobian_groups(a != 0.0)
    my, py, zy = a.copy(), np.zeros((n + 2) ** 2, dtype=np.int64), b.copy()
    I.lu_factor_symbolic(my, py, sym, 3 * n + 3 + int(np.count_nonzero(a)))
    I.lu_apply_sparse(my, py, zy)
    assert np.array_equal(md, my) and np.array_equal(pd, py[:n])
    assert np.array_equal(zd.view(np.int64), zy.view(np.int64))
    full = np.zeros((n + 2) ** 2, dtype=np.int64)
    m = a.copy()
    I.lu_factor_sparse(m, full)
    lp, up, _li, _ui, _, _ = I._sparse_offsets(n)
    nnz_l, nnz_u = full[lp + n], full[up + n]
    assert nnz_l == np.count_nonzero(np.tril(m, -1)) and nnz_u == np.count_nonzero(np.triu(m, 1))
    if fill is not None:
        assert nnz_l + nnz_u == fill + np.count_nonzero(a - np.diag(np.diag(a)))


def _ros(deriv, x0, h, t_end, every=1, backend="python", sparse=True):
    step = bound(I.rosenbrock_lanes, backend, deriv=deriv)
    n = len(x0)
    x = np.array([x0], dtype=float)
    ws, jac, piv = I.integrator_scratch(1, n, every)
    if not sparse:
        piv = piv[:, : n + 2].copy()
    live = np.ones(1, dtype=np.bool_)
    for _ in range(int(round(t_end / h))):
        step(x, np.zeros((1, 1)), np.zeros((1, 0)), np.zeros((1, 1)), h, live, ws, jac, piv, I.M_ROS)
    return x[0]


def test_rosenbrock_on_a_stiff_problem_against_radau_with_second_order_convergence():
    def f(t, x):
        return [-0.04 * x[0] + 1e4 * x[1] * x[2], 0.04 * x[0] - 1e4 * x[1] * x[2] - 3e7 * x[1] ** 2, 3e7 * x[1] ** 2]

    ref = solve_ivp(f, (0, 2.0), [1, 0, 0], method="Radau", rtol=1e-12, atol=1e-14).y[:, -1]
    errs = [np.max(np.abs(_ros(robertson, [1, 0, 0], h, 2.0) - ref)) for h in (0.001, 0.0005, 0.00025)]
    assert errs[0] < 1e-8
    assert 3.0 < errs[0] / errs[1] < 5.0 and 3.0 < errs[1] / errs[2] < 5.0  # order 2
    assert np.array_equal(_ros(robertson, [1, 0, 0], 0.001, 0.2), _ros(robertson, [1, 0, 0], 0.001, 0.2, 1, "numba"))
    assert np.array_equal(_ros(robertson, [1, 0, 0], 0.001, 0.2), _ros(robertson, [1, 0, 0], 0.001, 0.2, sparse=False))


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


@kernel
def ring_of_six(x, uc, w, p, dx):
    """A stiff ring: each state driven by the one before (row i: columns i - 1 and i)."""
    dx[0] = x[5] * x[5] - 50.0 * x[0]
    for i in range(1, 6):
        dx[i] = x[i - 1] - (1.0 + 10.0 * i) * x[i] * x[i] * x[i]


RING = np.eye(6, dtype=bool) | np.roll(np.eye(6, dtype=bool), -1, axis=1)


def test_jacobian_groups_share_no_row():
    g = I.jacobian_groups(RING)
    ng, nx = int(g[0]), 6
    gptr, cols = g[1 : nx + 2], g[nx + 2 : 2 * nx + 2]
    assert ng == 2  # a ring of even length: every other column
    assert sorted(cols) == list(range(nx))
    for k in range(ng):
        members = cols[gptr[k] : gptr[k + 1]]
        assert not (RING[:, members].sum(axis=1) > 1).any()
    with pytest.raises(ValueError, match="jacobian_pattern"):
        I.jacobian_groups(np.ones((3, 4), dtype=bool))


def _ring(groups, every):
    x = np.array([[1.0, 0.5, 0.2, 0.1, 0.3, 0.7]])
    ws, jac, piv = I.integrator_scratch_grouped(1, 6, every, groups)
    live = np.ones(1, dtype=np.bool_)
    for _ in range(40):
        I.rosenbrock_lanes(
            ring_of_six, x, np.zeros((1, 1)), np.zeros((1, 0)), np.zeros((1, 1)), 0.01, live, ws, jac, piv, I.M_ROS
        )
    return x[0]


@pytest.mark.parametrize("every", [1, 3])
def test_grouped_jacobian_is_the_column_by_column_one_bit_for_bit(every):
    """With a complete pattern one slope per group gives every entry as its own column's
    slope does (the entries off the pattern the same -0.0); an incomplete pattern mixes
    two columns and moves the result (why the pattern must hold every dependence)."""
    plain = _ring(np.zeros(0, dtype=np.int64), every)
    grouped = _ring(I.jacobian_groups(RING), every)
    assert np.array_equal(plain.view(np.int64), grouped.view(np.int64))
    dense = np.ones((6, 6), dtype=bool)
    assert np.array_equal(plain.view(np.int64), _ring(I.jacobian_groups(dense), every).view(np.int64))
    missing = RING.copy()
    missing[0, 5] = False  # x5 -> f0 left out: J[0, 5] is lost
    assert not np.array_equal(plain, _ring(I.jacobian_groups(missing), every))


def test_bsm1s_probed_pattern_holds_its_numeric_jacobians():
    """BSM1's structural pattern (plants/bsm1/pattern.py, probed at random states) holds
    the nonzeros of forward-difference Jacobians at states it was not probed at: the stored
    200-day state, bsm2-python's start (a settler far from equilibrium), the same under the
    dry file's first rows and BSM1's own limits (K_La 0 and 360, Q_intr 0), and random
    states of another seed; and it gives the 14 groups the speed figures rest on."""
    from looplab.plants.bsm1.benchmark import reference_state
    from looplab.plants.bsm1.influent import influent
    from looplab.plants.bsm1.model import NX, bsm1_deriv, bsm1_system, bsm2_python_initial_state
    from looplab.plants.bsm1.pattern import _probe_point, jacobian_pattern
    from looplab.plants.bsm1.simulate import open_loop_commands

    p = bsm1_system().params
    pat = jacobian_pattern(p)
    assert int(I.jacobian_groups(pat)[0]) == 14
    # pattern.py's account of the probing: 621 entries after 4 probes, and no more up to 16
    assert int(jacobian_pattern(p, probes=4).sum()) == int(pat.sum()) == 621
    assert np.array_equal(jacobian_pattern(p, probes=16), pat)
    u0 = open_loop_commands()
    sig = influent("dry")[0]
    rng = np.random.default_rng(12345)
    cases = [(reference_state(), u0, sig[0]), (bsm2_python_initial_state(), u0, sig[40])]
    for kla, qi in ((0.0, 0.0), (360.0, 92230.0)):
        u = u0.copy()
        u[4], u[5] = kla, qi
        cases.append((reference_state(), u, sig[200]))
    cases += [_probe_point(rng) for _ in range(3)]
    for x, u, w in cases:
        f0, f = np.zeros(NX), np.zeros(NX)
        bsm1_deriv(x.copy(), u, np.asarray(w, dtype=float), p, f0)
        for j in range(NX):
            xp = x.copy()
            xp[j] += 1.4901161193847656e-08 * max(1.0, abs(x[j]))
            bsm1_deriv(xp, u, np.asarray(w, dtype=float), p, f)
            outside = (f != f0) & ~pat[:, j]
            assert not outside.any(), (j, np.flatnonzero(outside))


def test_bsm1_hands_its_pattern_to_the_engine():
    """BSM1's plant carries its pattern; a pattern of the wrong shape is refused by name."""
    from looplab.engine.system import SystemPlant
    from looplab.plants.bsm1.model import bsm1_system
    from looplab.plants.bsm1.pattern import jacobian_pattern

    plant = bsm1_system()
    assert np.array_equal(plant.jacobian_pattern, jacobian_pattern(plant.params))
    with pytest.raises(ValueError, match=r"jacobian_pattern: need shape \(145, 145\)"):
        SystemPlant(
            plant.deriv,
            plant.output,
            plant.params,
            plant.x0,
            states=plant.states,
            inputs=plant.inputs,
            outputs=plant.outputs,
            disturbances=plant.disturbances,
            jacobian_pattern=np.ones((3, 3), dtype=bool),
        )
