"""tuning/multiloop.py on small plants: the delay matrix and the diagonal PID against their
definitions (numpy's e^{-j w theta}, python-control's frequency response), the grids, the
biggest log modulus of two decoupled loops (det(I + G K) is the product of the loops'),
the evaluation's four sensitivities of a decoupled plant (each a SISO one), BLT's edges,
SIMC per loop with scalar and per-loop tau_c, and the refusals."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from looplab.tuning import multiloop as M
from looplab.tuning import pid_rules as R

P1 = R.SisoPlant((2.0,), (5.0, 1.0), 1.0)  # 2 e^{-s}/(5 s + 1)
P2 = R.SisoPlant((-1.5,), (3.0, 1.0), 0.5)
ZERO = R.SisoPlant((0.0,), (1.0, 1.0))


def _diag():
    return M.DelayMatrix([[P1, ZERO], [ZERO, P2]], ("y1", "y2"), ("u1", "u2"), name="diag")


def test_delay_matrix_response_dc_and_scaling():
    G = M.DelayMatrix([[P1, P2], [P2, P1]])
    w = np.array([0.1, 1.0, 3.0])
    F = G.freq(w)
    assert F.shape == (3, 2, 2) and G.m == 2 and G.name == "plant"
    e1 = 2.0 / (5.0j * w + 1) * np.exp(-1j * w)
    e2 = -1.5 / (3.0j * w + 1) * np.exp(-0.5j * w)
    np.testing.assert_allclose(F[:, 0, 0], e1, rtol=1e-12)
    np.testing.assert_allclose(F[:, 0, 1], e2, rtol=1e-12)
    np.testing.assert_allclose(F[:, 1, 0], e2, rtol=1e-12)
    np.testing.assert_allclose(F[:, 1, 1], e1, rtol=1e-12)
    np.testing.assert_array_equal(G.dc(), [[2.0, -1.5], [-1.5, 2.0]])
    H = _diag().scaled((0.2, 1.0))  # times 1/(0.2 s + 1)
    assert (H.outputs, H.inputs, H.name) == (("y1", "y2"), ("u1", "u2"), "diag")
    np.testing.assert_allclose(H.freq(w)[:, 0, 0], e1 / (0.2j * w + 1), rtol=1e-12)
    assert H.elements[1][1].delay == 0.5
    for bad in ([], [[P1, P2]], [[P1], [P2, P1]]):
        with pytest.raises(ValueError, match="square m x m"):
            M.DelayMatrix(bad)
    with pytest.raises(ValueError, match="SisoPlant, got float"):
        M.DelayMatrix([[1.0]])


def test_gains_response_and_derived_settings():
    K = M.MultiLoopGains((2.0, -1.0), (0.5, 0.0), (0.3, 0.1), tf=0.2)
    w = np.array([0.5, 2.0])
    s = 1j * w
    F = K.freq(w)
    assert F.shape == (2, 2, 2) and not F[:, 0, 1].any() and not F[:, 1, 0].any()
    np.testing.assert_allclose(F[:, 0, 0], (2.0 + 0.5 / s + 0.3 * s) / (0.2 * s + 1), rtol=1e-12)
    np.testing.assert_allclose(F[:, 1, 1], (-1.0 + 0.1 * s) / (0.2 * s + 1), rtol=1e-12)
    assert K.kc == (2.0, -1.0) and K.tau_i == (4.0, math.inf)
    # a scalar w, and no kd: zeros per loop
    P = M.MultiLoopGains((1.0,), (1.0,))
    assert P.kd == (0.0,) and P.freq(1.0).shape == (1, 1, 1) and P.freq(1.0)[0, 0, 0] == pytest.approx(1 - 1j)
    for bad in (
        ((1.0,), (1.0, 2.0)),
        ((1.0, 2.0), (1.0,), (0.0,)),
        ((1.0,), (math.nan,)),
        ((math.inf,), (1.0,)),
        ((1.0,), (1.0,), (1.0, 2.0)),
    ):
        with pytest.raises(ValueError, match="one finite value per loop"):
            M.MultiLoopGains(*bad)


def test_rga_is_bristols_array():
    G0 = np.array([[2.0, 1.0], [1.0, 3.0]])
    lam = 1 / (1 - 1 * 1 / (2 * 3))
    np.testing.assert_allclose(M.rga(G0), [[lam, 1 - lam], [1 - lam, lam]], rtol=1e-12)


def test_zn_per_loop_records_its_ultimate_points_and_constants():
    G = _diag()
    zn = M.zn_per_loop(G, constants=(2.0, 1.5))
    for i, P in enumerate((P1, P2)):
        Ku, Pu, _ = R.ultimate(P)
        assert zn.kc[i] == pytest.approx(Ku / 2.0, rel=1e-12) and zn.tau_i[i] == pytest.approx(Pu / 1.5, rel=1e-12)
        assert zn.info["Ku"][i] == Ku and zn.info["Pu"][i] == Pu
    assert zn.info["constants"] == [2.0, 1.5] and zn.method == "zn"
    assert M.zn_per_loop(G).info["constants"] == [2.2, 1.2]  # Luyben (1986), Eq. 1


def test_grid_spans_the_slowest_and_fastest_time_constants():
    G = _diag()
    w = M._grid(G, 50)
    # time constants and delays: 5, 1, 1 (ZERO's pole), 3, 0.5: from 1e-3/5 to 1e2/0.5
    assert w.size == 50 and w[0] == pytest.approx(1e-3 / 5, rel=1e-12) and w[-1] == pytest.approx(1e2 / 0.5, rel=1e-12)
    assert np.allclose(np.diff(np.log10(w)), np.log10(w[-1] / w[0]) / 49)
    assert M._grid(G).size == 4000


def test_biggest_log_modulus_of_two_decoupled_loops():
    # det(I + G K) = (1 + L1)(1 + L2): W = L1 + L2 + L1 L2, L_cm = max 20 log10 |W/(1 + W)|
    G = _diag()
    K = M.MultiLoopGains((1.0, -0.8), (0.2, -0.3))
    w = np.logspace(-2, 1, 3001)
    L1 = P1.freq(w) * (1.0 + 0.2 / (1j * w))
    L2 = P2.freq(w) * (-0.8 - 0.3 / (1j * w))
    W = L1 + L2 + L1 * L2
    lc = 20 * np.log10(np.abs(W / (1 + W)))
    k = int(np.argmax(lc))
    val, wpk = M.biggest_log_modulus(G, K, w)
    # the peak refined on 401 points between the neighbours: at least the grid's, near its place
    assert lc[k] <= val <= lc[k] + 0.05 and w[k - 1] <= wpk <= w[k + 1]
    wf = np.linspace(w[k - 1], w[k + 1], 401)
    L1f = P1.freq(wf) * (1.0 + 0.2 / (1j * wf))
    L2f = P2.freq(wf) * (-0.8 - 0.3 / (1j * wf))
    Wf = L1f + L2f + L1f * L2f
    lf = 20 * np.log10(np.abs(Wf / (1 + Wf)))
    assert val == pytest.approx(lf.max(), rel=1e-12) and wpk == wf[int(np.argmax(lf))]
    # a peak at the grid's end is not refined
    v_end, w_end = M.biggest_log_modulus(G, K, w[: k - 5])
    assert v_end == pytest.approx(lc[k - 6], rel=1e-12) and w_end == w[k - 6]


def test_evaluate_a_decoupled_plant_loop_by_loop():
    G = _diag()
    K = M.MultiLoopGains((1.0, -0.8), (0.2, -0.3))
    w = np.logspace(-2, 1, 2001)
    ev = M.evaluate(G, K, w)
    # decoupled: S = diag(1/(1 + L_i)), sigma_max = max_i |1/(1 + L_i)|; T likewise with L/(1 + L)
    L = np.stack([P1.freq(w) * (1.0 + 0.2 / (1j * w)), P2.freq(w) * (-0.8 - 0.3 / (1j * w))])
    S = np.abs(1 / (1 + L)).max(axis=0)
    T = np.abs(L / (1 + L)).max(axis=0)
    for side in ("I", "O"):
        assert ev[f"max_sigma_S_{side}"] == pytest.approx(S.max(), rel=1e-9) and ev[f"w_S_{side}"] == w[np.argmax(S)]
        assert ev[f"max_sigma_T_{side}"] == pytest.approx(T.max(), rel=1e-9) and ev[f"w_T_{side}"] == w[np.argmax(T)]
    lcm, wl = M.biggest_log_modulus(G, K)
    assert (ev["Lcm_db"], ev["w_Lcm"]) == (lcm, wl) and ev["stable"] is M.is_stable(G, K) is True
    cur = M.sigma_curves(G, K, w)
    np.testing.assert_allclose(cur["S_I"], S, rtol=1e-9)
    np.testing.assert_allclose(cur["T_I"], T, rtol=1e-9)
    # the default grid: 3000 points from 1e-3 to 10^1.5
    d = M.evaluate(G, K)
    wd = np.logspace(-3, 1.5, 3000)
    Ld = np.stack([P1.freq(wd) * (1.0 + 0.2 / (1j * wd)), P2.freq(wd) * (-0.8 - 0.3 / (1j * wd))])
    Sd = np.abs(1 / (1 + Ld)).max(axis=0)
    assert d["max_sigma_S_I"] == pytest.approx(Sd.max(), rel=1e-9) and d["w_S_I"] == wd[np.argmax(Sd)]


def test_evaluate_a_siso_loop_against_python_control():
    P = R.SisoPlant((2.0,), (5.0, 1.0, 0.0 + 1.0))  # 2/(5 s^2 + s + 1), no delay
    G = M.DelayMatrix([[P]])
    K = M.MultiLoopGains((0.5,), (0.1,), (0.2,))
    w = np.logspace(-2, 1, 500)
    L = control.tf([2.0], [5.0, 1.0, 1.0]) * control.tf([0.2, 0.5, 0.1], [1.0, 0.0])
    S = control.feedback(1, L)
    ev = M.evaluate(G, K, w)
    mag = np.abs(S(1j * w))
    assert ev["max_sigma_S_O"] == pytest.approx(mag.max(), rel=1e-9) and ev["w_S_O"] == w[np.argmax(mag)]


def test_is_stable_refusals_and_the_integrator_count():
    U = R.SisoPlant((1.0,), (1.0, -1.0))
    with pytest.raises(ValueError, match="assumes a stable plant"):
        M.is_stable(M.DelayMatrix([[U]]), M.MultiLoopGains((1.0,), (0.0,)))
    I0 = R.SisoPlant((1.0,), (1.0, 0.0))  # a pole at s = 0 is not a stable plant either
    with pytest.raises(ValueError, match="assumes a stable plant"):
        M.is_stable(M.DelayMatrix([[I0]]), M.MultiLoopGains((1.0,), (0.0,)))
    # 1/(s + 1)^2 under PI: k_i/s closes as s^3 + 2 s^2 + (1 + kp) s + ki: Routh, stable iff ki < 2 (1 + kp)
    G = M.DelayMatrix([[R.SisoPlant((1.0,), (1.0, 2.0, 1.0))]])
    assert M.is_stable(G, M.MultiLoopGains((0.5,), (2.9,)))
    assert not M.is_stable(G, M.MultiLoopGains((0.5,), (3.1,)))
    # P only (no integrator): 1 + kp > 0, i.e. kp > -1
    assert M.is_stable(G, M.MultiLoopGains((-0.9,), (0.0,)))
    assert not M.is_stable(G, M.MultiLoopGains((-1.1,), (0.0,)))
    # a short grid is refined to 20000 points over its span
    w = np.logspace(-3, 3, 50)
    assert M.is_stable(G, M.MultiLoopGains((0.5,), (2.9,)), w) and not M.is_stable(
        G, M.MultiLoopGains((0.5,), (3.1,)), w
    )


def test_blt_edges():
    G = _diag()
    for bad in (0.0, -2.0, math.inf, math.nan):
        with pytest.raises(ValueError, match="target_db="):
            M.blt(G, target_db=bad)
    # a target above the ZN loop's own L_cm: no detuning (F = 1)
    zn = M.zn_per_loop(G)
    lz = M.biggest_log_modulus(G, zn, M._grid(G))[0]
    b = M.blt(G, target_db=lz + 1.0)
    assert b.info["F"] == 1.0 and b.kp == zn.kp
    assert b.ki == pytest.approx(zn.ki, rel=1e-12)
    # the default target is 2N dB; F makes L_cm hit it
    d = M.blt(G)
    assert d.info["target_db"] == 4.0 and d.info["Lcm_db"] == pytest.approx(4.0, abs=1e-4) and d.info["F"] > 1
    assert d.kp == pytest.approx(tuple(k / d.info["F"] for k in zn.kp), rel=1e-12)
    assert d.tau_i == pytest.approx(tuple(t * d.info["F"] for t in zn.tau_i), rel=1e-12)
    assert d.info["zn"]["kc"] == zn.kp and d.info["zn"]["Ku"] == zn.info["Ku"] and d.method == "blt"
    lcm, wpk = M.biggest_log_modulus(G, d, M._grid(G))
    assert (d.info["Lcm_db"], d.info["w_peak"]) == (lcm, wpk)


def test_simc_per_loop_tau_c_scalar_and_per_loop():
    G = _diag()
    a = M.simc_per_loop(G, tau_c=2.0)
    b = M.simc_per_loop(G, tau_c=[2.0, 0.7])
    for i, P in enumerate((P1, P2)):
        m = R.fopdt_of(P)
        ga = R.simc(m, "PI", tau_c=2.0)
        gb = R.simc(m, "PI", tau_c=[2.0, 0.7][i])
        assert (a.kp[i], a.ki[i]) == (ga.kp, ga.ki) and (b.kp[i], b.ki[i]) == (gb.kp, gb.ki)
        assert a.info["models"][i] == ga.model
    assert a.method == "simc" and b.kp[0] == a.kp[0] and b.kp[1] != a.kp[1]


def test_gains_and_plants_are_frozen():
    import dataclasses

    K = M.MultiLoopGains((1.0,), (0.5,))
    with pytest.raises(dataclasses.FrozenInstanceError):
        K.kp = (2.0,)
    with pytest.raises(dataclasses.FrozenInstanceError):
        _diag().name = "other"


def test_blt_brackets_past_a_factor_whose_excess_is_small_but_positive():
    # a target 0.5 dB under L_cm at F = 1.5: the bracket must go on to F = 2.25 (an excess of
    # 0.5 dB is still above the target), and brentq then finds F between 1.5 and 2.25
    G = _diag()
    zn = M.zn_per_loop(G)
    w = M._grid(G)
    k15 = tuple(k / 1.5 for k in zn.kp)
    g15 = M.MultiLoopGains(k15, tuple(k / (1.5 * t) for k, t in zip(k15, zn.tau_i)))
    target = M.biggest_log_modulus(G, g15, w)[0] - 0.5
    b = M.blt(G, target_db=target)
    assert 1.5 < b.info["F"] < 2.25 and b.info["Lcm_db"] == pytest.approx(target, abs=1e-4)
