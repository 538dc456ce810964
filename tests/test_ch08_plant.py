"""The flexible-arm plant (model.py) and the MPID (mpid.py): energy, the Eq. 15 states, Eq. 10."""

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp, trapezoid

from looplab import registry as R
from looplab.engine.frame import F_R, F_RD, F_V, F_Y, N_FRAME
from looplab.plants.flexible_arm.model import P, arm_deriv, flexible_arm_plant, pack
from looplab.plants.flexible_arm.mpid import MPIDParams, mpid_controller


def _energy(x, M, K, n):
    nn = n + 1
    q, v = x[:nn], x[nn : 2 * nn]
    return 0.5 * v @ M @ v + 0.5 * q @ K @ q


def test_energy_is_conserved_with_no_damping_and_no_control():
    # the kernel integrated by scipy's DOP853 to 1e-12: u = 0, no modal damping, no back EMF
    prm = R.plant("flexible-arm").params(zeta=0.0, modes=3)
    m = prm.galerkin()
    p = pack(prm, m)
    p[P.kw] = 0.0
    n = 3
    x0 = np.zeros(2 * (n + 1) + 2)
    x0[1:4] = [0.02, -0.003, 0.001]
    x0[n + 1] = 0.3
    x0[2 * (n + 1)] = 1.0
    uc, w = np.zeros(1), np.zeros(1)

    def f(t, x):
        dx = np.zeros_like(x)
        arm_deriv(x, uc, w, p, dx)
        return dx

    sol = solve_ivp(f, (0, 0.6), x0, method="DOP853", rtol=1e-12, atol=1e-14, t_eval=np.linspace(0, 0.6, 31))
    e = np.array([_energy(sol.y[:, k], m.M, m.K, n) for k in range(sol.y.shape[1])])
    assert np.max(np.abs(e / e[0] - 1)) < 1e-9
    # and momentum about the hub is conserved too (no torque): the first row of M v
    h = np.array([m.M[0] @ sol.y[n + 1 : 2 * (n + 1), k] for k in range(sol.y.shape[1])])
    assert np.max(np.abs(h - h[0])) < 1e-9 * abs(h[0])


def test_energy_after_a_tip_push_is_conserved_in_the_engine():
    # the engine's RK4 (interpreted): a tip force for 50 ms, then free; no damping, the motor
    # decoupled (R_m huge: no torque per volt and no back EMF), the gains zero
    pm = R.plant("flexible-arm")
    cm = R.controller("mpid", pm)
    prm = pm.params(zeta=0.0, R_m=1e15, modes=3)
    sc = replace(pm.scenario(), duration=0.4, disturbances=((0.0, 0.05, 1.0, "F_tip"),))
    r = pm.simulate(prm, cm, MPIDParams(kp=0.0, kd=0.0, kvc=0.0), sc, backend="python")
    m = prm.galerkin()
    names = flexible_arm_plant(prm).states
    X = np.vstack([np.asarray(r.signals[s]) for s in names])
    t = np.asarray(r.time)
    free = t > 0.06
    e = np.array([_energy(X[:, k], m.M, m.K, 3) for k in np.nonzero(free)[0]])
    assert e[0] > 1e-4  # the push did work
    assert np.max(np.abs(e / e[0] - 1)) < 1e-6


def test_the_criterion_states_are_eq_15_over_t_s():
    # C = int_0^t_s delta^2 e^t dt: against the trapezoid rule on the recorded tip deflection,
    # and frozen after t_s
    pm = R.plant("flexible-arm")
    cm = R.controller("mpid", pm)
    prm = pm.params(t_s=0.5, modes=2)
    r = pm.simulate(prm, cm, MPIDParams(), replace(pm.scenario(), duration=0.8), backend="python")
    t = np.asarray(r.time)
    d = np.asarray(r.signals["delta_tip"])
    k = t <= 0.5 + 1e-12
    ref = trapezoid(d[k] ** 2 * np.exp(t[k]), t[k])
    c = np.asarray(r.signals["criterion"])
    assert ref > 0
    assert abs(c[np.argmin(abs(t - 0.5))] / ref - 1) < 2e-3
    assert abs(r.final_state["criterion"] / ref - 1) < 2e-3
    assert np.allclose(c[t > 0.52], c[-1], rtol=1e-12)
    ez = np.asarray(r.signals["exp_t"])
    before = t < 0.5 - 0.001  # frozen within the inner step that crosses e^t_s
    assert np.allclose(ez[before], np.exp(t[before]), rtol=1e-9)


@pytest.mark.parametrize("sign", ["sign", "tanh"])
def test_mpid_is_eq_10(sign):
    plant = flexible_arm_plant()
    L = 1.0
    prm = MPIDParams(kp=600.0, kd=400.0, kvc=17600.0, sign=sign, eps=0.01)
    c = mpid_controller(prm, plant, 0.001)
    s = c.state0.copy()
    fr = np.zeros((N_FRAME, 3))
    u = np.zeros(1)
    integ = 0.0
    for k, (th, om, g) in enumerate([(0.0, 0.0, 0.0), (0.01, 0.5, 0.004), (0.05, 0.8, -0.01), (0.3, -0.2, 0.02)]):
        fr[F_Y, 0], fr[F_V, 0], fr[F_R, 0], fr[F_RD, 0] = th, om, math.radians(24), 0.0
        fr[F_Y, 1] = g
        c.step(s, c.params, fr, u)
        integ += 0.001 * g
        e = L * (math.radians(24) - th)
        ed = -L * om
        sg = math.tanh(ed / 0.01) if sign == "tanh" else float(np.sign(ed))
        want = 600 * e + 400 * ed + 17600 * g * sg * integ
        assert u[0] == pytest.approx(want, rel=1e-12, abs=1e-12), k


def test_the_torque_per_volt_is_the_adopted_motor():
    # T = K_g K_m (k_a u - K_g K_m theta') / R_m (ASEN 2003: 48.4, 0.0107, 3.29 ohm)
    p = R.plant("flexible-arm").params()
    assert p.torque_per_volt == pytest.approx(48.4 * 0.0107 * p.k_a / 3.29, rel=1e-12)
    assert p.emf_damping == pytest.approx((48.4 * 0.0107) ** 2 / 3.29, rel=1e-12)
    # thickness from EI and rho with aluminium: 3.3 mm
    assert p.thickness == pytest.approx(math.sqrt(12 * 5.41 * 2700 / (69e9 * 0.2332)), rel=1e-12)


def test_every_parameter_is_tagged():
    from dataclasses import fields

    from looplab.plants.flexible_arm import TAGS, FlexibleArmParams

    assert {f.name for f in fields(FlexibleArmParams)} == set(TAGS)
    assert set(TAGS.values()) <= {"text", "derived", "adopted", "assumed"}


def test_bad_settings_are_refused_in_one_line():
    pm = R.plant("flexible-arm")
    with pytest.raises(ValueError, match="modes"):
        pm.params(modes=0)
    with pytest.raises(ValueError, match="modes"):
        pm.params(modes=2.5)
    with pytest.raises(ValueError, match="signal"):
        MPIDParams(signal="shear")
    with pytest.raises(ValueError, match="kd"):
        MPIDParams(kd=-1.0)
