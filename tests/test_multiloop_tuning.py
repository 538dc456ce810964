"""Multi-loop tuning on the Wood-Berry column: Luyben's published BLT settings, the RGA,
the Nyquist stability test and the sensitivities against SISO truths."""

import json
import math

import numpy as np
import pytest

from looplab.cli.main import main
from looplab.plants.wood_berry import BLT_PI, CH07_EQ53, WoodBerryParams
from looplab.tuning import multiloop as M
from looplab.tuning import pid_rules as R


@pytest.fixture(scope="module")
def wb():
    return M.wood_berry_matrix()


@pytest.fixture(scope="module")
def blt(wb):
    return M.blt(wb)


def test_blt_reproduces_luyben_1986(blt):
    # Luyben (1986): F = 2.55, Kc = 0.375, -0.075, tau_I = 8.29, 23.6 min (the plant's defaults)
    assert blt.info["F"] == pytest.approx(2.55, rel=0.01)
    assert blt.kc == pytest.approx(BLT_PI["kc"], rel=0.01)
    assert blt.tau_i == pytest.approx(BLT_PI["tau_i"], rel=0.01)
    assert blt.info["Lcm_db"] == pytest.approx(4.0, abs=1e-3)  # 2N dB, N = 2


def test_zn_per_loop_is_ku_over_2_2(wb):
    from scipy.optimize import brentq

    zn = M.zn_per_loop(wb)
    w = brentq(lambda x: x + math.atan(16.7 * x) - math.pi, 0.1, 3.0, xtol=1e-14)
    assert zn.kc[0] == pytest.approx(math.hypot(1, 16.7 * w) / 12.8 / 2.2, rel=1e-8)
    assert zn.tau_i[0] == pytest.approx(2 * math.pi / w / 1.2, rel=1e-8)
    assert zn.kc[1] < 0  # the steam loop acts in reverse


def test_rga_of_wood_berry():
    G0 = np.array([[12.8, -18.9], [6.6, -19.4]])
    lam = 1 / (1 - 18.9 * 6.6 / (12.8 * 19.4))
    r = M.rga(G0)
    assert r[0, 0] == pytest.approx(lam) and r[0, 0] == pytest.approx(2.01, abs=0.005)
    assert r.sum(axis=0) == pytest.approx([1, 1]) and r.sum(axis=1) == pytest.approx([1, 1])


def test_nyquist_stability_against_routh():
    # k/(s (s+1)^2): stable iff k < 2
    G = M.DelayMatrix([[R.SisoPlant((1.0,), (1.0, 2.0, 1.0))]])
    assert M.is_stable(G, M.MultiLoopGains((0.0,), (1.9,)))
    assert not M.is_stable(G, M.MultiLoopGains((0.0,), (2.1,)))
    # P control of e^-s/(s+1) is stable iff k < Ku
    P = R.SisoPlant((1.0,), (1.0, 1.0), 1.0)
    Ku = R.ultimate(P)[0]
    G = M.DelayMatrix([[P]])
    assert M.is_stable(G, M.MultiLoopGains((0.97 * Ku,), (0.0,)))
    assert not M.is_stable(G, M.MultiLoopGains((1.03 * Ku,), (0.0,)))


def test_multiloop_stability_matches_pade_poles(wb, blt):
    import control
    from scipy.linalg import block_diag

    def poles_stable(K):
        # P (Pade order 8 per element) and K as one state-space loop, built by hand:
        # python-control needs slycot for a MIMO tf -> ss conversion
        parts = [control.ss(g.tf * control.tf(*control.pade(g.delay, 8))) for row in wb.elements for g in row]
        parts += [control.ss(control.tf([K.kp[i], K.ki[i]], [1, 0])) for i in range(2)]
        A = block_diag(*[p.A for p in parts])
        B = block_diag(*[p.B for p in parts])
        C = block_diag(*[p.C for p in parts])
        D = block_diag(*[p.D for p in parts])
        # inputs of the six blocks: elements (11, 12, 21, 22) take u1, u2, u1, u2; controllers take -y1, -y2
        # outputs: y1 = o11 + o12, y2 = o21 + o22, u = controller outputs; close u = K(-y)
        Min = np.zeros((6, 4))  # block inputs from [u1, u2, e1, e2]
        Min[[0, 2], 0] = 1
        Min[[1, 3], 1] = 1
        Min[4, 2] = Min[5, 3] = 1
        Mout = np.zeros((4, 6))  # [y1, y2, u1, u2] from block outputs
        Mout[0, [0, 1]] = 1
        Mout[1, [2, 3]] = 1
        Mout[2, 4] = Mout[3, 5] = 1
        Bb, Cb, Db = B @ Min, Mout @ C, Mout @ D @ Min
        # feedback: [u1, u2] = [yK1, yK2], [e1, e2] = -[y1, y2]; D is zero in the plant rows
        F = np.zeros((4, 4))
        F[0, 2] = F[1, 3] = 1
        F[2, 0] = F[3, 1] = -1
        Acl = A + Bb @ F @ np.linalg.solve(np.eye(4) - Db @ F, Cb)
        return bool(np.all(np.linalg.eigvals(Acl).real < 0))

    zn = M.zn_per_loop(wb)
    for K in (blt, zn, M.MultiLoopGains(tuple(3 * np.array(zn.kp)), tuple(3 * np.array(zn.ki)))):
        assert M.is_stable(wb, K) == poles_stable(K)


def test_sensitivity_of_one_loop_is_siso(wb):
    P = R.SisoPlant((2.0,), (5.0, 1.0), 1.0)
    G = M.DelayMatrix([[P]])
    K = M.MultiLoopGains((1.25,), (0.25,))
    ev = M.evaluate(G, K, w=np.logspace(-3, 2, 20000))
    assert ev["max_sigma_S_I"] == pytest.approx(R.margins(P, R.PIDGains(1.25, 0.25))["ms"], rel=1e-3)
    lcm, _ = M.biggest_log_modulus(G, K)
    w = np.logspace(-3, 2, 20000)
    L = P.freq(w) * K.freq(w)[:, 0, 0]
    assert lcm == pytest.approx(20 * np.log10(np.max(np.abs(L / (1 + L)))), abs=1e-3)


def test_wood_berry_matrix_presets():
    G = M.wood_berry_matrix(WoodBerryParams())
    assert G.dc() == pytest.approx(np.array([[12.8, -18.9], [6.6, -19.4]]))
    H = M.wood_berry_matrix(CH07_EQ53)
    assert H.dc() == pytest.approx(np.array([[12.8, 18.9], [6.6, 19.4]]))
    assert H.elements[1][0].delay == 7.0


def test_simc_per_loop_on_exact_fopdt(wb):
    K = M.simc_per_loop(wb)
    assert K.kp[0] == pytest.approx(16.7 / (12.8 * 2.0)) and K.tau_i[0] == pytest.approx(8.0)
    assert K.kp[1] == pytest.approx(14.4 / (-19.4 * 6.0)) and K.tau_i[1] == pytest.approx(14.4)


def test_cli_multiloop_blt_json(capsys):
    assert main(["tune", "multiloop", "--plant", "wood-berry", "--method", "blt", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["k_c"] == pytest.approx([0.375, -0.075], rel=0.01)
    assert out["tau_i"] == pytest.approx([8.29, 23.6], rel=0.01)
    assert main(["tune", "multiloop", "--plant", "column", "--method", "blt"]) == 2
    assert "--plant 'column'" in capsys.readouterr().err
