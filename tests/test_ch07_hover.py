"""Book chapter 7: the db10 wavelet of Fig. 5 (PyWavelets against Daubechies' table), the filters'
impulse response of Fig. 4, and Section 6's hovering stand-in with the data-driven design on it."""

import math

import numpy as np
import pytest

from looplab.plants.hover.model import (
    EQ58,
    EQ59,
    EQ60,
    STATES,
    HoverParams,
    closed_loop_matrix,
    frequency_response,
    is_stabilising,
    matrices,
    state_space,
    step_response,
)
from looplab.report.claims import NOT_REPRODUCED, NOT_TESTABLE, REPRODUCED, score
from looplab.studies.ch07 import wavelet as W
from looplab.tuning.ddls.filters import psi_hat

# -- Fig. 5: db10 ------------------------------------------------------------------------------
#: Daubechies (1992), Ten Lectures on Wavelets, Table 6.1, N = 10 (h_0 .. h_5, sum sqrt(2)),
#: typed from the table (the module's DB10_FIRST is the same table; both are checked here)
TABLE_6_1_N10 = (0.026670057901, 0.188176800078, 0.527201188932, 0.688459039454, 0.281172343661, -0.249846424327)


def test_pywavelets_db10_is_daubechies_table():
    import pywt

    h = np.array(pywt.Wavelet("db10").rec_lo)
    assert len(h) == 20
    np.testing.assert_allclose(h[:6], TABLE_6_1_N10, atol=1e-12)
    np.testing.assert_allclose(W.DB10_FIRST, TABLE_6_1_N10, atol=0)
    # orthonormality: sum h = sqrt 2, and the even shifts of h are orthonormal
    assert h.sum() == pytest.approx(math.sqrt(2.0), abs=1e-12)
    for m in range(10):
        assert np.dot(h[2 * m :], h[: len(h) - 2 * m]) == pytest.approx(1.0 if m == 0 else 0.0, abs=1e-12)
    # ten vanishing moments of the wavelet filter g_k = (-1)^k h_(19-k)
    g = np.array([(-1) ** k * h[19 - k] for k in range(20)])
    k = np.arange(20, dtype=float)
    for p in range(10):
        assert abs(np.sum(k**p * g)) < 1e-6 * max(1.0, np.sum(np.abs(k**p * g)))


def test_fig5_is_the_reversed_mother_wavelet():
    x, psi = W.db10()
    assert x[0] == 0 and x[-1] == pytest.approx(W.SUPPORT)
    dx = x[1] - x[0]
    assert np.sum(psi) * dx == pytest.approx(0.0, abs=1e-6)  # a wavelet: zero mean
    assert np.sum(psi**2) * dx == pytest.approx(1.0, rel=1e-3)  # unit energy
    tau, w = W.fig5_curve()
    np.testing.assert_allclose(w, -np.interp(W.SUPPORT - tau, x, psi), atol=1e-12)


@pytest.mark.parametrize("alpha", [0.5, 1.0])
def test_psi_impulse_is_the_inverse_of_psi_hat(alpha):
    # the Laplace transform of the impulse response, by quadrature, is Eq. 47 (independent of scipy's impulse)
    t = np.arange(0.0, 200.0, 0.002)
    y = W.psi_impulse(alpha, t)
    for s in (0.3 + 0.0j, 0.2 + 1.1j, 0.05 + 2.0j):
        lap = np.trapezoid(y * np.exp(-s * t), t)
        assert lap == pytest.approx(complex(psi_hat(s, alpha)), abs=2e-5)


def test_fit_finds_a_template_against_itself():
    # the reversed db10 dilated by 2.5 and delayed, as the 'response': the fit finds rho = 1 at 2.5
    a = 2.5
    g = W._template(a, True)
    y = np.concatenate([np.zeros(int(7.0 / W.DT)), 0.3 * g, np.zeros(500)])
    rho, shift, amp = W._rho_at(y, a, True)
    assert rho == pytest.approx(1.0, abs=1e-9) and shift == pytest.approx(7.0, abs=W.DT) and amp == pytest.approx(0.3)
    assert W._rho_at(y, 1.5, True)[0] < 0.9  # and not at another dilation


@pytest.fixture(scope="module")
def scan():
    return W.alpha_scan(alphas=(0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 1.0))


def test_db10_claims(scan):
    # alpha = 0.5 is about the best value; psi is not within 20 % of the reversed wavelet
    assert 0.4 <= scan["best"]["alpha"] <= 0.6 and scan["best"]["rho"] >= scan["at_text_alpha"]["rho"]
    assert 0.9 < scan["at_text_alpha"]["rho"] < 0.98 and scan["at_text_alpha_not_reversed"]["rho"] < 0.85
    rows = W.claims_rows(scan)
    v = {(r["claim"][:20], r["reading"]): r["verdict"] for r in rows}
    assert v[("alpha = 0.5 is the v", "noisy")] == REPRODUCED
    assert v[("with alpha = 0.5, ps", "noisy")] == NOT_REPRODUCED
    assert score(rows, "noisy")["total"] == 2 and score(rows, "noisy")["additions"]["matched"] == 1
    # the predicate fails where the best alpha is not about 0.5
    bad = dict(scan, best=dict(scan["best"], alpha=0.8))
    assert W.claims_rows(bad)[0]["verdict"] == NOT_REPRODUCED


# -- Section 6: the hovering stand-in -----------------------------------------------------------
def test_marginally_stable_and_the_printed_controllers_stabilise_it():
    p = HoverParams()
    A, B, C = matrices(p)
    ev = np.linalg.eigvals(A)
    assert np.sum(np.abs(ev) < 1e-9) == 2 and np.all(ev.real[np.abs(ev) >= 1e-9] < 0)  # two integrators
    assert np.abs(C @ B).max() == 0
    for eq in (EQ58, EQ59, EQ60):
        assert is_stabilising(p, eq["k_p"], eq["k_i"], eq["k_d"], eq["tf"])[0]
    # and a controller with the wrong sign does not
    assert not is_stabilising(p, (-0.5, 0.1), (0.0, 0.0), (1.0, 0.5), 0.01)[0]


def test_pitch_loop_is_the_chapters_pd():
    # the pitch block's poles: theta'' + b theta' = g (-(kp + kd s/(tf s + 1)) theta), i.e. the roots of
    # (s^2 + b s)(tf s + 1) + g (kp (tf s + 1) + kd s)
    p = HoverParams()
    A, _, _ = matrices(p)
    i = [STATES.index(s) for s in ("theta", "theta_dot", "pd_filter")]
    blk = np.sort_complex(np.linalg.eigvals(A[np.ix_(i, i)]))
    poly = np.polyadd(
        np.polymul([1.0, p.b_theta, 0.0], [p.pd_tf, 1.0]),
        p.g_theta * np.array([0.0, p.pd_kp * p.pd_tf + p.pd_kd, p.pd_kp]),
    )
    np.testing.assert_allclose(blk, np.sort_complex(np.roots(poly)), rtol=1e-9)
    assert (p.pd_kp, p.pd_kd, p.pd_tf) == (0.4, 0.2, 0.01)  # Section 6's 0.4 + 0.2 s/(1 + 0.01 s)


def test_frequency_response_is_python_controls():
    p = HoverParams()
    sys = state_space(p)
    w = np.array([0.05, 1.0, 20.0])
    ours = frequency_response(p, w)
    theirs = np.stack([sys(1j * x) for x in w])
    np.testing.assert_allclose(ours, theirs, rtol=1e-10)


def test_unfiltered_derivative_is_the_limit_of_the_filtered_one():
    p = HoverParams()
    a = np.sort(np.linalg.eigvals(closed_loop_matrix(p, *[EQ59[k] for k in ("k_p", "k_i", "k_d")], 0.0)).real)
    b = np.linalg.eigvals(closed_loop_matrix(p, *[EQ59[k] for k in ("k_p", "k_i", "k_d")], 1e-6))
    b = np.sort(b.real[np.abs(b) < 1e4])  # drop the filter's fast poles
    np.testing.assert_allclose(a, b, atol=1e-3)


def test_step_response_agrees_with_the_engine():
    # the continuous linear loop (lsim) against the engine's sampled PID on the registered plant
    from looplab import registry as R

    pm = R.plant("hover")
    c = R.controller("pid", pm)
    cp = c.Params(kp=EQ58["k_p"], ki=EQ58["k_i"], kd=EQ58["k_d"], Tf=(EQ58["tf"],) * 2)
    sc = R.Scenario(Ts=0.002, duration=8.0, reference={"y1": 0.2}, substeps=1)
    res = pm.simulate(pm.Params(), c, cp, sc, backend="python")
    assert res.status == "ok"
    t, y, _e = step_response(HoverParams(), EQ58["k_p"], EQ58["k_i"], EQ58["k_d"], EQ58["tf"], 0, 0.2, 8.0, dt=0.002)
    n = min(len(t), len(res["y1"]))
    assert np.abs(np.asarray(res["y1"])[:n] - y[:n, 0]).max() < 0.02 * 0.2
    assert np.abs(np.asarray(res["e1_applied"])).max() <= 5.0


@pytest.fixture(scope="module")
def noise_free():
    from dataclasses import replace

    from looplab.studies.ch07 import hover as H

    return H, H.run_design(replace(H.HoverDesign(), noise_std=0.0))


def test_ddls_on_the_stand_in(noise_free):
    _H, r = noise_free
    ev = r["evaluation"]
    assert r["K_a_inside"] and ev["stable"] and r["J"] > 0
    assert r["J"] == pytest.approx(sum(r["gains"]["k_i"]), rel=1e-9)
    # gamma2 = 1.5 bounds T_I on the data (necessary only: the exact peak may exceed it a little)
    assert ev["max_sigma_T_I"] < 1.5 * 1.1 and ev["max_sigma_S_I"] < 1.5 * 1.1
    # the evaluation is the same loop as is_stabilising
    g = r["gains"]
    assert is_stabilising(HoverParams(), g["k_p"], g["k_i"], g["k_d"], g["tf"])[0]


def test_noise_falsifies_k_a(noise_free):
    from dataclasses import replace

    H, _ = noise_free
    assert H.falsified(replace(H.HoverDesign(), noise_std=0.0))["n_falsified"] == 0
    f = H.falsified(replace(H.HoverDesign(), noise_std=1e-3))
    assert f["n_falsified"] > 0 and f["lowest_w"] > 1.0
    with pytest.raises(ValueError, match="infeasible"):
        H.run_design(replace(H.HoverDesign(), noise_std=1e-3))


def test_hover_claims_rows(noise_free):
    H, r = noise_free
    hv = {
        "noise_free": r,
        "stats": {k: {"mean": None, "std": None} for k in ("k_p", "k_i", "k_d")},
        "n_seeds": 2,
        "n_failed": 2,
        "n_stable": 0,
        "quick": False,
        "options": {"noise_std": 1e-3},
        "falsified": [{"noise_std": 1e-3, "n_falsified": 57, "n_sets": 200, "lowest_w": 5.6}],
        "printed": {"Eq. 59": {"max_real_pole": -0.34}},
    }
    rows = H.claims_rows(hv)
    src = [x for x in rows if x["origin"] == "source"]
    assert len(src) == 14 and all(x["verdict"] == NOT_TESTABLE and "Hardware" in x["tolerance"] for x in src)
    nf = next(x for x in src if x["reading"] == "noise-free" and x["claim"] == "Eq. 60 k_p[1]")
    assert nf["source_value"] == "1.4549" and nf["ours"] == pytest.approx(r["gains"]["k_p"][0])
    look = {x["reading"]: x["verdict"] for x in rows if x["origin"] == "looplab"}
    assert look == {"noise-free": REPRODUCED, "noisy": NOT_REPRODUCED}
    sc = score(rows, "noisy")
    assert (sc["matched"], sc["total"], sc["untested"]) == (0, 0, 7)
