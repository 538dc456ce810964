"""The chapter-3 vehicle (plant ``vehicle``): the appendix's values typed from the seed text, the
linearised ride model's eigenvalues against Eqs. 5-11 typed here and solved by python-control,
the steady roll gradient from the spring rates, the steady yaw gain against the bicycle model's
closed form and against CommonRoad's single-track model (``commonroad-vehicle-models``) on the
same inputs, and a run through the registry. A 10 % error in a spring rate or a geometry value
fails a test here."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from looplab.plants.vehicle.model import NX, S, deriv, pack, vehicle_deriv
from looplab.plants.vehicle.params import VehicleParams

P = VehicleParams()
G = 9.81
LB = 4.4482216152605


def test_appendix_vehicle_values_as_printed():
    # [B:1590-1594]: M lf lr w hcg; Iz Jw Ir; Cs per corner; Ks per corner
    assert (P.M, P.l_f, P.l_r, P.w, P.h_cg) == (920.0, 1.34, 1.04, 1.34, 0.5)
    assert (P.I_z, P.J_w, P.I_xx) == (3190.0, 1.2825, 400.0)
    assert (P.C_sf, P.C_sr, P.K_sf, P.K_sr) == (750.0, 750.0, 30000.0, 30000.0)
    # adopted from CommonRoad vehicle 1 (US DOT data, imperial there): 4.5 slug per axle,
    # 13000 lb/ft, 990 lb ft s^2; derived: a 155SR13's radius
    assert 2 * P.m_u == pytest.approx(4.5 * 14.593902937, rel=1e-12)
    assert P.K_t == pytest.approx(13000 * 14.593902937, rel=1e-12)
    assert P.I_yy == pytest.approx(990 * 1.3558179483, rel=1e-12)
    assert P.R_w == pytest.approx(0.2891, abs=5e-5)


def _step(f, x, h):
    k1 = f(x)
    k2 = f(x + h / 2 * k1)
    k3 = f(x + h / 2 * k2)
    k4 = f(x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def _steady_turn(p, sw, v0, duration=6.0, h=0.01):
    """The passive car after ``duration`` s of the constant steering-wheel angle ``sw``, from
    the speed ``v0`` (rolling freely: no drive torque)."""
    prm, w, u = pack(p), np.array([sw]), np.zeros(4)

    def f(x):
        d = np.zeros(NX)
        vehicle_deriv(x, u, w, prm, d)
        return d

    x = np.zeros(NX)
    x[S.v_x] = v0
    for _ in range(int(round(duration / h))):
        x = _step(f, x, h)
    return x


def test_straight_running_is_an_equilibrium():
    x = np.zeros(NX)
    x[S.v_x] = 50 / 3.6
    d = deriv(P, x)
    d[22] -= 50 / 3.6  # X' = v
    assert np.max(np.abs(d)) < 1e-9


def _ride_matrices(p):
    """Eqs. 5-11 (OCR slips fixed) with the tyre spring, plus the gravity moments m_s g b of
    Eqs. 25-26, typed from the text: M q'' + C q' + K q = 0, q = (Z_s, theta, phi, z_u fl fr rl rr)."""
    kf, kr, cf, cr, kt = p.K_sf, p.K_sr, p.C_sf, p.C_sr, p.K_t
    lf, lr, h = p.l_f, p.l_r, 0.5 * p.w
    ms = p.M - 4 * p.m_u
    gb = ms * G * (p.h_cg - p.h_rc)

    def rows(k, tyre, grav):
        pitch = 2 * (lf**2 * k[0] + lr**2 * k[1]) - grav
        return np.array(
            [
                [2 * (k[0] + k[1]), -2 * (lf * k[0] - lr * k[1]), 0, -k[0], -k[0], -k[1], -k[1]],
                [-2 * (lf * k[0] - lr * k[1]), pitch, 0, lf * k[0], lf * k[0], -lr * k[1], -lr * k[1]],
                [0, 0, 2 * h * h * (k[0] + k[1]) - grav, -h * k[0], h * k[0], -h * k[1], h * k[1]],
                [-k[0], lf * k[0], -h * k[0], k[0] + tyre, 0, 0, 0],
                [-k[0], lf * k[0], h * k[0], 0, k[0] + tyre, 0, 0],
                [-k[1], -lr * k[1], -h * k[1], 0, 0, k[1] + tyre, 0],
                [-k[1], -lr * k[1], h * k[1], 0, 0, 0, k[1] + tyre],
            ],
            dtype=float,
        )

    K = rows((kf, kr), kt, gb)
    C = rows((cf, cr), 0.0, 0.0)
    M = np.diag([ms, p.I_yy, p.I_xx] + [p.m_u] * 4)
    return M, C, K


def _ride_eigs_typed(p):
    import control

    M, C, K = _ride_matrices(p)
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((7, 7)), np.eye(7)], [-Mi @ K, -Mi @ C]])
    return control.ss(A, np.zeros((14, 1)), np.zeros((1, 14)), 0.0).poles()


def _ride_eigs_model(p):
    # finite-difference Jacobian of the model over the ride states, standing still
    idx = list(range(0, 14))
    J = np.zeros((14, 14))
    for j, s in enumerate(idx):
        e = np.zeros(NX)
        e[s] = 1e-6
        J[:, j] = (deriv(p, e)[idx] - deriv(p, -e)[idx]) / 2e-6
    return np.linalg.eigvals(J)


def _match(a, b):
    return max(np.min(np.abs(b - x)) / abs(x) for x in a)


@pytest.mark.parametrize(
    "changes", [{}, {"K_sf": 36000.0, "C_sr": 900.0, "l_f": 1.2, "h_rc": 0.1}], ids=["chapter", "changed"]
)
def test_ride_eigenvalues_match_the_printed_equations(changes):
    p = replace(P, **changes)
    typed, model = _ride_eigs_typed(p), _ride_eigs_model(p)
    assert _match(typed, model) < 1e-6 and _match(model, typed) < 1e-6


@pytest.mark.parametrize("changes", [{"K_sf": 33000.0}, {"K_sr": 27000.0}, {"w": 1.474}, {"l_r": 1.144}])
def test_a_ten_percent_error_in_a_spring_or_a_geometry_value_moves_an_eigenvalue(changes):
    # the chapter's equations with the printed values against the model with one value 10 % off
    assert _match(_ride_eigs_typed(P), _ride_eigs_model(replace(P, **changes))) > 1e-3


def test_steady_roll_gradient_follows_from_the_spring_rates():
    # roll stiffness 0.5 w^2 (K_sf + K_sr) = 53.9 kN m/rad (the sources note's number), each
    # axle's in series with its tyres'; phi / a_y = m_s b / (K_eff - m_s g b)
    assert pytest.approx(53.9e3, abs=50) == 0.5 * 1.34**2 * (30000 + 30000)
    x = _steady_turn(P, math.radians(10.0), 50 / 3.6)
    ms, b = 920 - 2 * 4.5 * 14.593902937, 0.5
    ax = 0.5 * 1.34**2
    k_eff = 2 / (1 / (ax * 30000) + 1 / (ax * 13000 * 14.593902937))
    assert x[S.phi] / x[S.a_y_acc] == pytest.approx(ms * b / (k_eff - ms * G * b), rel=2e-3)


def _calpha(fz_n):
    fl = fz_n / LB
    return (914.02 + 12.9 * fl - 12.9 / 2028.24 * fl**2) * LB


def test_steady_yaw_gain_is_the_bicycle_models():
    # r / delta = v / (L + K v^2), K = (m / L) (l_r / C_f - l_f / C_r), C per axle from the
    # Calspan closed form at the static loads; a small steer (10 deg at the wheel, 0.85 m/s^2)
    sw, v0 = math.radians(10.0), 50 / 3.6
    x = _steady_turn(P, sw, v0)
    v = x[S.v_x]
    L = 2.38
    cf, cr = 2 * _calpha(920 * G * 1.04 / L / 2), 2 * _calpha(920 * G * 1.34 / L / 2)
    K = 920 / L * (1.04 / cf - 1.34 / cr)
    assert K < 0  # as printed (l_f > l_r, equal tyres) the car oversteers
    assert x[S.r] == pytest.approx(v * (sw / 18.0) / (L + K * v * v), rel=2e-3)


def test_steady_turn_against_commonroad_single_track():
    vm = pytest.importorskip("vehiclemodels")
    from scipy.integrate import solve_ivp
    from vehiclemodels.parameters_vehicle1 import parameters_vehicle1
    from vehiclemodels.vehicle_dynamics_st import vehicle_dynamics_st

    assert vm is not None
    # CommonRoad's single track has one cornering stiffness per load for both axles: so the CG
    # midway (equal axle loads), the Calspan C_alpha / F_z at that load
    p = replace(P, l_f=1.19, l_r=1.19)
    sw, v0 = math.radians(10.0), 50 / 3.6
    x = _steady_turn(p, sw, v0)
    q = parameters_vehicle1()
    q.m, q.a, q.b, q.I_z, q.h_s = p.M, p.l_f, p.l_r, p.I_z, p.h_cg
    fz = p.M * G / 4
    q.tire.p_dy1 = 1.0
    q.tire.p_ky1 = -_calpha(fz) / fz
    v = x[S.v_x]
    x0 = [0.0, 0.0, sw / 18.0, v, 0.0, 0.0, 0.0]
    sol = solve_ivp(lambda t, s: vehicle_dynamics_st(s, [0.0, 0.0], q), (0, 6.0), x0, rtol=1e-9, atol=1e-12)
    r_st = sol.y[5, -1]
    assert x[S.r] == pytest.approx(r_st, rel=3e-3)
    assert x[S.a_y_acc] == pytest.approx(v * r_st, rel=3e-3)


def test_simulate_step_steer_under_pid_rmr_through_the_registry():
    from looplab import registry as R

    short = {"scenario.duration": 2.5}
    passive = R.simulate("vehicle", "passive", scenario="step-steer", backend="python", **short)
    res = R.simulate("vehicle", "pid-rmr", scenario="step-steer", backend="python", **short)
    assert res.metrics["status"] == passive.metrics["status"] == "ok"
    phi0, phi = np.asarray(passive.signals["phi"]), np.asarray(res.signals["phi"])
    # clockwise: a right turn (ISO a_y < 0), the passive body rolls out, its left (outside) side down (phi < 0)
    assert phi0.min() < -math.radians(3.0) and phi0.max() < 1e-6
    assert np.asarray(passive.signals["a_y"]).min() < -7.0
    assert np.abs(phi).max() < 0.6 * np.abs(phi0).max()
    assert set(res.signals) >= {"Z_s", "Z_s_ddot", "a_y", "phi_dot", "X", "Y"}
