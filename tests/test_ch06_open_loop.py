"""Book chapter 6, Sect. 4.1 (Figs. 4-5): the open-loop filtering errors against the sampling
period. The exact variances are checked against a frequency-domain integral (independent of
the Lyapunov and Riccati solutions), against the Kalman filter's optimality, and against a
Monte Carlo run of the continuous system; the claims' predicates against curves that break them."""

import itertools
import math

import numpy as np
import pandas as pd
import pytest
import scipy.signal as ssig
from scipy.integrate import quad

from looplab.plants.ch06.model import Ch06Params, disturbance_model, kalman_filter, noise_model
from looplab.report.claims import NOT_REPRODUCED, REPRODUCED, score
from looplab.studies.ch06 import open_loop as OL
from looplab.studies.ch06.claims import DEFAULT_READING, open_loop_claims


def _spectral_raw_variance(p: Ch06Params, filt: str, h: float) -> float:
    """var(d - K_f (d + n)) = (1/pi) int_0^inf |K_d (1 - K_f)|^2 + |K_n K_f|^2 dw (xi_d, xi_n
    independent unit white noises): from the transfer functions alone."""
    kd = disturbance_model(p).transfer_function()
    kn = noise_model(p).transfer_function()
    if filt == "butterworth":
        num, den = ssig.butter(2, math.pi / h, analog=True)  # scipy's, not looplab's

        def kf(s):
            return np.polyval(num, s) / np.polyval(den, s)
    elif filt == "kalman":
        kt = kalman_filter(p).transfer_function()

        def kf(s):
            return kt(s)
    else:

        def kf(s):
            return 1.0

    def f(w):
        s = 1j * w
        return abs(kd(s) * (1 - kf(s))) ** 2 + abs(kn(s) * kf(s)) ** 2

    # the narrow-band noise has a sharp peak at 1/T_n = 20 rad/s: integrate around it in pieces
    edges = [0.0, 5.0, 15.0, 19.0, 21.0, 25.0, 60.0, 200.0, np.inf]
    return sum(quad(f, a, b, limit=400, epsabs=1e-12)[0] for a, b in itertools.pairwise(edges)) / math.pi


@pytest.mark.parametrize(
    "noise,sigma,filt,h",
    [
        ("wide", 1.0, "butterworth", 0.4),
        ("wide", 0.01, "butterworth", 0.8),
        ("narrow", 1.0, "butterworth", 0.3),
        ("wide", 1.0, "kalman", 0.2),
        ("narrow", 0.1, "none", 0.5),
    ],
)
def test_raw_error_against_the_spectral_integral(noise, sigma, filt, h):
    p = Ch06Params(noise=noise, sigma_n=sigma)
    pt = OL.point(p, filt, h)
    assert pt["std_raw"] ** 2 == pytest.approx(_spectral_raw_variance(p, filt, h), rel=1e-6)


def test_no_filter_error_is_the_noise():
    # no filter: d_i - s_i = -n_i, whatever h is
    for h in (0.05, 0.7):
        pt = OL.point(Ch06Params(noise="wide", sigma_n=0.3), "none", h)
        assert pt["std_raw"] == pytest.approx(0.3, rel=1e-9)
        assert pt["std_raw_signal"] == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("noise", ["wide", "narrow"])
def test_parts_add_up_and_the_kalman_filter_beats_the_raw_sample(noise):
    df = OL.sweep(noises=(noise,), sigmas=(0.01, 1.0), h_grid=(0.05, 0.25, 0.6, 1.0))
    np.testing.assert_allclose(df.std_raw**2, df.std_raw_signal**2 + df.std_raw_noise**2, rtol=1e-8)
    k = df.dropna(subset=["std_dtk"])
    np.testing.assert_allclose(k.std_dtk**2, k.std_dtk_signal**2 + k.std_dtk_noise**2, rtol=1e-6)
    # the sample s_i is itself a linear estimate of d_i from the samples, so the optimal (Kalman)
    # estimate cannot do worse
    assert (k.std_dtk <= k.std_raw * (1 + 1e-9)).all()


def test_ct_kalman_does_not_depend_on_h():
    p = Ch06Params(noise="wide", sigma_n=1.0)
    v = [OL.point(p, "kalman", h)["std_raw"] for h in (0.05, 0.5, 1.0)]
    assert max(v) - min(v) < 1e-6 * max(v)  # the sampled Lyapunov solution, to its rounding


@pytest.mark.parametrize(
    "noise,filt,h,seed",
    [
        ("wide", "butterworth", 0.2, 3),
        ("wide", "kalman", 0.6, 4),
        ("narrow", "butterworth", 0.5, 5),
        ("narrow", "none", 0.3, 6),
    ],
)
def test_monte_carlo_agrees_with_the_exact_variances(noise, filt, h, seed):
    p = Ch06Params(noise=noise, sigma_n=1.0)
    ex = OL.point(p, filt, h)
    mc = OL.monte_carlo(p, filt, h, paths=300, samples=120, seed=seed)
    for key in ("raw", "dtk"):
        if f"var_{key}" not in mc:
            continue
        z = (mc[f"var_{key}"] - ex[f"std_{key}"] ** 2) / mc[f"se_{key}"]
        assert abs(z) <= 4.0, (key, mc[f"var_{key}"], ex[f"std_{key}"] ** 2, z)
        # and the standard error is small enough for the check to mean something (a few %)
        assert mc[f"se_{key}"] < 0.05 * ex[f"std_{key}"] ** 2


def test_monte_carlo_detects_a_wrong_variance():
    # the same run against a variance 15 % off is many standard errors away
    p = Ch06Params(noise="wide", sigma_n=1.0)
    ex = OL.point(p, "butterworth", 0.2)
    mc = OL.monte_carlo(p, "butterworth", 0.2, paths=300, samples=120, seed=7)
    assert abs(mc["var_dtk"] - 1.15 * ex["std_dtk"] ** 2) / mc["se_dtk"] > 4.0


@pytest.fixture(scope="module")
def sweep():
    return OL.sweep(h_grid=OL.H_OPEN[1::2])  # every other period: the claims read any grid


def test_sect41_claims_rows(sweep):
    rows = open_loop_claims(sweep, OL.SMALL_NOISE, OL.HIGH_NOISE)
    src = [r for r in rows if r["origin"] == "source"]
    assert len(src) == 5 and all(r["where"].startswith("Sect. 4.1") for r in src)
    for r in rows:
        assert r["reading"] == DEFAULT_READING and r["tolerance"] and r["why"]
    # the chapter's sentences hold on the exact curves
    assert [r["verdict"] for r in src] == [REPRODUCED] * 5
    sc = score(rows, DEFAULT_READING)
    assert (sc["matched"], sc["total"]) == (5, 5)
    assert sc["additions"]["total"] == len(rows) - 5


def test_sect41_predicates_can_fail(sweep):
    # a Butterworth curve that falls with h at small noise, and a DT Kalman filter that helps by 5 %
    bad = sweep.copy()
    m = (bad.noise == "wide") & np.isclose(bad.sigma_n, OL.SMALL_NOISE) & (bad["filter"] == "butterworth")
    bad.loc[m, "std_raw"] = 1.0 / bad.loc[m, "h"]
    m = (bad.noise == "wide") & np.isclose(bad.sigma_n, OL.HIGH_NOISE) & (bad["filter"] == "butterworth")
    bad.loc[m, "std_dtk"] = 0.95 * bad.loc[m, "std_raw"]
    bad.loc[m, "std_raw_signal"] = bad.loc[m, "std_raw_signal"].to_numpy()[::-1]
    v = {r["id"]: r["verdict"] for r in open_loop_claims(bad, OL.SMALL_NOISE, OL.HIGH_NOISE)}
    assert v["ol-small-noise-error-grows"] == NOT_REPRODUCED
    assert v["ol-dt-kalman-greatly-improves"] == NOT_REPRODUCED
    assert v["ol-high-noise-deformation-grows"] == NOT_REPRODUCED
    assert v["ol-high-noise-noise-falls"] == REPRODUCED


def test_sweep_rejects_no_noise():
    with pytest.raises(ValueError, match="sigma_n"):
        OL.sweep(sigmas=(0.0,))
    assert isinstance(OL.sweep(noises=("wide",), sigmas=(1.0,), h_grid=(0.2,)), pd.DataFrame)
