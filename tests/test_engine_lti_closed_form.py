"""engine/lti.py: the packed LTI kernels and the sampled-data integrals against closed forms.

For the scalar plant ``x' = -a x + b u + g w``: ``F = e^{-a h}``, ``g_d = (b / a)(1 - F)``,
``W = g^2 (1 - F^2) / (2 a)``; the period averages of ``x(t)^2`` are integrals of
exponentials; and the held-sample noise over ``nsub`` steps ``dt`` is the geometric sum
``W_d (1 - F_dt^{2 nsub}) / (1 - F_dt^2)``, ``W_d = Gamma^2 / dt``. For a 2-state plant the
integrals are checked by quadrature (scipy's ``quad_vec`` of ``expm``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad_vec
from scipy.linalg import expm

from looplab.engine.lti import LTIPlant, discretize, lti_deriv, lti_output, pack, period_quadratic, zoh_noise_covariance

A2 = np.array([[-1.0, 0.5], [0.2, -3.0]])
B2 = np.array([1.0, -2.0])
G2 = np.array([[0.3, 0.0], [0.1, 0.7]])
C2 = np.array([2.0, -1.0])


def test_the_packed_kernels_are_the_matrices():
    p = LTIPlant(A2, B2, G2, C2).pack()
    x, u, w = np.array([0.4, -1.2]), 0.7, np.array([1.5, -0.5])
    dx = np.zeros(2)
    lti_deriv(x, u, 0.0, w, p, dx)
    np.testing.assert_allclose(dx, A2 @ x + B2 * u + G2 @ w, rtol=1e-14)
    assert lti_output(x, p) == pytest.approx(C2 @ x, rel=1e-14)
    # a disturbance vector shorter than the plant's channels: the missing ones are 0
    lti_deriv(x, u, 0.0, w[:1], p, dx)
    np.testing.assert_allclose(dx, A2 @ x + B2 * u + G2[:, 0] * w[0], rtol=1e-14)


def test_a_plant_without_disturbances():
    plant = LTIPlant(A2, B2, [], C2)
    assert (plant.nx, plant.nw) == (2, 0)
    p = plant.pack()
    assert p[:2].tolist() == [2.0, 0.0]
    x, dx = np.array([1.0, 2.0]), np.zeros(2)
    lti_deriv(x, -1.0, 0.0, np.array([5.0]), p, dx)  # the engine's one-element placeholder
    np.testing.assert_allclose(dx, A2 @ x - B2, rtol=1e-14)
    assert lti_output(x, p) == pytest.approx(0.0, abs=1e-15)  # 2 - 2
    np.testing.assert_array_equal(p, pack(A2, B2, np.zeros((2, 0)), C2))


@pytest.mark.parametrize(
    ("kw", "msg"),
    [
        ({"A": [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]}, r"^A: must be square, got shape \(2, 3\)$"),
        ({"b": [1.0]}, r"^b: need 2 entries \(the state size\), got 1$"),
        ({"c": [1.0, 2.0, 3.0]}, r"^c: need 2 entries \(the state size\), got 3$"),
        ({"A": [[np.nan, 0.0], [0.0, 1.0]]}, r"^A: entries must be finite$"),
        ({"b": [np.inf, 0.0]}, r"^b: entries must be finite$"),
        ({"G": [[0.0], [np.nan]]}, r"^G: entries must be finite$"),
        ({"c": [0.0, -np.inf]}, r"^c: entries must be finite$"),
        ({"state_names": ("x",)}, r"^state_names: need 2 names, got 1$"),
    ],
)
def test_bad_matrices_are_named(kw, msg):
    args = {"A": A2, "b": B2, "G": G2, "c": C2, **kw}
    with pytest.raises(ValueError, match=msg):
        LTIPlant(**args)


def test_names_and_shapes_are_kept():
    plant = LTIPlant(A2, B2, G2[:, 0], C2, state_names=("p", "q"))
    assert plant.state_names == ("p", "q") and plant.G.shape == (2, 1) and plant.nw == 1


a, b, g, h = 1.5, 2.0, 0.8, 0.3


def test_scalar_discretisation_is_the_closed_form():
    F, gd, W = discretize([[-a]], [b], [[g]], h)
    E = math.exp(-a * h)
    assert F[0, 0] == pytest.approx(E, rel=1e-13)
    assert gd[0] == pytest.approx(b / a * (1 - E), rel=1e-13)
    assert W[0, 0] == pytest.approx(g * g * (1 - E * E) / (2 * a), rel=1e-12)
    for bad in (0.0, -0.1):
        with pytest.raises(ValueError, match=r"the sampling period must be > 0"):
            discretize([[-a]], [b], [[g]], bad)


def test_two_state_discretisation_by_quadrature():
    F, gd, W = discretize(A2, B2, G2, h)
    np.testing.assert_allclose(F, expm(A2 * h), rtol=1e-13)
    gq, _ = quad_vec(lambda s: expm(A2 * s) @ B2, 0.0, h, epsabs=1e-14)
    np.testing.assert_allclose(gd, gq, rtol=1e-10)
    Wq, _ = quad_vec(lambda s: expm(A2 * s) @ G2 @ G2.T @ expm(A2.T * s), 0.0, h, epsabs=1e-14)
    np.testing.assert_allclose(W, Wq, rtol=1e-10)


def test_scalar_period_quadratic_is_the_closed_form():
    """x(t) = E(t) x + (b/a)(1 - E(t)) u + noise, E(t) = e^{-a t}, M = m: Q holds the period
    averages of m [E, (b/a)(1 - E)]' [E, (b/a)(1 - E)]; qw = m g^2/(2a) (1 - (1 - e^{-2ah})/(2ah))."""
    m = 3.0
    Q, qw = period_quadratic([[-a]], [b], [[g]], [[m]], h)
    i1 = (1 - math.exp(-a * h)) / (a * h)  # mean of E
    i2 = (1 - math.exp(-2 * a * h)) / (2 * a * h)  # mean of E^2
    k = b / a
    want = m * np.array([[i2, k * (i1 - i2)], [k * (i1 - i2), k * k * (1 - 2 * i1 + i2)]])
    np.testing.assert_allclose(Q, want, rtol=1e-11)
    assert qw == pytest.approx(m * g * g / (2 * a) * (1 - i2), rel=1e-11)


def test_two_state_period_quadratic_by_quadrature():
    M = np.array([[2.0, 0.3], [0.3, 1.0]])
    Q, qw = period_quadratic(A2, B2, G2, M, h)

    def fg(t):
        Ab = np.zeros((3, 3))
        Ab[:2, :2], Ab[:2, 2] = A2, B2
        E = expm(Ab * t)
        return E[:2, :]  # [F(t) g(t)]

    Qq, _ = quad_vec(lambda t: fg(t).T @ M @ fg(t), 0.0, h, epsabs=1e-14)
    np.testing.assert_allclose(Q, Qq / h, rtol=1e-10)

    # int_0^h W(t) dt = int_0^h (h - s) e^{As} GG' e^{A's} ds (the order of integration swapped)
    IW, _ = quad_vec(lambda s: (h - s) * expm(A2 * s) @ G2 @ G2.T @ expm(A2.T * s), 0.0, h, epsabs=1e-14)
    assert qw == pytest.approx(np.trace(M @ IW) / h, rel=1e-9)


@pytest.mark.parametrize("nsub", [1, 4])
def test_held_sample_noise_is_a_geometric_sum(nsub):
    dt = h / nsub
    Fd = math.exp(-a * dt)
    gam = g * (1 - Fd) / a
    want = gam * gam / dt * (1 - Fd ** (2 * nsub)) / (1 - Fd * Fd)
    W = zoh_noise_covariance([[-a]], [[g]], h, nsub)
    assert W[0, 0] == pytest.approx(want, rel=1e-12)


def test_held_sample_noise_tends_to_the_continuous_covariance():
    exact = discretize(A2, B2, G2, h)[2]
    coarse = np.abs(zoh_noise_covariance(A2, G2, h, 2) - exact).max()
    fine = np.abs(zoh_noise_covariance(A2, G2, h, 64) - exact).max()
    assert fine < coarse / 10 and fine < 1e-3 * np.abs(exact).max()
    for bad in (0, 1.5):
        with pytest.raises(ValueError, match=r"^nsub=.*: must be a whole number >= 1$"):
            zoh_noise_covariance(A2, G2, h, bad)
