"""The spool lags of :mod:`looplab.plants.fluid_power.spool`: the second-order step response at
omega_n = 1 against python-control's, the settling time against the last root of
``|y(t) - 1| = band`` found by scipy's brentq on the textbook closed forms (typed here in another
form: the underdamped one as a phase-shifted cosine), the right-hand sides integrated against
python-control's step responses, and the refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from looplab.plants.fluid_power.spool import (
    _unit_step,
    first_order_tau,
    second_order_wn,
    settling_time_unit,
    spool_accel_second,
    spool_rate_first,
)

ZETAS = [0.05, 0.3, 0.7, 0.999, 1.0, 1.001, 1.6, 4.0]


def _step_ref(t, zeta):
    """1 - e^{-zeta t} cos(w_d t - phi) / w_d, phi = atan2(zeta, w_d), w_d = sqrt(1 - zeta^2),
    underdamped; 1 - (1 + t) e^{-t} critically; 1 - (p2 e^{-p1 t} - p1 e^{-p2 t}) / (p2 - p1)
    overdamped, p1 < p2 the poles' magnitudes (numpy, t a scalar or an array)."""
    if zeta < 1.0:
        wd = math.sqrt(1.0 - zeta * zeta)
        return 1.0 - np.exp(-zeta * t) * np.cos(wd * t - math.atan2(zeta, wd)) / wd
    if zeta == 1.0:
        return 1.0 - (1.0 + t) * np.exp(-t)
    r = math.sqrt(zeta * zeta - 1.0)
    p1, p2 = zeta - r, zeta + r
    return 1.0 - (p2 * np.exp(-p1 * t) - p1 * np.exp(-p2 * t)) / (p2 - p1)


@pytest.mark.parametrize("zeta", ZETAS)
def test_unit_step_is_python_controls(zeta):
    import control

    t = np.linspace(0.0, 30.0, 601)
    _, ref = control.step_response(control.tf([1.0], [1.0, 2.0 * zeta, 1.0]), T=t)
    assert np.max(np.abs(_unit_step(t, zeta) - np.ravel(ref))) < 1e-9
    assert np.max(np.abs(_unit_step(t, zeta) - _step_ref(t, zeta))) < 1e-12


def _last_crossing(zeta, band):
    """The last t where |y - 1| = band: a fine grid past the envelope's (or the slow pole's) entry
    into the band, then brentq between the last point outside and the next."""
    if zeta < 1.0:
        t_end = (math.log(1.0 / band) - math.log(math.sqrt(1.0 - zeta * zeta)) + 5.0) / zeta
    else:
        t_end = (math.log(1.0 / band) + 8.0) / (zeta - math.sqrt(zeta * zeta - 1.0))
    t = np.linspace(0.0, t_end, 400001)
    k = int(np.nonzero(np.abs(_step_ref(t, zeta) - 1.0) > band)[0][-1])
    return brentq(lambda x: abs(_step_ref(x, zeta) - 1.0) - band, t[k], t[k + 1], xtol=1e-15, rtol=1e-15)


@pytest.mark.parametrize("zeta", ZETAS)
@pytest.mark.parametrize("band", [0.05, 0.02, 0.9])
def test_settling_time_is_the_last_root_of_the_band(zeta, band):
    want = _last_crossing(zeta, band)
    got = settling_time_unit(zeta, band) if band != 0.05 else settling_time_unit(zeta)
    assert got == pytest.approx(want, rel=1e-11)


def test_rated_step_time_gives_omega_n_and_tau():
    # Table 3 of ch. 10: 0-100 % in 60 ms; tau = t_s / ln(1 / band), omega_n = T_1(zeta) / t_s
    assert first_order_tau(0.06) == pytest.approx(0.06 / math.log(20.0), rel=1e-15)
    assert first_order_tau(0.06, 0.02) == pytest.approx(0.06 / math.log(50.0), rel=1e-15)
    assert second_order_wn(0.06, 0.7) == pytest.approx(_last_crossing(0.7, 0.05) / 0.06, rel=1e-11)
    assert second_order_wn(0.03, 1.6, 0.02) == pytest.approx(_last_crossing(1.6, 0.02) / 0.03, rel=1e-11)


@pytest.mark.parametrize("zeta, band", [(0.0, 0.05), (-0.5, 0.05), (0.7, 0.0), (0.7, 1.0), (0.7, -0.1), (0.7, 1.5)])
def test_settling_time_refuses_no_damping_or_a_band_outside_0_1(zeta, band):
    with pytest.raises(ValueError, match=r"spool: zeta="):
        settling_time_unit(zeta, band)


@pytest.mark.parametrize("t_s, band", [(0.0, 0.05), (-0.06, 0.05), (0.06, 0.0), (0.06, -0.1), (0.06, 1.0), (0.06, 1.2)])
def test_first_order_refuses(t_s, band):
    with pytest.raises(ValueError, match=r"spool: t_s="):
        first_order_tau(t_s, band)


@pytest.mark.parametrize("t_s", [0.0, -0.06])
def test_second_order_refuses_no_step_time(t_s):
    with pytest.raises(ValueError, match=r"spool: t_s=.* must be > 0 s"):
        second_order_wn(t_s, 0.7)


def test_lags_right_hand_sides_follow_python_controls_step_responses():
    import control

    assert spool_rate_first(0.2, 0.7, 0.04) == pytest.approx((0.7 - 0.2) / 0.04, rel=1e-15)
    assert spool_accel_second(0.2, 1.5, 0.7, 90.0, 0.4) == pytest.approx(
        90.0**2 * 0.5 - 2 * 0.4 * 90.0 * 1.5, rel=1e-15
    )
    t = np.linspace(0.0, 0.12, 61)
    tau, wn, zeta, c = 0.02, 80.0, 0.4, 0.6
    s1 = solve_ivp(lambda _t, z: [spool_rate_first(z[0], c, tau)], (0, 0.12), [0.0], t_eval=t, rtol=1e-11, atol=1e-13)
    _, r1 = control.step_response(control.tf([1.0], [tau, 1.0]), T=t)
    assert np.max(np.abs(s1.y[0] - c * np.ravel(r1))) < 1e-8
    s2 = solve_ivp(
        lambda _t, z: [z[1], spool_accel_second(z[0], z[1], c, wn, zeta)],
        (0, 0.12),
        [0.0, 0.0],
        t_eval=t,
        rtol=1e-11,
        atol=1e-13,
        method="DOP853",
    )
    _, r2 = control.step_response(control.tf([wn * wn], [1.0, 2 * zeta * wn, wn * wn]), T=t)
    assert np.max(np.abs(s2.y[0] - c * np.ravel(r2))) < 1e-8
