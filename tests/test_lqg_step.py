"""The MV LQG's pieces on small systems worked independently: the engine step (filter update,
command, time update) against the equations in numpy, the sampled LQ gain with a control weight
against python-control's dlqr with the cross term (weights by quadrature of the continuous cost),
the padding over the states the law does not act on, and the refusals."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest
from scipy.integrate import quad_vec
from scipy.linalg import expm

from looplab.controllers.lqg import MVLQG, design_mv_lqg, dss_step, kalman_gain, lq_gain


def test_step_is_filter_then_law_then_prediction():
    rng = np.random.default_rng(3)
    n = 3
    F, g, kf, d, L = (
        rng.normal(0, 0.5, (n, n)),
        rng.normal(0, 1, n),
        rng.normal(0, 1, n),
        rng.normal(0, 1, n),
        rng.normal(0, 1, n),
    )
    lq = MVLQG(L, kf, F, g, np.eye(n), d, 0.1)
    p, s = lq.pack(), lq.initial_state()
    assert s.shape == (2 * n,) and not s.any()
    xhat = np.zeros(n)  # x_{i|i-1}
    for y, r in zip(rng.normal(0, 1, 12), rng.normal(0, 0.2, 12)):
        xf = xhat + kf * (y - r - d @ xhat)  # x_{i|i}
        u = L @ xf
        xhat = F @ xf + g * u
        assert dss_step(s, p, y, 0.0, r, 0.0, 0.0) == pytest.approx(u, rel=1e-12, abs=1e-14)
        np.testing.assert_allclose(s[:n], xhat, rtol=1e-12, atol=1e-14)


def weights_by_quadrature(A, b, dy, h):
    """(1/h) int_0^h [F(t) g(t)]' d d' [F(t) g(t)] dt, g(t) = int_0^t e^{As} b ds."""
    n = len(b)

    def integrand(t):
        E = expm(np.block([[A, b[:, None]], [np.zeros((1, n + 1))]]) * t)
        Fg = E[:n, :]  # [F(t) g(t)]
        return Fg.T @ np.outer(dy, dy) @ Fg

    Q, _ = quad_vec(integrand, 0.0, h, epsabs=1e-13, epsrel=1e-12)
    return Q / h


@pytest.mark.parametrize("lam", [0.0, 0.5])
def test_lq_gain_is_dlqr_with_the_cross_term_and_pads_the_other_states(lam):
    # plant states 0, 1 (a lag and an integrator); state 2 a filter that reads the plant
    A = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 0.0, -3.0]])
    b = np.array([1.0, 0.0, 0.0])
    dy = np.array([0.5, 1.0, 0.0])
    h = 0.3
    idx = [0, 1]
    k = lq_gain(A, b, dy, idx, h, lam)
    assert k[2] == 0.0
    Ap, bp = A[np.ix_(idx, idx)], b[idx]
    Q = weights_by_quadrature(Ap, bp, dy[idx], h)
    sysd = ct.c2d(ct.ss(Ap, bp[:, None], np.eye(2), np.zeros((2, 1))), h, "zoh")
    K, _, _ = ct.dlqr(sysd.A, sysd.B, Q[:2, :2], Q[2:, 2:] + lam, Q[:2, 2:])
    np.testing.assert_allclose(k[idx], np.ravel(K), rtol=1e-7)


def test_design_uses_minus_the_lq_gain():
    A = np.array([[-1.0, 0.0], [1.0, -2.0]])  # state 1 a filter of state 0
    b, C = np.array([1.0, 0.0]), np.array([[1.0], [0.0]])
    dy = np.array([1.0, 0.0])
    lq = design_mv_lqg(A, b, C, dy, dy, [0], 0.2)
    np.testing.assert_allclose(lq.L, -lq_gain(A, b, dy, [0], 0.2))
    assert lq.h == 0.2 and lq.L[1] == 0.0


@pytest.mark.parametrize("lam", [-0.1, math.nan])
def test_a_negative_control_weight_is_refused(lam):
    with pytest.raises(ValueError, match=r"^lam=-?\w+(\.\d+)?: the control weight must be >= 0$"):
        lq_gain(np.array([[-1.0]]), np.array([1.0]), np.array([1.0]), [0], 0.1, lam)


def test_plant_states_reading_other_states_are_refused():
    # state 0 (plant) reads state 1 (not in plant_idx): the law cannot ignore it
    A = np.array([[-1.0, 2.0], [0.0, -1.0]])
    with pytest.raises(ValueError, match=r"^plant_idx: the plant states must not depend on the other states$"):
        lq_gain(A, np.array([1.0, 0.0]), np.array([1.0, 0.0]), [0], 0.1)


def test_kalman_gain_of_a_dense_model_is_the_riccati_fixed_point():
    F = np.array([[0.5, 0.2], [-0.1, 0.7]])
    G = np.array([[1.0], [0.3]])
    W, d = G @ G.T, np.array([1.0, 0.5])
    S = W.copy()
    for _ in range(2000):  # Eq. 49 as a fixed-point iteration, no measurement noise
        Sd = S @ d
        S = W + F @ (S - np.outer(Sd, Sd) / (d @ Sd)) @ F.T
    np.testing.assert_allclose(kalman_gain(F, W, d), S @ d / (d @ S @ d), rtol=1e-9)


def test_kalman_gain_without_noise_is_refused_not_nan():
    # W = 0: Sigma = 0 and d' Sigma d = 0, no gain exists (it used to come back as nan)
    with (
        np.errstate(all="ignore"),
        pytest.raises(ValueError, match=r"^kalman_gain: the filter Riccati equation has no reliable solution"),
    ):
        kalman_gain(np.array([[1.0, 1.0], [0.0, 1.0]]), np.zeros((2, 2)), np.array([1.0, 0.0]))
