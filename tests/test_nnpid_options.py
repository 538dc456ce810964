"""The NN-PID's options that the chapter's default does not run, against the module docstring's
equations written here in numpy matrices: the positional form (Eq. 3: Kp e + Ki Ts sum e +
Kd (e_k - e_{k-1})/Ts), Liu's Jacobian estimate from the command's increments, Liu's output-gain
derivative 2/(e^K + e^-K)^2, a saturating command, the loop's output and input indices; the
initial weights' range and the refusals."""

from __future__ import annotations

import math
import re

import control as ct
import numpy as np
import pytest

from looplab.controllers import nnpid as NN
from looplab.engine.frame import F_R, F_Y
from looplab.plants.lti import from_lti

U_MIN, U_MAX = -2.0, 3.0


def plant():
    # input 1's limits differ from input 0's: the loop must clip with input 0's
    return from_lti(
        ct.ss(-np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2))),
        outputs=["y0", "y1"],
        u_min=[U_MIN, -50.0],
        u_max=[U_MAX, 50.0],
    )


def frames(n, out, seed=4):
    rng = np.random.default_rng(seed)
    y = np.cumsum(rng.normal(0.0, 0.3, n))
    r = np.where(np.arange(n) < n // 3, 8.0, np.where(np.arange(n) < 2 * n // 3, -8.0, 1.0))  # saturates both ways
    fr = np.zeros((n, 5, 2))
    fr[:, F_Y, out], fr[:, F_R, out] = y, r
    fr[:, F_Y, 1 - out], fr[:, F_R, 1 - out] = 300.0, -200.0  # a decoy on the other output
    return fr


def reference(p: NN.NNPIDParams, fr, ts, out):
    """Eqs. 19-24 of the module docstring, all options, with the command clipped to [U_MIN, U_MAX]."""
    W, V = p.initial_weights()
    dW, dV = np.zeros_like(W), np.zeros_like(V)
    sc = np.array(p.gain_scale)
    e1 = e2 = u1 = u2 = du1 = total = 0.0
    y1 = fr[0, F_Y, out]
    us = []
    for f in fr:
        r, y = f[F_R, out], f[F_Y, out]
        e = r - y
        x = np.array([r, y, e, 1.0][: W.shape[1]])
        O = np.tanh(W @ x)
        N = V @ O
        K = sc * (1 + np.tanh(N)) / 2
        if p.form == "incremental":
            xp = np.array([e - e1, e, e - 2 * e1 + e2])
            u = u1 + K @ xp
        else:
            total += e
            xp = np.array([e, total * ts, (e - e1) / ts])
            u = K @ xp
        u = min(max(u, U_MIN), U_MAX)
        du = u - u1
        if p.jacobian == "one":
            jac = 1.0
        else:
            q = (y - y1) / ((u1 - u2 if p.jacobian == "sign" else du - du1) + 1e-7)
            jac = float(np.sign(q))
        dg = 2.0 / (np.exp(K) + np.exp(-K)) ** 2 if p.dg == "liu" else sc * (1 - np.tanh(N) ** 2) / 2
        d3 = e * jac * xp * dg
        d2 = (1 - O**2) * (V.T @ d3)
        dW = p.eta * np.outer(d2, x) + p.alpha * dW
        dV = p.eta * np.outer(d3, O) + p.alpha * dV
        W, V = W + dW, V + dV
        e2, e1, u2, u1, y1, du1 = e1, e, u1, u, y, du
        us.append(u)
    return np.array(us), W, V


@pytest.mark.parametrize(
    ("form", "jacobian", "dg", "bias", "out"),
    [
        ("positional", "sign", "exact", False, 0),
        ("positional", "one", "liu", True, 1),
        ("incremental", "liu", "exact", False, 1),
        ("incremental", "liu", "liu", True, 0),
        ("incremental", "one", "exact", False, 0),
        ("positional", "liu", "liu", False, 1),
    ],
)
def test_every_option_follows_the_equations(form, jacobian, dg, bias, out):
    p = NN.NNPIDParams(
        form=form,
        jacobian=jacobian,
        dg=dg,
        bias=bias,
        output=out,
        eta=0.05,
        alpha=0.3,
        seed=5,
        gain_scale=(0.2, 0.05, 0.1),
    )
    ts = 0.01
    fr = frames(90, out)
    ctrl = NN.nnpid(p, ts, plant())
    s = ctrl.state0.copy()
    ours, other = [], []
    for f in fr:
        u = np.full(2, 9.0)
        ctrl.step(s, ctrl.params, f, u)
        ours.append(u[0])
        other.append(u[1])
    ref, W, V = reference(p, fr, ts, out)
    np.testing.assert_allclose(ours, ref, rtol=1e-10, atol=1e-10)
    assert U_MAX in ref  # the limit was reached
    assert other == [0.0] * len(fr)
    nin = 4 if bias else 3
    ow, _, ov, *_ = NN.nn_offsets(nin, 5)
    np.testing.assert_allclose(s[ow : ow + 5 * nin].reshape(5, nin), W, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(s[ov : ov + 15].reshape(3, 5), V, rtol=1e-7, atol=1e-9)
    assert np.abs(W - p.initial_weights()[0]).max() > 1e-4  # it learned


def test_one_hidden_node_is_a_network():
    p = NN.NNPIDParams(hidden=1, eta=0.05, seed=1, gain_scale=(0.2, 0.05, 0.1))
    fr = frames(30, 0)
    ctrl = NN.nnpid(p, 0.01, plant())
    s, u = ctrl.state0.copy(), np.zeros(2)
    ours = []
    for f in fr:
        ctrl.step(s, ctrl.params, f, u)
        ours.append(u[0])
    np.testing.assert_allclose(ours, reference(p, fr, 0.01, 0)[0], rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize(("w0", "seed"), [(0.5, 0), (2.0, 7)])
def test_initial_weights_are_uniform_on_plus_minus_w0(w0, seed):
    w, v = NN.NNPIDParams(w0=w0, seed=seed, bias=True).initial_weights()
    assert w.shape == (5, 4) and v.shape == (3, 5)
    both = np.concatenate([w.ravel(), v.ravel()])
    assert np.all(np.abs(both) <= w0)
    assert both.min() < -w0 / 4 and both.max() > w0 / 4  # both signs, spread over the range
    rng = np.random.default_rng(seed)  # the docstring's draw: w first, then v
    np.testing.assert_array_equal(w, rng.uniform(-w0, w0, (5, 4)))
    np.testing.assert_array_equal(v, rng.uniform(-w0, w0, (3, 5)))


@pytest.mark.parametrize(
    ("kw", "field"),
    [
        ({"eta": -0.001}, "eta"),
        ({"alpha": -0.05}, "alpha"),
        ({"w0": -0.5}, "w0"),
        ({"eta": math.inf}, "eta"),
        ({"hidden": 0}, "hidden"),
        ({"hidden": 2.0}, "hidden"),
        ({"init": "normal"}, "init"),
        ({"init": "zeros"}, "init"),
    ],
)
def test_bad_params_are_refused(kw, field):
    with pytest.raises(ValueError, match=f"^{field}="):
        NN.NNPIDParams(**kw)


def test_zero_rates_and_one_hidden_node_are_accepted():
    p = NN.NNPIDParams(eta=0.0, alpha=0.0, w0=0.0, hidden=1)
    assert (p.eta, p.alpha, p.w0, p.hidden) == (0.0, 0.0, 0.0, 1)


@pytest.mark.parametrize("ts", [0.0, -0.01, math.nan])
def test_bad_period_is_refused(ts):
    with pytest.raises(ValueError, match=f"^Ts={re.escape(repr(ts))}: must be > 0 s$"):
        NN.nnpid(NN.NNPIDParams(), ts, plant())


@pytest.mark.parametrize("out", [2, -1])
def test_bad_output_index_is_refused(out):
    with pytest.raises(ValueError, match=r"^output=-?\d: allowed 0\.\.1 \(y0, y1\)$"):
        NN.nnpid(NN.NNPIDParams(output=out), 0.01, plant())


@pytest.mark.parametrize(("out", "loop"), [(0, "y0 -> u[0]"), (1, "y1 -> u[0]")])
def test_the_loop_is_named_by_its_output_and_input_0(out, loop):
    assert NN.nnpid(NN.NNPIDParams(output=out), 0.01, plant()).info["loop"] == loop
