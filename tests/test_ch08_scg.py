"""Scaled conjugate gradient (tuning/scg.py): n steps on an n-dimensional quadratic, and the
same minimisers as scipy's conjugate gradient."""

import numpy as np
import pytest
from scipy.optimize import minimize, rosen, rosen_der

from looplab.tuning.scg import scg


def _quadratic(n, seed, cond=10.0):
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    H = q @ np.diag(np.geomspace(1.0, cond, n)) @ q.T
    b = rng.standard_normal(n)
    return H, b, (lambda x: 0.5 * x @ H @ x - b @ x), (lambda x: H @ x - b)


@pytest.mark.parametrize("n", [2, 5, 10])
def test_an_n_dimensional_quadratic_is_solved_in_at_most_n_steps(n):
    H, b, f, g = _quadratic(n, n)
    x_star = np.linalg.solve(H, b)
    # the starting lambda perturbs the first step's curvature by lambda0 |p|^2: made tiny here,
    # so that the n-step property of exact conjugate gradient shows to rounding
    r = scg(f, np.zeros(n), g, maxiter=n, gtol=0.0, lambda0=1e-14)
    assert r.nit <= n
    assert np.linalg.norm(r.x - x_star) < 1e-9 * np.linalg.norm(x_star)
    # with the default lambda0 (1e-6) n steps still leave the gradient 1e-4 of where it began
    r = scg(f, np.zeros(n), g, maxiter=n, gtol=0.0)
    assert np.linalg.norm(g(r.x)) < 1e-4 * np.linalg.norm(b)


def test_fewer_than_n_steps_do_not_solve_a_quadratic_with_distinct_eigenvalues():
    # the n-step property is not an accident of an easy problem: n - 2 steps fall short
    n = 10
    _, b, f, g = _quadratic(n, 3)
    r = scg(f, np.zeros(n), g, maxiter=n - 2, gtol=0.0, lambda0=1e-14)
    assert np.linalg.norm(g(r.x)) > 1e-5 * np.linalg.norm(b)


def test_scg_and_scipy_cg_find_the_same_minimum_of_rosenbrock():
    x0 = np.array([-1.2, 1.0, -0.5, 0.8])
    ours = scg(rosen, x0, rosen_der, maxiter=5000, gtol=1e-9)
    ref = minimize(rosen, x0, jac=rosen_der, method="CG", options={"gtol": 1e-9, "maxiter": 20000})
    assert ours.success and ref.success
    assert np.allclose(ours.x, ref.x, atol=1e-6)
    assert np.allclose(ours.x, 1.0, atol=1e-6)
    assert np.all(np.diff(ours.history) <= 0)  # SCG never accepts a rise


def test_scg_and_scipy_cg_agree_on_a_quadratic():
    # condition 1e3: SCG's acceptance test compares function values, whose rounding sets a floor
    # near |grad| ~ 1e-7 here, so the tolerance is 1e-6
    H, b, f, g = _quadratic(8, 11, cond=1e3)
    ours = scg(f, np.ones(8), g, maxiter=500, gtol=1e-6)
    ref = minimize(f, np.ones(8), jac=g, method="CG", options={"gtol": 1e-6})
    x_star = np.linalg.solve(H, b)
    assert ours.success and ref.success
    assert np.allclose(ours.x, x_star, atol=1e-5) and np.allclose(ref.x, x_star, atol=1e-5)
    assert ours.fun == pytest.approx(ref.fun, rel=1e-10)


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="sigma"):
        scg(rosen, np.zeros(2), rosen_der, sigma=0.0)
    with pytest.raises(ValueError, match="maxiter"):
        scg(rosen, np.zeros(2), rosen_der, maxiter=-1)
