"""The ``vehicle`` plant against CommonRoad's multi-body model (``vehicle_dynamics_mb``,
``commonroad-vehicle-models``) in a steady turn: the same car, the same speed and steering
angle, the steady yaw rate and lateral acceleration compared.

The MB model carries its own car (vehicle 1, the Ford Escort) and its own Pacejka tyre, so our
plant is configured as that car (every number below is read from the parameter file, none
typed):

* mass, sprung-mass roll / pitch inertias, yaw inertia, wheel spin inertia, wheel radius, tyre
  vertical stiffness, axle distances ``a``, ``b`` (our CG), the sprung CG height ``h_s`` (our
  roll arm: both roll axes on the ground, ``h_raf = h_rar = 0``, our ``h_rc = 0``), the
  unsprung mass per corner ``m_uf / 2``, one track (the mean of ``T_f``, ``T_r``);
* each axle's roll stiffness ``0.5 T^2 K_s - K_ts`` (springs and the front anti-roll bar,
  which our model lacks) folded into our corner springs ``K_s = 2 k_roll / w^2`` (a steady turn
  sees the roll stiffness, not the heave stiffness that this changes);
* the tyre: the Pacejka's cornering stiffness at zero camber, ``dF_y/dalpha = |p_ky1| F_z``
  (taken here from the library's own ``formula_lateral`` by a central difference), at the MB's
  static loads ``m_s g b / L + m_uf g`` per front axle (``init_mb``'s) and ``m_s g a / L + m_ur
  g`` per rear; our static loads differ (one CG for the whole mass: the MB's unsprung masses
  sit on its axles), so the Calspan's ``A0, A1`` (``A2`` -> infinity: linear in ``F_z`` as the
  Pacejka's) are solved so that each axle's cornering stiffness at OUR static load equals the
  MB's at its; friction ``mu0 = p_dy1`` (the Pacejka's peak factor, constant: ``K_mu = 0``);
  the longitudinal slip stiffness ``CS/FZ = p_kx1``. The Calspan's saturation coefficients
  (C1-C4) stay the 155SR13's: the curvature beyond small slip is not matched;
* the MB tyre's camber terms (``p_hy1, p_hy3, p_vy1, p_vy3, p_dy3, r_vy1, r_vy3``) are set to
  0: our model has no camber change with roll (the chapter's camber is a static option), and
  with them the MB car's yaw rate is 1.5 % lower at 0.8 m/s^2: a model difference, not one
  this comparison can judge.

Both cars roll freely (no drive torque: the MB's acceleration input 0, ours has none), start
at 50 km/h going straight with the wheels at the road-wheel angle, and are compared after 4 s
(the yaw rate settles in about 1 s; both lose 0.1 % of the speed to the front tyres' drag in
the small turn, 2 % in the larger: alike to 6e-4).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

vm = pytest.importorskip("vehiclemodels")

from scipy.integrate import solve_ivp  # noqa: E402
from vehiclemodels.init_mb import init_mb  # noqa: E402
from vehiclemodels.parameters_vehicle1 import parameters_vehicle1  # noqa: E402
from vehiclemodels.utils import tire_model  # noqa: E402
from vehiclemodels.vehicle_dynamics_mb import vehicle_dynamics_mb  # noqa: E402

from looplab import registry as R  # noqa: E402
from looplab.plants.vehicle.params import VehicleParams  # noqa: E402
from looplab.plants.vehicle.tyre import N_PER_LB, calspan_forces  # noqa: E402

G = 9.81  # the MB model's
SPEED = 50 / 3.6
T_END = 4.0
CAMBER_TERMS = ("p_hy1", "p_hy3", "p_vy1", "p_vy3", "p_dy3", "r_vy1", "r_vy3")


def _mb_params():
    q = parameters_vehicle1()
    for k in CAMBER_TERMS:
        setattr(q.tire, k, 0.0)
    return q


def _pacejka_stiffness(fz, tire) -> float:
    """dF_y/dalpha at zero slip and camber, from the library's formula (N/rad, > 0)."""
    h = 1e-7
    return -(tire_model.formula_lateral(h, 0.0, fz, tire)[0] - tire_model.formula_lateral(-h, 0.0, fz, tire)[0]) / (
        2 * h
    )


def _mb_axle_loads(q):
    """Static load per tyre, front and rear (N), as init_mb puts the car down."""
    L = q.a + q.b
    return (q.m_s * G * q.b / L + q.m_uf * G) / 2, (q.m_s * G * q.a / L + q.m_ur * G) / 2


def _our_car(q) -> dict:
    """Our plant's parameters for CommonRoad's vehicle 1 (module docstring)."""
    w = 0.5 * (q.T_f + q.T_r)
    k_roll_f = 0.5 * q.T_f**2 * q.K_sf - q.K_tsf
    k_roll_r = 0.5 * q.T_r**2 * q.K_sr - q.K_tsr
    car = dict(
        M=q.m,
        l_f=q.a,
        l_r=q.b,
        w=w,
        h_cg=q.h_s,
        h_rc=0.0,
        I_z=q.I_z,
        I_xx=q.I_Phi_s,
        I_yy=q.I_y_s,
        J_w=q.I_y_w,
        R_w=q.R_w,
        K_t=q.K_zt,
        m_u=q.m_uf / 2,
        K_sf=2 * k_roll_f / w**2,
        K_sr=2 * k_roll_r / w**2,
        C_sf=q.K_sdf,
        C_sr=q.K_sdr,
        steering_ratio=1.0,  # delta_sw is the road-wheel angle, as the MB's steering state
        tau_p=0.0,
        mu0=q.tire.p_dy1,
        K_mu=0.0,
        CS_FZ=q.tire.p_kx1,
    )
    # A0 + A1 F_z (lb/rad, F_z in lb) through each axle's MB stiffness at our static load
    ours = VehicleParams(**car).static_loads
    mb = _mb_axle_loads(q)
    cf, cr = (_pacejka_stiffness(f, q.tire) / N_PER_LB for f in mb)
    ff, fr = ours[0] / N_PER_LB, ours[2] / N_PER_LB
    a1 = (cf - cr) / (ff - fr)
    car.update(A1=a1, A0=cf - a1 * ff, A2=1e12)
    return car


def _ours(car, delta):
    sc = R.Scenario(
        Ts=0.01,
        duration=T_END,
        reference={"Z_s": 0.0, "phi": 0.0},
        substeps=2,
        signal=np.array([[delta]]),
        signal_dt=T_END,
        x0={"v_x": SPEED},
    )
    res = R.simulate("vehicle", "passive", scenario=sc, backend="python", **car)
    assert res.metrics["status"] == "ok"
    return {k: float(np.asarray(res.signals[k])[-1]) for k in ("r", "a_y", "phi", "v_x")}


def _mb(q, delta):
    x0 = init_mb([0.0, 0.0, delta, SPEED, 0.0, 0.0, 0.0], q)

    def f(t, x):
        return vehicle_dynamics_mb(list(x), [0.0, 0.0], q)

    sol = solve_ivp(f, (0.0, T_END), x0, method="LSODA", rtol=1e-8, atol=1e-9)
    assert sol.success
    x = sol.y[:, -1]
    d = f(T_END, x)
    # the sprung mass's lateral acceleration, v_y' + r v_x (x[10], x[5], x[3])
    return {"r": x[5], "a_y": d[10] + x[5] * x[3], "phi": x[6], "v_x": x[3]}


@pytest.fixture(scope="module")
def cars():
    q = _mb_params()
    return q, _our_car(q)


def test_the_calspan_tyre_matches_the_pacejka_at_the_static_loads(cars):
    q, car = cars
    p = VehicleParams(**car)
    t = p.tyre_vector()
    for ours, mb in zip(p.static_loads[::2], _mb_axle_loads(q)):
        c_ours = calspan_forces(ours, 1e-6, 0.0, 0.0, t)[1] / 1e-6
        assert c_ours == pytest.approx(_pacejka_stiffness(mb, q.tire), rel=1e-5)
        # the Pacejka simplification's K_y = p_ky1 F_z (its source line), as the difference gives
        assert _pacejka_stiffness(mb, q.tire) == pytest.approx(-q.tire.p_ky1 * mb, rel=1e-6)
    # saturation: F_y -> mu0 F_z, the Pacejka's peak p_dy1 F_z
    fz = p.static_loads[0]
    assert calspan_forces(fz, math.radians(80.0), 0.0, 0.0, t)[1] == pytest.approx(q.tire.p_dy1 * fz, rel=0.05)


def test_small_lateral_acceleration_agrees_with_the_multibody_model(cars):
    # delta = 0.01 rad at 50 km/h: 0.79 m/s^2 (0.08 g), slip angles below 0.3 deg, where both
    # tyres are linear and equal by construction: what is left is the models' structure (our
    # single CG against the MB's sprung CG with unsprung axle masses, the MB's compliant roll
    # joints, our unsprung masses' load transfer left out). Observed 4e-5 (r) and 6e-5 (a_y);
    # allowed 1e-3.
    q, car = cars
    ours, mb = _ours(car, 0.01), _mb(q, 0.01)
    assert ours["v_x"] == pytest.approx(mb["v_x"], rel=1e-4)
    assert ours["r"] == pytest.approx(mb["r"], rel=1e-3)
    assert ours["a_y"] == pytest.approx(mb["a_y"], rel=1e-3)
    assert 0.7 < ours["a_y"] < 0.9
    # roll: the same roll stiffness per axle (bar folded into the springs); the MB's roll angle
    # is positive with the left side down (ours ISO: right side down). Observed 0.5 %; allowed
    # 3 % (its roll joints' compliance, its unsprung roll, our unsprung transfer left out)
    assert ours["phi"] == pytest.approx(-mb["phi"], rel=0.03)


def test_a_larger_lateral_acceleration_agrees_within_the_tyres_difference(cars):
    # delta = 0.05 rad: 3.7 m/s^2 (0.38 g), slip angles about 1.2 deg where the Calspan's
    # saturation (155SR13 C1-C4) and the Pacejka's shape (C = p_cy1, E = p_ey1) part: each
    # tyre's force is below its tangent by a different amount. Observed 2.3e-3 (r) and 2.7e-3
    # (a_y); allowed 1e-2.
    q, car = cars
    ours, mb = _ours(car, 0.05), _mb(q, 0.05)
    assert 3.4 < ours["a_y"] < 4.0
    assert ours["r"] == pytest.approx(mb["r"], rel=1e-2)
    assert ours["a_y"] == pytest.approx(mb["a_y"], rel=1e-2)
