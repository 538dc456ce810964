"""tuning/ddls/filters.py's default bank against the seed text (book ch. 7, Sec. 4's example):
"omega_i, i = 1, 2, ..., 40 logarithmically equally spaced frequencies between 0.1[rad/s] and
10[rad/s] ... the bandpass filters by (46)", and (Sec. 3) "alpha = 0.5 is the value with which
psi(t) can be close to -phi_db10(-t)"."""

from __future__ import annotations

import numpy as np
import pytest

from looplab.tuning.ddls.filters import FilterBank


def test_the_default_bank_is_the_texts():
    fb = FilterBank()
    assert (fb.w_lo, fb.w_hi, fb.n, fb.alpha) == (0.1, 10.0, 40, 0.5)
    w = fb.omegas
    assert len(w) == 40 and w[0] == pytest.approx(0.1, rel=1e-15) and w[-1] == pytest.approx(10.0, rel=1e-15)
    np.testing.assert_allclose(np.diff(np.log(w)), np.log(100.0) / 39, rtol=1e-12)  # equally spaced in log


def test_each_filters_peak_is_one_at_w_i_sqrt_1_plus_alpha2():
    # Sec. 3: "the peak gain is taken at omega = omega_i (1 + alpha^2)^0.5"
    fb = FilterBank()
    for wi in fb.omegas[[0, 17, 39]]:
        wp = wi * np.sqrt(1 + 0.25)
        g = np.abs(fb.freq(wi, wp * np.array([0.97, 1.0, 1.03])))
        assert g[1] == pytest.approx(1.0, rel=1e-12) and g[0] < g[1] and g[2] < g[1]
