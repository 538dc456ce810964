"""Book chapter 1: the printed numbers checked against each other, and the tunings
(tuning.mimo_pi) against their definitions and an independent cost integral."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

from looplab.tuning.mimo_pi import align, closed_loop, lyapunov_cost, m4_matrix, optimise_scalars, tune

# Table 3 (Case 1), dry and rain columns: M1/M2 K_i (= G(0)^-1), M2 K_c (= (C B)^-1), M4 K
KI = {
    "dry": [[59.14, 26.06, -40.77], [-37.30, 124.33, -65.83], [-9.23, -23.39, 28.20]],
    "rain": [[75.294, 13.37, -41.365], [-18.162, 80.695, -39.243], [-20.946, -19.925, 38.292]],
}
KC = {
    "dry": [[0.201, -0.04, -0.02], [0.009, 0.127, -0.232], [-0.019, -0.014, 0.297]],
    "rain": [[0.159, -0.088, 0.185], [-0.063, 0.113, 0.002], [-0.041, -0.043, 0.131]],
}
K4 = {
    "dry": [[25.530, -2.595, -8.371], [0.097, 21.744, -17.936], [-5.620, -2.438, 12.232]],
    "rain": [[25.849, -4.399, 1.839], [-9.249, 21.571, -5.454], [-6.849, -5.581, 14.655]],
}
ALPHA_PRINTED = {"dry": 0.95, "rain": 0.96}
ALPHA_READ = {"dry": 0.995, "rain": 0.996}
# Table 4 (Case 2), constant influent
KI2 = [[3427.0, -5302.0], [3.5, 36.9]]
KC2 = [[181.673, 29.368], [1.627, 0.511]]
K42 = [[1694.5, -564.1], [11.3, 8.7]]
# Table 6: AE (kWh/d), NH4, NO3 (mg/l); printed percentages
TABLE6 = {
    "Benchmark": (7241.27, 2.528, 12.439),
    "M2": (6532.14, 3.029, 12.489),
    "M3": (6387.12, 2.267, 14.53),
    "M4": (6376.11, 2.411, 12.045),
}
TABLE6_PCT = {"M2": (-9.8, 19.8, 0.4), "M3": (-11.7, -10.3, 16.8), "M4": (-11.9, -4.6, -3.2)}


def _m4_error(case, alpha):
    K = m4_matrix(np.linalg.inv(KI[case]), np.linalg.inv(KC[case]), alpha)
    return np.linalg.norm(K - np.array(K4[case])) / np.linalg.norm(K4[case])


@pytest.mark.parametrize("case", ["dry", "rain"])
def test_printed_m4_follows_eq25_with_alpha_read_0995_0996(case):
    assert _m4_error(case, ALPHA_READ[case]) < 0.01
    assert _m4_error(case, ALPHA_PRINTED[case]) > 0.5  # the printed alpha does not give the printed K
    best = minimize_scalar(lambda a: _m4_error(case, a), bounds=(0.9, 1.0), method="bounded").x
    assert best == pytest.approx(ALPHA_READ[case], abs=1e-3)


def test_case2_m4_best_alpha_is_0986_not_the_printed_0988():
    def err(a):
        K = m4_matrix(np.linalg.inv(KI2), np.linalg.inv(KC2), a)
        return np.linalg.norm(K - np.array(K42)) / np.linalg.norm(K42)

    best = minimize_scalar(err, bounds=(0.95, 1.0), method="bounded").x
    assert best == pytest.approx(0.9858, abs=5e-4) and err(best) < 1e-3
    assert err(0.988) > 0.05


def test_table6_percentages():
    ae0, nh0, no0 = TABLE6["Benchmark"]
    for m, pct in TABLE6_PCT.items():
        ae, nh, no = TABLE6[m]
        mine = (100 * (ae / ae0 - 1), 100 * (nh / nh0 - 1), 100 * (no / no0 - 1))
        # every printed percentage is the rounding of the table's values but M3's AE
        # (printed -11.7 %, computed -11.80 %)
        for k, (a, b) in enumerate(zip(mine, pct)):
            tol = 0.06 if (m, k) != ("M3", 0) else 0.11
            assert a == pytest.approx(b, abs=tol), (m, k, a, b)
    ranking = sorted(TABLE6, key=lambda k: TABLE6[k][0])
    assert ranking == ["M4", "M3", "M2", "Benchmark"]


def _plant():
    A = np.array([[-2.0, 0.3, 0.0], [0.1, -1.0, 0.2], [0.0, 0.4, -3.0]])
    B = np.array([[1.0, 0.2], [0.0, 0.5], [0.3, 1.0]])
    C = np.array([[1.0, 0.0, 0.5], [0.0, 1.0, 0.0]])
    return A, B, C


def test_methods_are_their_formulas():
    A, B, C = _plant()
    G0 = -C @ np.linalg.inv(A) @ B
    m1 = tune((A, B, C), "M1", eps=3.0)
    np.testing.assert_allclose(m1.ki, 3.0 * np.linalg.inv(G0))
    assert not m1.kp.any()
    m2 = tune((A, B, C), "M2", rho=2.0, eps=3.0)
    np.testing.assert_allclose(m2.kp, 2.0 * np.linalg.inv(C @ B))
    m4 = tune((A, B, C), "M4", rho=2.0, eps=3.0, alpha=1.0)
    np.testing.assert_allclose(m4.K, np.linalg.inv(G0))
    m4b = tune((A, B, C), "M4", alpha=0.0)
    np.testing.assert_allclose(m4b.K, np.linalg.inv(C @ B))
    with pytest.raises(ValueError, match="alpha"):
        tune((A, B, C), "M4", alpha=1.5)


def test_align_is_the_inverse_of_a_real_matrix_and_beats_re_inverse():
    G = np.array([[2.0, 1.0], [0.5, 3.0]])
    np.testing.assert_allclose(align(G), np.linalg.inv(G), atol=1e-12)
    A, B, C = _plant()
    Gb = C @ np.linalg.solve(1j * 1.5 * np.eye(3) - A, B)
    K = align(Gb)

    def cost(K):  # Eq. 23 with the best phases per column
        GK = Gb @ K
        return sum(np.sum(np.abs(GK[:, i]) ** 2) - 2 * abs(GK[i, i]) + 1 for i in range(2))

    assert cost(K) <= cost(np.linalg.inv(Gb).real) + 1e-12
    rng = np.random.default_rng(0)
    for _ in range(20):
        assert cost(K) <= cost(K + 0.01 * rng.normal(size=K.shape)) + 1e-12


def test_lyapunov_cost_equals_the_integral_of_the_simulated_loop():
    A, B, C = _plant()
    g = tune((A, B, C), "M4", rho=1.0, eps=2.0, alpha=0.9)
    P, val = lyapunov_cost((A, B, C), g.kp, g.ki, q=10.0, r=0.1)
    Ac, Kz = closed_loop(A, B, C, g.kp, g.ki)
    z0 = np.array([1.0, -0.5, 0.3, 0.2, -0.1])
    Q = np.zeros((5, 5))
    Q[3:, 3:] = 10 * np.eye(2)

    def f(t, s):
        z = s[:5]
        u = Kz @ z
        return np.concatenate([Ac @ z, [z @ Q @ z + 0.1 * u @ u]])

    sol = solve_ivp(f, (0, 60), np.concatenate([z0, [0.0]]), rtol=1e-10, atol=1e-12)
    assert sol.y[5, -1] == pytest.approx(z0 @ P @ z0, rel=1e-6)
    assert val == pytest.approx(np.max(np.linalg.eigvalsh(P)))
    # unstable gains: infinite cost
    assert lyapunov_cost((A, B, C), -50 * np.eye(2), np.eye(2))[1] == np.inf


def test_optimised_scalars_lower_the_cost():
    A, B, C = _plant()
    start = {"rho": 1.0, "eps": 1.0, "alpha": 0.9}
    g0 = tune((A, B, C), "M4", **start)
    c0 = lyapunov_cost((A, B, C), g0.kp, g0.ki, q=10.0, r=0.1)[1]
    _g, c = optimise_scalars((A, B, C), "M4", start, q=10.0, r=0.1)
    assert c < c0 and np.isfinite(c)
