"""The SRM loop's kernel in each reading of Eq. 16, against the chapter's transfer functions.

Book ch. 4, Eqs. 14-17 in deviations: ``J dw/dt = k_u U_s - (B + k_w) w - T_L`` and
``T_w dw_m/dt = k_n w - w_m``; the inverter ``G_c(s) = k_c / (1 + T s)`` ("kc"),
``k_c T / (1 + T s)`` ("literal", as printed) or ``dU_s/dt = k_c (u(t) - u(t - T))`` ("window").
The kernel is linear: its (A, B, E) are read by probing it, checked at a random point, and its
frequency response u -> omega is compared with the product of the chapter's factors evaluated
here with complex numbers. J = 2 (not the chapter's 1) so that a division by J shows.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from looplab.plants.srm.model import SRMParams, srm_plant

P = dict(kc=45.0, T=0.5e-3, ku=22.45, J=2.0, B=0.7, kn=0.9, Tw=1.5e-3, kw=0.05)


def _deriv(plant, x, u, w):
    dx = np.zeros(3)
    plant.deriv(np.asarray(x, float), np.asarray(u, float), np.asarray(w, float), plant.params, dx)
    return dx


def _probe(plant, nu):
    A = np.column_stack([_deriv(plant, np.eye(3)[j], np.zeros(nu), [0.0]) for j in range(3)])
    B = np.column_stack([_deriv(plant, np.zeros(3), np.eye(nu)[j], [0.0]) for j in range(nu)])
    E = _deriv(plant, np.zeros(3), np.zeros(nu), [1.0])
    return A, B, E


def _response(A, B, s):
    """omega(s)/u(s) of dx/dt = A x + B u (input 0)."""
    return np.linalg.solve(s * np.eye(3) - A, B[:, 0])[1]


@pytest.mark.parametrize("reading", ["kc", "literal"])
def test_first_order_inverter_readings_are_the_chapter_product(reading):
    prm = SRMParams(**P, inverter=reading)
    plant = srm_plant(prm)
    A, B, E = _probe(plant, 1)
    rng = np.random.default_rng(4)
    x, u, w = rng.normal(size=3), rng.normal(size=1), rng.normal(size=1)
    np.testing.assert_allclose(_deriv(plant, x, u, w), A @ x + B @ u + E * w[0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(E, [0.0, -1.0 / P["J"], 0.0], rtol=1e-14)
    gain = P["kc"] if reading == "kc" else P["kc"] * P["T"]
    for f in (0.1, 3.0, 40.0, 900.0):
        s = 2j * math.pi * f
        ref = gain / (1 + P["T"] * s) * P["ku"] / (P["J"] * s + P["B"] + P["kw"])
        assert _response(A, B, s) == pytest.approx(ref, rel=1e-10)
    # the measured speed: w_m = k_n / (1 + T_w s) w
    s = 2j * math.pi * 7.0
    xs = np.linalg.solve(s * np.eye(3) - A, B[:, 0])
    assert xs[2] / xs[1] == pytest.approx(P["kn"] / (1 + P["Tw"] * s), rel=1e-10)


def test_kc_reading_has_the_inverter_gain_kc():
    # the "kc" reading's DC gain u -> omega is k_c k_u / (B + k_w) (45 k_u, not 0.0225 k_u)
    A, B, _ = _probe(srm_plant(SRMParams(**P, inverter="kc")), 1)
    assert _response(A, B, 0.0) == pytest.approx(45.0 * 22.45 / 0.75, rel=1e-12)


def test_window_reading_integrates_u_over_the_last_period():
    plant = srm_plant(SRMParams(**P, inverter="window"))
    dx = _deriv(plant, [3.0, 0.2, -0.1], [1.0, 0.25], [0.0])
    assert dx[0] == pytest.approx(45.0 * (1.0 - 0.25), rel=1e-14)
    assert dx[1] == pytest.approx((22.45 * 3.0 - 0.75 * 0.2) / 2.0, rel=1e-14)
    assert dx[2] == pytest.approx((0.9 * 0.2 + 0.1) / 1.5e-3, rel=1e-14)


def test_outputs_are_the_measured_then_the_true_speed():
    plant = srm_plant(SRMParams(**P))
    y = np.zeros(2)
    plant.output(np.array([5.0, 2.0, 1.5]), np.zeros(1), plant.params, y)
    np.testing.assert_array_equal(y, [1.5, 2.0])


@pytest.mark.parametrize("name", ["kc", "T", "ku", "J", "kn", "Tw"])
@pytest.mark.parametrize("value", [0.0, -0.5, -1.0, math.nan, math.inf])
def test_positive_fields(name, value):
    with pytest.raises(ValueError, match=name):
        SRMParams(**{name: value})


@pytest.mark.parametrize("name", ["B", "kw"])
@pytest.mark.parametrize("value", [-0.5, -1.0, math.nan, math.inf])
def test_non_negative_fields(name, value):
    with pytest.raises(ValueError, match=name):
        SRMParams(**{name: value})


def test_zero_friction_and_small_positive_values_are_allowed():
    p = SRMParams(B=0.0, kw=0.0, J=0.5, T=1e-4)
    assert (p.B, p.kw, p.J, p.T) == (0.0, 0.0, 0.5, 1e-4)
    q = SRMParams(kc=0.5, ku=0.5, kn=0.5, Tw=0.5)  # any positive gain, below 1 too
    assert (q.kc, q.ku, q.kn, q.Tw) == (0.5, 0.5, 0.5, 0.5)


def test_unknown_reading_and_assignment_are_refused():
    with pytest.raises(ValueError, match="inverter"):
        SRMParams(inverter="KC")
    with pytest.raises(dataclasses.FrozenInstanceError):
        SRMParams().J = 2.0  # type: ignore[misc]
