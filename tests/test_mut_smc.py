"""plants/birotor/smc.py's kernel and packing, one period at a time, against Eq. 13 written out
here from the module's docstring (the paper's Eq. 13a/b on the CTC's inverse dynamics, Eq. 23):
S = e' + 2 L e + L^2 e_int, alpha''_des = alpha''_N + 2 L e' + L^2 e + K tanh(S/w),
u = g [Theta alpha''_des (rad/s^2) + d alpha'] + F(alpha), with F the static curve of Eq. 22;
and Eq. 13b's boundary-layer solution w asinh(sinh(S0/w) e^{-K t/w}) in 50-digit arithmetic."""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest

from looplab.plants.birotor.ctc import inverse_gain
from looplab.plants.birotor.model import INVERSE_GAINS, TABLE2
from looplab.plants.birotor.smc import N_STATE, SMCParams, boundary_layer_solution, smc_params, smc_step

LAM, K, W, TS = 2.5, 300.0, 40.0, 0.016
C = (0.011, 2.1e-4, -3.0e-6, 4.0e-8, 5.0e-10)  # a static curve with every coefficient nonzero


def _p(theta=0.03, d=6.0e-7, gain=1.7):
    p = smc_params(SMCParams(lam=LAM, k=K, w=W), TABLE2, TS)
    p[3], p[4], p[5] = theta, d, gain  # M.theta, M.d, M.gain: values that all differ
    p[7:12] = C
    return p


def _eq13(e_int, y, v, r, rd, rdd, theta=0.03, d=6.0e-7, gain=1.7):
    e, ed = r - y, rd - v
    e_int = e_int + e * TS
    S = ed + 2 * LAM * e + LAM**2 * e_int
    acc = rdd + 2 * LAM * ed + LAM**2 * e + K * math.tanh(S / W)
    F = sum(c * y**k for k, c in enumerate(C))
    return gain * (theta * acc * math.pi / 180 + d * v) + F, e_int, S


def test_one_period_is_eq13():
    s = np.array([0.4, 0.0])
    y, v, r, rd, rdd = 12.0, -3.0, 20.0, 5.0, -7.0
    u = smc_step(s, _p(), y, v, r, rd, rdd)
    want, e_int, S = _eq13(0.4, y, v, r, rd, rdd)
    assert u == pytest.approx(want, rel=1e-12)
    assert s[0] == pytest.approx(e_int, rel=1e-14) and s[1] == pytest.approx(S, rel=1e-14)
    assert N_STATE == 2


def test_several_periods_integrate_the_error():
    s = np.zeros(2)
    e_int = 0.0
    for k, (y, v) in enumerate([(0.0, 0.0), (-4.0, 2.0), (-6.5, 9.0), (30.0, -1.0)]):
        r, rd, rdd = 10.0 - k, 0.5 * k, -1.0 + k
        u = smc_step(s, _p(), y, v, r, rd, rdd)
        want, e_int, S = _eq13(e_int, y, v, r, rd, rdd)
        assert u == pytest.approx(want, rel=1e-12)
        assert s[1] == pytest.approx(S, rel=1e-12)
    assert s[0] == pytest.approx(e_int, rel=1e-14)


def test_the_packed_parameters():
    p = smc_params(SMCParams(lam=LAM, k=K, w=W), TABLE2, TS)
    assert p.shape == (12,)
    assert p[:3].tolist() == [LAM, K, W]
    assert (p[3], p[4]) == (TABLE2.theta, TABLE2.d)
    assert p[5] == inverse_gain(TABLE2, "consistent") == pytest.approx(2.0 / (TABLE2.A * TABLE2.L), rel=1e-15)
    assert p[6] == TS
    assert p[7:].tolist() == list(TABLE2.static_coeffs)
    (other,) = [r for r in INVERSE_GAINS if r != "consistent"]  # the paper's literal Eq. 23
    q = smc_params(SMCParams(), TABLE2, 1, reading=other)  # an int period is a number too
    assert q[5] == pytest.approx(2.0 * TABLE2.L / TABLE2.A, rel=1e-15) and q[6] == 1.0


@pytest.mark.parametrize("ts", [0.0, -0.016, math.inf, math.nan, "0.016", None])
def test_the_period_is_refused_unless_finite_and_positive(ts):
    with pytest.raises(ValueError, match=r"^Ts=.*: must be a finite number > 0$"):
        smc_params(SMCParams(), TABLE2, ts)


def test_the_defaults():
    assert SMCParams() == SMCParams(lam=2.25, k=60.0, w=6.0)


def _exact(s0, t, k, w):
    mpmath.mp.dps = 50
    return float(mpmath.mpf(w) * mpmath.asinh(mpmath.sinh(mpmath.mpf(s0) / w) * mpmath.exp(-mpmath.mpf(k) * t / w)))


@pytest.mark.parametrize(
    ("s0", "k", "w"),
    [(30.0, 60.0, 6.0), (-30.0, 60.0, 6.0), (5000.0, 100.0, 1.0), (-4000.0, 50.0, 2.0), (699.0 * 3, 10.0, 3.0)],
)
def test_boundary_layer_solution_in_50_digits(s0, k, w):
    # t up to past the reaching time: both branches of the large-|s0| form (lz > 30 and below)
    t_reach = abs(s0) / k
    t = np.array([0.0, 0.3 * t_reach, 0.9 * t_reach, t_reach, 1.2 * t_reach + 3 * w / k])
    got = boundary_layer_solution(s0, t, k, w)
    for tk, g in zip(t, got):
        want = _exact(s0, float(tk), k, w)
        assert g == pytest.approx(want, rel=1e-9, abs=1e-12 * abs(s0)), (s0, tk)


def test_small_positive_settings_are_accepted_and_zero_is_not():
    p = SMCParams(lam=0.5, k=0.25, w=0.125)
    assert (p.lam, p.k, p.w) == (0.5, 0.25, 0.125)
    for field in ("lam", "k", "w"):
        with pytest.raises(ValueError, match=field):
            SMCParams(**{field: 0.0})


@pytest.mark.parametrize("lz", [29.5, 30.25, 30.75, 31.5])
def test_boundary_layer_solution_around_its_switch_of_forms(lz):
    # the large-|s0| form switches from asinh(e^lz) to lz + log 2 at lz = 30 (lz = |s0|/w - log 2 - K t/w)
    s0, k, w = 5000.0, 100.0, 1.0
    t = (s0 / w - math.log(2.0) - lz) * w / k
    got = boundary_layer_solution(s0, np.array([t]), k, w)[0]
    assert got == pytest.approx(_exact(s0, t, k, w), rel=1e-9)
