"""The nonlinear SRM of chapter 4 (Eqs. 12-13, plants/srm/nonlinear.py) against independent truths:
Eq. 12 computed by hand at a few points (the formula typed here from the seed), the quasi-linear
flux-linkage model at its known limits (linear region, saturation), the torque as the co-energy's
angle derivative, Eq. 12 as the energy loop of that flux model, Eq. 13's slopes against the
printed k_u (typed from the seed), and the open-loop response from the operating point against
its analytic linearisation. A 10 % error in any coefficient of Eq. 12 fails the hand check."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from looplab.plants.srm import SRMNonlinear, SRMNonlinearParams, srm_nonlinear_plant
from looplab.plants.srm import nonlinear as NL

DEG = math.pi / 180
# the chapter's printed values (Sect. 6.1 of the seed), typed here
KU_PRINTED, KW_PRINTED, B_PRINTED, J_PRINTED = 22.45, 0.05, 1.0, 1.0
KC_PRINTED, T_PRINTED, TW_PRINTED = 45.0, 0.5e-3, 1.5e-3
OMEGA_REF, LOAD = 100.0, 50.0  # Fig. 16: 100 rad/s, 50 N m at 10 s


def hand_eq12(U, w, m, Nr, th_on, th_off, th_1, Lmin, Lmax):
    """Eq. 12 as the seed prints it, typed here:
    T_av = m N_r U_s^2 / (2 pi w_r^2) (th_off - th_1) [ (th_1 - th_on)/L_min - 1/2 (th_off - th_1)/(L_max - L_min) ]"""
    a = m * Nr * U * U / (2.0 * math.pi * w * w)
    return a * (th_off - th_1) * ((th_1 - th_on) / Lmin - 0.5 * (th_off - th_1) / (Lmax - Lmin))


def _hand(p: SRMNonlinearParams, U, w):
    return hand_eq12(U, w, p.m, p.Nr, p.theta_on, p.theta_off, p.theta_1, p.L_min, p.L_max)


POINTS = [(8.9087, 100.0), (5.0, 80.0), (10.0, 150.0), (12.0, 120.0), (10.911, 100.0)]


def test_the_assumed_geometry_is_what_the_docstring_says():
    p = SRMNonlinearParams()
    assert (p.m, p.Nr) == (3, 8)
    assert p.beta == pytest.approx(15 * DEG) and p.theta_off - p.theta_1 == pytest.approx(15 * DEG)
    assert p.theta_1 - p.theta_on == pytest.approx(3 * DEG) and p.L_max / p.L_min == pytest.approx(8.0)
    assert (p.kc, p.T, p.J, p.B, p.kn, p.Tw) == (KC_PRINTED, T_PRINTED, J_PRINTED, B_PRINTED, 1.0, TW_PRINTED)


@pytest.mark.parametrize("U, w", POINTS)
def test_torque_is_eq12_by_hand(U, w):
    p = SRMNonlinearParams()
    assert p.torque(U, w) == pytest.approx(_hand(p, U, w), rel=1e-12)
    assert p.eq12(U, w) == pytest.approx(_hand(p, U, w), rel=1e-12)


@pytest.mark.parametrize(
    "field, factor",
    [
        ("m", 1.1),
        ("Nr", 1.1),
        ("theta_on", 1.1),
        ("theta_off", 0.9),
        ("L_min", 1.1),
        ("L_max", 1.1),
    ],
)
def test_a_ten_percent_error_in_a_coefficient_fails_the_hand_check(field, factor):
    """The hand check above has rel 1e-12; a model with any Eq. 12 coefficient 10 % off misses
    the hand computation (with the right coefficients) by far more than that."""
    good = SRMNonlinearParams()
    bad = replace(good, **{field: getattr(good, field) * factor})
    worst = max(abs(bad.torque(U, w) - _hand(good, U, w)) / _hand(good, U, w) for U, w in POINTS)
    assert worst > 1e-3


def test_eq13_slopes_at_the_calibration_point_are_the_printed_ku_and_2():
    """The default calibration: dT/dU_s at Fig. 16's no-load point (100 rad/s, T = B w = 100 N m)
    is the printed k_u = 22.45; -dT/dw there is 2 T / w = 2, not the printed 0.05."""
    p = SRMNonlinearParams()
    st = p.steady_state(0.0, OMEGA_REF)
    assert st["T"] == pytest.approx(B_PRINTED * OMEGA_REF)
    U0, h = st["U_s"], 1e-6
    ku = (p.torque(U0 + h, OMEGA_REF) - p.torque(U0 - h, OMEGA_REF)) / (2 * h)
    kw = -(p.torque(U0, OMEGA_REF + 1e-4) - p.torque(U0, OMEGA_REF - 1e-4)) / 2e-4
    assert ku == pytest.approx(KU_PRINTED, rel=1e-6)
    assert p.torque(U0, OMEGA_REF) == pytest.approx(100.0, rel=1e-12)
    assert pytest.approx(2 * 100.0 / KU_PRINTED, rel=1e-12) == U0  # 8.909 V
    assert kw == pytest.approx(2.0, rel=1e-6) and abs(kw - KW_PRINTED) > 1.0
    # under the 50 N m load: k_w = 2 (B + T_L / w) = 3
    assert p.steady_state(LOAD)["kw"] == pytest.approx(3.0)
    # the other calibration matches both printed slopes at one point, 2.5 N m at 100 rad/s
    q = SRMNonlinearParams.calibrated("ku-kw")
    Uq = 2 * 2.5 / KU_PRINTED
    assert q.torque(Uq, OMEGA_REF) == pytest.approx(2.5, rel=1e-12)
    kw_q = -(q.torque(Uq, OMEGA_REF + 1e-4) - q.torque(Uq, OMEGA_REF - 1e-4)) / 2e-4
    assert kw_q == pytest.approx(KW_PRINTED, rel=1e-6)


def test_chopping_cap_and_no_braking():
    p = SRMNonlinearParams()
    tmax = 1.5**2 * 100.0  # the current capped at 1.5 x the no-load flat-top current: torque x 2.25
    assert p.torque(8.0, 0.0) == pytest.approx(tmax, rel=1e-12)
    assert p.torque(8.0, -3.0) == pytest.approx(tmax, rel=1e-12)
    assert p.torque(0.0, 50.0) == 0.0 and p.torque(-4.0, 50.0) == 0.0
    w = 8.0 / p.x_lim()  # the corner speed: continuous there
    assert p.torque(8.0, w * (1 + 1e-9)) == pytest.approx(tmax, rel=1e-6)
    assert p.flat_top_current(8.0, w) == pytest.approx(p.i_lim, rel=1e-12)


# -- the quasi-linear flux-linkage and torque characteristics -------------------------------


def test_flux_linear_region():
    p = SRMNonlinearParams()
    i = np.linspace(0, p.i_sat, 7)
    th_u, th_a = p.theta_1 - 5 * DEG, p.theta_1 + p.beta  # unaligned, aligned
    np.testing.assert_allclose(p.flux_linkage(th_u, i), p.L_min * i, rtol=1e-12)
    np.testing.assert_allclose(p.flux_linkage(th_a, i), p.L_max * i, rtol=1e-12)
    np.testing.assert_allclose(p.flux_linkage(p.theta_1 + p.beta / 2, i), 0.5 * (p.L_min + p.L_max) * i, rtol=1e-12)
    # the next pole pair, one rotor pitch later, is the same
    np.testing.assert_allclose(p.flux_linkage(th_a + 2 * math.pi / p.Nr, i), p.L_max * i, rtol=1e-12)
    # torque = 1/2 i^2 dL/dth: positive while L rises, negative while it falls, 0 unaligned
    K = (p.L_max - p.L_min) / p.beta
    np.testing.assert_allclose(p.phase_torque(p.theta_1 + 5 * DEG, i), 0.5 * K * i**2, rtol=1e-12)
    np.testing.assert_allclose(p.phase_torque(p.theta_1 + p.beta + 5 * DEG, i), -0.5 * K * i**2, rtol=1e-12)
    assert np.all(p.phase_torque(th_u, i) == 0.0)


def test_flux_saturation():
    p = SRMNonlinearParams()
    i = np.linspace(1.2 * p.i_sat, 2.5 * p.i_sat, 9)
    for th in (p.theta_1 + 1 * DEG, p.theta_1 + 7 * DEG, p.theta_1 + p.beta):
        # beyond the knee the incremental inductance is L_min at every angle
        dpsi = (p.flux_linkage(th, i + 1e-3) - p.flux_linkage(th, i - 1e-3)) / 2e-3
        np.testing.assert_allclose(dpsi, p.L_min, rtol=1e-6)
    np.testing.assert_allclose(
        p.flux_linkage(p.theta_1 + p.beta, i), p.L_max * p.i_sat + p.L_min * (i - p.i_sat), rtol=1e-12
    )
    # the torque is linear in i: K i_sat (i - i_sat / 2)
    K = (p.L_max - p.L_min) / p.beta
    np.testing.assert_allclose(p.phase_torque(p.theta_1 + 5 * DEG, i), K * p.i_sat * (i - 0.5 * p.i_sat), rtol=1e-12)
    # continuous at the knee
    k = p.i_sat
    for f in (p.flux_linkage, p.phase_torque, p.coenergy):
        assert f(p.theta_1 + 4 * DEG, k * (1 + 1e-9)) == pytest.approx(f(p.theta_1 + 4 * DEG, k), rel=1e-7)


def test_torque_is_the_coenergy_angle_derivative_and_psi_its_current_derivative():
    p = SRMNonlinearParams()
    for th in (p.theta_1 + 2 * DEG, p.theta_1 + 9 * DEG, p.theta_1 + p.beta + 6 * DEG):
        for cur in (0.3 * p.i_sat, 0.9 * p.i_sat, 1.7 * p.i_sat):
            h = 1e-6
            dW = (p.coenergy(th + h, cur) - p.coenergy(th - h, cur)) / (2 * h)
            assert p.phase_torque(th, cur) == pytest.approx(dW, rel=1e-6)
            ii = np.linspace(0.0, cur, 20001)
            assert p.coenergy(th, cur) == pytest.approx(np.trapezoid(p.flux_linkage(th, ii), ii), rel=1e-7)


def test_eq12_is_the_energy_loop_of_the_flux_model_at_the_calibration_point():
    """m N_r / (2 pi) times the area between the aligned curve and the unaligned line up to the
    flat-top current equals Eq. 12 (by hand) where the loop closes on the knee: Fig. 16's point."""
    p = SRMNonlinearParams()
    U0, w0 = 2 * 100.0 / KU_PRINTED, OMEGA_REF
    im = p.flat_top_current(U0, w0)
    assert im > p.i_sat  # the flat top is in saturation
    ii = np.linspace(0.0, im, 400001)
    area = np.trapezoid(p.flux_linkage(p.theta_1 + p.beta, ii) - p.flux_linkage(p.theta_1 - 5 * DEG, ii), ii)
    assert p.m * p.Nr / (2 * math.pi) * area == pytest.approx(_hand(p, U0, w0), rel=1e-6)
    # the flux rise over the flat top reaches the aligned curve's knee: dpsi = (L_max - L_min) i_sat
    assert (U0 / w0) * (p.theta_off - p.theta_1) == pytest.approx((p.L_max - p.L_min) * p.i_sat, rel=1e-12)
    # ... and with the turn-off at alignment the current is flat there: U / w = K i_sat
    assert U0 / w0 == pytest.approx((p.L_max - p.L_min) / p.beta * p.i_sat, rel=1e-12)


# -- the engine's plant ---------------------------------------------------------------------


def test_plant_derivative_is_eqs_15_to_17_with_eq12():
    p = SRMNonlinearParams()
    plant = srm_nonlinear_plant(p)
    x, dx = np.array([9.5, 97.0, 96.0]), np.zeros(3)
    plant.deriv(x, np.array([420.0]), np.array([12.0]), plant.params, dx)
    T = _hand(p, 9.5, 97.0)
    np.testing.assert_allclose(
        dx,
        [
            (KC_PRINTED * T_PRINTED * 420.0 - 9.5) / T_PRINTED,
            (T - B_PRINTED * 97.0 - 12.0) / J_PRINTED,
            (97.0 - 96.0) / TW_PRINTED,
        ],
        rtol=1e-12,
    )
    assert plant.u_min == (0.0,) and plant.u_max[0] == pytest.approx(p.U_dc / (KC_PRINTED * T_PRINTED))
    assert SRMNonlinear().system(p).name == "srm-nl"


def test_open_loop_from_the_operating_point_follows_its_linearisation():
    """At constant command from the no-load steady state, a 0.1 N m load step: Eq. 15 linearised
    with k_w = 2 gives d_omega = -0.1 / (B + k_w) (1 - exp(-(B + k_w) t / J)); the printed k_w
    = 0.05 would give a final drop of 0.1 / 1.05, three times deeper."""
    p = SRMNonlinearParams()
    st = p.steady_state(0.0)
    plant = srm_nonlinear_plant(p)
    x0 = np.array([st["U_s"], OMEGA_REF, OMEGA_REF])
    uc, w = np.array([st["u_asr"]]), np.array([0.1])

    def f(t, x):
        dx = np.zeros(3)
        plant.deriv(x, uc, w, plant.params, dx)
        return dx

    ts = np.array([0.2, 0.5, 1.0, 3.0])
    sol = solve_ivp(f, (0, 3.0), x0, method="LSODA", t_eval=ts, rtol=1e-10, atol=1e-12)
    lam = (B_PRINTED + 2.0) / J_PRINTED
    ref = -0.1 / (B_PRINTED + 2.0) * (1 - np.exp(-lam * ts))
    np.testing.assert_allclose(sol.y[1] - OMEGA_REF, ref, rtol=2e-3)
    assert abs((sol.y[1][-1] - OMEGA_REF) - (-0.1 / (B_PRINTED + KW_PRINTED))) > 0.05


def test_bad_settings_are_one_line():
    with pytest.raises(ValueError, match="calibration='x'"):
        SRMNonlinearParams.calibrated("x")
    with pytest.raises(ValueError, match="L_max"):
        SRMNonlinearParams(L_max=1e-7)
    with pytest.raises(ValueError, match="angles"):
        SRMNonlinearParams(theta_off=30 * DEG)
    with pytest.raises(ValueError, match="inverter='lit'"):
        SRMNonlinearParams(inverter="lit")
    with pytest.raises(ValueError, match="i_lim"):
        SRMNonlinearParams(i_lim=0.0)
    assert NL.KU == KU_PRINTED and NL.KW == KW_PRINTED


def test_the_calibration_fills_what_is_left_open_on_any_geometry():
    """Left at None, the inductances come from the calibration on the instance's geometry: a 6/4
    machine still has the printed k_u at Fig. 16's point; a value given is kept."""
    q = SRMNonlinearParams(m=3, Nr=4, beta=30 * DEG, calibration="ku")
    st = q.steady_state(0.0)
    h = 1e-6
    ku = (q.torque(st["U_s"] + h, OMEGA_REF) - q.torque(st["U_s"] - h, OMEGA_REF)) / (2 * h)
    assert ku == pytest.approx(KU_PRINTED, rel=1e-6) and q.L_min != SRMNonlinearParams().L_min
    assert SRMNonlinearParams(calibration="ku-kw").L_min == pytest.approx(NL.calibrate("ku-kw")["L_min"])
    assert SRMNonlinearParams(L_min=3e-6).L_min == 3e-6
