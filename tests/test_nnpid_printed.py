"""The NN-PID (book chapter 4, Eqs. 19-24) with the chapter's printed learning rates.

The chapter (seed 1, Sect. 5.2) prints "In this chapter, eta =0.001 and alpha =0.05" and a
3-5-3 network: those are typed here, not read from the module. A few periods of the
default controller are checked against a hand computation of the update law, written
element by element from the equations::

    hidden  O_i = tanh(sum_j w_ij x_j),  x = (r, y, e)                    (19), (21)
    output  K_l = g(N_l) = (1 + tanh N_l)/2,  N_l = sum_i v_li O_i        (20)-(22)
    PID     u_k = u_{k-1} + K_p (e_k - e_{k-1}) + K_i e_k + K_d (e_k - 2 e_{k-1} + e_{k-2})
    Eq. 24  dv_li(k) = -eta dJ/dv_li + alpha dv_li(k-1),  J = e^2/2 (23), and likewise dw_ij,
            dJ/dv_li = -e sgn(dy/du) (du/dK_l) g'(N_l) O_i,
            dJ/dw_ij = sum_l [-e sgn(dy/du) (du/dK_l) g'(N_l)] v_li (1 - O_i^2) x_j

(``sgn(dy/du)`` is estimated as ``sign((y_k - y_{k-1}) / (u_{k-1} - u_{k-2} + 1e-7))``, the
module's default reading after Liu 2003). A learning rate or momentum 10 % off changes the
weight increments by 10 %: the comparison is on the increments, to 1e-9.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.controllers import nnpid as NN
from looplab.engine.frame import F_R, F_Y
from looplab.plants.srm import srm_plant

ETA = 0.001  # printed: "eta =0.001"
ALPHA = 0.05  # printed: "alpha =0.05"
N_HIDDEN = 5  # printed: "There are five nodes (neurones) in the hidden layer"
N_IN = 3  # printed: r(k), y(k), e(k)


def test_defaults_are_the_printed_values():
    p = NN.NNPIDParams()
    assert p.eta == ETA
    assert p.alpha == ALPHA
    assert p.hidden == N_HIDDEN
    assert p.bias is False  # three inputs
    ctrl = NN.nnpid(p, 1e-3, srm_plant())
    assert ctrl.params[NN.P.eta] == ETA and ctrl.params[NN.P.alpha] == ALPHA
    assert ctrl.info["shape"] == f"{N_IN}-{N_HIDDEN}-3"


def _hand(w, v, frames):
    """The update law by hand (module docstring of this test), element by element."""
    w = [list(r) for r in w]
    v = [list(r) for r in v]
    dw = [[0.0] * N_IN for _ in range(N_HIDDEN)]
    dv = [[0.0] * N_HIDDEN for _ in range(3)]
    e1 = e2 = u1 = u2 = 0.0
    y1 = None
    out = []
    for r, y in frames:
        e = r - y
        if y1 is None:
            y1 = y
        x = [r, y, e]
        O = [math.tanh(sum(w[i][j] * x[j] for j in range(N_IN))) for i in range(N_HIDDEN)]
        N = [sum(v[l][i] * O[i] for i in range(N_HIDDEN)) for l in range(3)]
        K = [(1 + math.tanh(n)) / 2 for n in N]
        dudK = [e - e1, e, e - 2 * e1 + e2]
        u = u1 + sum(K[l] * dudK[l] for l in range(3))
        q = (y - y1) / (u1 - u2 + 1e-7)
        sgn = 1.0 if q > 0 else (-1.0 if q < 0 else 0.0)
        gprime = [(1 - math.tanh(n) ** 2) / 2 for n in N]
        delta = [e * sgn * dudK[l] * gprime[l] for l in range(3)]  # = -dJ/dN_l
        new_dv = [[ETA * delta[l] * O[i] + ALPHA * dv[l][i] for i in range(N_HIDDEN)] for l in range(3)]
        new_dw = [
            [
                ETA * sum(delta[l] * v[l][i] for l in range(3)) * (1 - O[i] ** 2) * x[j] + ALPHA * dw[i][j]
                for j in range(N_IN)
            ]
            for i in range(N_HIDDEN)
        ]
        dv, dw = new_dv, new_dw
        v = [[v[l][i] + dv[l][i] for i in range(N_HIDDEN)] for l in range(3)]
        w = [[w[i][j] + dw[i][j] for j in range(N_IN)] for i in range(N_HIDDEN)]
        e2, e1, u2, u1, y1 = e1, e, u1, u, y
        out.append((u, np.array(w), np.array(v), np.array(dw), np.array(dv)))
    return out


def test_a_few_periods_of_the_default_controller_follow_the_update_law():
    ctrl = NN.nnpid(NN.NNPIDParams(), 1e-3, srm_plant())
    ow, odw, ov, odv, *_ = NN.nn_offsets(N_IN, N_HIDDEN)
    s = ctrl.state0.copy()
    w0 = s[ow : ow + N_HIDDEN * N_IN].reshape(N_HIDDEN, N_IN).copy()
    v0 = s[ov : ov + 3 * N_HIDDEN].reshape(3, N_HIDDEN).copy()
    # a 10 rad/s set point and a measurement that rises, then dips: the Jacobian's sign
    # changes, and from the third period the momentum carries the previous increments
    ys = [0.0, 0.8, 2.1, 3.0, 2.6, 3.4]
    frames = [(10.0, y) for y in ys]
    ref = _hand(w0, v0, frames)
    u = np.zeros(1)
    fr = np.zeros((5, 2))
    moved = 0
    for k, ((r, y), (u_ref, w_ref, v_ref, dw_ref, dv_ref)) in enumerate(zip(frames, ref)):
        fr[F_R, 0], fr[F_Y, 0] = r, y
        ctrl.step(s, ctrl.params, fr, u)
        assert u[0] == pytest.approx(u_ref, rel=1e-12)
        dw = s[odw : odw + N_HIDDEN * N_IN].reshape(N_HIDDEN, N_IN)
        dv = s[odv : odv + 3 * N_HIDDEN].reshape(3, N_HIDDEN)
        scale = max(np.abs(dv_ref).max(), 1e-300)
        np.testing.assert_allclose(dv, dv_ref, rtol=1e-9, atol=1e-9 * scale, err_msg=f"dv at period {k}")
        scale = max(np.abs(dw_ref).max(), 1e-300)
        np.testing.assert_allclose(dw, dw_ref, rtol=1e-9, atol=1e-9 * scale, err_msg=f"dw at period {k}")
        np.testing.assert_allclose(s[ow : ow + N_HIDDEN * N_IN].reshape(N_HIDDEN, N_IN), w_ref, rtol=1e-12)
        np.testing.assert_allclose(s[ov : ov + 3 * N_HIDDEN].reshape(3, N_HIDDEN), v_ref, rtol=1e-12)
        moved += np.abs(dv_ref).max() > 1e-6
    assert moved >= 4  # the comparison is not of zeros


def test_momentum_carries_a_printed_fraction_of_the_last_increment():
    """With the error held at zero (r = y), the gradient term vanishes and Eq. 24 leaves
    ``dv(k) = alpha dv(k-1)`` exactly: the ratio of successive increments is the printed 0.05."""
    ctrl = NN.nnpid(NN.NNPIDParams(), 1e-3, srm_plant())
    _, _, _ov, odv, *_ = NN.nn_offsets(N_IN, N_HIDDEN)
    s = ctrl.state0.copy()
    u = np.zeros(1)
    fr = np.zeros((5, 2))
    for y in (0.0, 0.8, 2.1):  # learn something first
        fr[F_R, 0], fr[F_Y, 0] = 10.0, y
        ctrl.step(s, ctrl.params, fr, u)
    before = s[odv : odv + 3 * N_HIDDEN].copy()
    assert np.abs(before).max() > 1e-6
    fr[F_R, 0] = fr[F_Y, 0] = 5.0  # e = 0
    ctrl.step(s, ctrl.params, fr, u)
    np.testing.assert_allclose(s[odv : odv + 3 * N_HIDDEN], ALPHA * before, rtol=1e-12)
