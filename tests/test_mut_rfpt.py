"""plants/birotor/rfpt.py's kernel period by period against the module docstring's algorithm,
written here on plain Python lists (the whole history, no ring): the CTC's desired acceleration
(Eq. 10) x_d = alpha''_N + L^3 e_int + 3 L^2 e + 3 L e'; the realised acceleration, the
velocity's difference low-passed by 1 - e^{-Ts/t_acc}; G(x | x_d) = (x + K_c)[1 + B_c
sigma(A_c (f - x_d))] - K_c; the delayed pairing (the deformation found lag periods back,
held while that command saturated) and the literal one (restart from x_d after a saturated
command); the inverse dynamics u = g [Theta x (rad/s^2) + d alpha'] + F(alpha) (Eq. 23)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.plants.birotor.ctc import inverse_gain
from looplab.plants.birotor.model import TABLE2
from looplab.plants.birotor.rfpt import N_STATE, RING, RFPTParams, ctc_rfpt_step, rfpt_map, rfpt_params, rfpt_sigmoid

TS = 0.016
KC, BC, AC = 1.0e3, -1.0, 2.0e-4


def _sigma(z, kind):
    return math.tanh(z) if kind == "tanh" else min(max(z, -1.0), 1.0)


def _G(x, f, xd, kind, kc=KC, bc=BC, ac=AC):
    return (x + kc) * (1.0 + bc * _sigma(ac * (f - xd), kind)) - kc


def _reference(ys, vs, rs, params, ulim):
    """The commands of the docstring's algorithm for the inputs (y, v, r, r', r''), and the
    deformation x - x_d of each period (the state's "current deformation")."""
    lam, lag = params.lam, params.lag
    kind = (params.sigmoid, params.k_c, params.b_c, params.a_c)
    cacc = 1.0 - math.exp(-TS / params.t_acc) if params.t_acc > 0 else 1.0
    g, th, d = inverse_gain(TABLE2), TABLE2.theta, TABLE2.d
    c = TABLE2.static_coeffs
    e_int, acc, vprev, deform = 0.0, 0.0, 0.0, 0.0
    X, XD, U, DEF = [], [], [], []
    for n, (y, v, (r, rd, rdd)) in enumerate(zip(ys, vs, rs)):
        e, ed = r - y, rd - v
        e_int += e * TS
        xd = rdd + lam**3 * e_int + 3 * lam**2 * e + 3 * lam * ed
        acc = 0.0 if n == 0 else acc + cacc * ((v - vprev) / TS - acc)
        vprev = v
        if params.pairing == "delayed":
            if n > lag and abs(U[n - lag]) < ulim:
                deform = _G(X[n - lag], acc, XD[n - lag], *kind) - XD[n - lag]
            x = xd + deform
        else:
            x = xd if n < 2 or abs(U[n - 1]) >= ulim else _G(X[n - 1], acc, xd, *kind)
        u = g * (th * x * math.pi / 180 + d * v) + sum(ck * y**k for k, ck in enumerate(c))
        X.append(x)
        XD.append(xd)
        U.append(u)
        DEF.append(x - xd)
    return np.array(U), np.array(DEF)


def _inputs(n):
    k = np.arange(n)
    ys = 10.0 * np.sin(0.3 * k) + 0.2 * k
    vs = 40.0 * np.cos(0.23 * k) - 3.0 * np.sin(0.9 * k)
    rs = [(12.0 + 0.1 * j, 5.0 * math.cos(0.1 * j), -7.0 + 0.5 * j) for j in k]
    return ys, vs, rs


@pytest.mark.parametrize("pairing", ["delayed", "literal"])
@pytest.mark.parametrize(("sigmoid", "t_acc", "lag"), [("tanh", 0.05, 3), ("linear", 0.0, 1), ("tanh", 0.0, 5)])
@pytest.mark.parametrize("ulim", [1e9, 2.0e-4])
def test_periods_follow_the_docstrings_algorithm(pairing, sigmoid, t_acc, lag, ulim):
    params = RFPTParams(lam=2.5, k_c=KC, b_c=BC, a_c=AC, sigmoid=sigmoid, t_acc=t_acc, pairing=pairing, lag=lag)
    n = RING + 12  # past one turn of the rings
    ys, vs, rs = _inputs(n)
    p = rfpt_params(params, TABLE2, TS, u_limit=ulim)
    s = np.zeros(N_STATE)
    got, deform = np.zeros(n), np.zeros(n)
    for k in range(n):
        got[k] = ctc_rfpt_step(s, p, ys[k], vs[k], *rs[k])
        deform[k] = s[4]  # RS.deform
    want, want_def = _reference(ys, vs, rs, params, ulim)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(deform, want_def, rtol=1e-9, atol=1e-9 * np.max(np.abs(want_def)))
    if ulim < 1:  # the limit is reached by some commands and not by others
        assert 0 < np.sum(np.abs(want) >= ulim) < n
    assert s[3] == n  # periods controlled


def test_the_deformation_is_not_zero_in_these_runs():
    # the checks above are not of an undeformed CTC: the pairings differ from it and from each other
    ys, vs, rs = _inputs(20)
    base = RFPTParams(lam=2.5, k_c=KC, b_c=BC, a_c=AC, t_acc=0.0, lag=2)
    a = _reference(ys, vs, rs, base, 1e9)[0]
    b = _reference(ys, vs, rs, RFPTParams(**{**base.__dict__, "pairing": "literal"}), 1e9)[0]
    tiny = _reference(ys, vs, rs, RFPTParams(**{**base.__dict__, "a_c": 1e-30}), 1e9)[0]
    scale = np.max(np.abs(a))
    assert np.max(np.abs(a - tiny)) > 1e-3 * scale and np.max(np.abs(a - b)) > 1e-3 * scale


def test_sigmoids_and_the_map():
    for z in (-2.5, -1.0, -0.4, 0.0, 0.7, 3.0):
        assert rfpt_sigmoid(z, 0.0) == math.tanh(z)
        assert rfpt_sigmoid(z, 1.0) == min(max(z, -1.0), 1.0)
    for kind, k in (("tanh", 0.0), ("linear", 1.0)):
        assert rfpt_map(150.0, 90.0, 120.0, KC, BC, AC, k) == pytest.approx(_G(150.0, 90.0, 120.0, kind), rel=1e-15)


def test_the_packed_parameters():
    params = RFPTParams(lam=2.5, k_c=KC, b_c=1.0, a_c=AC, sigmoid="linear", t_acc=0.1, pairing="literal", lag=7)
    p = rfpt_params(params, TABLE2, TS, reading="printed", u_limit=3e-4)
    assert p[:4].tolist() == [2.5, KC, 1.0, AC]
    assert p[4] == 1.0  # linear
    assert p[5] == pytest.approx(1.0 - math.exp(-TS / 0.1), rel=1e-15)
    assert (p[6], p[7], p[8]) == (3e-4, 7.0, 1.0)
    assert (p[9], p[10]) == (TABLE2.theta, TABLE2.d)
    assert p[11] == pytest.approx(2.0 * TABLE2.L / TABLE2.A, rel=1e-15)
    assert p[12] == TS and p[13:].tolist() == list(TABLE2.static_coeffs)
    q = rfpt_params(RFPTParams(t_acc=0.0), TABLE2, TS)
    assert (q[4], q[5], q[6], q[8]) == (0.0, 1.0, TABLE2.u_max, 0.0)
    assert q[11] == pytest.approx(2.0 / (TABLE2.A * TABLE2.L), rel=1e-15)
    for ts in (0.0, -TS, math.inf, math.nan, "0.016"):
        with pytest.raises(ValueError, match=r"^Ts=.*: must be a finite number > 0$"):
            rfpt_params(params, TABLE2, ts)


def test_the_lag_from_the_model():
    # round(tau/Ts + 1.5 + t_acc/Ts), within [1, RING - 1]
    assert RFPTParams(t_acc=0.1).lag_for(TABLE2, TS) == round(0.08 / TS + 1.5 + 0.1 / TS) == 13
    assert RFPTParams(t_acc=0.0).lag_for(TABLE2.replace(tau=0.0), 1.0) == 2
    assert RFPTParams(t_acc=0.0).lag_for(TABLE2.replace(tau=0.0), 100.0) == 2  # round(1.5 + 0) = 2
    assert RFPTParams(t_acc=2.0).lag_for(TABLE2, TS) == RING - 1
    assert RFPTParams(t_acc=2.9).lag_for(TABLE2.replace(tau=0.0), 1.0) == 4  # round(4.4)
    assert RFPTParams(t_acc=3.1).lag_for(TABLE2.replace(tau=0.0), 1.0) == 5  # round(4.6)
    assert RFPTParams(lag=4).lag_for(TABLE2, TS) == 4
    assert RFPTParams(lag=12.0).lag == 12 and isinstance(RFPTParams(lag=12.0).lag, int)


def test_refusals_and_the_step_gain():
    assert RFPTParams(b_c=-1.0, a_c=5e-8, k_c=1e5).step_gain == pytest.approx(5e-3, rel=1e-15)
    assert RFPTParams(b_c=1).step_gain == pytest.approx(-5e-3, rel=1e-15)
    for bad in (0.0, 0.5, 2.0):
        with pytest.raises(ValueError, match=r"^b_c=.*: allowed \+1 or -1$"):
            RFPTParams(b_c=bad)
    for bad in (0, RING, 2.5, -1):
        with pytest.raises(ValueError, match=r"^lag=.*: a whole number of periods from 1 to 31, or None$"):
            RFPTParams(lag=bad)
    assert RFPTParams(lag=1).lag == 1 and RFPTParams(lag=RING - 1).lag == RING - 1
