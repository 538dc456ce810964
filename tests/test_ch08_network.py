"""The chapter-8 surrogate network (studies/ch08/network.py): 80 weights, Eq. 14's tanh,
back-propagation against finite differences, SCG training on a known function."""

import numpy as np
import pytest

from looplab.studies.ch08.network import LAYERS, Scaling, forward, loss_and_grad, n_weights, nmse_r, train


def test_the_5_5_7_1_network_has_80_weights():
    # (5+1)*5 + (5+1)*7 + (7+1)*1 (sources note, Ch 8: 80 parameters)
    assert LAYERS == (5, 5, 7, 1)
    assert n_weights() == 80


def test_eq_14_is_tanh():
    x = np.linspace(-5, 5, 101)
    assert np.allclose(2.0 / (1.0 + np.exp(-2.0 * x)) - 1.0, np.tanh(x), rtol=0, atol=1e-15)


def test_backpropagation_equals_central_differences():
    rng = np.random.default_rng(4)
    X = rng.uniform(-1, 1, (30, 5))
    y = rng.standard_normal(30)
    th = rng.standard_normal(80) * 0.5
    _, g = loss_and_grad(th, X, y)
    h = 1e-6
    fd = np.array(
        [(loss_and_grad(th + h * e, X, y)[0] - loss_and_grad(th - h * e, X, y)[0]) / (2 * h) for e in np.eye(80)]
    )
    assert np.max(np.abs(g - fd)) < 1e-8 * max(1.0, np.max(np.abs(g)))
    # the loss is Eq. 18 summed over the patterns, halved and over their number
    assert loss_and_grad(th, X, y)[0] == pytest.approx(0.5 * np.mean((forward(th, X) - y) ** 2), rel=1e-12)


def test_a_wrong_output_weight_gradient_is_caught_by_the_check():
    # a 10 % error in one back-propagated layer would not pass the check above
    rng = np.random.default_rng(5)
    X = rng.uniform(-1, 1, (20, 5))
    y = rng.standard_normal(20)
    th = rng.standard_normal(80) * 0.5
    _, g = loss_and_grad(th, X, y)
    bad = g.copy()
    bad[-8:] *= 1.1
    h = 1e-6
    fd = np.array(
        [(loss_and_grad(th + h * e, X, y)[0] - loss_and_grad(th - h * e, X, y)[0]) / (2 * h) for e in np.eye(80)[-8:]]
    )
    assert np.max(np.abs(bad[-8:] - fd)) > 1e-4 * np.max(np.abs(fd))


def test_scg_trains_the_network_on_a_smooth_function_of_five_inputs():
    rng = np.random.default_rng(0)
    X = rng.uniform(0, 1, (220, 5))
    C = 10 ** (np.sin(2 * X[:, 0]) + X[:, 1] * X[:, 4] - 0.5 * X[:, 2] ** 2 + 0.3 * X[:, 3])
    Xt = rng.uniform(0, 1, (60, 5))
    Ct = 10 ** (np.sin(2 * Xt[:, 0]) + Xt[:, 1] * Xt[:, 4] - 0.5 * Xt[:, 2] ** 2 + 0.3 * Xt[:, 3])
    net = train(X, C, seed=1, maxiter=800)
    nmse, r = nmse_r(net.predict_target(Xt), net.scaling.target(Ct))
    assert r > 0.99 and nmse < 0.02
    assert np.all(np.diff(net.result.history) <= 0)


def test_nmse_and_r_against_numpy():
    a = np.array([1.0, 2.0, 3.5, 4.0])
    b = np.array([1.1, 1.9, 3.0, 4.4])
    nmse, r = nmse_r(a, b)
    assert nmse == pytest.approx(np.mean((a - b) ** 2) / np.var(b), rel=1e-12)
    assert r == pytest.approx(np.corrcoef(a, b)[0, 1], rel=1e-12)


def test_scaling_round_trips():
    X = np.array([[1.0, 0.25, 300, 100, 0.0], [25.0, 0.5, 800, 400, 1e6], [10, 0.3, 500, 200, 5e5]])
    C = np.array([1e-3, 2.0, 0.05])
    s = Scaling.fit(X, C)
    assert np.allclose(s.inputs(X).min(axis=0), -1) and np.allclose(s.inputs(X).max(axis=0), 1)
    assert np.allclose(s.criterion(s.target(C)), C, rtol=1e-12)
