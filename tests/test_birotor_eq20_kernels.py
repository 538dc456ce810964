"""The birotor's plant kernels against Eqs. 19-22 of Varga et al. (2021), typed here.

Eq. 20: ``Theta alpha'' + d alpha' + f(alpha) = A (L/2) [u(t - tau) - t_rise u'(t - tau)]`` with
f = A (L/2) F (Eq. 21-22: F = c0 + c1 a + ... + c4 a^4, the static curve), Theta acting on
rad/s^2 and the angle in deg; Fig. 4 splits the signed command onto the two rotors above their
idle pulse width u_lowest. Table 2: Theta = 0.0294, d = 5.3e-7, t_rise = 0.1578, L = 0.6,
A = 2296.2, c0..c4 = 2.390e-5, 5.878e-6, 4.102e-8, 5.477e-10, -1.119e-11, u_lowest = 1.3e-4 s.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.plants.birotor.model import BirotorParams, P, deriv, distribute, initial_state, output, static_curve

THETA, D, TRISE, L_ARM, A = 0.0294, 5.3e-7, 0.1578, 0.6, 2296.2
C2 = (2.390e-5, 5.878e-6, 4.102e-8, 5.477e-10, -1.119e-11)
ULOW = 1.3e-4
G = A * L_ARM / 2  # N m per s of pulse width
RAD = math.pi / 180.0


def _F(a):
    return float(np.polyval(C2[::-1], a))


@pytest.mark.parametrize("alpha", [-45.0, -7.5, 0.0, 3.0, 38.0])
def test_static_curve_is_eq22(alpha):
    assert static_curve(alpha, *C2) == pytest.approx(_F(alpha), rel=1e-12, abs=1e-20)


def test_distribute_splits_the_sign_onto_the_rotors():
    assert distribute(2e-4, ULOW, 6e-4) == pytest.approx((ULOW + 2e-4, ULOW), rel=1e-15)
    assert distribute(-2e-4, ULOW, 6e-4) == pytest.approx((ULOW, ULOW + 2e-4), rel=1e-15)
    assert distribute(1e-3, ULOW, 6e-4) == pytest.approx((ULOW + 6e-4, ULOW), rel=1e-15)
    assert distribute(-1e-3, ULOW, 6e-4) == pytest.approx((ULOW, ULOW + 6e-4), rel=1e-15)
    assert distribute(0.0, ULOW, 6e-4) == (ULOW, ULOW)


def _d(actuator, x, u, du, w):
    p = BirotorParams(actuator=actuator).pack()
    dx = np.full(4, np.nan)
    deriv(np.asarray(x, float), u, du, np.array([w]), p, dx)
    return dx


@pytest.mark.parametrize(("u", "w"), [(2.5e-4, 0.0), (-1.7e-4, 0.03)])
def test_delay_reading_is_eq20_without_the_rise_time(u, w):
    x = [12.0, -6.0, 0.0, 0.0]
    dx = _d("delay", x, u, 0.4, w)
    acc = (G * u + w - D * x[1] - G * _F(x[0])) / THETA  # rad/s^2
    np.testing.assert_allclose(dx, [x[1], acc / RAD, 0.0, 0.0], rtol=1e-12)


def test_taylor_reading_subtracts_the_rise_time_term():
    x, u, du = [-9.0, 4.0, 0.0, 0.0], 1.2e-4, 3e-3
    dx = _d("taylor", x, u, du, 0.0)
    acc = (G * (u - TRISE * du) - D * x[1] - G * _F(x[0])) / THETA
    np.testing.assert_allclose(dx, [x[1], acc / RAD, 0.0, 0.0], rtol=1e-12)


def test_lag_reading_drives_the_rotor_states_and_the_torque_from_them():
    x, u = [20.0, 1.5, 3.1e-4, 1.6e-4], -2.0e-4
    dx = _d("lag", x, u, 5.0, 0.01)
    u1, u2 = ULOW, ULOW + 2.0e-4  # Fig. 4 for the negative command
    acc = (G * (x[2] - x[3]) + 0.01 - D * x[1] - G * _F(x[0])) / THETA
    np.testing.assert_allclose(dx, [x[1], acc / RAD, (u1 - x[2]) / TRISE, (u2 - x[3]) / TRISE], rtol=1e-12)


def test_output_and_initial_state():
    p = BirotorParams()
    assert output(np.array([7.5, -1.0, 0.0, 0.0]), p.pack()) == 7.5
    np.testing.assert_array_equal(initial_state(p, 3.0, -2.0), [3.0, -2.0, ULOW, ULOW])
    np.testing.assert_array_equal(initial_state(p), [0.0, 0.0, ULOW, ULOW])


def test_rest_angle_and_the_free_natural_frequency():
    p = BirotorParams()
    a0 = p.rest_angle()
    assert abs(_F(a0)) < 1e-18 and abs(a0) < 10.0
    # linearised about the rest angle: Theta x'' = -G F'(a0) x / RAD (x in rad)
    slope = float(np.polyval(np.polyder(C2[::-1]), a0))
    f = math.sqrt(G * slope / RAD / THETA) / (2 * math.pi)
    assert p.natural_frequency() == pytest.approx(f, rel=1e-10)
    assert 0.4 < f < 0.5  # "around 0.5 Hz"


def test_scaled_static_scales_a_and_the_curve_together():
    q = BirotorParams().scaled(static=1.25, theta=0.75)
    assert pytest.approx(1.25 * A, rel=1e-15) == q.A
    assert q.static_coeffs == pytest.approx(tuple(1.25 * c for c in C2), rel=1e-15)
    assert q.theta == pytest.approx(0.75 * THETA, rel=1e-15)
    assert q.L == L_ARM and "static x 1.25" in q.source and "theta x 0.75" in q.source
    assert BirotorParams().scaled() == BirotorParams()
    assert q.torque_gain == pytest.approx(1.25 * G, rel=1e-15)
    assert BirotorParams().max_torque == pytest.approx(G * 6e-4, rel=1e-15)


@pytest.mark.parametrize("name", ["theta", "L", "A", "u_max"])
@pytest.mark.parametrize("value", [0.0, -0.5, math.nan, math.inf])
def test_positive_physical_parameters(name, value):
    with pytest.raises(ValueError, match=name):
        BirotorParams(**{name: value})


@pytest.mark.parametrize("name", ["tau", "t_rise", "d", "m", "u_lowest"])
@pytest.mark.parametrize("value", [-0.5, -1e-9, math.nan])
def test_non_negative_physical_parameters(name, value):
    with pytest.raises(ValueError, match=name):
        BirotorParams(**{name: value})


def test_boundary_values_and_the_lag_actuators_rise_time():
    p = BirotorParams(tau=0.0, t_rise=0.0, d=0.0, m=0.0, u_lowest=0.0, theta=0.5, L=0.5, A=0.5, u_max=0.5)
    assert (p.tau, p.t_rise, p.theta, p.u_max) == (0.0, 0.0, 0.5, 0.5)
    with pytest.raises(ValueError, match="t_rise"):
        BirotorParams(actuator="lag", t_rise=0.0)
    with pytest.raises(ValueError, match="actuator"):
        BirotorParams(actuator="Lag")
    assert BirotorParams(actuator="lag", t_rise=0.01).pack()[P.invtr] == pytest.approx(100.0, rel=1e-14)


def test_the_rise_time_may_be_zero_outside_the_lag_reading():
    for act in ("delay", "taylor"):
        p = BirotorParams(actuator=act, t_rise=0.0)
        assert p.pack()[P.invtr] == 0.0  # no 1/t_rise for a reading that has no lag state


def test_rest_angle_skips_a_complex_pair_near_zero():
    # F = 1e-8 (a^2 + 0.25)(a - 5)(a + 30): the real roots 5 and -30, a complex pair at +-0.5j
    c4, c3, c2, c1, c0 = (1e-8 * v for v in np.poly([0.5j, -0.5j, 5.0, -30.0]).real)
    p = BirotorParams(c0=c0, c1=c1, c2=c2, c3=c3, c4=c4)
    assert p.rest_angle() == pytest.approx(5.0, rel=1e-9)
