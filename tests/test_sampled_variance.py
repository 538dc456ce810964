"""Exact sampled-data variances, the chapter-6 PID as looplab's PID, the MV LQG design."""

import math

import numpy as np
import pytest
from scipy.integrate import quad_vec

from looplab.analysis.sampled_variance import (
    ClosedLoop,
    SampledPlant,
    lqg_variance,
    pid_closed_loop,
    pid_matrices,
    pid_variance,
    sample_variance_sd,
)
from looplab.controllers.lqg import MVLQG, design_mv_lqg, kalman_gain
from looplab.controllers.pid import PID
from looplab.engine.lti import discretize
from looplab.plants.ch06.model import Ch06Params, build_system

Z = np.exp(1j * np.array([0.1, 0.7, 1.9, 3.0]))


@pytest.mark.parametrize(
    "kp,ti,td,h", [(2.8146, 0.7045, 0.1761, 0.2), (0.93, 1.5, 0.0, 0.5), (1.2, math.inf, 0.3, 0.1)]
)
def test_chapter_pid_is_looplab_pid(kp, ti, td, h):
    # Eq. 15 by hand, looplab's PID.transfer_function, and the Eq. 18 matrices
    eq15 = kp * (1 + (0 if math.isinf(ti) else h / ti) * Z / (Z - 1) + (td / h) * (Z - 1) / Z)
    pid = PID.standard(kp, ti, td, Ts=h, integrator="backward", Tf=0.0)
    np.testing.assert_allclose(pid.transfer_function()(Z), eq15, rtol=1e-12)
    ss = pid.state_space()
    np.testing.assert_allclose(ss(Z).ravel(), eq15, rtol=1e-10)
    Fr, gr, dr, er = pid_matrices(kp, ti, td, h)
    # u = d_r' x_r + e_r e with x_r+ = F_r x_r + g_r e (e = -z): transfer function of e -> u
    nr = len(gr)
    eq18 = np.array([dr @ np.linalg.solve(z * np.eye(nr) - Fr, gr) + er for z in Z])
    np.testing.assert_allclose(eq18, eq15, rtol=1e-12)


def test_scalar_loop_closed_form():
    # dx = -a x + u + xi, y = z = x, P controller: var = W / (1 - (F - g kp)^2)
    a, h, kp = 1.5, 0.3, 2.0
    A, b, C = np.array([[-a]]), np.array([1.0]), np.array([[1.0]])
    sp = SampledPlant.build(A, b, C, [1.0], [1.0], h)
    F, g, W = math.exp(-a * h), (1 - math.exp(-a * h)) / a, (1 - math.exp(-2 * a * h)) / (2 * a)
    phi = F - g * kp
    v = pid_variance(sp, kp, math.inf, 0.0)
    assert v.var_y == pytest.approx(W / (1 - phi**2), rel=1e-12)
    assert v.var_u == pytest.approx(kp**2 * W / (1 - phi**2), rel=1e-12)
    # the continuous variance averaged over the period, by quadrature of
    # var x(ih + t) = [F(t) g(t)] cov([x; u]) [F(t) g(t)]' + W(t)
    S = v.var_y * np.array([[1.0, -kp], [-kp, kp**2]])

    def var_t(t):
        Ft, gt, Wt = math.exp(-a * t), (1 - math.exp(-a * t)) / a, (1 - math.exp(-2 * a * t)) / (2 * a)
        m = np.array([Ft, gt])
        return m @ S @ m + Wt

    avg = quad_vec(var_t, 0, h, epsabs=1e-14)[0] / h
    assert v.var_y_cont == pytest.approx(avg, rel=1e-10)
    # looplab's PID object gives the same closed loop
    from looplab.analysis.sampled_variance import loop_variance

    v2 = loop_variance(pid_closed_loop(sp, pid=PID.standard(kp, math.inf, 0.0, Ts=h)), sp)
    assert v2.var_y == pytest.approx(v.var_y, rel=1e-12)


def test_unstable_loop_is_inf_not_nan():
    a, h = 1.5, 0.3
    sp = SampledPlant.build(np.array([[-a]]), [1.0], np.array([[1.0]]), [1.0], [1.0], h)
    v = pid_variance(sp, 50.0, math.inf, 0.0)
    assert not v.stable and v.var_y == math.inf and v.var_u == math.inf


def test_sample_variance_sd_of_ar1():
    # AR(1) s+ = phi s + w: Var(mean s^2) = (2 sigma^4/N) (1 + phi^2)/(1 - phi^2) for large N
    phi, N = 0.8, 200000
    cl = ClosedLoop(np.array([[phi]]), np.eye(1), np.eye(1), 1, np.zeros(1))
    var = 1 / (1 - phi**2)
    want = math.sqrt(2 * var**2 / N * (1 + phi**2) / (1 - phi**2))
    assert sample_variance_sd(cl, np.ones(1), N, max_lag=500) == pytest.approx(want, rel=1e-3)


@pytest.fixture(scope="module")
def table2_system():
    sys = build_system(Ch06Params(), "none", 0.2)
    return sys, SampledPlant.build(sys.A, sys.b, sys.C, sys.d_y, sys.d, 0.2)


def test_kalman_gain_without_measurement_noise_matches_eq49_iteration(table2_system):
    _sys, sp = table2_system
    kf = kalman_gain(sp.F, sp.W, sp.d)
    S = sp.W.copy()
    for _ in range(3000):  # Eq. 49 as a fixed-point iteration
        Sd = S @ sp.d
        S = sp.W + sp.F @ (S - np.outer(Sd, Sd) / (sp.d @ Sd)) @ sp.F.T
    np.testing.assert_allclose(kf, S @ sp.d / (sp.d @ S @ sp.d), rtol=1e-7, atol=1e-10)


def test_mv_lqg_is_minimal_and_beats_pid(table2_system):
    sys, sp = table2_system
    lq = design_mv_lqg(sys.A, sys.b, sys.C, sys.d_y, sys.d, sys.plant_indices(), 0.2)
    assert np.all(lq.L[sys.parts["n"]] == 0)
    J = lqg_variance(lq, sp).var_y_cont  # the continuous cost (Eq. 29, lam = 0)
    rng = np.random.default_rng(0)
    idx = sys.plant_indices()
    for _ in range(6):  # any perturbed law on the same estimate costs more
        dL = np.zeros_like(lq.L)
        dL[idx] = 0.02 * rng.standard_normal(len(idx)) * np.abs(lq.L[idx]).max()
        other = MVLQG(lq.L + dL, lq.kf, lq.F, lq.g, lq.W, lq.d, lq.h)
        assert lqg_variance(other, sp).var_y_cont > J
    # the benchmark is below the chapter's optimal PID (Table 2: 0.50)
    assert math.sqrt(J) < pid_variance(sp, 0.9383, 0.9647, 0.2199).std_y_cont


def test_lq_law_matches_brute_force_riccati_iteration(table2_system):
    # the DARE with the cross term (scipy) against iterating the Riccati recursion
    sys, _sp = table2_system
    from looplab.controllers.lqg import lq_gain
    from looplab.engine.lti import period_quadratic

    idx = sys.plant_indices()
    Ap, bp, dp = sys.A[np.ix_(idx, idx)], sys.b[idx], sys.d_y[idx]
    Fp, gp, _ = discretize(Ap, bp, np.zeros((len(idx), 1)), 0.2)
    Q, _ = period_quadratic(Ap, bp, np.zeros((len(idx), 1)), np.outer(dp, dp), 0.2)
    n = len(idx)
    Q1, q12, q2 = Q[:n, :n], Q[:n, n], Q[n, n]
    K = Q1.copy()
    for _ in range(5000):
        m = q12 + Fp.T @ K @ gp
        K = Q1 + Fp.T @ K @ Fp - np.outer(m, m) / (q2 + gp @ K @ gp)
    kx = (q12 + Fp.T @ K @ gp) / (q2 + gp @ K @ gp)
    np.testing.assert_allclose(lq_gain(sys.A, sys.b, sys.d_y, idx, 0.2)[idx], kx, rtol=1e-7)
