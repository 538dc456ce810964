"""Theorem 3 (gamma_2 > 1), condition (17), the cone's factor R and the gamma checks of the
data-driven loop shaping (book ch. 7), each against the geometry worked here in numpy.

(18) ``||u|| < gamma_2 ||e + u||`` with gamma_2 > 1 expands to
``||u + e~||^2 > ||e~||^2 / gamma_2^2`` with ``e~ = gamma_2^2 / (gamma_2^2 - 1) e`` (Eq. 37):
u must stay outside the sphere of centre ``-e~`` and radius ``||e~|| / gamma_2``. Theorem 3 is
Theorem 1's tangent half-space to that sphere at the point ``u0`` where the segment from the
centre to the stabilising ``u_a`` crosses it: ``<u0 + e~, u> >= <u0 + e~, u0>``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from looplab.tuning.ddls import constraints as C


def _data(seed, n=200, m=2, v=3):
    rng = np.random.default_rng(seed)
    e = rng.normal(size=(n, m))
    Phi = rng.normal(size=(m, n, v))
    w = rng.uniform(0.01, 0.05, size=n)  # uneven quadrature weights
    return C.DataSet(e, Phi, w), e, Phi, w


def _ip(w, a, b):
    return float(np.sum(w[:, None] * a * b))


def _u(Phi, x):
    m, _, v = Phi.shape
    X = np.asarray(x).reshape(m, v)
    return np.stack([Phi[i] @ X[i] for i in range(m)], axis=1)


def _rows(w, r, Phi):
    m, _, v = Phi.shape
    return np.concatenate([[np.sum(w * r[:, i] * Phi[i][:, k]) for k in range(v)] for i in range(m)])


@pytest.mark.parametrize(("seed", "gamma2"), [(1, 1.3), (2, 2.0), (3, 1.05)])
def test_theorem3_is_the_tangent_half_space_of_eq37s_sphere(seed, gamma2):
    d, e, Phi, w = _data(seed)
    x_a = np.random.default_rng(50 + seed).normal(size=Phi.shape[0] * Phi.shape[2])
    lin = C.theorem3(d, gamma2, x_a)
    et = gamma2**2 / (gamma2**2 - 1) * e
    radius = np.sqrt(_ip(w, et, et)) / gamma2
    ua = _u(Phi, x_a)
    q = ua + et
    u0 = -et + radius * q / np.sqrt(_ip(w, q, q))
    nrm = u0 + et
    np.testing.assert_allclose(lin.a, _rows(w, nrm, Phi), rtol=1e-10, atol=1e-14)
    assert lin.b == pytest.approx(_ip(w, nrm, u0), rel=1e-10)
    # q0: u0 = q0 u_a - (1 - q0) e~
    assert lin.q0 == pytest.approx(radius / np.sqrt(_ip(w, q, q)), rel=1e-10)
    assert lin.kind == "theorem3"
    # every gain vector in the half-space satisfies (18) with gamma_2
    rng = np.random.default_rng(seed)
    inside = 0
    for _ in range(300):
        x = rng.normal(size=x_a.size) * 3
        if lin.a @ x > lin.b:
            inside += 1
            assert C.ratio_18(d, x) < gamma2
    assert inside > 10


def test_satisfies_17_is_the_strict_ratio_of_norms():
    d, e, Phi, w = _data(7)
    x = np.random.default_rng(8).normal(size=6)
    wv = e + _u(Phi, x)
    r_ref = np.sqrt(_ip(w, e, e) / _ip(w, wv, wv))
    ok, r = C.satisfies_17(d, x, 10.0)
    assert ok and r == pytest.approx(r_ref, rel=1e-12)
    assert C.satisfies_17(d, x, r * 1.01)[0] is True
    assert C.satisfies_17(d, x, r)[0] is False  # (17) is strict
    assert C.satisfies_17(d, x, r * 0.99)[0] is False


def test_theorem1_half_space_implies_17():
    d, _e, _Phi, _w = _data(9)
    x_a = np.random.default_rng(10).normal(size=6)
    lin = C.theorem1(d, 1.4, x_a)
    rng = np.random.default_rng(11)
    hits = 0
    for _ in range(300):
        x = rng.normal(size=6) * 3
        if lin.a @ x > lin.b:
            hits += 1
            assert C.satisfies_17(d, x, 1.4)[0]
    assert hits > 10


def test_a_zero_tangent_point_is_refused():
    # e in the span of the regressors and K_a cancelling it: u_a + e = 0, no tangent point
    rng = np.random.default_rng(3)
    Phi = rng.normal(size=(2, 50, 2))
    x_a = np.array([0.5, -1.0, 2.0, 0.3])
    d0 = C.DataSet(np.zeros((50, 2)), Phi, np.full(50, 0.1))
    e = -d0.u(x_a)
    d = C.DataSet(e, Phi, np.full(50, 0.1))
    with pytest.raises(ValueError, match="tangent point"):
        C.theorem1(d, 1.5, x_a)


@pytest.mark.parametrize("gamma1", [1.0, 0.5, 0.0, -2.0])
def test_theorem1_needs_gamma1_above_one(gamma1):
    d, *_ = _data(1, n=20)
    with pytest.raises(ValueError, match="gamma1"):
        C.theorem1(d, gamma1, np.ones(6))


@pytest.mark.parametrize("gamma2", [1.0, 0.5, 0.0])
def test_theorem3_needs_gamma2_above_one(gamma2):
    d, *_ = _data(1, n=20)
    with pytest.raises(ValueError, match="gamma2"):
        C.theorem3(d, gamma2, np.ones(6))


@pytest.mark.parametrize("gamma2", [0.0, -0.5, 1.0, 1.5])
def test_the_cone_is_for_gamma2_strictly_between_zero_and_one(gamma2):
    d, *_ = _data(1, n=20)
    with pytest.raises(ValueError, match="gamma2"):
        C.theorem2_cone(d, gamma2)


@pytest.mark.parametrize(("m", "v"), [(3, 2), (3, 1), (1, 3)])
def test_cone_factor_is_square_m_v_and_gives_the_norm_of_u(m, v):
    d, e, Phi, w = _data(5, n=80, m=m, v=v)
    cone = C.theorem2_cone(d, 0.6)
    assert cone.R.shape == (m * v, m * v)
    assert cone.beta == pytest.approx(1 / 0.36 - 1, rel=1e-12)
    x = np.random.default_rng(6).normal(size=m * v)
    u = _u(Phi, x)
    assert float(np.sum((cone.R @ x) ** 2)) == pytest.approx(_ip(w, u, u), rel=1e-10)
    np.testing.assert_allclose(cone.p, 2 * _rows(w, e, Phi), rtol=1e-12)


def test_cone_factor_of_collinear_regressors_is_finite():
    # a rank-deficient Gram matrix: eigh may return -1e-16 for its zero eigenvalue
    for seed in range(6):
        rng = np.random.default_rng(seed)
        a = rng.normal(size=(50, 1))
        Phi = np.stack([np.hstack([a, 2 * a, 0.5 * a])] * 2)
        d = C.DataSet(rng.normal(size=(50, 2)), Phi, np.full(50, 0.1))
        R = C.theorem2_cone(d, 0.5).R
        assert np.isfinite(R).all()
        x = rng.normal(size=6)
        u = _u(Phi, x)
        assert float(np.sum((R @ x) ** 2)) == pytest.approx(_ip(d.weights, u, u), rel=1e-9)


def test_data_sets_and_constraints_are_frozen():
    d, *_ = _data(1, n=10)
    lin = C.theorem2_linear(d)
    cone = C.theorem2_cone(d, 0.5)
    for obj, field in ((d, "e"), (lin, "b"), (cone, "c")):
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, field, None)
