"""Chapter 5's 13-body dynamics (Eq. 8, Appendices A-B) against independent references:

- the statics of the digest (leg force at home = m_p g l0 / (6 h), Table 1's numbers typed here);
- the kinetic energy of the 13 bodies written here from their *positions* alone (central
  differences of the tubes' and rods' centres of mass and of the platform's rotation), which
  gives ``M`` by polarisation;
- Pinocchio (``pin``): the platform as a free flyer and each leg as a universal joint plus a
  prismatic joint, its tree mass matrix and gravity mapped through the loop's velocities;
- the energy balance along simulated trajectories, ``M`` SPD and ``Mdot - 2C`` skew there.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from looplab.plants.parallel import is_spd, rot_zyx, skew_defect
from looplab.plants.stewart.dynamics import Dynamics
from looplab.plants.stewart.kinematics import Geometry, rates_from_twist
from looplab.plants.stewart.params import StewartParams

P = StewartParams()
DYN = Dynamics(P)
POSE = np.array([0.05, -0.03, 0.1, 0.1, -0.08, 0.2])
TWIST = np.array([0.1, 0.2, -0.1, 0.3, -0.2, 0.4])


def test_home_leg_force_is_the_digests_statics_with_table1_typed():
    massless = Dynamics(replace(P, leg_density=0.0))
    F = massless.static_leg_forces(np.zeros(6))
    # m_p g l0 / (6 h): Table 1 (2940 kg, 1.830 m) and the digest's h = 1.6388 m
    np.testing.assert_allclose(F, 2940.0 * 9.81 * 1.830 / (6 * 1.6388), rtol=5e-5)


@pytest.mark.parametrize("field", ["m_p", "l0", "R_d"])
def test_a_10_percent_error_in_mass_or_geometry_fails_the_statics(field):
    p = replace(P, leg_density=0.0, **{field: getattr(P, field) * 1.1})
    F = Dynamics(p).static_leg_forces(np.zeros(6))
    assert abs(F[0] / (2940.0 * 9.81 * 1.830 / (6 * 1.6388)) - 1) > 5e-3


def test_leg_masses_are_the_sources_notes_scaled_mathworks_legs():
    # ../shared/notes/book-ch02-03-05-08-10-11-sources.md: "the cylinder is 53.4 kg and the rod 30.1 kg"
    assert P.m_t == pytest.approx(53.4, abs=0.05)
    assert P.m_u == pytest.approx(30.1, abs=0.05)


def test_platform_mass_matrix_is_appendix_a_with_table1_typed():
    q = np.array([0.0, 0.0, 0.0, 0.3, -0.2, 0.5])
    R = Rotation.from_euler("ZYX", q[[5, 4, 3]]).as_matrix()
    M = DYN.platform_mass_matrix(q)
    np.testing.assert_allclose(M[:3, :3], 2940.0 * np.eye(3), rtol=1e-15)
    np.testing.assert_allclose(M[3:, 3:], R @ np.diag([217.37, 217.37, 266.75]) @ R.T, rtol=1e-12, atol=1e-12)
    bad = Dynamics(replace(P, I_xx=1.1 * 217.37)).platform_mass_matrix(q)
    assert np.max(np.abs(bad[3:, 3:] - M[3:, 3:])) > 10.0


def _kinetic_energy_from_positions(p, q, qdot, h=1e-6):
    """The 13 bodies' kinetic energy with every velocity a central difference of a position
    (or of the platform's rotation matrix, or of a leg's direction): nothing of the model's
    Jacobians. Pose rates ``qdot`` (Euler rates)."""
    geo = Geometry(p)

    def bodies(t):
        x = q + t * qdot
        R = rot_zyx(x[3], x[4], x[5])
        L = (R @ geo.A.T).T + x[:3] - geo.B
        lengths = np.linalg.norm(L, axis=1)
        n = L / lengths[:, None]
        tube = geo.B + p.e_t * n
        rod = geo.B + (lengths - p.e_u)[:, None] * n
        return x[:3], R, n, tube, rod

    cp, Rp, n_p, tp, rp = bodies(h)
    cm, Rm, n_m, tm, rm = bodies(-h)
    _c0, R0, n0, _, _ = bodies(0.0)
    v = (cp - cm) / (2 * h)
    Wsk = (Rp - Rm) / (2 * h) @ R0.T
    w = np.array([Wsk[2, 1], Wsk[0, 2], Wsk[1, 0]])
    ndot = (n_p - n_m) / (2 * h)
    w_leg = np.cross(n0, ndot)
    T = 0.5 * p.mass * v @ v + 0.5 * w @ (R0 @ np.diag(p.inertia) @ R0.T) @ w
    T += 0.5 * p.m_t * np.sum(((tp - tm) / (2 * h)) ** 2)
    T += 0.5 * p.m_u * np.sum(((rp - rm) / (2 * h)) ** 2)
    T += 0.5 * (p.I_t + p.I_u) * np.sum(w_leg**2)
    return T


def _mass_by_polarisation(p, q):
    e = np.eye(6)
    Mq = np.zeros((6, 6))
    for i in range(6):
        Mq[i, i] = 2 * _kinetic_energy_from_positions(p, q, e[i])
    for i in range(6):
        for j in range(i + 1, 6):
            Tij = _kinetic_energy_from_positions(p, q, e[i] + e[j])
            Mq[i, j] = Mq[j, i] = Tij - 0.5 * (Mq[i, i] + Mq[j, j])
    return Mq


def _in_pose_rates(dyn, q):
    """``M`` in the pose rates: ``T^T M* T``, ``T = blockdiag(I, E)``."""
    from looplab.plants.parallel import euler_rates_to_omega_zyx

    Tm = np.eye(6)
    Tm[3:, 3:] = euler_rates_to_omega_zyx(q[3], q[4], q[5])
    return Tm.T @ dyn.mass_matrix(q) @ Tm


@pytest.mark.parametrize("q", [np.zeros(6), POSE, np.array([-0.1, 0.1, -0.1, -0.12, 0.15, -0.3])])
def test_mass_matrix_equals_the_energy_of_the_bodies_positions(q):
    Mq = _mass_by_polarisation(P, q)
    np.testing.assert_allclose(_in_pose_rates(DYN, q), Mq, rtol=1e-6, atol=1e-5 * np.max(np.abs(Mq)))


def test_a_10_percent_error_in_a_leg_inertia_is_seen_by_the_energy_reference():
    bad = Dynamics(replace(P, tube_r_out=1.1 * P.tube_r_out))  # the tube's mass and inertia
    Mq = _mass_by_polarisation(P, POSE)
    assert np.max(np.abs(_in_pose_rates(bad, POSE) - Mq)) > 1.0


def _pinocchio_model(p, pin):
    """Free-flyer platform; per leg a universal joint (x then y) at the lower joint with the
    tube, then a prismatic joint along the leg with the rod."""
    geo = Geometry(p)
    model = pin.Model()
    model.gravity.linear = np.array([0.0, 0.0, -p.g])
    ff = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "platform")
    model.appendBodyToJoint(ff, pin.Inertia(p.mass, np.zeros(3), np.diag(p.inertia)), pin.SE3.Identity())
    # no inertia about the leg's own axis: the chapter ignores the legs' spin (a universal
    # joint turns the leg about its axis at alpha_dot sin(beta); with the tube's own spin
    # inertia, 0.09 kg m^2, the two differ by ~1e-5 relative)
    It = np.diag([p.I_t, p.I_t, 0.0])
    Iu = np.diag([p.I_u, p.I_u, 0.0])
    for i in range(6):
        jx = model.addJoint(0, pin.JointModelRX(), pin.SE3(np.eye(3), geo.B[i]), f"ux{i}")
        jy = model.addJoint(jx, pin.JointModelRY(), pin.SE3.Identity(), f"uy{i}")
        model.appendBodyToJoint(jy, pin.Inertia(p.m_t, np.array([0, 0, p.e_t]), It), pin.SE3.Identity())
        jz = model.addJoint(jy, pin.JointModelPZ(), pin.SE3.Identity(), f"pz{i}")
        model.appendBodyToJoint(jz, pin.Inertia(p.m_u, np.array([0, 0, -p.e_u]), Iu), pin.SE3.Identity())
    return model, geo


def _pinocchio_configuration(geo, q):
    R = rot_zyx(q[3], q[4], q[5])
    quat = Rotation.from_matrix(R).as_quat()  # x, y, z, w: pinocchio's order
    L, _ = geo.legs(q)
    lengths = np.linalg.norm(L, axis=1)
    n = L / lengths[:, None]
    legs = []
    for i in range(6):
        beta = np.arcsin(n[i, 0])
        alpha = np.arctan2(-n[i, 1], n[i, 2])
        legs += [alpha, beta, lengths[i]]
    return np.concatenate([q[:3], quat, legs]), R


def test_mass_matrix_and_gravity_against_pinocchio():
    pin = pytest.importorskip("pinocchio")
    model, geo = _pinocchio_model(P, pin)
    data = model.createData()
    for q in (np.zeros(6), POSE):
        x, R = _pinocchio_configuration(geo, q)
        Mt = pin.crba(model, data, x)
        Mt = np.triu(Mt) + np.triu(Mt, 1).T
        g_tree = pin.computeGeneralizedGravity(model, data, x)
        # the tree's velocity per unit twist: free flyer in the local frame, leg joints by
        # central differences of their coordinates along the motion
        W = np.zeros((model.nv, 6))
        h = 1e-6
        for j in range(6):
            nu = np.eye(6)[j]
            W[:3, j] = R.T @ nu[:3]
            W[3:6, j] = R.T @ nu[3:]
            qd = rates_from_twist(q, nu)
            xp, _ = _pinocchio_configuration(geo, q + h * qd)
            xm, _ = _pinocchio_configuration(geo, q - h * qd)
            W[6:, j] = (xp[7:] - xm[7:]) / (2 * h)
        M_ref = W.T @ Mt @ W
        np.testing.assert_allclose(DYN.mass_matrix(q), M_ref, rtol=1e-7, atol=1e-6 * np.max(np.abs(M_ref)))
        # pinocchio's g is the force that holds the tree (dU/dq); ours is gravity's force
        np.testing.assert_allclose(DYN.gravity(q), -W.T @ g_tree, rtol=1e-7, atol=1e-5)


def _simulate_free(dyn, q, nu, steps, dt, force=None):
    """RK4 with leg forces ``force(q, nu)`` (None: none)."""

    def f(x):
        qq, vv = x[:6], x[6:]
        F = np.zeros(6) if force is None else force(qq, vv)
        return np.concatenate([rates_from_twist(qq, vv), dyn.accel(qq, vv, F)])

    x = np.concatenate([q, nu])
    out = [x]
    for _ in range(steps):
        k1 = f(x)
        k2 = f(x + dt / 2 * k1)
        k3 = f(x + dt / 2 * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(x)
    return np.array(out)


def test_energy_is_conserved_in_free_motion_under_gravity():
    traj = _simulate_free(DYN, POSE, TWIST, 150, 1e-3)
    E = np.array([sum(DYN.energy(x[:6], x[6:])) for x in traj[::30]])
    T0 = DYN.energy(POSE, TWIST)[0]
    assert np.max(np.abs(E - E[0])) < 1e-7 * max(T0, 1.0)
    # and it is not trivially constant: the platform fell
    assert traj[-1, 2] < POSE[2] - 1e-3


def test_leg_forces_do_the_work_the_energy_gains():
    """d(T + U)/dt = F . ldot: a spring-damper pushed leg set (work integrated by the trapezoid)."""
    hold = DYN.static_leg_forces(np.zeros(6))

    def force(q, nu):
        return hold - 2e5 * (DYN.geo.lengths(q) - P.l0) - 2e3 * (DYN.geo.jacobian(q) @ nu)

    dt = 1e-3
    traj = _simulate_free(DYN, POSE, TWIST, 120, dt, force)
    E = np.array([sum(DYN.energy(x[:6], x[6:])) for x in traj])
    power = np.array([force(x[:6], x[6:]) @ (DYN.geo.jacobian(x[:6]) @ x[6:]) for x in traj])
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * dt)])
    scale = np.max(np.abs(work))
    assert scale > 100.0  # the forces did real work
    assert np.max(np.abs(E - E[0] - work)) < 2e-3 * scale  # trapezoid's O(dt^2)


def test_mass_spd_and_mdot_minus_2c_skew_along_a_trajectory():
    traj = _simulate_free(DYN, POSE, TWIST, 60, 2e-3)
    for x in traj[::15]:
        q, nu = x[:6], x[6:]
        M = DYN.mass_matrix(q)
        assert is_spd(M)
        C = DYN.coriolis_matrix(q, nu)
        np.testing.assert_allclose(C @ nu, DYN.bias(q, nu), atol=1e-6 * max(1.0, np.max(np.abs(DYN.bias(q, nu)))))
        eps = 1e-6
        qd = rates_from_twist(q, nu)
        Mdot = (DYN.mass_matrix(q + eps * qd) - DYN.mass_matrix(q - eps * qd)) / (2 * eps)
        assert skew_defect(Mdot, C) < 1e-6 * np.max(np.abs(Mdot))
        # a wrong C (the platform's omega x I_L read as I_L Omega) breaks it
        bad = C.copy()
        bad[3:, 3:] = DYN.inertia_L(q) @ np.array([[0, -nu[5], nu[4]], [nu[5], 0, -nu[3]], [-nu[4], nu[3], 0]])
        assert skew_defect(Mdot, bad) > 1e-3 * np.max(np.abs(Mdot))
