"""The DNN-PID of the book's chapter 11 (Eqs. 1-15) against the printed text and against
independent arithmetic: the bipolar sigmoid (Eq. 2) is tanh(x/2) and its Eq. 13 slope
(1 - f^2)/2; the analytic gradients (Eqs. 10-12) match central finite differences of
E = (e_p - D du)^2 / 2 (the locally linear plant y = y(k) + D du the chain rule assumes); one
period's weight increments equal Eqs. 14-15 typed from the text with the printed learning rate
(0.0005, Fig. 7) and the printed f' = 2 e^-x / (1 + e^-x)^2, so a 10 % error in any
coefficient of the law fails; with learning off the command is the fixed structure by hand.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.controllers import dnn_pid as D
from looplab.engine.frame import F_R, F_Y, N_FRAME
from looplab.plants.pam_arm import pam_arm_plant

ETA = 0.0005  # printed, Fig. 7: "Learning rate: 0.0005"
TS = 0.01  # printed, Fig. 7: "Step size: 0.01"
# the prose's initial values, stated twice: "G = 0.8, Kp = 0.089, Ki = 0.09, Kd = 0.07", "B_i and B_h ... 0"
PROSE = {"K0": 0.8, "kp0": 0.089, "ki0": 0.09, "kd0": 0.07, "bi0": 0.0, "bh0": 0.0}


def test_bipolar_sigmoid_is_tanh_of_half_x_and_its_slope_is_eq13():
    xs = np.concatenate([np.linspace(-40, 40, 801), [-800.0, -1e-9, 0.0, 1e-9, 800.0]])
    for x in xs:
        f = D.bipolar_sigmoid(float(x))
        assert f == pytest.approx(math.tanh(x / 2.0), rel=1e-14, abs=1e-15)
        s = D.bipolar_sigmoid_slope(float(x))
        assert s == pytest.approx((1.0 - f * f) / 2.0, rel=1e-9, abs=1e-15)  # 1 - f^2 cancels for large x
        if abs(x) < 30:  # Eq. 13 as printed, where its exponential does not overflow
            a = math.exp(-x)
            assert s == pytest.approx(2.0 * a / (1.0 + a) ** 2, rel=1e-12)
            assert f == pytest.approx((1.0 - a) / (1.0 + a), rel=1e-12, abs=1e-15)  # Eq. 2 as printed


def test_logistic_and_its_slope_against_finite_differences():
    for x in np.linspace(-12, 12, 97):
        f, fp = D.activation(float(x), D.ACT_SIG)
        assert f == pytest.approx(1.0 / (1.0 + math.exp(-x)), rel=1e-14)
        h = 1e-6
        fd = (D.logistic(x + h) - D.logistic(x - h)) / (2 * h)
        assert fp == pytest.approx(fd, rel=1e-6, abs=1e-9)  # the difference loses ~1e-10 near f = 1


def _u(w, ep, ei, ed, kind):
    K, kp, ki, kd, bi, bh = w
    f, _ = D.activation(kp * ep + ki * ei + kd * ed + bi, kind)
    return K * f + bh


def _energy(w, w0, ep, ei, ed, delta, kind):
    # E = (r - y_hat)^2 / 2 with y_hat = y(k) + D (u(w) - u(w0)): the chain rule's plant
    return 0.5 * (ep - delta * (_u(w, ep, ei, ed, kind) - _u(w0, ep, ei, ed, kind))) ** 2


@pytest.mark.parametrize("kind", [D.ACT_HYP, D.ACT_SIG])
def test_analytic_gradients_match_finite_differences(kind):
    rng = np.random.default_rng(11)
    worst = 0.0
    for _ in range(40):
        w0 = tuple(rng.uniform(-1.0, 1.0, 6) * np.array([1.0, 0.2, 0.2, 0.1, 0.5, 0.5]))
        ep, ei, ed, delta = rng.uniform(-3, 3), rng.uniform(-2, 2), rng.uniform(-20, 20), rng.uniform(-2, 2)
        g = D.dnn_pid_gradients(*w0, ep, ei, ed, delta, kind, D.KD_CORRECTED)[:6]
        for i in range(6):
            h = 1e-6 * max(1.0, abs(w0[i]))
            wp, wm = list(w0), list(w0)
            wp[i] += h
            wm[i] -= h
            fd = (_energy(wp, w0, ep, ei, ed, delta, kind) - _energy(wm, w0, ep, ei, ed, delta, kind)) / (2 * h)
            err = abs(g[i] - fd) / max(abs(fd), 1e-8)
            worst = max(worst, err)
    assert worst < 1e-5


def test_eq14_as_printed_is_not_the_gradient_for_kd():
    # the printed K_d law multiplies e_p e_i (Eq. 14); the chain rule (Eq. 11) gives e_p e_d
    w0 = (0.8, 0.089, 0.09, 0.07, 0.0, 0.0)
    ep, ei, ed, delta = 1.5, 0.4, -7.0, 1.0
    printed = D.dnn_pid_gradients(*w0, ep, ei, ed, delta, D.ACT_HYP, D.KD_PRINTED)[3]
    corrected = D.dnn_pid_gradients(*w0, ep, ei, ed, delta, D.ACT_HYP, D.KD_CORRECTED)[3]
    h = 1e-6
    wp, wm = list(w0), list(w0)
    wp[3] += h
    wm[3] -= h
    fd = (_energy(wp, w0, ep, ei, ed, delta, D.ACT_HYP) - _energy(wm, w0, ep, ei, ed, delta, D.ACT_HYP)) / (2 * h)
    assert corrected == pytest.approx(fd, rel=1e-6)
    assert abs(printed - fd) > 0.5 * abs(fd)


def test_defaults_are_the_printed_values():
    p = D.DNNPIDParams()
    assert p.eta == ETA
    assert {k: getattr(p, k) for k in PROSE} == PROSE
    assert p.activation == "hyp"  # Fig. 7: "Sigmoid (1) / tanh (0): 0"
    assert p.rates() == (ETA,) * 6
    assert D.DNNPIDParams(learning=False).rates() == (0.0,) * 6


def _controller(**kw):
    plant = pam_arm_plant()
    return D.dnn_pid(D.DNNPIDParams(**kw), TS, plant)


def _steps(ctrl, frames):
    s = ctrl.state0.copy()
    fr = np.zeros((N_FRAME, 1))
    u = np.zeros(1)
    out = []
    for r, y in frames:
        fr[F_R, 0], fr[F_Y, 0] = r, y
        ctrl.step(s, ctrl.params, fr, u)
        out.append((u[0], s.copy()))
    return out


FRAMES = [(2.0, 0.0), (2.0, 0.1), (2.0, 0.3), (2.5, 0.7), (2.5, 1.2), (3.0, 1.6)]


def test_one_period_follows_eqs_14_15_as_printed_with_the_stated_corrections():
    """Eqs. 3, 4 (e_i summed: the reading), 14, 15 (e_d in the K_d law, e_p for e_n) by hand,
    D = +1 (``jacobian="one"``); the increments are compared, so 10 % in eta or any factor fails."""
    u0 = 5.0
    out = _steps(_controller(jacobian="one", u0=u0), FRAMES)
    K, kp, ki, kd, bi, bh = 0.8, 0.089, 0.09, 0.07, 0.0, 0.0
    ei, e1 = 0.0, None
    for (r, y), (u, s) in zip(FRAMES, out):
        ep = r - y
        if e1 is None:
            e1 = ep
        ei = ei + ep * TS
        ed = (ep - e1) / TS
        x = kp * ep + ki * ei + kd * ed + bi
        O = (1.0 - math.exp(-x)) / (1.0 + math.exp(-x))  # Eq. 2
        assert u == pytest.approx(u0 + K * O + bh, rel=1e-12)  # Eqs. 1, 3
        fp = 2.0 * math.exp(-x) / (1.0 + math.exp(-x)) ** 2  # Eq. 13 as printed
        d = 1.0
        inc = (
            ETA * ep * d * O,  # K
            ETA * ep * ep * d * K * fp,  # K_p
            ETA * ep * ei * d * K * fp,  # K_i
            ETA * ep * ed * d * K * fp,  # K_d (printed e_i: a typo)
            ETA * ep * d * K * fp,  # B_i
            ETA * ep * d,  # B_h (printed e_n: e_p)
        )
        new = (K + inc[0], kp + inc[1], ki + inc[2], kd + inc[3], bi + inc[4], bh + inc[5])
        got = s[D.S.k : D.S.k + 6]
        old = np.array([K, kp, ki, kd, bi, bh])
        np.testing.assert_allclose(got - old, inc, rtol=1e-9, atol=1e-15)
        K, kp, ki, kd, bi, bh = new
        e1 = ep


def test_learning_off_is_the_fixed_structure():
    out = _steps(_controller(learning=False, u0=5.0, integral="printed"), FRAMES)
    e1 = None
    for (r, y), (u, s) in zip(FRAMES, out):
        ep = r - y
        e1 = ep if e1 is None else e1
        x = 0.089 * ep + 0.09 * ep * TS + 0.07 * (ep - e1) / TS  # Eq. 4 as printed: e_i = e_p Ts
        assert u == pytest.approx(5.0 + 0.8 * math.tanh(x / 2.0), rel=1e-12)
        assert tuple(s[D.S.k : D.S.k + 6]) == (0.8, 0.089, 0.09, 0.07, 0.0, 0.0)
        e1 = ep


def test_dy_du_guard_holds_and_clips():
    ctrl = _controller(jacobian="ratio", delta_max=0.5, delta0=0.25, learning=False, integral="printed", u0=5.0)
    # constant error and y: the command does not change, du = 0: the estimate is held at delta0
    out = _steps(ctrl, [(1.0, 0.0)] * 4)
    assert all(s[D.S.delta] == 0.25 for _, s in out)
    assert all(np.isfinite(u) for u, _ in out)
    # a change in y over a small change in u: the ratio is clipped to delta_max
    out = _steps(ctrl, [(1.0, 0.0), (1.0, 0.0), (1.0, 0.5), (1.0, 1.0), (1.0, 1.5)])
    deltas = [s[D.S.delta] for _, s in out]
    assert deltas[:3] == [0.25, 0.25, 0.25]  # u(1) - u(0) = 0: held
    # y rose 0.5 deg while the command fell by a few 0.01 V: the ratio's -10 or so clipped
    assert deltas[3] == -0.5 and deltas[4] == -0.5
    # sign: the sign of dy du
    out = _steps(
        _controller(jacobian="sign", learning=False, integral="printed"),
        [(1.0, 0.0), (1.0, 0.0), (1.0, 0.5), (1.0, 1.0)],
    )
    assert out[3][1][D.S.delta] == -1.0  # y rose while u fell (less error, less command)


def test_compiled_equals_interpreted():
    from looplab.core.kernel import compiled

    ctrl = _controller(jacobian="ratio", u0=5.0)
    rng = np.random.default_rng(3)
    frames = [(float(r), float(y)) for r, y in zip(np.sin(np.arange(60) * 0.1) * 5, rng.normal(0, 1, 60))]
    step = compiled(D.dnn_pid_step)
    s1, s2 = ctrl.state0.copy(), ctrl.state0.copy()
    fr = np.zeros((N_FRAME, 1))
    u1, u2 = np.zeros(1), np.zeros(1)
    for r, y in frames:
        fr[F_R, 0], fr[F_Y, 0] = r, y
        ctrl.step(s1, ctrl.params, fr, u1)
        step(s2, ctrl.params, fr, u2)
        assert u1[0] == u2[0]
    assert np.array_equal(s1, s2)


def test_bad_settings_are_refused_in_one_line():
    with pytest.raises(ValueError, match=r"etas=.*six rates"):
        D.DNNPIDParams(etas=(0.1, 0.2))
    with pytest.raises(ValueError, match="activation='relu'"):
        D.DNNPIDParams(activation="relu")
    with pytest.raises(ValueError, match="eta=-1"):
        D.DNNPIDParams(eta=-1.0)


def test_per_weight_rates_move_only_their_weight():
    rates = (0.0, 1e-3, 0.0, 0.0, 0.0, 0.0)
    out = _steps(_controller(jacobian="one", etas=rates), FRAMES[:2])
    (_, s0), (_, s1) = out
    w0 = np.array(list(PROSE.values()))
    # period 0: e_p = 2, e_i = 0.02, e_d = 0 (the first error is its own previous)
    ep, ei = 2.0, 0.02
    x = 0.089 * ep + 0.09 * ei
    fp = (1.0 - math.tanh(x / 2.0) ** 2) / 2.0
    want = w0.copy()
    want[1] += 1e-3 * ep * ep * 0.8 * fp
    np.testing.assert_allclose(s0[D.S.k : D.S.k + 6], want, rtol=1e-12, atol=0)
    assert s1[D.S.k] == 0.8 and s1[D.S.bh] == 0.0


def test_printed_pairing_divides_by_this_periods_command_change():
    ctrl = _controller(jacobian="ratio", pairing="printed", learning=False, delta_max=1e9, integral="printed", u0=5.0)
    frames = [(1.0, 0.0), (1.0, 0.2), (1.0, 0.5)]
    out = _steps(ctrl, frames)
    u = [x for x, _ in out]
    assert out[0][1][D.S.delta] == 1.0  # no previous command: delta0
    assert out[1][1][D.S.delta] == pytest.approx((0.2 - 0.0) / (u[1] - u[0]), rel=1e-12)
    assert out[2][1][D.S.delta] == pytest.approx((0.5 - 0.2) / (u[2] - u[1]), rel=1e-12)
    causal = _steps(_controller(jacobian="ratio", learning=False, delta_max=1e9, integral="printed", u0=5.0), frames)
    assert causal[1][1][D.S.delta] == 1.0  # u(0) - u(-1) unknown: held
    assert causal[2][1][D.S.delta] == pytest.approx((0.5 - 0.2) / (u[1] - u[0]), rel=1e-12)
