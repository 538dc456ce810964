"""Book chapter 6's blocks and their assembly, against closed forms and python-control.

Closed forms (unit-intensity white noise in): ``var`` of ``k/(1 + T s)^2`` is ``k^2/(4 T)``; of
``k/(T^2 s^2 + 2 zeta T s + 1)`` it is ``k^2/(4 zeta T)``. The assembled system's sampled signal
``z`` is ``K_f (K_c u + K_d xi_d + K_n xi_n)`` and the plant output ``y = K_c u + K_d xi_d``
(Fig. 2 of the chapter); both are checked against the blocks' own transfer functions multiplied
in python-control.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

from looplab.plants.ch06.model import (
    Block,
    Ch06Params,
    analog_filter,
    block_from_tf,
    build_system,
    butterworth,
    control_path,
    disturbance_model,
    noise_model,
)

W = np.array([0.05, 0.7, 3.0, 20.0, 90.0])


def _resp(A, B, C, w):
    return np.array([C @ np.linalg.solve(1j * wk * np.eye(A.shape[0]) - A, B) for wk in w])


def _tf(blk, w):
    return np.squeeze(blk.transfer_function()(1j * w))


def test_white_noise_variances_are_the_closed_forms():
    assert block_from_tf([1.0], [9.0, 6.0, 1.0]).white_noise_variance() == pytest.approx(1 / 12, rel=1e-12)
    assert block_from_tf([1.0], [0.04, 0.2, 1.0]).white_noise_variance() == pytest.approx(
        1 / (4 * 0.5 * 0.2), rel=1e-12
    )
    p = Ch06Params(Td=3.0, var_d=2.5)
    assert disturbance_model(p).dc_gain() == pytest.approx(math.sqrt(4 * 3.0 * 2.5), rel=1e-12)
    # wide and narrow noise at sigma_n = 2: k = sqrt(4 zeta T_n) sigma_n
    for noise, zeta in (("wide", 1.0), ("narrow", 0.05)):
        q = Ch06Params(noise=noise, sigma_n=2.0, Tn=0.1)
        assert noise_model(q).dc_gain() == pytest.approx(math.sqrt(4 * zeta * 0.1) * 2.0, rel=1e-12)


@pytest.mark.parametrize("reading", ["equal-variance", "unit-gain"])
def test_mixed_noise_adds_the_two_filters_in_the_chosen_proportion(reading):
    p = Ch06Params(noise="mixed", mixed=reading, sigma_n=1.5)
    blk = noise_model(p)
    assert blk.n == 4
    assert blk.white_noise_variance() == pytest.approx(1.5**2, rel=1e-10)
    s = 1j * W
    k1 = 1 / (0.05**2 * s**2 + 2 * 1.0 * 0.05 * s + 1)
    k2 = 1 / (0.05**2 * s**2 + 2 * 0.05 * 0.05 * s + 1)
    a1, a2 = (
        (1 / math.sqrt(1 / (4 * 0.05)), 1 / math.sqrt(1 / (4 * 0.05 * 0.05))) if reading == "equal-variance" else (1, 1)
    )
    shape = a1 * k1 + a2 * k2
    ratio = _tf(blk, W) / shape
    np.testing.assert_allclose(ratio, ratio[0], rtol=1e-9)  # the same shape up to one scale


def test_a_noiseless_sensor_keeps_the_noise_states_with_zero_gain():
    blk = noise_model(Ch06Params(sigma_n=0.0))
    assert blk.n == 2 and not blk.c.any()
    sys = build_system(Ch06Params(sigma_n=0.0), "none", 0.2)
    assert sys.n == 6 and sys.parts["n"] == slice(4, 6)


def test_block_from_tf_refuses_a_proper_but_not_strictly_proper_one():
    with pytest.raises(ValueError, match="strictly proper"):
        block_from_tf([1.0, 0.0], [1.0, 1.0])
    b = block_from_tf([2.0], [0.5, 1.0])
    assert isinstance(b, Block) and b.dc_gain() == pytest.approx(2.0, rel=1e-14)
    assert b.scaled(3.0).dc_gain() == pytest.approx(6.0, rel=1e-14)


def test_butterworth_refusals():
    for h in (0.0, -0.2):
        with pytest.raises(ValueError, match="h="):
            butterworth(2, h)
    with pytest.raises(ValueError, match="butterworth_order=3"):
        butterworth(3, 0.2)
    assert analog_filter(Ch06Params(), "none", 0.2) is None
    one = analog_filter(Ch06Params(butterworth_order=1), "butterworth", 0.5)
    np.testing.assert_allclose(_tf(one, W), 1 / (1j * W / (math.pi / 0.5) + 1), rtol=1e-12)


@pytest.mark.parametrize("filt", ["none", "butterworth", "kalman"])
def test_assembled_system_is_fig2(filt):
    p = Ch06Params(Tc=0.7, Td=1.5, sigma_n=0.6)
    h = 0.25
    sys = build_system(p, filt, h)
    kc, kd, kn = (_tf(b, W) for b in (control_path(p), disturbance_model(p), noise_model(p)))
    kf = np.ones_like(kc) if filt == "none" else _tf(analog_filter(p, filt, h), W)
    np.testing.assert_allclose(_resp(sys.A, sys.b, sys.d, W), kf * kc, rtol=1e-9)
    np.testing.assert_allclose(_resp(sys.A, sys.C[:, 0], sys.d, W), kf * kd, rtol=1e-9)
    np.testing.assert_allclose(_resp(sys.A, sys.C[:, 1], sys.d, W), kf * kn, rtol=1e-9)
    np.testing.assert_allclose(_resp(sys.A, sys.b, sys.d_y, W), kc, rtol=1e-9)
    np.testing.assert_allclose(_resp(sys.A, sys.C[:, 0], sys.d_y, W), kd, rtol=1e-9)
    np.testing.assert_allclose(np.abs(_resp(sys.A, sys.C[:, 1], sys.d_y, W)), 0.0, atol=1e-12)
    nf = {"none": 0, "butterworth": 2, "kalman": 2}[filt]
    assert sys.n == 6 + nf and len(sys.state_names) == sys.n
    assert sys.state_names[:3] == ("c0", "c1", "d0") and sys.parts["f"] == slice(6, 6 + nf)
    np.testing.assert_array_equal(sys.plant_indices(), [0, 1, 2, 3])
    assert (sys.filter, sys.h, sys.params) == (filt, h, p)
    lti = sys.lti()
    np.testing.assert_array_equal(lti.A, sys.A)
    # python-control's view of the u -> z path agrees
    g = ct.ss(sys.A, sys.b.reshape(-1, 1), sys.d.reshape(1, -1), 0.0)
    np.testing.assert_allclose(np.squeeze(g(1j * W)), kf * kc, rtol=1e-9)


@pytest.mark.parametrize("name", ["Tc", "Td", "var_d", "Tn", "zeta_wide", "zeta_narrow"])
@pytest.mark.parametrize("value", [0.0, -0.5, -1.0, math.nan, math.inf])
def test_positive_fields(name, value):
    with pytest.raises(ValueError, match=name):
        Ch06Params(**{name: value})


def test_other_fields():
    for kw, name in (
        ({"sigma_n": -0.5}, "sigma_n"),
        ({"sigma_n": math.inf}, "sigma_n"),
        ({"sigma_n": math.nan}, "sigma_n"),
        ({"butterworth_order": 3}, "butterworth_order"),
        ({"butterworth_order": 0}, "butterworth_order"),
        ({"mixed": "sum"}, "mixed"),
    ):
        with pytest.raises(ValueError, match=name):
            Ch06Params(**kw)
    assert Ch06Params(sigma_n=0.0, Tn=0.01, zeta_narrow=0.5, butterworth_order=1).sigma_n == 0.0
