"""The general LTI plant: kernels, exact discretisation (Van Loan) and the engine run."""

import math

import control as ct
import numpy as np
import pytest
import scipy.linalg as sla
from scipy.integrate import quad_vec

from looplab.controllers.pid import PID, pid_step
from looplab.core.kernel import compiled, kernel
from looplab.engine.frame import F_R, F_RD, F_RDD, F_V, F_Y
from looplab.engine.lti import LTIPlant, discretize, lti_deriv, lti_output, period_quadratic, zoh_noise_covariance
from looplab.engine.mimo import simulate_system
from looplab.engine.references import steps
from looplab.engine.system import Run, SystemController, SystemPlant


@kernel
def general_lti_deriv(x, uc, w, p, dx):
    """The single-input LTI kernel behind the general engine's plant signature."""
    lti_deriv(x, uc[0], 0.0, w, p, dx)


@kernel
def general_lti_output(x, uc, p, y):
    y[0] = lti_output(x, p)


@kernel
def general_pid_step(s, p, frame, u):
    u[0] = pid_step(s, p, frame[F_Y, 0], frame[F_V, 0], frame[F_R, 0], frame[F_RD, 0], frame[F_RDD, 0])


def _random_plant(seed=0, n=3, nw=2):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n)) - 2.5 * np.eye(n)
    return A, rng.standard_normal(n), rng.standard_normal((n, nw)), rng.standard_normal(n)


@pytest.mark.parametrize("backend", ["python", "numba"])
def test_kernels_are_the_matrices(backend):
    A, b, G, c = _random_plant()
    p = LTIPlant(A, b, G, c).pack()
    deriv, output = (lti_deriv, lti_output) if backend == "python" else (compiled(lti_deriv), compiled(lti_output))
    x, w, u = np.array([0.3, -1.2, 2.0]), np.array([0.7, -0.4]), 1.7
    dx = np.zeros(3)
    deriv(x, u, 0.0, w, p, dx)
    np.testing.assert_allclose(dx, A @ x + b * u + G @ w, rtol=1e-14)
    assert output(x, p) == pytest.approx(c @ x, rel=1e-14)
    # fewer engine channels than model channels: the missing ones are zero
    deriv(x, u, 0.0, w[:1], p, dx)
    np.testing.assert_allclose(dx, A @ x + b * u + G[:, 0] * w[0], rtol=1e-14)


def test_discretize_matches_python_control_and_quadrature():
    A, b, G, c = _random_plant(1)
    h = 0.37
    F, g, W = discretize(A, b, G, h)
    d = ct.c2d(ct.ss(A, b.reshape(-1, 1), c.reshape(1, -1), 0), h, method="zoh")
    np.testing.assert_allclose(F, d.A, atol=1e-12)
    np.testing.assert_allclose(g, d.B.ravel(), atol=1e-12)
    Wq = quad_vec(lambda s: sla.expm(A * s) @ G @ G.T @ sla.expm(A.T * s), 0, h, epsabs=1e-13)[0]
    np.testing.assert_allclose(W, Wq, atol=1e-11)


def test_period_quadratic_matches_quadrature():
    A, b, G, c = _random_plant(2)
    h = 0.5
    M = np.outer(c, c)
    Q, qw = period_quadratic(A, b, G, M, h)

    def integrand(t):
        F, g, _ = discretize(A, b, G, t) if t > 0 else (np.eye(3), np.zeros(3), None)
        P = np.column_stack([F, g])
        return P.T @ M @ P

    np.testing.assert_allclose(Q, quad_vec(integrand, 0, h, epsabs=1e-12)[0] / h, atol=1e-10)
    IW = quad_vec(lambda t: discretize(A, b, G, t)[2] if t > 0 else np.zeros((3, 3)), 0, h, epsabs=1e-12)[0]
    assert qw == pytest.approx(np.trace(M @ IW) / h, rel=1e-9)


def test_held_white_noise_covariance_closed_form():
    # scalar dx = -a x + xi: one held sample of variance 1/h over the period gives
    # Gamma^2/h with Gamma = (1 - e^{-ah})/a; the exact value is (1 - e^{-2ah})/(2a)
    a, h = 3.0, 0.4
    A, G = np.array([[-a]]), np.array([[1.0]])
    gam = (1 - math.exp(-a * h)) / a
    assert zoh_noise_covariance(A, G, h, 1)[0, 0] == pytest.approx(gam**2 / h, rel=1e-12)
    exact = (1 - math.exp(-2 * a * h)) / (2 * a)
    assert discretize(A, [0.0], G, h)[2][0, 0] == pytest.approx(exact, rel=1e-12)
    # finer holds converge to the exact covariance, error O(dt^2)
    e1 = abs(zoh_noise_covariance(A, G, h, 10)[0, 0] - exact)
    e2 = abs(zoh_noise_covariance(A, G, h, 20)[0, 0] - exact)
    assert 3.5 < e1 / e2 < 4.5


@pytest.mark.parametrize("backend", ["python", "numba"])
def test_engine_runs_lti_plant_like_the_exact_sampled_loop(backend):
    # a P controller on a unit step through looplab's engine against the exact
    # ZOH recursion x+ = F x + g kp (1 - c'x) (python-control's c2d)
    A, b, G, c = _random_plant(3)
    h, kp, n = 0.1, 0.8, 60
    lti = LTIPlant(A, b, G, c)
    plant = SystemPlant(
        general_lti_deriv,
        general_lti_output,
        lti.pack(),
        np.zeros(3),
        states=("x0", "x1", "x2"),
        inputs=("u",),
        outputs=("y",),
        disturbances=("w0", "w1"),
    )
    pid = PID(kp=kp, Ts=h)
    ctrl = SystemController(general_pid_step, pid.pack(), pid.initial_state(), h)
    res = simulate_system(
        plant, ctrl, steps(plant.outputs, {"y": 1.0}), Run(duration=n * h, substeps=20), backend=backend
    )
    d = ct.c2d(ct.ss(A, b.reshape(-1, 1), c.reshape(1, -1), 0), h)
    x = np.zeros(3)
    ys = []
    for _ in range(n):
        y = c @ x
        ys.append(y)
        x = d.A @ x + d.B.ravel() * kp * (1 - y)
    np.testing.assert_allclose(res["y"], ys, atol=1e-8)


def test_bad_shapes_name_the_field():
    A, b, G, c = _random_plant()
    with pytest.raises(ValueError, match="b: need 3"):
        LTIPlant(A, b[:2], G, c)
    with pytest.raises(ValueError, match="A: must be square"):
        LTIPlant(np.ones((2, 3)), b, G, c)
    with pytest.raises(ValueError, match="A: entries must be finite"):
        LTIPlant(A * np.nan, b, G, c)
    with pytest.raises(ValueError, match="h=0"):
        discretize(A, b, G, 0)
