"""The Calspan tyre of book ch. 3 (Eqs. 27-36, the 155SR13 set of the appendix): the saturation
function's limits typed from the model's definition, the small-slip cornering stiffness against
its closed form A0 + A1 F_z - (A1/A2) F_z^2, the slip stiffness against (CS/FZ) F_z, and the
friction limit. Each coefficient is typed from the seed text [B:1600-1612]; a 10 % error in any
of them fails a test here."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from looplab.plants.vehicle.params import VehicleParams
from looplab.plants.vehicle.tyre import calspan_forces, saturation

P = VehicleParams()
LB = 4.4482216152605  # N per lbf (exact definition: 0.45359237 kg x 9.80665 m/s^2)


def _cornering_lb(fz_lb):
    # Eq. 30 times ap0^2 / 2, typed from the appendix constants
    return 914.02 + 12.9 * fz_lb - (12.9 / 2028.24) * fz_lb**2


def test_appendix_tyre_values_as_printed():
    assert (P.T_w, P.T_p, P.F_ZT) == (6.0, 24.0, 810.0)
    assert (P.C1, P.C2, P.C3, P.C4) == (1.0, 0.34, 0.57, 0.32)
    assert (P.A0, P.A1, P.A2) == (914.02, 12.9, 2028.24)
    assert (P.K_a, P.CS_FZ, P.mu0) == (0.05, 18.7, 0.85)
    assert pytest.approx(0.45359237 * 9.80665, rel=1e-12) == LB


def test_saturation_starts_at_zero_with_slope_four_over_pi_and_tends_to_one():
    c = (P.C1, P.C2, P.C3, P.C4)
    assert saturation(0.0, *c) == 0.0
    h = 1e-7
    assert saturation(h, *c) / h == pytest.approx(4.0 / math.pi, rel=1e-6)
    assert saturation(1e7, *c) == pytest.approx(1.0, abs=1e-6)
    s = np.linspace(1e-3, 200.0, 4000)
    f = np.array([saturation(x, *c) for x in s])
    assert np.all((f > 0) & (f < 1))
    # rises monotonically over the working range (sigma up to 2, f there 0.9988) ...
    rising = f[s <= 2.0]
    assert np.all(np.diff(rising) > 0)
    # ... and, with these coefficients (C3 > C2), peaks just below 1 near sigma 2.2 and
    # dips before it tends to 1 from below: f = 1 - (C3 - C2)/sigma + ... for large sigma
    assert saturation(5.0, *c) < saturation(2.2, *c)
    assert 1.0 - saturation(1000.0, *c) == pytest.approx((0.57 - 0.34) / 1000.0, rel=0.01)


def test_the_printed_form_without_c3_would_exceed_one():
    # Eq. 27 as printed (C2 in both): num - den = (4/pi - C4) sigma - 1 > 0 beyond 1/(4/pi - C4)
    c_printed = (P.C1, P.C2, P.C2, P.C4)
    s_cross = 1.0 / (4.0 / math.pi - P.C4)
    assert saturation(1.1 * s_cross, *c_printed) > 1.0
    assert saturation(1.1 * s_cross, P.C1, P.C2, P.C3, P.C4) < 1.0


@pytest.mark.parametrize("fz_n", [1000.0, 1971.9, 2256.3, 2540.7, 4000.0])
def test_small_slip_cornering_stiffness_is_the_closed_form(fz_n):
    t = P.tyre_vector()
    a = 1e-6
    _, fy = calspan_forces(fz_n, a, 0.0, 0.0, t)
    assert fy / a == pytest.approx(_cornering_lb(fz_n / LB) * LB, rel=1e-6)


def test_cornering_stiffness_at_the_mean_static_load():
    # 920 kg on four wheels: 2256 N = 507.2 lb -> C_alpha = 5820.6 lb/rad = 25891 N/rad
    fz = 920 * 9.81 / 4
    t = P.tyre_vector()
    _, fy = calspan_forces(fz, 1e-6, 0.0, 0.0, t)
    assert fy / 1e-6 / LB == pytest.approx(5820.6, abs=0.5)
    # a 10 % error in A0, A1 or A2 moves it by more than 1 %
    for name in ("A0", "A1", "A2"):
        _, fy2 = calspan_forces(fz, 1e-6, 0.0, 0.0, replace(P, **{name: 1.1 * getattr(P, name)}).tyre_vector())
        assert abs(fy2 / fy - 1.0) > 0.01, name


@pytest.mark.parametrize("fz_n", [1500.0, 2256.3, 3500.0])
def test_longitudinal_slip_stiffness_is_cs_over_fz_times_the_load(fz_n):
    t = P.tyre_vector()
    s = 1e-7
    fx, fy = calspan_forces(fz_n, 0.0, s, 0.0, t)
    assert fy == 0.0
    assert fx / s == pytest.approx(18.7 * fz_n, rel=1e-5)
    fx2, _ = calspan_forces(fz_n, 0.0, s, 0.0, replace(P, CS_FZ=1.1 * 18.7).tyre_vector())
    assert fx2 / fx == pytest.approx(1.1, rel=1e-5)


def test_lateral_force_saturates_at_the_friction_of_eq36():
    fz = 2256.3
    t0 = replace(P, K_mu=0.0).tyre_vector()
    # K_mu = 0: mu = mu0; at 10 deg the force is 430.2 lb against mu0 F_z = 431.2 lb
    # (the sources note's check)
    _, fy = calspan_forces(fz, math.radians(10.0), 0.0, 0.0, t0)
    assert fy / LB == pytest.approx(430.2, abs=0.3)
    assert 0.85 * fz / LB == pytest.approx(431.2, abs=0.05)
    # pure slip angle: F_y / (mu F_z) = f(sigma), sigma = (pi/4) C_alpha tan(alpha) / (mu0 F_z)
    # (Eqs. 30, 32, 33 at S = 0, ap = ap0), mu = mu0 (1 - K_mu sin(alpha)) (Eq. 36), and -> 1
    t = P.tyre_vector()
    c = (1.0, 0.34, 0.57, 0.32)
    for deg in (2.0, 10.0, 40.0, 80.0, 89.0):
        a = math.radians(deg)
        _, fy = calspan_forces(fz, a, 0.0, 0.0, t)
        mu = 0.85 * (1.0 - 0.124 * math.sin(a))
        sigma = math.pi / 4 * _cornering_lb(fz / LB) * math.tan(a) / (0.85 * fz / LB)
        assert fy / (mu * fz) == pytest.approx(saturation(sigma, *c), rel=1e-9)
    assert fy / (mu * fz) == pytest.approx(1.0, abs=1e-3)
    # and it is odd in alpha
    _, fp = calspan_forces(fz, 0.1, 0.0, 0.0, t)
    _, fm = calspan_forces(fz, -0.1, 0.0, 0.0, t)
    assert fm == -fp


def test_a_ten_percent_error_in_a_saturation_coefficient_shows():
    fz, a = 2256.3, math.radians(4.0)  # sigma about 1: the saturation's knee
    t = P.tyre_vector()
    _, fy = calspan_forces(fz, a, 0.0, 0.0, t)
    for name in ("C1", "C2", "C3", "C4"):
        _, fy2 = calspan_forces(fz, a, 0.0, 0.0, replace(P, **{name: 1.1 * getattr(P, name)}).tyre_vector())
        assert abs(fy2 / fy - 1.0) > 1e-3, name


def test_camber_term_is_an_option():
    t = replace(P, y_gamma=0.5).tyre_vector()
    fz = 2000.0
    _, fy = calspan_forces(fz, 0.0, 0.0, 0.02, t)
    assert fy == pytest.approx(0.85 * fz * 0.5 * 0.02, rel=1e-12)
    assert calspan_forces(fz, 0.0, 0.0, 0.02, P.tyre_vector())[1] == 0.0
