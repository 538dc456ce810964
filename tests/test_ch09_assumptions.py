"""Chapter 9's assumption checks and ideal trajectories against independent truths:
Eqs. 7-8 on random reference states, python-control's invariant zeros, scipy's Lyapunov
solver for Eq. 34, and the classical servo fact behind Assumption 1 (a reference pole at
a plant zero leaves the Stein equation singular)."""

import control
import numpy as np
import pytest
from scipy.linalg import expm, solve_continuous_lyapunov

from looplab.analysis.tracking_assumptions import (
    check_assumptions,
    ideal_trajectories,
    invariant_zeros,
    p_xi,
    partition,
    stein_t11,
    xi_closed_loop,
)
from looplab.plants.ch09.model import missile, unstable

EXAMPLES = [missile(), unstable(), missile(a_row7="shifted", d_i="trailing")]


def _rel(residual, *terms):
    return np.abs(residual).max() / max(1.0, *(np.abs(t).max() for t in terms))


@pytest.mark.parametrize("ex", EXAMPLES, ids=lambda e: e.name + str(sorted(e.readings.values())))
def test_ideal_trajectories_satisfy_eqs_7_8(ex):
    it = ideal_trajectories(ex.A, ex.B, ex.C, ex.A_M, ex.B_M, ex.C_M)
    u_M = ex.u_M
    rng = np.random.default_rng(1)
    for _ in range(5):
        xm = rng.normal(size=ex.A_M.shape[0])
        xs = it.x_star(xm, u_M, ex.d_i, ex.d_o)
        us = it.u_star(xm, u_M, ex.d_i, ex.d_o)
        xs_dot = it.T11 @ (ex.A_M @ xm + ex.B_M @ u_M)  # d/dt of Eq. 9 (u_M, d constant)
        rhs = ex.A @ xs + ex.B @ us + ex.d_i
        assert _rel(xs_dot - rhs, xs_dot, ex.A @ xs, ex.B @ us) < 1e-9  # Eq. 7
        y_M = ex.C_M @ xm
        assert np.abs(ex.C @ xs + ex.d_o - y_M).max() < 1e-9 * max(1.0, np.abs(ex.C @ xs).max())  # Eq. 8
        # Eq. 15: T21 x_M = S1 y_M + S2 (y_M' - C_M B_M u_M)
        ymd = ex.C_M @ (ex.A_M @ xm + ex.B_M @ u_M)
        lhs = it.T21 @ xm
        assert np.abs(lhs - it.S1 @ y_M - it.S2 @ (ymd - ex.C_M @ ex.B_M @ u_M)).max() < 1e-9 * max(
            1.0, np.abs(lhs).max()
        )


def test_ideal_trajectory_along_the_reference_solution():
    """x*(t) from Eq. 9 along x_M(t) = expm(A_M t) x_M0 solves Eq. 7 by finite differences."""
    ex = unstable()
    it = ideal_trajectories(ex.A, ex.B, ex.C, ex.A_M, ex.B_M, ex.C_M)
    nm = 4
    big = np.zeros((nm + 2, nm + 2))
    big[:nm, :nm] = ex.A_M
    big[:nm, nm:] = ex.B_M

    def xm(t):
        return (expm(big * t) @ np.concatenate([ex.x_M0, ex.u_M]))[:nm]

    t, h = 1.3, 1e-5
    xs = lambda s: it.x_star(xm(s), ex.u_M, ex.d_i, ex.d_o)  # noqa: E731
    deriv = (xs(t + h) - xs(t - h)) / (2 * h)
    rhs = ex.A @ xs(t) + ex.B @ it.u_star(xm(t), ex.u_M, ex.d_i, ex.d_o) + ex.d_i
    assert np.abs(deriv - rhs).max() < 1e-6


def test_stein_solution_is_the_kronecker_one_and_solves_eq_51():
    ex = missile()
    M11, M12, _, _ = partition(ex.A, ex.B, ex.C)
    T11 = stein_t11(M11, M12, ex.A_M, ex.C_M)
    assert np.abs(T11 - (M11 @ T11 @ ex.A_M + M12 @ ex.C_M)).max() < 1e-12 * max(1, np.abs(T11).max())
    # M11 is singular when CB = 0 (M11 B = 0): why a Sylvester solver cannot be used
    assert np.abs(M11 @ ex.B).max() < 1e-12


@pytest.mark.parametrize("seed", range(6))
def test_p_xi_of_eq_35_solves_eq_34(seed):
    rng = np.random.default_rng(seed)
    m = int(rng.integers(1, 4))
    H1 = np.diag(rng.uniform(0.05, 5.0, m))
    H2 = np.diag(rng.uniform(0.05, 5.0, m))
    eps = float(rng.uniform(0.01, 50.0))
    Acl = xi_closed_loop(H1, H2, eps)
    P = p_xi(H1, H2, eps)
    lhs = P @ Acl + Acl.T @ P
    assert np.abs(lhs + 2 * eps * np.eye(2 * m)).max() < 1e-9 * max(1.0, np.abs(P).max())
    ref = solve_continuous_lyapunov(Acl.T, -2 * eps * np.eye(2 * m))  # A^T P + P A = -2 eps I
    assert np.allclose(P, ref, rtol=1e-8, atol=1e-10)
    assert np.linalg.eigvalsh(P).min() > 0
    # B_xi^T P_xi = [H1 H2]: what makes the adaptive terms cancel in Eq. 38
    assert np.allclose(P[m:, :], np.hstack([H1, H2]))


def _sorted(z):
    z = np.asarray(z, dtype=complex)
    return z[np.lexsort((np.round(z.imag, 6), np.round(z.real, 6)))]


@pytest.mark.parametrize("ex", EXAMPLES[:2], ids=lambda e: e.name)
def test_invariant_zeros_match_python_control(ex):
    z = invariant_zeros(ex.A, ex.B, ex.C)
    zc = control.ss(ex.A, ex.B, ex.C, np.zeros((2, 2))).zeros()
    assert len(z) == len(zc)
    assert np.allclose(_sorted(z), _sorted(zc), rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("seed", range(5))
def test_invariant_zeros_random_systems(seed):
    rng = np.random.default_rng(10 + seed)
    n, m = 5, 2
    A, B, C = rng.normal(size=(n, n)), rng.normal(size=(n, m)), rng.normal(size=(m, n))
    z = invariant_zeros(A, B, C)
    zc = control.ss(A, B, C, np.zeros((m, m))).zeros()
    assert np.allclose(_sorted(z), _sorted(zc), rtol=1e-6, atol=1e-6)
    # a zero drops the rank of the Rosenbrock matrix
    for s in z:
        R = np.block([[s * np.eye(n) - A, -B], [C, np.zeros((m, m))]])
        assert np.linalg.svd(R, compute_uv=False).min() < 1e-8 * np.abs(R).max()


def test_examples_pass_every_assumption_with_the_default_readings():
    c1 = check_assumptions(*(getattr(missile(), k) for k in ("A", "B", "C", "A_M", "B_M", "C_M")))
    assert c1.ok and c1.case == "A"
    assert np.allclose(c1.checks["4"].values["CAB"], 2073 * np.eye(2))
    c2 = check_assumptions(*(getattr(unstable(), k) for k in ("A", "B", "C", "A_M", "B_M", "C_M")))
    assert c2.ok and c2.case == "B"
    assert np.allclose(sorted(c2.zeros.real), [-3 - np.sqrt(5), -3 + np.sqrt(5)])  # s^2 + 6 s + 4


def _check(ex):
    return check_assumptions(ex.A, ex.B, ex.C, ex.A_M, ex.B_M, ex.C_M)


def test_failures_say_which_assumption_and_why():
    c = _check(missile(b="positive"))
    assert c.as_dict() == {"1": True, "2": True, "3": True, "4": False}
    assert "CAB is not > 0" in c.checks["4"].why and "-2073" in c.checks["4"].why
    c = _check(missile(c_row1="shifted"))
    assert not c.checks["3"].ok and "non-minimum phase" in c.checks["3"].why
    assert not c.checks["4"].ok and "not symmetric" in c.checks["4"].why
    c = _check(unstable(c="printed-rows-2-3"))
    assert not c.checks["1"].ok and "rank [[A, B], [C, 0]] = 5 < n + m = 6" in c.checks["1"].why
    # Assumption 2: an oscillator read through one channel only
    ex = unstable()
    c = check_assumptions(ex.A, ex.B, ex.C, ex.A_M, ex.B_M, np.array([[0, 1.0, 0, 0], [0, 2.0, 0, 0]]))
    assert not c.checks["2"].ok and "rank [C_M; C_M A_M] = 2 < n_M = 4" in c.checks["2"].why
    with pytest.raises(ValueError, match="Assumption 2"):
        ideal_trajectories(ex.A, ex.B, ex.C, ex.A_M, ex.B_M, np.array([[0, 1.0, 0, 0], [0, 2.0, 0, 0]]))


def test_reference_pole_at_a_plant_zero_breaks_assumption_1():
    """lambda(M11) lambda(A_M) = 1 exactly when a reference pole is an invariant zero (for a
    nonsingular A): the Stein equation of Appendix A then has no unique solution."""
    ex = unstable()
    z = invariant_zeros(ex.A, ex.B, ex.C)
    A_M = np.diag([z[0].real, 0.3])
    C_M = np.eye(2)
    c = check_assumptions(ex.A, ex.B, ex.C, A_M, None, C_M)
    assert not c.checks["1"].ok and "lambda_i(M11) lambda_j(A_M) = 1" in c.checks["1"].why
    c = check_assumptions(ex.A, ex.B, ex.C, np.diag([z[0].real + 0.1, 0.3]), None, C_M)
    assert c.checks["1"].ok


def test_bad_shapes_are_one_line_errors():
    ex = unstable()
    with pytest.raises(ValueError, match=r"C: shape \(3, 4\), need \(2, 4\)"):
        check_assumptions(ex.A, ex.B, np.zeros((3, 4)), ex.A_M, ex.B_M, ex.C_M)
    with pytest.raises(ValueError, match="C_M: shape"):
        check_assumptions(ex.A, ex.B, ex.C, ex.A_M, ex.B_M, np.zeros((3, 4)))
    with pytest.raises(ValueError, match="eps"):
        p_xi(np.eye(2), np.eye(2), 0.0)
