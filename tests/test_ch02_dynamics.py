"""Chapter 2's dynamics (Eqs. 24-28) against a sympy Lagrangian of one leg, the kinetic
energy of the links computed from their positions, and energy conservation."""

from dataclasses import replace

import numpy as np
import pytest

from looplab.plants import parallel as pm
from looplab.plants.rrr3 import dynamics as dyn
from looplab.plants.rrr3 import fast
from looplab.plants.rrr3 import kinematics as kin
from looplab.plants.rrr3.params import Rrr3Params

P = Rrr3Params()
A = kin.base_points(P.d)
C0 = kin.centre(P.d)


def sympy_leg():
    """M and the Christoffel C of one 2-link leg from its kinetic energy, written from the
    links' centre-of-mass positions (nothing of Eq. 24 used)."""
    sp = pytest.importorskip("sympy")
    m1, m2, a, r1, r2, I1, I2, Jr = sp.symbols("m1 m2 a r1 r2 I1 I2 Jr", positive=True)
    q = sp.symbols("q0 q1")
    qd = sp.symbols("qd0 qd1")
    th, al = q
    c1 = sp.Matrix([r1 * sp.cos(th), r1 * sp.sin(th)])
    c2 = sp.Matrix([a * sp.cos(th) + r2 * sp.cos(th + al), a * sp.sin(th) + r2 * sp.sin(th + al)])
    v1, v2 = c1.jacobian(q) * sp.Matrix(qd), c2.jacobian(q) * sp.Matrix(qd)
    Ts = (m1 * v1.dot(v1) + m2 * v2.dot(v2)) / 2 + (I1 + Jr) * qd[0] ** 2 / 2 + I2 * (qd[0] + qd[1]) ** 2 / 2
    M = sp.Matrix(2, 2, lambda i, j: sp.diff(Ts, qd[i], qd[j]))
    C = sp.zeros(2, 2)
    for k in range(2):
        for j in range(2):
            C[k, j] = sum(
                (sp.diff(M[k, j], q[i]) + sp.diff(M[k, i], q[j]) - sp.diff(M[i, j], q[k])) / 2 * qd[i] for i in range(2)
            )
    args = (q, qd, m1, m2, a, r1, r2, I1, I2, Jr)
    return sp.lambdify(args, M), sp.lambdify(args, C)


def test_leg_model_matches_sympy_lagrangian_and_fixes_c21():
    Mf, Cf = sympy_leg()
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = rng.uniform(-3, 3, 2)
        qd = rng.uniform(-2, 2, 2)
        args = ((q[0], q[1]), (qd[0], qd[1]), P.m1, P.m2, P.L, P.r1, P.r2, P.I1, P.I2, P.rotor_inertia * 3.6**2)
        M_ref, C_ref = np.array(Mf(*args), dtype=float), np.array(Cf(*args), dtype=float)
        M, C = dyn.leg_mc(q[0], q[1], qd[0], qd[1], P.lam, P.beta, P.gam)
        assert np.allclose(M, M_ref, rtol=1e-12, atol=1e-15)
        assert np.allclose(C, C_ref, rtol=1e-12, atol=1e-15)
        # the printed C_bar_21 = beta alphadot sin(alpha) is not the Lagrangian's
        printed = P.beta * qd[1] * np.sin(q[1])
        assert not np.isclose(printed, C_ref[1, 0], rtol=1e-3)


def test_printed_c21_breaks_the_skew_property():
    th, al, thd, ald = 0.4, -1.7, 0.9, -1.3
    _, C = dyn.leg_mc(th, al, thd, ald, P.lam, P.beta, P.gam)
    Mdot = np.array([[-2 * P.beta * np.sin(al) * ald, -P.beta * np.sin(al) * ald], [-P.beta * np.sin(al) * ald, 0.0]])
    assert pm.skew_defect(Mdot, C) < 1e-15
    Cp = C.copy()
    Cp[1, 0] = P.beta * ald * np.sin(al)
    assert pm.skew_defect(Mdot, Cp) > 1e-4


def kinetic_energy_from_links(X, V, p, h=1e-6):
    """Sum of the links' kinetic energies, velocities by central differences of positions."""

    def parts(z):
        th, al = kin.inverse(z, A, p.L, int(p.branch))
        e1 = np.column_stack((np.cos(th), np.sin(th)))
        e2 = np.column_stack((np.cos(th + al), np.sin(th + al)))
        return A + p.r1 * e1, A + p.L * e1 + p.r2 * e2, th, th + al

    c1p, c2p, thp, psp = parts(X + h * V)
    c1m, c2m, thm, psm = parts(X - h * V)
    v1, v2 = (c1p - c1m) / (2 * h), (c2p - c2m) / (2 * h)
    w1, w2 = (thp - thm) / (2 * h), (psp - psm) / (2 * h)
    jr = p.rotor_inertia * p.belt_ratio**2
    return (
        0.5 * (p.m1 * np.sum(v1**2) + p.m2 * np.sum(v2**2) + (p.I1 + jr) * np.sum(w1**2) + p.I2 * np.sum(w2**2))
        + 0.5 * p.end_mass * V @ V
    )


@pytest.mark.parametrize("branch", [0, 4, 5])
def test_task_inertia_is_the_links_kinetic_energy(branch):
    p = replace(P, branch=branch, end_mass=0.02)
    for X, V in [(C0 + np.array([0.01, -0.02]), [0.3, 0.1]), (C0 + np.array([-0.03, 0.025]), [-0.2, 0.5])]:
        V = np.array(V)
        M = dyn.mass_matrix(X, p)
        assert np.isclose(0.5 * V @ M @ V, kinetic_energy_from_links(X, V, p), rtol=1e-8)


@pytest.mark.parametrize("field", ["I1", "I2", "m1", "m2", "r1", "r2", "rotor_inertia", "L"])
def test_a_ten_percent_parameter_error_fails_the_energy_check(field):
    X, V = C0 + np.array([0.01, -0.02]), np.array([0.3, 0.1])
    wrong = replace(P, **{field: 1.1 * getattr(P, field)})
    M = dyn.mass_matrix(X, wrong)
    ke = kinetic_energy_from_links(X, V, P)
    assert abs(0.5 * V @ M @ V - ke) > 1e-3 * ke  # far above the 1e-8 the check uses


def free_trajectory(p, X0, V0, dt=5e-4, n=400):
    k = fast.packed(p)
    X, V = np.array(X0, float), np.array(V0, float)
    out = []
    f = lambda x, v: (v, np.array(fast.accel(x[0], x[1], v[0], v[1], 0.0, 0.0, 0.0, k)))  # noqa: E731
    for _ in range(n):
        out.append((X.copy(), V.copy()))
        k1 = f(X, V)
        k2 = f(X + dt / 2 * k1[0], V + dt / 2 * k1[1])
        k3 = f(X + dt / 2 * k2[0], V + dt / 2 * k2[1])
        k4 = f(X + dt * k3[0], V + dt * k3[1])
        X = X + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        V = V + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    return out


def test_m_spd_and_mdot_minus_2c_skew_along_a_trajectory():
    p = replace(P, viscous=0.0, n_bar=(0.0,) * 6)
    traj = free_trajectory(p, C0 + np.array([0.02, 0.0]), [0.1, 0.25])
    energies = []
    for X, V in traj[::20]:
        M, C, _, _ = dyn.task_dynamics(X, V, p)
        assert pm.is_spd(M)
        Md = dyn.mdot_fd(X, V, p)
        assert pm.skew_defect(Md, C) < 1e-6 * np.max(np.abs(Md) + np.abs(C))
        energies.append(0.5 * V @ M @ V)
    # the robot moved, and without torques or friction its kinetic energy is conserved
    assert np.linalg.norm(traj[-1][0] - traj[0][0]) > 0.02
    assert np.ptp(energies) < 1e-9 * energies[0]


def test_viscous_friction_dissipates_at_its_rate():
    # dE/dt = -visc |thetadot|^2 under zero commands (nbar zero)
    p = replace(P, viscous=0.01, n_bar=(0.0,) * 6)
    X, V = C0 + np.array([0.0, 0.01]), np.array([0.2, -0.1])
    M, _, _, S = dyn.task_dynamics(X, V, p)
    acc = dyn.accel(X, V, np.zeros(3), p)
    Md = dyn.mdot_fd(X, V, p)
    dE = V @ M @ acc + 0.5 * V @ Md @ V
    assert np.isclose(dE, -p.viscous * np.sum((S @ V) ** 2), rtol=1e-6)


def test_scalar_dynamics_equal_the_projected_ones():
    for b in range(8):
        p = replace(P, branch=b, end_mass=0.01 * b)
        X, V, tau = C0 + np.array([0.01, -0.02]), np.array([0.3, -0.2]), np.array([0.1, -0.2, 0.05])
        ref = dyn.accel(X, V, tau, p)
        assert np.allclose(fast.accel(*X, *V, *tau, fast.packed(p)), ref, rtol=1e-12, atol=1e-12)
