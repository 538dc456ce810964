"""Book chapter 1, Case 2 beyond u2 (studies/ch01/case2_study.py): the RGA against the hand
computation G .* inv(G)^T, the identification path on a system whose G(0) is known, Table
4's printed gains and Table 6's rows against numbers typed from the seed text, ũ3's
equilibrium against bsm2-python's own equations, and the rows' predicates."""

from __future__ import annotations

import numpy as np
import pytest

from looplab.studies.ch01 import case2_study as S
from looplab.studies.ch01.readings import DEFAULT_READING, RETUNED

# typed from the seed text (book ch. 1)
EQ13 = np.array([[1.031, -0.031], [-0.031, 1.031]])
EQ15 = np.array([[0.948, 0.052], [0.052, 0.948]])
EQ16 = np.array([[1.558, -0.558], [-0.558, 1.558]])
KI_DRY = np.array([[5642.8, 6996.0], [2.2, 7.5]])  # Table 4, dry, M2 K_i
KC_DRY = np.array([[283.386, -494.794], [0.058, 0.635]])  # Table 4, dry, M2 K_c
K3_DRY = np.array([[0.001, -0.03], [0.0, 0.025]])
K4_DRY = np.array([[4483.1, 4624.4], [1.7, 6.2]])
K4_CONST = np.array([[1694.5, -564.1], [11.3, 8.7]])
# Table 6: AE kWh/d, NH4, NO3 mg/l; the printed percentages
T6 = {
    "Benchmark": (7241.27, 2.528, 12.439),
    "M2": (6532.14, 3.029, 12.489),
    "M3": (6387.12, 2.267, 14.53),
    "M4": (6376.11, 2.411, 12.045),
}


def _hand_rga(G):
    return G * np.linalg.inv(G).T


def test_rga_is_the_hand_computation_and_the_printed_ki_gives_eq16():
    from looplab.analysis.interaction import rga, rga_steady_state

    G = np.linalg.inv(KI_DRY)
    np.testing.assert_allclose(rga(G), _hand_rga(G), rtol=1e-12)
    # 2 x 2 by hand: lambda_11 = k11 k22 / (k11 k22 - k12 k21) of K = G^-1 (RGA(G^-1) = RGA(G)^T)
    lam = 5642.8 * 7.5 / (5642.8 * 7.5 - 6996.0 * 2.2)
    assert rga(G)[0, 0] == pytest.approx(lam, rel=1e-12) and lam == pytest.approx(1.5715, abs=1e-4)
    assert abs(lam - EQ16[0, 0]) < 0.014  # within Eq. 16's digits plus K_i's carried half units (the study's row)
    # the steady-state RGA of a state-space model: Eq. 9 on -C A^-1 B, by hand
    import control

    A = np.array([[-2.0, 0.5, 0.0, 0.0], [0.0, -1.0, 0.3, 0.0], [0.2, 0.0, -3.0, 0.1], [0.0, 0.0, 0.4, -0.5]])
    B = np.array([[1.0, 0.0], [0.3, 0.2], [0.0, 1.0], [0.5, -0.4]])
    C = np.array([[1.0, 0.0, 0.0, 0.5], [0.0, 1.0, 1.0, 0.0]])
    G0 = -C @ np.linalg.solve(A, B)
    np.testing.assert_allclose(rga_steady_state(control.ss(A, B, C, 0)), _hand_rga(G0), rtol=1e-10)


def test_case2_identification_path_recovers_a_known_dc_gain_and_its_rga():
    """identify_case2 with measured disturbances (the dry model's u+d path) on a 4-state
    system sampled as the chapter's Case 2 (0.01): G(0) of the (Q_intr, K_La5)-part is
    -C A^-1 B_p of the true system; its RGA is the hand computation's."""
    from scipy.signal import cont2discrete

    from looplab.identification.subspace import prbs
    from looplab.studies.ch01 import case2 as C

    A = np.diag([-3.0, -8.0, -40.0, -60.0])
    A[0, 1], A[2, 3] = 2.0, 10.0
    Bp = np.array([[1.0, 0.0], [0.0, 2.0], [3.0, 1.0], [0.0, 4.0]])
    Bd = np.array([[0.5, 0.0, 0.2], [0.0, 0.3, 0.0], [0.1, 0.0, 0.4], [0.0, 0.2, 0.1]])
    Cm = np.array([[1.0, 0.0, 1.0, 0.5], [0.3, 1.0, 0.0, 1.0]])
    B = np.hstack([Bp, Bd])
    Ad, Bdd, *_ = cont2discrete((A, B, Cm, np.zeros((2, 5))), C.SAMPLE, method="zoh")
    n = 1200
    u = prbs(n, 2, hold=5, seed=3)
    d = prbs(n, 3, hold=7, seed=5)  # the measured disturbances, independent of u
    x = np.zeros(4)
    y = np.zeros((n, 2))
    ud = np.hstack([u, d])
    for k in range(n):
        y[k] = Cm @ x
        x = Ad @ x + Bdd @ ud[k]
    m, v = C.identify_case2(u, y, d=d)
    assert (v > 95.0).all()  # noise-free; the held-out quarter is simulated from x = 0
    G0_true = -Cm @ np.linalg.solve(A, Bp)  # [[0.408, 0.242], [0.1, 0.367]]
    assert np.abs(G0_true).min() > 0.05
    G0 = -m.C @ np.linalg.solve(m.Ac, m.Bc[:, :2])
    np.testing.assert_allclose(G0, G0_true, atol=0.01)
    L = np.asarray(S._model_data(m, C.plant_part(m), v)["rga"])
    hand = _hand_rga(G0_true)  # lambda_11 1.192
    assert hand[0, 0] == pytest.approx(1.1925, abs=1e-4)
    np.testing.assert_allclose(L, hand, atol=0.01)


def test_printed_gains_are_the_printed_matrices_times_the_printed_scalars():
    g = S.printed_gains("dry")
    np.testing.assert_allclose(g["M2"][0], 31.038 * KC_DRY)
    np.testing.assert_allclose(g["M2"][1], 117.231 * KI_DRY)
    np.testing.assert_allclose(g["M3"][0], 4000 * K3_DRY)
    np.testing.assert_allclose(g["M3"][1], 1326700 * K3_DRY)
    np.testing.assert_allclose(g["M4"][0], 25 * K4_DRY)
    np.testing.assert_allclose(g["M4"][1], 3183 * K4_DRY)
    c = S.printed_gains("constant")
    np.testing.assert_allclose(c["M4"][0], 3.798 * K4_CONST)
    np.testing.assert_allclose(c["M4"][1], 518.408 * K4_CONST)


def _points(L1, L3):
    return {
        "u1": {"rga": L1, "u": [57552, 88], "y_op": [4.1, 0.56]},
        "u3": {"rga": L3, "u": [83007, 84.84], "y_op": [5.6, 0.53]},
    }


def _dry(L):
    return {"u+d": {"rga": L, "vaf": [90.0, 80.0]}, "u": {"rga": L, "vaf": [10.0, 5.0]}}


def _by_claim(rows):
    return {r["claim"]: r for r in rows}


def test_rga_rows_judge_the_printed_digits_and_the_texts_words():
    rows = _by_claim(S.rga_rows(_points(EQ13, EQ15), _dry(EQ16)))
    for k, eq in (("u1", 13), ("u3", 15)):
        assert rows[f"Case 2 at {k}: the steady-state RGA (Eq. 9) of our identified model is Eq. {eq}"]["verdict"] == (
            "reproduced"
        )
    assert (
        rows["Case 2 dry: the steady-state RGA (Eq. 9) of our identified dry model is Eq. 16"]["verdict"]
        == "reproduced"
    )
    assert all(r["reading"] == DEFAULT_READING and r["origin"] == "source" for r in rows.values())
    # 0.001 off the printed 1.031 is beyond +-0.0005; still 'close to one' with negative off-diagonals
    L1 = EQ13 + np.array([[0.001, -0.001], [-0.001, 0.001]])
    rows = _by_claim(S.rga_rows(_points(L1, np.array([[1.25, -0.25], [-0.25, 1.25]])), _dry(-EQ16 + 1.0)))
    assert (
        rows["Case 2 at u1: the steady-state RGA (Eq. 9) of our identified model is Eq. 13"]["verdict"]
        == "not reproduced"
    )
    key = "Case 2 at u1: the off-diagonal RGA elements negative and the diagonal close to one (a diagonal controller)"
    assert rows[key]["verdict"] == "reproduced"
    # 1.25 is more than 20 % from one (the rule's 'about')
    assert rows["Case 2 at u3: the diagonal RGA elements close to one (low interaction)"]["verdict"] == "not reproduced"
    # -EQ16 + 1: off-diagonal +1.558, not negative
    assert rows["Case 2 dry: the anti-diagonal RGA elements negative, as for the constant flow"]["verdict"] == (
        "not reproduced"
    )
    # positive off-diagonals at u1 fail the text's sign
    rows = _by_claim(S.rga_rows(_points(np.array([[0.9, 0.1], [0.1, 0.9]]), EQ15), None))
    assert rows[key]["verdict"] == "not reproduced"
    assert rows["Case 2 dry: the steady-state RGA (Eq. 9) of our identified dry model is Eq. 16"]["verdict"] == (
        "not run (--quick)"
    )


def _entry(ae, nh4, no3, q=18000.0, rms=(0.05, 0.05), mae=(0.04, 0.04)):
    rel = float(np.sqrt(np.mean([(rms[0] / 1.0) ** 2, (rms[1] / 2.0) ** 2])))
    return {
        "status": "ok",
        "ae": ae,
        "nh4": nh4,
        "no3": no3,
        "q_intr_avg": q,
        "fig7": {"rms": list(rms), "mae": list(mae), "rel_rms": rel},
    }


def test_table6_rows_against_the_printed_table():
    """The printed values as our runs: each absolute row holds, each percentage row holds
    against the printed benchmark, except M3's AE (6387.12 / 7241.27 - 1 = -11.80 %, printed -11.7 %)."""
    t6 = {m: _entry(*T6[m]) for m in ("M2", "M3", "M4")}
    bench = {"evaluation": {"ae": 7241.27, "effluent_avg": {"S_NH": 2.528, "S_NO": 12.439}, "q_intr_avg": 18000.0}}
    rows = _by_claim(S.table6_rows(t6, bench, DEFAULT_READING, "test"))
    for m in ("M2", "M3", "M4"):
        assert rows[f"Table 6 {m}: AE (kWh/d), average NH4-N and NO3-N (mg/l)"]["verdict"] == "reproduced"
    pct = {m: rows[f"Table 6 {m}: AE, NH4, NO3 against the benchmark, %"]["verdict"] for m in ("M2", "M3", "M4")}
    assert pct == {"M2": "reproduced", "M3": "not reproduced", "M4": "reproduced"}
    assert rows["Table 6: M4 the lowest AE of the MPID designs"]["verdict"] == "reproduced"
    assert rows["Sect. 5.2: a lower aeration energy with MPID (M2, M3, M4 each below the benchmark)"]["verdict"] == (
        "reproduced"
    )
    # the printed M4: NH4 2.411 < 2.528 and NO3 12.045 < 12.439
    assert rows["Sect. 5.2: better nitrogen removal with M4, both NH4 and NO3 below the benchmark's"]["verdict"] == (
        "reproduced"
    )
    # one unit of the last printed digit off (6376.12 for 6376.11) fails the absolute row
    t6["M4"]["ae"] = 6376.12
    rows = _by_claim(S.table6_rows(t6, bench, RETUNED, "test"))
    r = rows["Table 6 M4: AE (kWh/d), average NH4-N and NO3-N (mg/l)"]
    assert r["verdict"] == "not reproduced" and r["reading"] == RETUNED


def test_fig7_rows():
    t6 = {
        "M2": _entry(7000, 2.9, 12.2, rms=(0.69, 0.57), mae=(0.5, 0.4)),
        "M3": _entry(7000, 2.2, 14.0, rms=(1.40, 0.019), mae=(1.2, 0.015)),
        "M4": _entry(7000, 2.4, 12.4, rms=(0.042, 0.045), mae=(0.03, 0.03)),
    }
    rows = _by_claim(S.fig7_rows(t6, DEFAULT_READING, "test"))
    assert all(r["verdict"] == "reproduced" for r in rows.values()), rows
    # M3's S_NO2 error only 4 x M4's: not 'no control' under the rule's 5 x
    t6["M3"]["fig7"]["rms"][0] = 4 * 0.042
    t6["M3"]["fig7"]["rel_rms"] = 0.3
    rows = _by_claim(S.fig7_rows(t6, DEFAULT_READING, "test"))
    assert rows["Fig. 7: M3 has no control on S_NO2 (against M4's)"]["verdict"] == "not reproduced"
    assert rows["Fig. 7: M2 performs better than M3, but not as good as M4"]["verdict"] == "not reproduced"
    # a mean |DO5 error| of 0.11 mg/l is more than 5 % of 2 mg/l
    t6["M3"]["fig7"]["mae"][1] = 0.11
    rows = _by_claim(S.fig7_rows(t6, DEFAULT_READING, "test"))
    assert rows["Fig. 7: M3 shows good tracking of DO5 (and compensates its disturbances)"]["verdict"] == (
        "not reproduced"
    )


def test_u3_equilibrium_is_an_equilibrium_of_bsm2_pythons_equations():
    """ũ3 (Q_intr 83007 m3/d, K_La5 84.84 1/d) needs 20 continuation steps; the state found
    is a steady state of bsm2-python's own ASM1 and settler equations."""
    pytest.importorskip("bsm2_python")
    from looplab.plants.bsm1.benchmark import open_loop_steady_state
    from looplab.plants.bsm1.params import CONSTANT_INFLUENT
    from looplab.studies.ch01 import case2 as C
    from test_bsm1 import _bsm2_derivative

    x, u = C.operating_point(open_loop_steady_state(), S.U3)
    assert (u[5], u[4]) == S.U3 and (u[2], u[3]) == (240.0, 240.0)
    f = _bsm2_derivative(x, u, np.array(CONSTANT_INFLUENT.row()))
    assert np.max(np.abs(f) / np.maximum(np.abs(x), 1.0)) < 1e-6
    # and it is not the open-loop point: more nitrate in tank 2 under the larger recycle
    assert x[13 + 8] > 5.0
