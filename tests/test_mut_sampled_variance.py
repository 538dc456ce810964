"""analysis/sampled_variance.py against independent references: the frequency-domain variance
(1/2 pi) int |G(e^{j th})|^2 W d th of a PID loop on a sampled first-order lag (the closed loop
assembled by transfer functions, not by the module's matrices), the AR(1) autocovariance
phi^k var, and the estimator's standard deviation as its double sum over i, j."""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.analysis.sampled_variance import (
    UNSTABLE,
    ClosedLoop,
    LoopVariance,
    SampledPlant,
    pid_closed_loop,
    pid_matrices,
    pid_variance,
    sample_variance_sd,
)

a, h = 1.5, 0.3
F = math.exp(-a * h)
G = (1 - F) / a
W = (1 - math.exp(-2 * a * h)) / (2 * a)


def _sp(**kw):
    return SampledPlant.build(np.array([[-a]]), [1.0], np.array([[1.0]]), [1.0], [1.0], h, **kw)


def _spectral(kp, ti, td, w_noise=W):
    """var y and var u by the frequency integral (the midpoint rule on the periodic integrand:
    exact to rounding with this many points; the midpoints miss z = 1, the integrator's pole)."""
    n = 20000
    th = -math.pi + (np.arange(n) + 0.5) * (2 * math.pi / n)
    z = np.exp(1j * th)
    K = kp * (1 + (0 if math.isinf(ti) else h / ti) * z / (z - 1) + (td / h) * (z - 1) / z)  # Eq. 15, e -> u
    Pu, Pw = G / (z - F), 1.0 / (z - F)
    Syw = Pw / (1 + Pu * K)  # e = -y
    return float(np.mean(np.abs(Syw) ** 2) * w_noise), float(np.mean(np.abs(K * Syw) ** 2) * w_noise)


@pytest.mark.parametrize(("kp", "ti", "td"), [(1.0, 0.8, 0.1), (2.0, math.inf, 0.05), (0.5, 2.0, 0.0)])
def test_pid_loop_variance_is_the_frequency_integral(kp, ti, td):
    v = pid_variance(_sp(), kp, ti, td)
    vy, vu = _spectral(kp, ti, td)
    assert v.stable and v.spectral_radius < 1
    assert v.var_y == pytest.approx(vy, rel=1e-9)
    assert v.var_u == pytest.approx(vu, rel=1e-9)
    assert (v.std_y, v.std_u) == (math.sqrt(v.var_y), math.sqrt(v.var_u))
    assert v.as_dict() == {
        "std_y": v.std_y,
        "std_u": v.std_u,
        "std_y_cont": math.sqrt(v.var_y_cont),
        "spectral_radius": v.spectral_radius,
    }


def test_the_noise_covariance_given_replaces_the_exact_one():
    sp = _sp(W=np.array([[2.0 * W]]))
    v = pid_variance(sp, 1.0, 0.8, 0.1)
    assert v.var_y == pytest.approx(_spectral(1.0, 0.8, 0.1, 2.0 * W)[0], rel=1e-9)
    np.testing.assert_array_equal(sp.W, [[2.0 * W]])
    assert _sp().W[0, 0] == pytest.approx(W, rel=1e-12)


def test_the_closed_loop_of_eq28_by_its_blocks():
    kp, ti, td = 1.0, 0.8, 0.1
    cl = pid_closed_loop(_sp(), settings=(kp, ti, td))
    Fr, gr, dr, er = pid_matrices(kp, ti, td, h)
    assert er == pytest.approx(kp * (1 + h / ti + td / h), rel=1e-15)
    np.testing.assert_allclose(dr, [kp * h / ti, -kp * td / h], rtol=1e-15)
    want = np.array([[F - er * G, G * dr[0], G * dr[1]], [-gr[0], Fr[0, 0], Fr[0, 1]], [-gr[1], Fr[1, 0], Fr[1, 1]]])
    np.testing.assert_allclose(cl.Phi, want, rtol=1e-14)
    np.testing.assert_array_equal(cl.Omega, [[1.0], [0.0], [0.0]])
    np.testing.assert_allclose(cl.t_u, [-er, dr[0], dr[1]], rtol=1e-15)
    assert cl.n == 1


def test_without_the_continuous_part_it_is_nan():
    v = pid_variance(_sp(), 1.0, 0.8, 0.1, continuous=False)
    assert math.isnan(v.var_y_cont) and v.var_y == pytest.approx(_spectral(1.0, 0.8, 0.1)[0], rel=1e-9)


def test_an_unstable_loop():
    # P control: pole F - G kp, unstable beyond kp = (1 + F)/G
    kmax = (1 + F) / G
    v = pid_variance(_sp(), 1.01 * kmax, math.inf, 0.0)
    assert (v.var_y, v.var_u, v.var_y_cont) == (math.inf,) * 3
    assert v.spectral_radius == pytest.approx(abs(F - G * 1.01 * kmax), rel=1e-12) and not v.stable
    assert pid_variance(_sp(), 0.99 * kmax, math.inf, 0.0).stable
    cl = pid_closed_loop(_sp(), settings=(1.01 * kmax, math.inf, 0.0))
    with pytest.raises(ValueError, match=r"^closed loop: unstable \(spectral radius 1\.0\d* >= 1\)$"):
        cl.covariance()
    assert not UNSTABLE.stable and UNSTABLE.var_y == UNSTABLE.var_u == UNSTABLE.var_y_cont == math.inf
    assert LoopVariance(1.0, 4.0, 9.0, 0.999999).stable and not LoopVariance(1.0, 4.0, 9.0, 1.0).stable


def test_an_empty_closed_loop_has_radius_zero():
    assert ClosedLoop(np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((0, 0)), 0, np.zeros(0)).spectral_radius == 0.0


PHI = 0.6


def _ar1():
    return ClosedLoop(np.array([[PHI]]), np.eye(1), np.array([[2.0]]), 1, np.zeros(1))


def test_autocovariance_of_an_ar1():
    var = 2.0 / (1 - PHI**2)
    np.testing.assert_allclose(_ar1().autocovariance(np.ones(1), 5), var * PHI ** np.arange(5), rtol=1e-12)
    np.testing.assert_allclose(_ar1().autocovariance(np.array([3.0]), 2), 9.0 * var * PHI ** np.arange(2), rtol=1e-12)


@pytest.mark.parametrize(("N", "max_lag"), [(7, None), (7, 3), (4, 10)])
def test_sample_variance_sd_is_the_double_sum(N, max_lag):
    var = 2.0 / (1 - PHI**2)
    lags = min(N, max_lag or N)

    def gam(k):
        return var * PHI ** abs(k) if abs(k) < lags else 0.0

    want = math.sqrt(2.0 / N**2 * sum(gam(i - j) ** 2 for i in range(N) for j in range(N)))
    assert sample_variance_sd(_ar1(), [1.0], N, max_lag) == pytest.approx(want, rel=1e-12)


@pytest.mark.parametrize("phi", [1.0, -1.0])
def test_a_loop_on_the_unit_circle_has_no_covariance(phi):
    cl = ClosedLoop(np.array([[phi]]), np.eye(1), np.eye(1), 1, np.zeros(1))
    assert cl.spectral_radius == 1.0
    with pytest.raises(ValueError, match=r"^closed loop: unstable \(spectral radius 1 >= 1\)$"):
        cl.covariance()


def _scalar_lqg():
    from looplab.controllers.lqg import MVLQG

    # a scalar law u = -0.8 xhat with the Kalman gain 1 (z = x measured exactly)
    return MVLQG(np.array([-0.8]), np.array([1.0]), np.array([[F]]), np.array([G]), np.array([[W]]), np.array([1.0]), h)


def test_the_lqg_loop_takes_the_noise_it_is_given():
    from looplab.analysis.sampled_variance import lqg_closed_loop, lqg_variance

    lqg = _scalar_lqg()
    np.testing.assert_array_equal(lqg_closed_loop(lqg).W, [[W]])  # the design's own by default
    np.testing.assert_array_equal(lqg_closed_loop(lqg, np.array([[3.0 * W]])).W, [[3.0 * W]])
    # the variances are linear in the noise covariance: the plant's W, not the design's, counts
    v1 = lqg_variance(lqg, _sp(), continuous=False)
    v3 = lqg_variance(lqg, _sp(W=np.array([[3.0 * W]])), continuous=False)
    assert v3.var_y == pytest.approx(3.0 * v1.var_y, rel=1e-12) and v3.var_u == pytest.approx(3.0 * v1.var_u, rel=1e-12)
    # with z = x exact and kf = 1 the estimate is the state: x+ = (F - 0.8 G) x + w
    phi = F - 0.8 * G
    assert v1.var_y == pytest.approx(W / (1 - phi**2), rel=1e-12)
    assert v1.var_u == pytest.approx(0.64 * W / (1 - phi**2), rel=1e-12)


def test_loop_variance_adds_the_continuous_part_by_default():
    from looplab.analysis.sampled_variance import loop_variance

    sp = _sp()
    v = loop_variance(pid_closed_loop(sp, settings=(1.0, 0.8, 0.1)), sp)
    assert not math.isnan(v.var_y_cont)
    assert v.var_y_cont == pytest.approx(pid_variance(sp, 1.0, 0.8, 0.1).var_y_cont, rel=1e-14)
