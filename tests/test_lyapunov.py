"""The Lyapunov check of Eq. 7: -Q = A^T P + P A for the error dynamics of Eq. 3."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad_vec
from scipy.linalg import expm

from looplab.controllers.lyapunov import lyapunov_check, lyapunov_check_lambda
from looplab.plants.birotor.ctc import ctc_gains


@pytest.mark.parametrize("lam", [1.75, 2.25, 3.0])
def test_lambda_design_is_stable_with_a_triple_pole(lam):
    chk = lyapunov_check_lambda(lam)
    assert chk.stable
    assert np.all(chk.eigenvalues_P > 0)
    # a triple root is ill-conditioned: eigenvalues carry an error ~ eps^(1/3) ~ 6e-6
    np.testing.assert_allclose(np.sort_complex(chk.eigenvalues_A), [-lam] * 3, atol=1e-4)
    # the characteristic polynomial is exactly (s + lam)^3
    np.testing.assert_allclose(np.poly(chk.A), np.poly([-lam] * 3), rtol=1e-12)
    np.testing.assert_allclose(chk.A.T @ chk.P + chk.P @ chk.A, -np.eye(3), atol=1e-10)
    assert ctc_gains(lam) == pytest.approx((lam**3, 3 * lam**2, 3 * lam))


def test_P_is_the_integral_of_Eq_7():
    chk = lyapunov_check_lambda(2.25)
    P, _ = quad_vec(lambda x: expm(x * chk.A.T) @ expm(x * chk.A), 0, 60)
    np.testing.assert_allclose(chk.P, P, rtol=1e-6)


@pytest.mark.parametrize(
    "ki,kp,kd",
    [
        (10.733, 0.0, 2.649),  # the paper's literal Eq. 26 reading: no s term (digest C1)
        (10.0, 1.0, 2.0),  # Routh-Hurwitz: kd kp < ki
        (-1.0, 3.0, 3.0),  # negative integral gain
    ],
)
def test_unstable_gains_are_reported_unstable(ki, kp, kd):
    chk = lyapunov_check(ki, kp, kd)
    assert not chk.stable
    assert np.any(chk.eigenvalues_A.real >= 0)


def test_routh_hurwitz_boundary():
    # s^3 + kd s^2 + kp s + ki is stable iff kd kp > ki (all positive)
    assert lyapunov_check(5.9, 3.0, 2.0).stable
    assert not lyapunov_check(6.1, 3.0, 2.0).stable
    # the ideal-form reading of Table 3 (digest C1) is stable
    assert lyapunov_check(10.733, 7.155, 2.649).stable
