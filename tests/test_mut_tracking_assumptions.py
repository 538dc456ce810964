"""analysis/tracking_assumptions.py (book chapter 9) at its edges: the shapes refused, a singular
Rosenbrock pencil (two identical inputs, more inputs than states) at any scale, a regular one whose
zeros sit on n - m of the normal-rank test's n - m + 1 points or on both points it once tried, zeros that
scale with the plant (c M has c times M's zeros), the relative tolerances of CB = 0 and of "> 0" (symmetric positive
definite), each reason Assumption 4 gives, Eq. 17's constant d~ typed from
../shared/notes/book-ch07-09.md, and Eq. 35's P_xi for any eps > 0. Since the full mutation run: frozen
results, output rows short, B_M = None, the floors of the rank and CB = 0 tolerances, the finite threshold from
inside, a reference pole 1e-8 from a zero, zeros on the imaginary axis and right of it, and tol passed to
every test of Assumption 4 (a bug: CAB's symmetry was judged at the default 1e-9 whatever tol)."""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest
from scipy.linalg import solve_continuous_lyapunov

from looplab.analysis.tracking_assumptions import (
    TOL,
    _pd,
    check_assumptions,
    ideal_trajectories,
    invariant_zeros,
    p_xi,
    rosenbrock,
    xi_closed_loop,
)
from looplab.plants.ch09.model import missile, unstable

A2 = np.array([[0.0, 1.0], [-2.0, -3.0]])
AM1 = np.array([[-1.0]])
CM1 = np.array([[1.0]])


def test_non_square_matrices_are_refused_in_either_orientation():
    for A in (np.zeros((2, 3)), np.zeros((3, 2))):
        with pytest.raises(ValueError, match=r"A: shape \(.*\), need a square matrix"):
            rosenbrock(A, np.ones(2), np.ones((1, 2)))
    for A_M in (np.zeros((1, 2)), np.zeros((2, 1))):
        with pytest.raises(ValueError, match="A_M: shape"):
            check_assumptions(A2, [[0.0], [1.0]], [[1.0, 0.0]], A_M, None, np.ones((1, 2)))
    with pytest.raises(ValueError, match="B: must be finite"):
        rosenbrock(A2, [[0.0], [np.nan]], [[1.0, 0.0]])


def _twin_inputs(scale=1.0):
    # two outputs, two identical input columns: [[A - sI, B], [C, 0]] has two equal columns for every s
    A = scale * np.array([[-1.0, 0.2, 0.0], [0.0, -2.0, 0.3], [0.1, 0.0, -3.0]])
    B = scale * np.array([[1.0, 1.0], [0.5, 0.5], [0.0, 0.0]])
    C = scale * np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    return A, B, C


@pytest.mark.parametrize("scale", [1.0, 1e-12, 1e6])
def test_a_singular_pencil_is_refused_at_any_scale(scale):
    A, B, C = _twin_inputs(scale)
    with pytest.raises(ValueError, match=r"Rosenbrock pencil is singular \(normal rank < n \+ m\)"):
        invariant_zeros(A, B, C)
    chk = check_assumptions(A, B, C, np.diag([-1.0, -2.0]), None, np.eye(2))
    c3 = chk.checks["3"]
    assert not c3.ok and "pencil is singular" in c3.why
    assert chk.zeros.size == 0 and c3.values["zeros"] == [] and np.isnan(c3.values["max_real_part"])


def test_zeros_at_the_rank_tests_points_are_still_zeros():
    # a regular pencil loses rank exactly at its zeros; the normal rank is tried at the n - m + 1
    # points scale * (0.7137 + 0.3191 k), scale = max |[[A, B], [C, 0]]|. G(s) = sum r_i / (s - p_i)
    # with A = diag(p), B = 1, C = r: poles -10, -1, -2 and r_i = N(p_i) / prod_j (p_i - p_j),
    # N(s) = 0.5 (s - z1)(s - z2), give |r| < 10, so scale = 10 and the zeros z1, z2 sit on the
    # first two of the three points (the third decides)
    p = np.array([-10.0, -1.0, -2.0])
    z = 10.0 * (0.7137 + 0.3191 * np.arange(2))
    r = np.array([0.5 * np.prod(pi - z) / np.prod([pi - pj for pj in p if pj != pi]) for pi in p])
    assert np.abs(r).max() < 10.0
    got = invariant_zeros(np.diag(p), np.ones((3, 1)), r[None, :])
    np.testing.assert_allclose(np.sort(got.real), z, rtol=1e-9)
    np.testing.assert_allclose(got.imag, 0.0, atol=1e-9)


def test_zeros_at_both_former_test_points_are_found():
    # the module once tried the normal rank at 0.7137 + 0.3191j and -0.4219 + 1.1732j only and
    # refused this regular pencil, whose four zeros are those points and their conjugates
    zs = [0.7137 + 0.3191j, -0.4219 + 1.1732j]
    zs += [v.conjugate() for v in zs]
    sys = control.ss(control.tf(np.real(np.poly(zs)), np.poly([-1.0, -2.0, -3.0, -4.0, -5.0])))
    got = invariant_zeros(sys.A, sys.B, sys.C)
    key = lambda v: (round(v.real, 6), v.imag)  # noqa: E731
    np.testing.assert_allclose(sorted(got, key=key), sorted(zs, key=key), rtol=1e-8)


@pytest.mark.parametrize("c", [1e-12, 1e-5, 1e-3, 1e6])
def test_invariant_zeros_scale_with_the_plant(c):
    # det(c M - s E) = c^(n+m) det(M - (s/c) E): the zeros of (c A, c B, c C) are c times those
    # of (A, B, C); Example 2's are the roots of s^2 + 6 s + 4 (test_ch09_assumptions). Points of
    # order 1 beside entries of 1e-5 once made the pencil read as singular while Assumption 1 found
    # [[A, B], [C, 0]] of full rank
    ex = unstable()
    want = c * np.array([-3.0 - np.sqrt(5.0), -3.0 + np.sqrt(5.0)])
    got = invariant_zeros(c * ex.A, c * ex.B, c * ex.C)
    np.testing.assert_allclose(np.sort(got.real), want, rtol=1e-8)
    chk = check_assumptions(c * ex.A, c * ex.B, c * ex.C, ex.A_M, ex.B_M, ex.C_M)
    assert chk.checks["3"].ok and chk.checks["3"].why == ""
    if chk.checks["1"].ok:  # R = M is the pencil at s = 0: of full rank, the pencil is regular
        np.testing.assert_allclose(np.sort(chk.zeros.real), want, rtol=1e-8)


def test_more_inputs_than_states_is_a_singular_pencil():
    # [C, 0] is m x (n + m) of rank <= n < m: M - s E has rank < n + m at every s
    with pytest.raises(ValueError, match="pencil is singular"):
        invariant_zeros([[-1.0]], [[1.0, 2.0]], [[1.0], [3.0]])
    with pytest.raises(ValueError, match="pencil is singular"):
        invariant_zeros(np.zeros((2, 2)), np.zeros((2, 2)), np.zeros((2, 2)))


def _singular_kinds():
    # three more singular pencils, each rank deficient for every s: an input twice another (columns
    # b, 2 b of [[A - sI, B], [C, 0]]), an input that drives nothing (a zero column), an output
    # that sees nothing (a zero row)
    A, B, C = _twin_inputs()
    yield A, B * [[1.0, 2.0]], C
    yield A, B * [[1.0, 0.0]], C
    yield A, B, C * [[1.0], [0.0]]


@pytest.mark.parametrize("scale", [1.0, 1e-12, 1e6])
def test_proportional_dead_or_blind_channels_make_a_singular_pencil(scale):
    for A, B, C in _singular_kinds():
        with pytest.raises(ValueError, match="pencil is singular"):
            invariant_zeros(scale * A, scale * B, scale * C)


@pytest.mark.parametrize("c", [1.0, 1e6])
def test_a_zero_at_the_origin_breaks_the_servo_rank_at_any_scale(c):
    # det [[A, B], [C, 0]] is the pencil's determinant at s = 0: a plant zero at the origin makes
    # it singular (rank n + m - 1). G(s) = s / ((s+1)(s+2)(s+3)) in coordinates T x (T not
    # orthogonal), so the rounding leaves the smallest singular value at eps |R|, not at 0
    sys = control.ss(control.tf([1.0, 0.0], np.poly([-1.0, -2.0, -3.0])))
    T = np.array([[1.0, 0.3, -0.2], [0.1, 1.2, 0.4], [-0.3, 0.2, 0.9]])
    Ti = np.linalg.inv(T)
    A, B, C = c * T @ sys.A @ Ti, c * T @ sys.B, c * sys.C @ Ti
    chk = check_assumptions(A, B, C, AM1, None, CM1)
    assert not chk.checks["1"].ok and chk.checks["1"].values["rank"] == 3
    assert chk.checks["1"].why == "rank [[A, B], [C, 0]] = 3 < n + m = 4"


@pytest.mark.parametrize("c", [1e-3, 1e-6, 1e-9])
def test_small_plants_have_no_spurious_infinite_zeros(c):
    # a random 3-state, 2 x 2 plant has n - m = 1 zero (python-control's at unit scale) and four
    # infinite eigenvalues of the pencil, whose beta QZ returns at rounding level (1e-16 to 1e-19):
    # at any scale they stay infinite (|beta| <= 1e-10 max(1, |alpha|)) and the zero is c z
    rng = np.random.default_rng(0)
    A, B, C = rng.normal(size=(3, 3)), rng.normal(size=(3, 2)), rng.normal(size=(2, 3))
    z = control.ss(A, B, C, np.zeros((2, 2))).zeros()
    assert z.size == 1
    np.testing.assert_allclose(invariant_zeros(c * A, c * B, c * C), c * z, rtol=1e-8)


def test_an_exact_tolerance_reads_cb_exactly_zero_as_case_a():
    # tol = 0: the tests are exact. The double integrator x1' = x2, x2' = u, y = x1 has CB = 0
    # exactly and CAB = 1 > 0: Case A (Assumption 4a), no zero (n - 2 m = 0)
    chk = check_assumptions([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], AM1, None, CM1, tol=0.0)
    assert chk.case == "A" and chk.checks["4"].ok and chk.checks["3"].ok and chk.zeros.size == 0


def test_the_reference_rank_uses_the_servo_ranks_tolerance():
    # Assumption 2's rank [C_M; C_M A_M] like Assumption 1's: 1e-9 relative to max(1, |matrix|).
    # O = diag(0.5, sv) (C_M = [0.5, 0], A_M = [[0, 2 sv], [-1, -1]]) has singular values 0.5, sv:
    # of full rank when sv > 1e-9, not below, as R = [[-1, 1], [sv sqrt 2, 0]] for Assumption 1
    for sv, full in ((1.05e-9, True), (0.95e-9, False)):
        A_M, C_M = np.array([[0.0, 2 * sv], [-1.0, -1.0]]), np.array([[0.5, 0.0]])
        chk = check_assumptions([[-1.0]], [[1.0]], [[sv * np.sqrt(2.0)]], A_M, None, C_M)
        assert chk.checks["2"].values["rank"] == (2 if full else 1) and chk.checks["2"].ok is full
        assert chk.checks["1"].values["rank"] == (2 if full else 1)


def test_pd_reads_symmetry_and_definiteness_relative_to_the_size():
    # TOL = 1e-9 relative to max(1, |M|): an asymmetry of 5e-9 on entries of 10 is symmetric
    sym, pd, lam = _pd(np.array([[10.0, 5e-9], [0.0, 10.0]]))
    assert sym and pd and lam == pytest.approx(10.0)
    assert not _pd(np.array([[10.0, 2e-8], [0.0, 10.0]]))[0]
    assert not _pd(np.array([[1.0, 2e-9], [0.0, 1.0]]))[0]
    # positive semidefinite is not > 0, nor a negative eigenvalue
    assert _pd(np.diag([1.0, 0.0]))[:2] == (True, False)
    assert _pd(np.diag([1.0, -0.5]))[:2] == (True, False) and _pd(np.diag([1.0, -0.5]))[2] == -0.5
    assert _pd(np.diag([1.0, 2e-9]))[1] and not _pd(np.diag([100.0, 2e-8]))[1]
    # the floor of the scale is 1: an eigenvalue of 1.05e-9 on a matrix of norm below 1 is > 0
    assert _pd(np.diag([0.5, 1.05e-9]))[1] and not _pd(np.diag([0.5, 0.95e-9]))[1]
    assert _pd(np.array([[0.5, 1.05e-9], [0.0, 0.5]]))[0] is False and _pd(np.array([[0.5, 0.95e-9], [0.0, 0.5]]))[0]


def _case(B, C, A=A2):
    return check_assumptions(A, np.asarray(B, float), np.asarray(C, float), AM1, None, CM1)


def test_cb_zero_is_relative_to_b_times_c_at_least_one():
    # |B| |C| = 10: CB = 5e-9 is below 1e-9 x 10, zero: Case A (CAB = 10 - 1.5e-8 > 0)
    c = _case([[0.0], [1.0]], [[10.0, 5e-9]])
    assert c.case == "A" and c.checks["4"].values["CB"] == [[5e-9]]
    # |B| = 10, |C| = 1: CB = 1.05e-8 is above 1e-9 x 10, not zero: Case B
    assert _case([[0.0], [10.0]], [[1.0, 1.05e-9]]).case == "B"
    # |B| |C| = 1e-6 < 1: the floor 1 keeps CB = 1e-13 zero; CAB = 1e-6 > 1e-9: Case A
    assert _case([[1e-10], [1e-3]], [[1e-3, 0.0]]).case == "A"


def test_each_reason_of_assumption_4():
    # CB = 0 and CAB not symmetric: with and without a positive definite symmetric part
    A = np.array([[0.0, 1.0, 0.0, 0.0], [-1.0, -2.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, -1.0, -2.0]])
    B = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    C = np.array([[1.0, 0.0, 0.5, 0.0], [0.0, 0.0, 1.0, 0.0]])  # CAB = [[1, 0.5], [0, 1]]
    AM, CM = np.diag([-1.0, -2.0]), np.eye(2)
    c = check_assumptions(A, B, C, AM, None, CM)
    assert (
        c.case is None
        and c.checks["4"].why == "CB = 0 but CAB is not > 0: not symmetric (its symmetric part is positive definite)"
    )
    C2 = np.array([[1.0, 0.0, 3.0, 0.0], [0.0, 0.0, 1.0, 0.0]])  # CAB = [[1, 3], [0, 1]]: sym part indefinite
    c = check_assumptions(A, B, C2, AM, None, CM)
    assert c.checks["4"].why == "CB = 0 but CAB is not > 0: not symmetric"
    # CB != 0: symmetric but negative; not symmetric
    c = _case([[0.0], [1.0]], [[0.0, -1.0]])
    assert c.case is None and c.checks["4"].why == "CB != 0 and CB is not > 0: min eigenvalue -1 <= 0"
    B3 = np.eye(4)[:, [1, 3]]
    C3 = np.array([[0.0, 1.0, 0.0, 0.5], [0.0, 0.0, 0.0, 1.0]])  # CB = [[1, 0.5], [0, 1]]
    c = check_assumptions(A, B3, C3, AM, None, CM)
    assert c.case is None and c.checks["4"].why == "CB != 0 and CB is not > 0: not symmetric"
    assert c.checks["4"].values["case"] is None and not c.ok
    assert "Assumption 4 (relative degree <= 2, high-frequency gain > 0) fails" in c.failures()[-1]


def test_d_tilde_is_eq_17s_constant():
    # the notes: d~ := (S2 C_M B_M - T22) u_M + M21 d_i + M22 d_o
    ex = unstable()
    it = ideal_trajectories(ex.A, ex.B, ex.C, ex.A_M, ex.B_M, ex.C_M)
    rng = np.random.default_rng(3)
    u_M = rng.normal(size=ex.B_M.shape[1])
    d_i = rng.normal(size=ex.A.shape[0])
    d_o = rng.normal(size=ex.C.shape[0])
    want = (it.S2 @ ex.C_M @ ex.B_M - it.T22) @ u_M + it.M21 @ d_i + it.M22 @ d_o
    np.testing.assert_allclose(it.d_tilde(ex.C_M, ex.B_M, u_M, d_i, d_o), want, rtol=1e-12, atol=1e-12)
    # each term on its own
    z_u, z_i, z_o = np.zeros_like(u_M), np.zeros_like(d_i), np.zeros_like(d_o)
    np.testing.assert_allclose(it.d_tilde(ex.C_M, ex.B_M, z_u, d_i, z_o), it.M21 @ d_i, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(it.d_tilde(ex.C_M, ex.B_M, z_u, z_i, d_o), it.M22 @ d_o, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("eps", [0.05, 0.5, 3.0])
def test_p_xi_solves_eq_34_for_any_positive_eps(eps):
    H1, H2 = np.diag([0.7, 1.3]), np.diag([2.0, 0.4])
    P = p_xi(H1, H2, eps)
    Acl = xi_closed_loop(H1, H2, eps)
    np.testing.assert_allclose(P, solve_continuous_lyapunov(Acl.T, -2 * eps * np.eye(4)), rtol=1e-9, atol=1e-12)
    for bad in (0.0, -1.0, np.nan):
        with pytest.raises(ValueError, match="eps="):
            p_xi(H1, H2, bad)


def test_a_zero_beyond_the_finite_threshold_is_a_count_mismatch():
    # G(s) = (1 + d)/(s + 1000) - 1/(s + 2000): CB = d = 2e-9 (above the CB = 0 tolerance: Case B)
    # puts the one zero near -1000/d = -5e11, past the 1e10 the QZ test counts as finite; Case B's
    # normal form has n - m = 1 zero-dynamics state, so Assumption 3 reports the missing zero
    d = 2e-9
    A = 1e3 * np.diag([-1.0, -2.0])
    chk = check_assumptions(A, np.array([[1.0], [1.0]]), np.array([[1 + d, -1.0]]), AM1, None, CM1)
    assert chk.case == "B" and chk.zeros.size == 0
    assert not chk.checks["3"].ok
    assert chk.checks["3"].why == "0 finite zeros, but the normal form of Case B has 1 zero-dynamics states"


def test_ideal_trajectories_of_many_reference_states_are_column_by_column():
    ex = unstable()
    it = ideal_trajectories(ex.A, ex.B, ex.C, ex.A_M, ex.B_M, ex.C_M)
    X = np.random.default_rng(4).normal(size=(ex.A_M.shape[0], 3))
    xs = it.x_star(X, ex.u_M, ex.d_i, ex.d_o)
    us = it.u_star(X, ex.u_M, ex.d_i, ex.d_o)
    assert xs.shape == (ex.A.shape[0], 3) and us.shape == (ex.B.shape[1], 3)
    for j in range(3):
        np.testing.assert_allclose(xs[:, j], it.x_star(X[:, j], ex.u_M, ex.d_i, ex.d_o), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(us[:, j], it.u_star(X[:, j], ex.u_M, ex.d_i, ex.d_o), rtol=1e-12, atol=1e-12)


def test_the_servo_rank_is_relative_to_max_one_and_r():
    # R = [[-1, 1], [c, 0]]: singular values near sqrt 2 and |c|/sqrt 2; TOL = 1e-9 times max(1, |R|) = 1
    for sv, full in ((1.05e-9, True), (0.95e-9, False)):
        c = sv * np.sqrt(2.0)
        chk = check_assumptions([[-1.0]], [[1.0]], [[c]], AM1, None, CM1)
        assert chk.checks["1"].values["rank"] == (2 if full else 1)


def test_the_results_are_frozen():
    # Check, TrackingCheck and IdealTrajectories are frozen dataclasses: a verdict or a trajectory
    # handed to a caller cannot be edited behind the checks that produced it
    ex = unstable()
    chk = check_assumptions(ex.A, ex.B, ex.C, ex.A_M, ex.B_M, ex.C_M)
    it = ideal_trajectories(ex.A, ex.B, ex.C, ex.A_M, ex.B_M, ex.C_M)
    for obj, name, value in ((chk.checks["1"], "ok", False), (chk, "case", "B"), (it, "T11", it.T12)):
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, name, value)


def test_too_few_output_rows_are_refused():
    # C needs m rows (as many outputs as inputs) and C_M one row per plant output: a row short is
    # refused with the one-line message, like a row too many (test_ch09_assumptions)
    ex = unstable()
    with pytest.raises(ValueError, match=r"C: shape \(1, 4\), need \(2, 4\)"):
        check_assumptions(ex.A, ex.B, ex.C[:1], ex.A_M, ex.B_M, ex.C_M)
    with pytest.raises(ValueError, match=r"C_M: shape \(1, 4\), need \(2, 4\): one row per plant output"):
        check_assumptions(ex.A, ex.B, ex.C, ex.A_M, ex.B_M, ex.C_M[:1])


def test_a_reference_model_without_input_gives_trajectories_with_no_u_m():
    # B_M = None: x_M' = A_M x_M (Example 1's oscillator has no u_M). x* and u* of Eqs. 9-10 with
    # an empty u_M still solve Eq. 7 (x*' = T11 A_M x_M = A x* + B u* + d_i) and Eq. 8 (C x* + d_o = y_M)
    ex = missile()
    it = ideal_trajectories(ex.A, ex.B, ex.C, ex.A_M, None, ex.C_M)
    u_M = np.zeros(0)
    for xm in np.random.default_rng(5).normal(size=(3, ex.A_M.shape[0])):
        xs, us = it.x_star(xm, u_M, ex.d_i, ex.d_o), it.u_star(xm, u_M, ex.d_i, ex.d_o)
        rhs = ex.A @ xs + ex.B @ us + ex.d_i
        np.testing.assert_allclose(it.T11 @ ex.A_M @ xm, rhs, rtol=1e-9, atol=1e-9 * np.abs(ex.A @ xs).max())
        np.testing.assert_allclose(ex.C @ xs + ex.d_o, ex.C_M @ xm, rtol=1e-9, atol=1e-9)


def test_three_zeros_on_three_of_the_four_rank_test_points():
    # n = 6 states, m = 3 channels: det(M - s E) has degree n - m = 3, so the normal-rank test needs
    # n - m + 1 = 4 points. Three decoupled channels g_k(s) = 0.5 (s - z_k) / ((s + 10)(s + 1)),
    # A_k = diag(-10, -1), B_k = [1, 1], C_k = residues (below 10): scale = 10, and the zeros z_k
    # sit on the first three points 10 (0.7137 + 0.3191 k); only the fourth has full rank
    p = np.array([-10.0, -1.0])
    zk = 10.0 * (0.7137 + 0.3191 * np.arange(3))
    A, B, C = np.zeros((6, 6)), np.zeros((6, 3)), np.zeros((3, 6))
    for k, z in enumerate(zk):
        r = 0.5 * (p - z) / (p - p[::-1])
        assert np.abs(r).max() < 10.0
        A[2 * k : 2 * k + 2, 2 * k : 2 * k + 2] = np.diag(p)
        B[2 * k : 2 * k + 2, k] = 1.0
        C[k, 2 * k : 2 * k + 2] = r
    got = invariant_zeros(A, B, C)
    zc = control.ss(A, B, C, np.zeros((3, 3))).zeros()
    np.testing.assert_allclose(np.sort(zc.real), zk, rtol=1e-9)
    np.testing.assert_allclose(np.sort(got.real), zk, rtol=1e-9)
    np.testing.assert_allclose(got.imag, 0.0, atol=1e-9)


def test_the_servo_rank_floor_of_one_for_a_small_plant():
    # R = [[-a, a], [c, 0]] with a = 1e-3: |R| < 1, so the tolerance is 1e-9 x max(1, |R|) = 1e-9
    # itself (as for Assumption 2 and _pd). The smallest singular value (numpy's SVD) is 1.05e-9:
    # full rank; at 0.95e-9: rank 1, Assumption 1 fails
    a = 1e-3
    for sv, full in ((1.05e-9, True), (0.95e-9, False)):
        # sigma_1 sigma_2 = a |c| and sigma_1^2 + sigma_2^2 = 2 a^2 + c^2: c from sigma_2 = sv
        c = sv * np.sqrt((2 * a * a - sv * sv) / (a * a - sv * sv))
        R = np.array([[-a, a], [c, 0.0]])
        assert np.linalg.svd(R, compute_uv=False).min() == pytest.approx(sv, rel=1e-6)
        chk = check_assumptions([[-a]], [[a]], [[c]], AM1, None, CM1)
        assert chk.checks["1"].values["rank"] == (2 if full else 1) and chk.checks["1"].ok is full


def test_a_passing_assumption_gives_no_reason():
    # the book's Examples 1 and 2 pass Assumptions 1-4 (test_ch09_assumptions): each Check's why is
    # empty and failures() lists nothing
    for ex in (missile(), unstable()):
        chk = check_assumptions(ex.A, ex.B, ex.C, ex.A_M, ex.B_M, ex.C_M)
        assert [c.why for c in chk.checks.values()] == ["", "", "", ""]
        assert chk.failures() == []


def test_cb_zero_floor_of_one_for_small_b_and_c():
    # |B| |C| = 5e-4 < 1: CB = 0 means |CB| <= 1e-9 x max(1, |B| |C|) = 1e-9. CB = 1.05e-9 > 0 is
    # not zero (Case B); CB = 0.95e-9 is (Case A: CAB = 5e-4 - 3e-3 c2 > 0)
    for cb, case in ((1.05e-9, "B"), (0.95e-9, "A")):
        c2 = cb / 1e-3
        chk = _case([[0.0], [1e-3]], [[0.5, c2]])
        assert chk.checks["4"].values["CB"][0][0] == pytest.approx(cb, rel=1e-12)
        assert chk.case == case


def test_a_tiny_cb_read_as_zero_leaves_a_zero_the_normal_form_lacks():
    # G(s) = (10 + 5e-9 s) / (s^2 + 3 s + 2): CB = 5e-9 is zero to the tolerance (Case A, whose
    # normal form has n - 2 m = 0 zero-dynamics states), but the plant has one finite zero,
    # s = -10 / 5e-9 = -2e9: Assumption 3 reports the count
    chk = _case([[0.0], [1.0]], [[10.0, 5e-9]])
    assert chk.case == "A"
    np.testing.assert_allclose(chk.zeros, [-2e9], rtol=1e-6)
    assert not chk.checks["3"].ok
    assert chk.checks["3"].why == "1 finite zeros, but the normal form of Case A has 0 zero-dynamics states"


@pytest.mark.parametrize("z", [5e9, 9.5e9])
def test_a_zero_within_the_finite_threshold_is_counted(z):
    # the other side of test_a_zero_beyond_the_finite_threshold_is_a_count_mismatch: G(s) =
    # (1 + d)/(s + 1000) - 1/(s + 2000) has the one zero -(1000 + 2000 d)/d (its numerator is
    # d s + 1000 + 2000 d); d = 1000/(z - 2000) puts it at -z, inside the 1e10 the QZ test counts
    # as finite: Case B's one zero-dynamics state is there, Assumption 3 holds
    d = 1000.0 / (z - 2000.0)
    chk = check_assumptions(
        1e3 * np.diag([-1.0, -2.0]), np.array([[1.0], [1.0]]), np.array([[1 + d, -1.0]]), AM1, None, CM1
    )
    assert chk.case == "B"
    np.testing.assert_allclose(chk.zeros, [-(1000 + 2000 * d) / d], rtol=1e-6)
    assert chk.checks["3"].ok and chk.checks["3"].why == ""


def test_pd_with_an_exact_tolerance():
    # tol = 0: the tests are exact. A symmetric matrix is symmetric (|M - M^T| = 0 <= 0), and
    # "> 0" is strict: a singular positive semidefinite matrix (eigenvalue exactly 0) is not > 0
    S = np.array([[2.0, 0.5], [0.5, 1.0]])
    sym, pd, lam = _pd(S, tol=0.0)
    assert sym and pd and lam == pytest.approx(1.5 - np.sqrt(0.5), rel=1e-12)  # eigenvalues 1.5 +- sqrt(0.5)
    assert _pd(np.diag([1.0, 0.0]), tol=0.0)[:2] == (True, False)
    assert _pd(np.array([[1.0, 1e-15], [0.0, 1.0]]), tol=0.0)[0] is False


def _two_channel_case_a(e):
    # two decoupled double-integrator-like channels (test_each_reason_of_assumption_4): CB = 0
    # exactly and CAB = [[1, e], [0, 1]]
    A = np.array([[0.0, 1.0, 0.0, 0.0], [-1.0, -2.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, -1.0, -2.0]])
    B = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    C = np.array([[1.0, 0.0, e, 0.0], [0.0, 0.0, 1.0, 0.0]])
    return A, B, C


def test_the_tolerance_argument_governs_the_symmetry_of_cab_too():
    # check_assumptions(tol=...) is the relative tolerance of every rank, zero and symmetry test: an
    # asymmetry of 1e-12 in CAB is symmetric at the default 1e-9 (Case A) and not with exact tests
    # (tol = 0); one of 1e-7 is not symmetric at 1e-9 and is at tol = 1e-6
    AM, CM = np.diag([-1.0, -2.0]), np.eye(2)
    for e, tol, case in ((1e-12, TOL, "A"), (1e-12, 0.0, None), (1e-7, TOL, None), (1e-7, 1e-6, "A")):
        A, B, C = _two_channel_case_a(e)
        chk = check_assumptions(A, B, C, AM, None, CM, tol=tol)
        assert chk.checks["4"].values["CB"] == [[0.0, 0.0], [0.0, 0.0]]
        assert chk.case == case, (e, tol)
        if case is None:
            assert (
                chk.checks["4"].why
                == "CB = 0 but CAB is not > 0: not symmetric (its symmetric part is positive definite)"
            )


def test_the_reference_rank_is_relative_to_a_big_observability_matrix():
    # O = [C_M; C_M A_M] = diag(5, sv) (C_M = [5, 0], A_M = [[0, sv / 5], [-1, -1]]), singular
    # values 5 and sv: the tolerance is 1e-9 x max(1, |O|) = 5e-9, so sv = 5.25e-9 is full rank
    # and 4.75e-9 is not
    for sv, full in ((5.25e-9, True), (4.75e-9, False)):
        A_M, C_M = np.array([[0.0, sv / 5.0], [-1.0, -1.0]]), np.array([[5.0, 0.0]])
        np.testing.assert_allclose(np.linalg.svd(np.vstack([C_M, C_M @ A_M]), compute_uv=False), [5.0, sv], rtol=1e-12)
        chk = check_assumptions([[-1.0]], [[1.0]], [[1.0]], A_M, None, C_M)
        assert chk.checks["2"].values["rank"] == (2 if full else 1) and chk.checks["2"].ok is full


def test_a_reference_pole_near_a_plant_zero_is_judged_by_the_gap_1e_8():
    # Example 2's zero z = -3 - sqrt 5 (a root of s^2 + 6 s + 4, the notes); lambda(M11) holds 1/z,
    # so a reference pole p = z (1 + delta) gives lambda(M11) p - 1 = delta: the Stein equation is
    # called singular below |delta| = 1e-8 (test_ch09: delta = 0 fails, 0.1 passes)
    ex = unstable()
    z = -3.0 - np.sqrt(5.0)
    for delta, ok in ((1.05e-8, True), (0.95e-8, False)):
        chk = check_assumptions(ex.A, ex.B, ex.C, np.diag([z * (1 + delta), 0.3]), None, np.eye(2))
        assert chk.checks["1"].values["min_abs_product_minus_1"] == pytest.approx(delta, rel=1e-6)
        assert chk.checks["1"].ok is ok


def test_zeros_on_or_right_of_the_imaginary_axis_fail_assumption_3():
    # Assumption 3 needs every invariant zero in the open left half plane: G(s) = s / ((s+1)(s+2))
    # (controllable form) has its zero at the origin, G(s) = (s - 0.5) / ((s+1)(s+2)) at 0.5
    A = np.array([[0.0, 1.0], [-2.0, -3.0]])
    for num, z in (([0.0, 1.0], 0.0), ([-0.5, 1.0], 0.5)):
        chk = check_assumptions(A, [[0.0], [1.0]], [num], AM1, None, CM1)
        np.testing.assert_allclose(chk.zeros, [z], atol=1e-12)
        assert not chk.checks["3"].ok
        assert chk.checks["3"].why == f"invariant zero with real part {z:.4g} >= 0 (non-minimum phase)"
