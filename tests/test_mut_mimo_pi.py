"""tuning/mimo_pi.py (book chapter 1, Sect. 4) beyond the printed tables: the M3 gains from
python-control's frequency response, the refusals and edges of each scalar, the Lyapunov
cost's P from the Kronecker form of Eq. 33 (not scipy's solver), its Q readings and norms,
the chapter's weights (Q = 1e6 I, R = 0.001 I, ../shared/notes/book-ch01-03.md), and the
Nelder-Mead search of the scalars against a one-dimensional search of the same cost."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from looplab.tuning.mimo_pi import align, closed_loop, lyapunov_cost, optimise_scalars, tune

A = np.array([[-2.0, 0.3, 0.0], [0.1, -1.0, 0.2], [0.0, 0.4, -3.0]])
B = np.array([[1.0, 0.2], [0.0, 0.5], [0.3, 1.0]])
C = np.array([[1.0, 0.0, 0.5], [0.0, 1.0, 0.0]])
SYS = (A, B, C)


def _kron_p(Ac, Qt):
    """P of Ac' P + P Ac + Qt = 0 by the Kronecker form (column stacking)."""
    n = Ac.shape[0]
    K = np.kron(np.eye(n), Ac.T) + np.kron(Ac.T, np.eye(n))
    return np.linalg.solve(K, -Qt.reshape(-1, order="F")).reshape((n, n), order="F")


def test_m3_aligns_the_frequency_response_at_the_bandwidth():
    w_b = 0.7
    g = tune(SYS, "M3", rho=2.0, eps=0.5, w_b=w_b)
    Gb = control.ss(A, B, C, np.zeros((2, 2)))(1j * w_b)  # python-control's G(j w_b)
    K = align(Gb)
    np.testing.assert_allclose(g.K, K, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(g.kp, 2.0 * K, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(g.ki, 0.5 * K, rtol=1e-12, atol=1e-14)
    assert g.extra == {"w_b": w_b} and g.method == "M3" and (g.rho, g.eps) == (2.0, 0.5)
    # ALIGN's sign choice: each loop's own gain (G K)_ii has a positive real part
    assert np.all(np.diag(Gb @ K).real > 0)
    for bad in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ValueError, match="w_b="):
            tune(SYS, "M3", w_b=bad)
    # the default bandwidth is 1 rad per time unit
    np.testing.assert_allclose(tune(SYS, "M3").K, align(control.ss(A, B, C, np.zeros((2, 2)))(1j)), rtol=1e-12)


def test_align_picks_the_sign_with_positive_diagonal():
    # a real G: ALIGN is G^-1 (G K = I); -G likewise: (-G)^-1 with (G K)_ii = +1
    G = np.array([[-2.0, 1.0], [0.5, -3.0]])
    np.testing.assert_allclose(align(G), np.linalg.inv(G), atol=1e-12)
    np.testing.assert_allclose(G @ align(G), np.eye(2), atol=1e-12)
    # a G whose inverse of the real part leaves a column with a negative phase: still + on the diagonal
    Gc = np.array([[-1.0 + 2.0j, 0.3], [0.2j, 1.0 - 0.5j]])
    K = align(Gc)
    assert np.all(np.diag(Gc @ K).real > 0)
    with pytest.raises(ValueError, match="align: need a square matrix"):
        align(np.ones((2, 3)))
    with pytest.raises(ValueError, match="align: need a square matrix"):
        align(np.ones((3, 2)))
    with pytest.raises(ValueError, match="align: need a square matrix"):
        align(np.ones(3))


def test_methods_keep_their_matrices_and_scalars():
    G0 = -C @ np.linalg.solve(A, B)
    m1 = tune(SYS, "M1", rho=5.0, eps=2.0)
    np.testing.assert_allclose(m1.K, np.linalg.inv(G0), rtol=1e-12)
    assert m1.kp.shape == (2, 2) and not m1.kp.any() and m1.extra == {} and m1.rho == 5.0
    m2 = tune(SYS, "M2", rho=2.0, eps=3.0)
    np.testing.assert_allclose(m2.extra["Kc"], np.linalg.inv(C @ B), rtol=1e-12)
    np.testing.assert_allclose(m2.ki, 3.0 * np.linalg.inv(G0), rtol=1e-12)
    np.testing.assert_allclose(m2.K, np.linalg.inv(G0), rtol=1e-12)
    m4 = tune(SYS, "M4", rho=2.0, eps=3.0, alpha=0.25)
    K4 = np.linalg.inv(0.25 * G0 + 0.75 * C @ B)
    np.testing.assert_allclose(m4.K, K4, rtol=1e-12)
    np.testing.assert_allclose(m4.kp, 2.0 * K4, rtol=1e-12)
    np.testing.assert_allclose(m4.ki, 3.0 * K4, rtol=1e-12)
    assert m4.extra == {"alpha": 0.25} and isinstance(m4.rho, float) and isinstance(m4.eps, float)
    # the defaults rho = eps = 1, alpha = 0.5
    d = tune(SYS, "M4")
    np.testing.assert_allclose(d.kp, np.linalg.inv(0.5 * G0 + 0.5 * C @ B), rtol=1e-12)
    np.testing.assert_allclose(d.ki, d.kp, rtol=0)
    # a python-control state space is read like the tuple
    np.testing.assert_allclose(tune(control.ss(A, B, C, 0), "M4").K, d.K, rtol=1e-12)


def test_scalars_are_refused_outside_their_ranges():
    for m in ("M0", "m1", ""):
        with pytest.raises(ValueError, match=r"method=.*allowed M1, M2, M3, M4"):
            tune(SYS, m)
    for name in ("rho", "eps"):
        for bad in (-1e-12, -1.0, math.inf, math.nan):
            with pytest.raises(ValueError, match=f"{name}="):
                tune(SYS, "M2", **{name: bad})
        assert getattr(tune(SYS, "M2", **{name: 0.0}), name) == 0.0  # zero is allowed
    for bad in (-1e-9, 1 + 1e-9, 2.0, math.nan):
        with pytest.raises(ValueError, match="alpha="):
            tune(SYS, "M4", alpha=bad)
    assert tune(SYS, "M4", alpha=0.0).extra["alpha"] == 0.0 and tune(SYS, "M4", alpha=1.0).extra["alpha"] == 1.0
    with pytest.raises(ValueError, match=r"^tune: the plant is 2 x 1; the methods need a square plant$"):
        tune((A, B[:, :1], C), "M1")
    with pytest.raises(ValueError, match=r"^tune: the plant is 1 x 2; the methods need a square plant$"):
        tune((A, B, C[:1]), "M1")
    for bad in ((A, B, C[:, :2]), (A[:2], B, C), (A[:, :2], B, C), (A, B[:2], C)):
        with pytest.raises(ValueError, match="state space: A"):
            tune(bad, "M1")


def _cost(kp, ki, q, r, q_on, sys=SYS):
    A_, B_, C_ = sys
    n, m = A_.shape[0], C_.shape[0]
    Ac = np.block([[A_ - B_ @ kp @ C_, B_ @ ki], [-C_, np.zeros((m, m))]])
    Kz = np.hstack([-kp @ C_, ki])
    if q_on == "integrators":
        Q = np.zeros((n + m, n + m))
        Q[n:, n:] = q * np.eye(m)
    else:
        Cz = np.hstack([C_, np.zeros((m, m))])
        Q = q * Cz.T @ Cz
    return _kron_p(Ac, Q + r * Kz.T @ Kz)


@pytest.mark.parametrize("q_on", ["integrators", "outputs"])
def test_lyapunov_cost_is_the_kronecker_solution(q_on):
    g = tune(SYS, "M4", rho=0.8, eps=1.5, alpha=0.7)
    P, val = lyapunov_cost(SYS, g.kp, g.ki, q=10.0, r=0.1, q_on=q_on)
    Pk = _cost(g.kp, g.ki, 10.0, 0.1, q_on)
    np.testing.assert_allclose(P, Pk, rtol=1e-9, atol=1e-12 * np.abs(Pk).max())
    assert val == pytest.approx(np.linalg.eigvalsh(Pk).max(), rel=1e-9)
    assert lyapunov_cost(SYS, g.kp, g.ki, q=10.0, r=0.1, q_on=q_on, norm="fro")[1] == pytest.approx(
        np.sqrt((Pk**2).sum()), rel=1e-9
    )
    assert lyapunov_cost(SYS, g.kp, g.ki, q=10.0, r=0.1, q_on=q_on, norm="trace")[1] == pytest.approx(
        np.trace(Pk), rel=1e-9
    )
    # the chapter's weights are the defaults: Q = 1e6 I on the integrators, R = 0.001 I
    P0, v0 = lyapunov_cost(SYS, g.kp, g.ki)
    Pd = _cost(g.kp, g.ki, 1e6, 1e-3, "integrators")
    np.testing.assert_allclose(P0, Pd, rtol=1e-9, atol=1e-12 * np.abs(Pd).max())
    assert v0 == pytest.approx(np.linalg.eigvalsh(Pd).max(), rel=1e-9)


def test_lyapunov_cost_refusals_and_the_stability_edge():
    g = tune(SYS, "M4")
    with pytest.raises(ValueError, match="q_on='states': allowed integrators, outputs"):
        lyapunov_cost(SYS, g.kp, g.ki, q_on="states")
    with pytest.raises(ValueError, match="norm='inf': allowed 2, fro, trace"):
        lyapunov_cost(SYS, g.kp, g.ki, norm="inf")
    # an integrator plant without gains: A_c has eigenvalues at 0 exactly, no finite cost
    z = (np.zeros((1, 1)), np.ones((1, 1)), np.ones((1, 1)))
    assert lyapunov_cost(z, np.zeros((1, 1)), np.zeros((1, 1))) == (None, math.inf)
    Ac, _ = closed_loop(*z, np.zeros((1, 1)), np.zeros((1, 1)))
    assert np.max(np.linalg.eigvals(Ac).real) == 0.0


def _scalar_plant():
    # x' = -x + u, y = x: M1's ki = eps G(0)^-1 = eps
    return (np.array([[-1.0]]), np.array([[1.0]]), np.array([[1.0]]))


def test_m1_searches_eps_alone_and_finds_the_one_dimensional_minimum():
    sys = _scalar_plant()

    def cost(eps):
        P = _cost(np.zeros((1, 1)), np.array([[eps]]), 10.0, 0.1, "integrators", sys)
        return np.linalg.eigvalsh(P).max()

    ref = minimize_scalar(lambda le: cost(math.exp(le)), bounds=(-5, 5), method="bounded", options={"xatol": 1e-9})
    g, c = optimise_scalars(sys, "M1", {"rho": 3.0, "eps": 1.0}, q=10.0, r=0.1)
    assert g.method == "M1" and g.rho == 3.0  # M1 has no rho: it stays the start's
    assert math.log(g.eps) == pytest.approx(ref.x, abs=5e-4)
    assert c == pytest.approx(ref.fun, rel=1e-6)
    assert c == pytest.approx(lyapunov_cost(sys, g.kp, g.ki, 10.0, 0.1)[1], rel=1e-12)


def test_alpha_is_searched_on_its_logit_inside_zero_one():
    # M4 with rho and eps fixed: the best alpha of the cost, against a bounded scalar search
    start = {"rho": 0.5, "eps": 0.8, "alpha": 0.5}

    def cost(a):
        g = tune(SYS, "M4", rho=0.5, eps=0.8, alpha=a)
        return lyapunov_cost(SYS, g.kp, g.ki, q=10.0, r=0.1)[1]

    ref = minimize_scalar(cost, bounds=(1e-6, 1 - 1e-6), method="bounded", options={"xatol": 1e-10})
    g, c = optimise_scalars(SYS, "M4", start, q=10.0, r=0.1, free=("alpha",))
    assert (g.rho, g.eps) == (0.5, 0.8)
    assert 0 < g.extra["alpha"] < 1 and g.extra["alpha"] == pytest.approx(ref.x, abs=1e-3)
    assert c == pytest.approx(ref.fun, rel=1e-6) and c <= cost(0.5)


def test_the_search_passes_its_weights_and_norm_and_stops_at_maxiter():
    start = {"rho": 1.0, "eps": 1.0, "alpha": 0.9}
    g, c = optimise_scalars(SYS, "M4", start, q=10.0, r=0.1, q_on="outputs", norm="trace", free=("rho",))
    assert g.eps == 1.0 and g.extra["alpha"] == 0.9 and g.rho != 1.0
    assert c == pytest.approx(lyapunov_cost(SYS, g.kp, g.ki, 10.0, 0.1, "outputs", "trace")[1], rel=1e-12)
    # a short search stops above the full one; the default weights are the chapter's
    gd, cd = optimise_scalars(SYS, "M4", start, maxiter=3)
    assert cd == pytest.approx(lyapunov_cost(SYS, gd.kp, gd.ki, 1e6, 1e-3)[1], rel=1e-12)
    assert cd > optimise_scalars(SYS, "M4", start)[1]


def test_the_search_is_scipys_nelder_mead_on_the_logarithms():
    # the docstring's search, spelled out: log rho, log eps and logit alpha, xatol 1e-4, fatol 1e-9
    from scipy.optimize import minimize

    start = {"rho": 0.7, "eps": 1.3, "alpha": 0.8}

    def cost(z):
        rho, eps, alpha = math.exp(z[0]), math.exp(z[1]), 1 / (1 + math.exp(-z[2]))
        g = tune(SYS, "M4", rho=rho, eps=eps, alpha=alpha)
        return lyapunov_cost(SYS, g.kp, g.ki, 10.0, 0.1)[1]

    z0 = [math.log(0.7), math.log(1.3), math.log(0.8 / 0.2)]
    ref = minimize(cost, z0, method="Nelder-Mead", options={"maxiter": 400, "xatol": 1e-4, "fatol": 1e-9})
    g, c = optimise_scalars(SYS, "M4", start, q=10.0, r=0.1, free=("rho", "eps", "alpha"))
    assert c == pytest.approx(ref.fun, rel=1e-12)
    assert (g.rho, g.eps, g.extra["alpha"]) == pytest.approx(
        (math.exp(ref.x[0]), math.exp(ref.x[1]), 1 / (1 + math.exp(-ref.x[2]))), rel=1e-12
    )
    # no iteration: the best vertex of the initial simplex, the start among them
    g0, _ = optimise_scalars(SYS, "M4", start, q=10.0, r=0.1, free=("alpha",), maxiter=0)
    assert abs(g0.extra["alpha"] - 0.8) < 0.02


def test_only_the_methods_own_scalars_are_searched():
    sys = _scalar_plant()
    a = optimise_scalars(sys, "M1", {"eps": 1.0}, q=10.0, r=0.1, free=("eps",))
    b = optimise_scalars(sys, "M1", {"eps": 1.0}, q=10.0, r=0.1, free=("rho", "eps", "alpha", "w_b"))
    assert a[1] == b[1] and a[0].eps == b[0].eps
    c = optimise_scalars(SYS, "M2", {"rho": 1.0, "eps": 1.0}, q=10.0, r=0.1, free=("rho", "eps", "alpha"))
    d = optimise_scalars(SYS, "M2", {"rho": 1.0, "eps": 1.0}, q=10.0, r=0.1)
    assert c[1] == d[1] and (c[0].rho, c[0].eps) == (d[0].rho, d[0].eps)
    with pytest.raises(ValueError, match="free: 'gain' is not one of rho, eps, alpha, w_b"):
        optimise_scalars(SYS, "M2", {}, free=("gain",))


def test_a_missing_start_takes_tunes_defaults():
    # rho = eps = 1, alpha = 0.5 (tune's signature): M4 with only eps free and no iteration ends
    # at the start or its initial-simplex neighbour (5 % of the log, 0.00025 at log 1 = 0)
    g, _ = optimise_scalars(SYS, "M4", {}, q=10.0, r=0.1, free=("eps",), maxiter=0)
    assert g.rho == 1.0 and g.extra["alpha"] == 0.5 and abs(g.eps - 1.0) < 1e-3
    g2, _ = optimise_scalars(SYS, "M2", {}, q=10.0, r=0.1, free=("rho",), maxiter=0)
    assert g2.eps == 1.0 and abs(g2.rho - 1.0) < 1e-3


# scipy warns that the Lyapunov operator of these loops is near singular (it is: the point)
@pytest.mark.filterwarnings("ignore:Input .a. has an eigenvalue pair:RuntimeWarning")
def test_a_nearly_marginal_loop_has_no_negative_cost():
    # J = int z'Qz + u'Ru dt >= 0, so P is positive semidefinite for a stable loop. M4 with
    # eps = 2e-19 has two integrator poles at -2e-19: stable on paper, but the Lyapunov solve's
    # P (entries of 1e16) has eigenvalues of both signs, the largest -1.5, which a search from a
    # far start once returned as its (negative) minimum cost: no finite cost, as for an unstable loop
    g = tune(SYS, "M4", rho=0.0056841256683420015, eps=2.1193707293266726e-19, alpha=0.9999954683247297)
    Ac, _ = closed_loop(A, B, C, g.kp, g.ki)
    assert np.max(np.linalg.eigvals(Ac).real) < 0
    for norm in ("2", "fro", "trace"):
        P, v = lyapunov_cost(SYS, g.kp, g.ki, 10.0, 0.1, norm=norm)
        assert P is None and v == math.inf
    far = {"rho": math.exp(12.0), "eps": math.exp(-20.0), "alpha": 1 / (1 + math.exp(-10.0))}
    assert not optimise_scalars(SYS, "M4", far, q=10.0, r=0.1)[1] < 0
    # along eps -> 0 a finite cost comes with a positive semidefinite P, of which it is the largest eigenvalue
    for eps in np.logspace(-3.0, -19.0, 17):
        g = tune(SYS, "M4", rho=0.5, eps=eps, alpha=0.5)
        P, v = lyapunov_cost(SYS, g.kp, g.ki, 10.0, 0.1)
        if P is not None:
            lam = np.linalg.eigvalsh(0.5 * (P + P.T))
            assert lam[0] >= -1e-9 * lam[-1] and v == lam[-1] > 0


def _hidden(a_h):
    # SYS with a fourth state x4' = a_h x4 that no input reaches and no output sees: the same G(s)
    Ah = np.zeros((4, 4))
    Ah[:3, :3], Ah[3, 3] = A, a_h
    return Ah, np.vstack([B, np.zeros((1, 2))]), np.hstack([C, np.zeros((2, 1))])


def test_a_hidden_mode_is_free_when_stable_and_unstable_otherwise():
    g = tune(SYS, "M4", rho=0.8, eps=1.5, alpha=0.7)
    # stable (-0.7): z4 enters neither v nor u, so J costs nothing along it (P singular there)
    # and P is the visible loop's (the Kronecker form of Eq. 33), bordered by zeros
    P, v = lyapunov_cost(_hidden(-0.7), g.kp, g.ki, 10.0, 0.1)
    Pk = _cost(g.kp, g.ki, 10.0, 0.1, "integrators")
    keep = [0, 1, 2, 4, 5]  # z = [x1, x2, x3, x4, v1, v2]
    np.testing.assert_allclose(P[np.ix_(keep, keep)], Pk, rtol=1e-9, atol=1e-12 * np.abs(Pk).max())
    assert np.abs(P[3]).max() <= 1e-12 * np.abs(Pk).max()
    assert v == pytest.approx(np.linalg.eigvalsh(Pk).max(), rel=1e-9)
    # unstable (+0.5): the loop diverges along x4 though J would not see it: no finite cost
    assert lyapunov_cost(_hidden(0.5), g.kp, g.ki, 10.0, 0.1) == (None, math.inf)


def test_the_default_search_stops_after_400_iterations(monkeypatch):
    """The docstring's "at most ``maxiter`` iterations", default 400, on a cost that improves at
    every evaluation (so Nelder-Mead never converges and only the iteration limit stops it):
    the search evaluates the cost as often as scipy's own Nelder-Mead with maxiter=400 does."""
    import types

    from scipy.optimize import minimize

    import looplab.tuning.mimo_pi as mp

    calls = []

    def ever_better(*_args, **_kw):
        calls.append(1)
        return None, -float(len(calls))

    monkeypatch.setattr(mp, "lyapunov_cost", ever_better)
    monkeypatch.setattr(mp, "tune", lambda *a, **kw: types.SimpleNamespace(kp=None, ki=None))
    with np.errstate(over="ignore"):  # the simplex doubles each iteration: exp of its corners overflows
        mp.optimise_scalars(SYS, "M2", {"rho": 1.0, "eps": 1.0})
    ours = len(calls)
    calls.clear()
    opts = {"maxiter": 400, "xatol": 1e-4, "fatol": 1e-9}
    ref = minimize(lambda z: ever_better()[1], [0.0, 0.0], method="Nelder-Mead", options=opts)
    assert ref.nit == 400 and not ref.success  # the limit, not convergence, ended scipy's search
    assert ours == len(calls) > 400
