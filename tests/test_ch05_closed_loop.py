"""Chapter 5's closed loops: the multirate integration against the full one, and the steady
states of the controllers against the statics written out here (linear stiffness for force
legs; the valve-leakage balance of Eqs. 9-10 for the hydraulic legs)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from looplab.plants.stewart.control import PDGC, JointPID, JointPIDParams, PDGCParams
from looplab.plants.stewart.dynamics import Dynamics
from looplab.plants.stewart.hydraulics import HydraulicLegParams
from looplab.plants.stewart.params import StewartParams
from looplab.plants.stewart.simulate import gain_phase, simulate, sine_reference, step_reference

HP = HydraulicLegParams()
SP = StewartParams()


def _zero(t):
    return np.zeros(6)


def test_held_configuration_terms_match_rk4_on_the_full_dynamics():
    ref = step_reference(3, np.radians(2.0), t0=0.0)
    a = simulate(JointPID(), ref, 0.1, hydraulic=HP, substeps=1)
    b = simulate(JointPID(), ref, 0.1, hydraulic=HP, substeps=2, frozen=False)
    assert np.max(np.abs(a.q - b.q)) < 2e-6
    assert np.max(np.abs(a.q[:, 3])) > 1e-3  # it moved


def test_force_leg_pd_sags_by_the_linear_statics_and_pdgc_does_not():
    kp = 2e5
    pd = JointPID(JointPIDParams(kp=kp, ki=0.0, kd=5e4, u_limit=1e6))
    # start at home with the legs pushing nothing beyond kp e: the sag the statics predict
    r = simulate(pd, _zero, 1.0, hydraulic=None, substeps=1)
    dyn = Dynamics(SP)
    J = dyn.geo.jacobian(np.zeros(6))
    sag = np.linalg.solve(kp * J.T @ J, dyn.gravity(np.zeros(6)))  # kp J^T J dq = G*
    np.testing.assert_allclose(r.q[-1], sag, rtol=0.02, atol=1e-7)
    assert sag[2] < -0.02  # 2.8 cm: a large gravity error in heave
    g = PDGC(PDGCParams(kp=kp, kd=5e4, u_limit=1e6), model=dyn)
    r2 = simulate(g, _zero, 0.2, hydraulic=None, substeps=1)
    assert np.max(np.abs(r2.q[-1])) < 1e-9


def test_hydraulic_p_control_error_is_the_leakage_over_kq_kp_and_eq20_removes_it():
    kp = 40.0
    p_only = JointPID(JointPIDParams(kp=kp, ki=0.0))
    r = simulate(p_only, _zero, 0.6, hydraulic=HP, substeps=1)
    dyn = Dynamics(SP)
    pl = dyn.static_leg_forces(np.zeros(6)) / HP.area  # load pressure per leg
    # at rest: C_v x sqrt((ps - pL)/2) = C_te pL (Eqs. 9-10), e = x / kp
    x_hold = HP.C_te * pl / (HP.cv * np.sqrt((HP.ps - pl) / 2.0))
    np.testing.assert_allclose(r.l_des[-1] - r.l[-1], x_hold / kp, rtol=0.01)
    assert x_hold[0] / kp > 5e-4  # ~0.76 mm per leg
    g = PDGC(PDGCParams(kp=kp), model=dyn, hydraulic=HP)
    r2 = simulate(g, _zero, 0.3, hydraulic=HP, substeps=1)
    assert np.max(np.abs(r2.l_des[-1] - r2.l[-1])) < 0.01 * x_hold[0] / kp


def test_pdgc_uses_the_nominal_model_so_a_heavier_payload_leaves_a_small_error():
    g = PDGC(PDGCParams(), model=Dynamics(SP), hydraulic=HP)
    heavy = replace(SP, mass_scale=1.12)
    r = simulate(g, _zero, 0.6, plant=heavy, hydraulic=HP, substeps=1)
    e = r.l_des[-1] - r.l[-1]
    assert np.all(e > 0) and np.max(e) < 0.2 * 0.76e-3  # the 12 % the model does not know


def test_gain_phase_of_a_known_sinusoid():
    t = np.arange(0, 2, 1e-3)
    x = 0.5 * np.sin(2 * np.pi * 2 * t - 0.3) + 0.1
    a, ph = gain_phase(t, x, 2.0, 0.5)
    assert a == pytest.approx(0.5, rel=1e-10) and ph == pytest.approx(-0.3, abs=1e-10)
    ref = sine_reference(2, 0.01, 1.0)
    assert ref(0.25)[2] == pytest.approx(0.01)
