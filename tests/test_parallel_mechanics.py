"""The shared parallel-mechanics layer (looplab.plants.parallel) against independent references:
scipy's rotations, Christoffel symbols of a finite-differenced inertia, energy gradients,
closed-form roots."""

import numpy as np
import pytest

from looplab.plants import parallel as pm

scipy_rot = pytest.importorskip("scipy.spatial.transform")


ANGLES = [(0.1, -0.4, 1.2), (-1.3, 0.7, -2.5), (0.0, 0.0, 0.0), (2.9, 1.4, 0.3)]


@pytest.mark.parametrize("phi,theta,psi", ANGLES)
def test_rot_zyx_matches_scipy_extrinsic_xyz(phi, theta, psi):
    # Rz(psi) Ry(theta) Rx(phi): rotations about the fixed axes x, then y, then z
    ref = scipy_rot.Rotation.from_euler("xyz", [phi, theta, psi]).as_matrix()
    assert np.allclose(pm.rot_zyx(phi, theta, psi), ref, atol=1e-14)
    assert np.allclose(pm.rot_zyx(phi, theta, psi), pm.rot_z(psi) @ pm.rot_y(theta) @ pm.rot_x(phi), atol=1e-14)


def test_rot_zyx_row_printed_in_chapter5():
    # Eq. 2's last row: (-s5, c5 s4, c5 c4)
    phi, theta, psi = 0.3, -0.5, 0.8
    R = pm.rot_zyx(phi, theta, psi)
    assert np.allclose(R[2], [-np.sin(theta), np.cos(theta) * np.sin(phi), np.cos(theta) * np.cos(phi)])


@pytest.mark.parametrize("phi,theta,psi", ANGLES)
def test_euler_rates_to_omega_from_rdot(phi, theta, psi):
    rates = np.array([0.7, -1.1, 0.4])
    a = np.array([phi, theta, psi])
    h = 1e-6
    Rdot = (pm.rot_zyx(*(a + h * rates)) - pm.rot_zyx(*(a - h * rates))) / (2 * h)
    Om = Rdot @ pm.rot_zyx(*a).T  # skew(omega), omega in the base frame
    omega = np.array([Om[2, 1], Om[0, 2], Om[1, 0]])
    assert np.allclose(Om, -Om.T, atol=1e-8)
    assert np.allclose(pm.euler_rates_to_omega_zyx(*a) @ rates, omega, atol=1e-8)


def test_euler_rates_map_singular_at_gimbal_lock():
    assert abs(np.linalg.det(pm.euler_rates_to_omega_zyx(0.2, np.pi / 2, 0.5))) < 1e-15
    assert abs(np.linalg.det(pm.euler_rates_to_omega_zyx(0.2, 0.3, 0.5))) > 0.9


# --- a leg system for project_dynamics: a 2-link arm whose joints are tied to task
# coordinates x by a nonlinear map q = g(x); the Lagrangian in x is then independent ---
M1, M2, L1, LC1, LC2, I1, I2, G = 1.3, 0.8, 0.5, 0.22, 0.18, 0.04, 0.02, 9.81


def arm_mcn(q, qd):
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    a = I1 + I2 + M1 * LC1**2 + M2 * (L1**2 + LC2**2 + 2 * L1 * LC2 * c2)
    b = I2 + M2 * (LC2**2 + L1 * LC2 * c2)
    d = I2 + M2 * LC2**2
    M = np.array([[a, b], [b, d]])
    h = M2 * L1 * LC2 * s2
    C = np.array([[-h * qd[1], -h * (qd[0] + qd[1])], [h * qd[0], 0.0]])
    N = np.array(
        [
            (M1 * LC1 + M2 * L1) * G * np.cos(q[0]) + M2 * LC2 * G * np.cos(q[0] + q[1]),
            M2 * LC2 * G * np.cos(q[0] + q[1]),
        ]
    )
    return M, C, N


def arm_potential(q):
    return (M1 * LC1 + M2 * L1) * G * np.sin(q[0]) + M2 * LC2 * G * np.sin(q[0] + q[1])


def g_map(x):
    return np.array([x[0] + 0.3 * np.sin(x[1]), x[1] - 0.2 * x[0] ** 2])


def W_of(x):
    return np.array([[1.0, 0.3 * np.cos(x[1])], [-0.4 * x[0], 1.0]])


def Wdot_of(x, xd):
    return np.array([[0.0, -0.3 * np.sin(x[1]) * xd[1]], [-0.4 * xd[0], 0.0]])


def task_mcn(x, xd):
    q, qd = g_map(x), W_of(x) @ xd
    Mb, Cb, Nb = arm_mcn(q, qd)
    return pm.project_dynamics(W_of(x), Wdot_of(x, xd), Mb, Cb, Nb)


@pytest.mark.parametrize("x,xd", [((0.3, -0.7), (1.2, -0.5)), ((-1.1, 0.4), (-0.3, 2.0))])
def test_project_dynamics_matches_christoffel_symbols(x, xd):
    x, xd = np.array(x), np.array(xd)
    M, C, N = task_mcn(x, xd)

    def M_of(z):
        return task_mcn(z, np.zeros(2))[0]

    dM = pm.finite_difference_jacobian(lambda z: M_of(z), x, 1e-6).reshape(2, 2, 2)  # [i,j,k]
    # Coriolis/centripetal vector from the Lagrangian: c_i = sum_jk (dM_ij/dx_k - dM_jk/dx_i / 2) xd_j xd_k
    c_ref = np.einsum("ijk,j,k->i", dM, xd, xd) - 0.5 * np.einsum("jki,j,k->i", dM, xd, xd)
    assert np.allclose(C @ xd, c_ref, rtol=1e-7, atol=1e-8)
    # gravity is the gradient of the potential
    grad = pm.finite_difference_jacobian(lambda z: np.array([arm_potential(g_map(z))]), x, 1e-6)
    assert np.allclose(N, grad.ravel(), rtol=1e-8, atol=1e-9)
    # inertia is the kinetic energy's Hessian in xdot
    qd = W_of(x) @ xd
    assert np.isclose(0.5 * xd @ M @ xd, 0.5 * qd @ arm_mcn(g_map(x), qd)[0] @ qd, rtol=1e-13)
    assert pm.is_spd(M)
    Mdot = np.einsum("ijk,k->ij", dM, xd)
    assert pm.skew_defect(Mdot, C) < 1e-7


def test_project_dynamics_wrong_shape_names_the_field():
    with pytest.raises(ValueError, match="M_bar"):
        pm.project_dynamics(np.eye(2), np.zeros((2, 2)), np.eye(3), np.zeros((2, 2)), np.zeros(2))


def test_newton_fk_quadratic_convergence():
    x, it, res = pm.newton_fk(
        lambda x: np.array([x[0] ** 2 - 2.0, x[1] ** 3 - 27.0]),
        lambda x: np.diag([2 * x[0], 3 * x[1] ** 2]),
        [1.0, 2.0],
    )
    assert np.allclose(x, [np.sqrt(2.0), 3.0], rtol=1e-14)
    assert res <= 1e-12 and it <= 8


def test_newton_fk_redundant_least_squares():
    # 3 residuals, 2 unknowns, consistent: (x, y) = (1, 2)
    x, _, res = pm.newton_fk(
        lambda x: np.array([x[0] + x[1] - 3, x[0] - x[1] + 1, x[0] ** 2 - 1]),
        lambda x: np.array([[1.0, 1.0], [1.0, -1.0], [2 * x[0], 0.0]]),
        [0.7, 1.5],
    )
    assert np.allclose(x, [1.0, 2.0]) and res < 1e-12


def test_newton_fk_raises_when_no_root():
    with pytest.raises(ValueError, match="did not converge"):
        pm.newton_fk(lambda x: x**2 + 1.0, lambda x: np.diag(2 * x), [0.5], max_iter=20)


def test_newton_fk_raises_on_singular_jacobian():
    with pytest.raises(ValueError, match="singular"):
        pm.newton_fk(lambda x: x**2 + 1.0, lambda x: np.diag(2 * x), [0.0])


def test_is_spd_cases():
    assert pm.is_spd(np.array([[2.0, 1.0], [1.0, 2.0]]))
    assert not pm.is_spd(np.array([[1.0, 2.0], [2.0, 1.0]]))  # eigenvalues 3 and -1
    assert not pm.is_spd(np.array([[2.0, 1.0], [0.0, 2.0]]))  # not symmetric
    assert not pm.is_spd(np.zeros((2, 2)))
    assert not pm.is_spd(np.ones(3))


def test_skew_defect_cases():
    S = np.array([[0.0, 1.5], [-1.5, 0.0]])
    C = np.array([[0.3, -0.2], [0.7, 1.1]])
    Mdot = C + C.T  # the Christoffel property makes Mdot - 2C skew
    assert pm.skew_defect(Mdot, C) < 1e-15
    assert pm.skew_defect(Mdot + S, C) < 1e-15
    assert np.isclose(pm.skew_defect(Mdot, C + np.diag([0.0, 0.25])), 1.0)


def test_finite_difference_jacobian_vs_analytic():
    def f(x):
        return np.array([np.sin(x[0]) * x[1], np.exp(x[1]), x[0] ** 3])

    x = np.array([0.4, -0.3])
    J = np.array([[np.cos(x[0]) * x[1], np.sin(x[0])], [0.0, np.exp(x[1])], [3 * x[0] ** 2, 0.0]])
    assert np.allclose(pm.finite_difference_jacobian(f, x, 1e-5), J, atol=1e-9)
    with pytest.raises(ValueError, match="h = "):
        pm.finite_difference_jacobian(f, x, 0.0)
