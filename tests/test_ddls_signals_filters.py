"""The data-driven loop shaping's signal operators and filter bank (book ch. 7, Eqs. 21, 46-47)
against closed forms and scipy.

* integral of y = t is t^2/2 (the trapezoid rule is exact on a line); central differences are
  exact on a parabola inside the record; ``s/(tau s + 1)`` driven by the ramp t answers
  ``1 - e^{-t/tau}``, which the first-order hold reproduces at the samples.
* A section ``w s/(s^2 + 2 alpha w s + (1 + alpha^2) w^2)`` peaks at 1 for ``w sqrt(1 + alpha^2)``;
  Tustin maps ``H_d(e^{j w T}) = H_c(j (2/T) tan(w T/2))`` exactly; a zero-order hold is exact for
  a step input.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal as ssig

from looplab.tuning.ddls import filters as F
from looplab.tuning.ddls import signals as S

DT = 0.05
T = np.arange(0, 200) * DT


def test_record_shapes_and_refusals():
    r = S.Record(np.arange(6.0), np.arange(6.0) * 2, 0.1)  # one row: read as a column
    assert (r.n, r.m) == (6, 1)
    r2 = S.Record(np.ones((5, 2)), np.zeros((5, 2)), 0.1)
    assert (r2.n, r2.m) == (5, 2)
    d = S.Record(np.arange(5.0) + 3, np.arange(5.0) - 1, 0.1).debiased()
    np.testing.assert_array_equal(d.e[:, 0], np.arange(5.0))
    np.testing.assert_array_equal(d.y[:, 0], np.arange(5.0))
    assert d.dt == 0.1
    for e, y, dt, what in (
        (np.ones((5, 2)), np.ones((5, 3)), 0.1, "same shape"),
        (np.ones((3, 1)), np.ones((3, 1)), 0.1, "n >= 4"),
        (np.full((5, 1), np.nan), np.ones((5, 1)), 0.1, "finite"),
        (np.ones((5, 1)), np.full((5, 1), np.inf), 0.1, "finite"),
        (np.ones((5, 1)), np.ones((5, 1)), 0.0, "dt="),
        (np.ones((5, 1)), np.ones((5, 1)), math.nan, "dt="),
    ):
        with pytest.raises(ValueError, match=what):
            S.Record(e, y, dt)
    S.Record(np.ones((4, 1)), np.ones((4, 1)), 1e-3)  # four samples suffice


def test_integrals_of_a_line():
    y = np.stack([T, 2 * T], axis=1)
    np.testing.assert_allclose(S.integral(y, DT), np.stack([T**2 / 2, T**2], axis=1), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(S.integral(y, DT, "rectangle"), np.cumsum(y, axis=0) * DT, rtol=1e-14)
    with pytest.raises(ValueError, match="integral"):
        S.integral(y, DT, "simpson")


def test_derivatives():
    y = (T**2)[:, None]
    g = S.derivative(y, DT)
    np.testing.assert_allclose(g[1:-1, 0], 2 * T[1:-1], rtol=1e-10)
    b = S.derivative(y, DT, "backward")
    assert b[0, 0] == 0.0
    np.testing.assert_allclose(b[1:, 0], (T[1:] ** 2 - T[:-1] ** 2) / DT, rtol=1e-12)
    tau = 0.3
    f = S.derivative(T[:, None], DT, ("filtered", tau))
    np.testing.assert_allclose(f[:, 0], 1 - np.exp(-T / tau), atol=1e-9)
    f2 = S.derivative(T[:, None], DT, ["filtered", tau])
    np.testing.assert_allclose(f2, f)
    for bad in (("filtered", 0.0), ("filtered", -1.0), ("filtered", math.inf)):
        with pytest.raises(ValueError, match="tau must be > 0"):
            S.derivative(y, DT, bad)
    for bad in ("central", ("filtered",), ("smooth", 0.1), ("filtered", 0.1, 2)):
        with pytest.raises(ValueError, match="allowed"):
            S.derivative(y, DT, bad)


def test_inner_products():
    rng = np.random.default_rng(2)
    a, b = rng.normal(size=(30, 2)), rng.normal(size=(30, 2))
    assert S.inner(a, b, DT) == pytest.approx(DT * float(np.sum(a * b)), rel=1e-12)
    assert S.inner(a, b, DT, "trapezoid") == pytest.approx(np.trapezoid(np.sum(a * b, axis=1), dx=DT), rel=1e-12)
    a3 = rng.normal(size=(30, 2, 3))
    assert S.inner(a3, a3, DT, "trapezoid") == pytest.approx(
        np.trapezoid(np.sum(a3 * a3, axis=(1, 2)), dx=DT), rel=1e-12
    )
    with pytest.raises(ValueError, match="inner"):
        S.inner(a, b, DT, "simpson")


def test_section_and_psi():
    alpha, w = 0.5, 2.0
    num, den = F.section(w, alpha)
    peak = w * math.sqrt(1 + alpha**2)
    h = np.polyval(num, 1j * peak) / np.polyval(den, 1j * peak)
    assert abs(h) == pytest.approx(1.0, rel=1e-12)
    s = np.array([0.3j, 1.1j, 4.0j])
    np.testing.assert_allclose(F.psi_hat(s, alpha), (s / ((s + alpha) ** 2 + 1)) ** 4, rtol=1e-14)
    # psi(s/w) is the section to the fourth power
    sec = np.polyval(num, s * w) / np.polyval(den, s * w)
    np.testing.assert_allclose(F.psi_hat(s, alpha), sec**4, rtol=1e-12)


def test_bilinear_sections_are_tustins_frequency_map():
    num, den = F.section(3.0, 0.5)
    sos = F.discrete_sos(num, den, DT, "bilinear", order=2)
    assert sos.shape == (2, 6)
    wd = np.array([0.5, 3.0, 20.0])
    _, hd = ssig.sosfreqz(sos, worN=wd * DT)
    wc = 2 / DT * np.tan(wd * DT / 2)
    hc = (np.polyval(num, 1j * wc) / np.polyval(den, 1j * wc)) ** 2
    np.testing.assert_allclose(hd, hc, rtol=1e-9)


def test_zoh_sections_are_exact_for_a_step():
    num, den = F.section(1.5, 0.5)
    sos = F.discrete_sos(num, den, DT, "zoh")
    y = F.apply(sos, np.ones(len(T)))
    _, yc = ssig.step((num, den), T=T)
    np.testing.assert_allclose(y, yc, atol=1e-10)
    with pytest.raises(ValueError, match="method"):
        F.discrete_sos(num, den, DT, "tustin")


def test_filter_bank():
    fb = F.FilterBank(w_lo=0.2, w_hi=5.0, n=5, alpha=0.7, method="zoh")
    np.testing.assert_allclose(fb.omegas, [0.2, 0.2 * 25**0.25, 1.0, 5.0 / 25**0.25, 5.0], rtol=1e-12)
    assert F.FilterBank(w_lo=1.0, w_hi=1.0, n=1).omegas == pytest.approx([1.0])
    w = np.array([0.3, 1.0])
    np.testing.assert_allclose(fb.freq(2.0, w), F.psi_hat(1j * w / 2.0, 0.7), rtol=1e-14)
    out = fb.filter(np.ones((len(T), 2)), DT)
    assert len(out) == 5 and out[0].shape == (len(T), 2)
    num, den = F.section(fb.omegas[2], 0.7)
    ref = F.apply(F.discrete_sos(num, den, DT, "zoh", order=4), np.ones(len(T)))
    np.testing.assert_allclose(out[2][:, 1], ref, rtol=1e-14)
    for kw, what in (
        ({"w_lo": 0.0}, "w_lo"),
        ({"w_lo": 2.0, "w_hi": 1.0}, "w_lo"),
        ({"w_hi": math.inf}, "w_lo"),
        ({"n": 0}, "n="),
        ({"n": 2.0}, "n="),
        ({"alpha": 0.0}, "alpha"),
        ({"alpha": math.nan}, "alpha"),
        ({"method": "tustin"}, "method"),
    ):
        with pytest.raises(ValueError, match=what):
            F.FilterBank(**kw)
