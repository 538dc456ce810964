"""The pam-arm plant (the chapter-11 surrogate): the muscle's pressure fits against Serres et al.
2009 as the sources note types them (so a 10 % error in any coefficient fails), the 10 mm
muscle's scale (630 N at 400 kPa), the fits' continuity at their breaks, the three-element
equilibrium x = (F_ce - load) / K, no torque without a pressure difference, the joint's
equations written again from the module docstring, and the open-loop run against scipy."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from looplab.plants.pam_arm import MUSCLE_SCALE, SOURCES, PamArmParams, pam_arm_plant
from looplab.plants.pam_arm.muscle import muscle_contractile, muscle_damping, muscle_force, muscle_stiffness

# Serres et al. 2009, typed from ../shared/notes (kPa, N/mm, N s/mm, N)
FITS = {
    "K_low": lambda P: 32.7 - 0.0321 * P,  # 150-314 kPa
    "K_high": lambda P: 17 + 0.0179 * P,  # 314-550 kPa
    "B_contract": lambda P: 2.90,
    "B_relax_low": lambda P: 1.57,  # 150-372 kPa
    "B_relax_high": lambda P: 0.311 + 0.00338 * P,  # 372-550 kPa
    "F_ce": lambda P: 2.91 * P + 44.6,
}


@pytest.mark.parametrize("P", [150.0, 200.0, 300.0])
def test_low_pressure_fits(P):
    assert muscle_stiffness(P) == pytest.approx(FITS["K_low"](P), rel=1e-12)
    assert muscle_damping(P, 1.0) == pytest.approx(FITS["B_contract"](P), rel=1e-12)
    assert muscle_damping(P, -1.0) == pytest.approx(FITS["B_relax_low"](P), rel=1e-12)
    assert muscle_contractile(P) == pytest.approx(FITS["F_ce"](P), rel=1e-12)


@pytest.mark.parametrize("P", [400.0, 450.0, 550.0])
def test_high_pressure_fits(P):
    assert muscle_stiffness(P) == pytest.approx(FITS["K_high"](P), rel=1e-12)
    assert muscle_damping(P, -1.0) == pytest.approx(FITS["B_relax_high"](P), rel=1e-12)
    assert muscle_contractile(P) == pytest.approx(FITS["F_ce"](P), rel=1e-12)


def test_three_element_force_and_its_equilibrium():
    P, x, v, s = 350.0, 12.0, -30.0, 0.7
    want = s * (FITS["F_ce"](P) - FITS["K_high"](P) * x - FITS["B_relax_low"](P) * v)
    assert muscle_force(P, x, v, s) == pytest.approx(want, rel=1e-12)
    # a muscle holding a load at rest sits at x = (F_ce - load) / K (the sources note's check)
    load = 300.0
    xe = (FITS["F_ce"](P) - load) / FITS["K_high"](P)
    assert muscle_force(P, xe, 0.0, 1.0) == pytest.approx(load, rel=1e-12)
    assert muscle_force(P, 1e3, 0.0, 1.0) == 0.0  # slack: a muscle does not push


def test_fits_meet_at_their_breaks():
    # 22.62 N/mm on both sides of 314 kPa; 1.568 against 1.57 N s/mm at 372 kPa (sources note)
    assert FITS["K_low"](314.0) == pytest.approx(22.62, abs=5e-3)
    assert FITS["K_high"](314.0) == pytest.approx(22.62, abs=5e-3)
    assert muscle_stiffness(314.0 - 1e-9) == pytest.approx(muscle_stiffness(314.0), abs=1e-3)
    assert muscle_damping(372.0, -1.0) == pytest.approx(1.568, abs=5e-4)
    assert muscle_damping(372.0 - 1e-9, -1.0) == 1.57


def test_scale_gives_the_10mm_muscles_630N_at_400kPa():
    assert FITS["F_ce"](400.0) == pytest.approx(1208.6, abs=1e-9)
    assert MUSCLE_SCALE * FITS["F_ce"](400.0) == pytest.approx(630.0, rel=1e-12)
    assert PamArmParams().muscle_scale == MUSCLE_SCALE


def test_every_parameter_is_tagged():
    from dataclasses import fields

    names = {f.name for f in fields(PamArmParams)}
    assert set(SOURCES) == names
    for n, tag in SOURCES.items():
        assert tag.split(":")[0] in ("text", "derived", "adopted", "assumed"), n
    p = PamArmParams()
    # typed from the chapter: 4 bar, u_0 = 5 V, 0.5 kg (and 2 kg) payloads
    assert (p.supply, p.u_center, p.payload) == (400.0, 5.0, 0.5)


def _torque(p: PamArmParams, th, om, P1, P2, tau_l=0.0):
    """The joint of the module docstring, written again with the typed fits."""

    def K(P):
        return FITS["K_low"](P) if P < 314 else FITS["K_high"](P)

    def B(P, v):
        if v >= 0:
            return 2.90
        return 1.57 if P < 372 else FITS["B_relax_high"](P)

    def F(P, x, v):
        return max(0.0, p.muscle_scale * (FITS["F_ce"](P) - K(P) * x - B(P, v) * v))

    rmm = p.r * 1000
    f1 = F(P1, p.x0 + rmm * th, rmm * om)
    f2 = F(P2, p.x0 - rmm * th, -rmm * om)
    L = p.link_length
    J = p.link_mass * L * L / 3 + p.payload * L * L
    mg = (p.link_mass / 2 + p.payload) * L * p.g
    t = p.r * (f1 - f2) - mg * math.sin(th) - p.b_v * om - p.tau_c * math.tanh(om / p.w_eps) - tau_l
    return t / J


def test_derivative_is_the_documented_model():
    rng = np.random.default_rng(4)
    for payload in (0.5, 2.0):
        p = PamArmParams(payload=payload)
        plant = pam_arm_plant(p)
        for _ in range(50):
            x = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-2, 2), rng.uniform(100, 400), rng.uniform(100, 400)])
            u = rng.uniform(0, 10)
            dx = np.zeros(4)
            plant.deriv(x, np.array([u]), np.array([0.3]), plant.params, dx)
            dp = 40.0 * (u - 5.0)
            assert dx[2] == pytest.approx((min(max(200 + dp, 0), 400) - x[2]) / 0.05, rel=1e-12)
            assert dx[3] == pytest.approx((min(max(200 - dp, 0), 400) - x[3]) / 0.05, rel=1e-12)
            assert dx[0] == x[1]
            assert dx[1] == pytest.approx(_torque(p, *x, tau_l=0.3), rel=1e-10, abs=1e-12)


def test_no_pressure_difference_no_torque():
    for payload in (0.5, 2.0):
        plant = pam_arm_plant(PamArmParams(payload=payload))
        dx = np.zeros(4)
        plant.deriv(plant.x0, np.array([5.0]), np.zeros(1), plant.params, dx)
        assert dx.tolist() == [0.0, 0.0, 0.0, 0.0]
    p = PamArmParams(payload=2.0)
    assert p.inertia == pytest.approx(0.3 * 0.09 / 3 + 2.0 * 0.09, rel=1e-12)


def test_open_loop_run_matches_scipy():
    """A constant 6 V (the DNN-PID with K = 0 and no learning commands u0 + B_h) through the
    engine's RK4 against scipy's solve_ivp on the same derivative, 2 s."""
    from scipy.integrate import solve_ivp

    from looplab import registry as R

    res = R.simulate(
        "pam-arm",
        "dnn-pid",
        backend="python",
        **{
            "controller.K0": 0.0,
            "controller.learning": False,
            "controller.u0": 6.0,
            "scenario.duration": 2.0,
            "scenario.quantization": 0.0,
            "scenario.substeps": 20,
        },
    )
    t = np.asarray(res.time)
    y = np.asarray(res.signals["theta"])
    plant = pam_arm_plant()

    def f(_t, x):
        dx = np.zeros(4)
        plant.deriv(x, np.array([6.0]), np.zeros(1), plant.params, dx)
        return dx

    sol = solve_ivp(f, (0, 2.0), plant.x0, rtol=1e-10, atol=1e-10, dense_output=True, max_step=0.005)
    ref = np.degrees(sol.sol(t)[0])
    assert np.max(np.abs(y - ref)) < 2e-3  # deg; the damper's switch at xdot = 0 limits RK4's order
    assert 10.0 < y[-1] < 20.0  # 1 V above the centre lifts the arm by some 10-20 deg


def test_bad_payload_is_refused_in_one_line():
    r = subprocess.run(
        [sys.executable, "-m", "looplab", "simulate", "pam-arm", "--set", "plant.payload=-1", "--backend", "python"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2
    assert "payload=-1.0" in r.stderr and "Traceback" not in r.stderr
