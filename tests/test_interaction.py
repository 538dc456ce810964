"""analysis.interaction: RGA, dynamic RGA, singular values, S and T against analytic
values, python-control, and the chapter-1 printed numbers."""

from __future__ import annotations

import control
import numpy as np
import pytest

from looplab.analysis.interaction import (
    dynamic_rga,
    loop_sensitivities,
    pi_controller,
    rga,
    rga_steady_state,
    singular_values,
    steady_state_gain,
)

# chapter 1 Table 3, M1 "K_i" for the dry and rain models (the printed matrices are G(0)^-1)
KI_DRY = np.array([[59.14, 26.06, -40.77], [-37.30, 124.33, -65.83], [-9.23, -23.39, 28.20]])
KI_RAIN = np.array([[75.294, 13.37, -41.365], [-18.162, 80.695, -39.243], [-20.946, -19.925, 38.292]])
EQ11 = np.array([[1.508, -0.104, -0.401], [0.560, 2.076, -1.640], [-1.068, -0.974, 3.041]])
EQ12 = np.array([[1.588, -0.052, -0.540], [0.185, 1.492, -0.675], [-0.777, -0.439, 2.217]])


def test_rga_of_a_2x2_is_the_textbook_formula_and_sums_to_one():
    G = np.array([[12.8, -18.9], [6.6, -19.4]])  # Wood-Berry gains
    lam11 = 1.0 / (1.0 - G[0, 1] * G[1, 0] / (G[0, 0] * G[1, 1]))
    L = rga(G)
    assert L[0, 0] == pytest.approx(lam11, rel=1e-12)
    assert L[0, 0] == pytest.approx(2.0094, abs=1e-4)  # the published Wood-Berry value
    np.testing.assert_allclose(L.sum(axis=0), 1.0, atol=1e-12)
    np.testing.assert_allclose(L.sum(axis=1), 1.0, atol=1e-12)


def test_rga_is_scaling_invariant_and_rejects_singular():
    rng = np.random.default_rng(3)
    G = rng.normal(size=(3, 3))
    D1, D2 = np.diag(rng.uniform(0.1, 10, 3)), np.diag(rng.uniform(0.1, 10, 3))
    np.testing.assert_allclose(rga(D1 @ G @ D2), rga(G), atol=1e-10)
    with pytest.raises(ValueError, match="singular"):
        rga(np.array([[1.0, 2.0], [2.0, 4.0]]))
    with pytest.raises(ValueError, match="square"):
        rga(np.ones((2, 3)))


@pytest.mark.parametrize("ki,printed", [(KI_DRY, EQ11), (KI_RAIN, EQ12)])
def test_printed_ki_is_g0_inverse_its_rga_is_eq11_12(ki, printed):
    # RGA(G(0)) with G(0) = inv(K_i): the chapter's Eqs. 11-12 to its 3-decimal rounding of K_i
    L = rga(np.linalg.inv(ki))
    np.testing.assert_allclose(L, printed, atol=5e-3)
    # read as eps * G(0)^-1 instead, any eps gives the same RGA: the test is of the matrix
    np.testing.assert_allclose(rga(np.linalg.inv(195.0 * ki)), L, atol=1e-12)


def test_steady_state_gain_and_dynamic_rga_of_a_state_space():
    A = np.array([[-1.0, 0.2], [0.0, -3.0]])
    B = np.array([[1.0, 0.5], [0.3, 2.0]])
    C = np.eye(2)
    sys = control.ss(A, B, C, np.zeros((2, 2)))
    np.testing.assert_allclose(steady_state_gain(sys), -C @ np.linalg.inv(A) @ B, rtol=1e-12)
    w = np.array([0.0, 1e-6, 1.0, 100.0])
    D = dynamic_rga(sys, w)
    np.testing.assert_allclose(D[0].real, rga_steady_state(sys), atol=1e-10)
    np.testing.assert_allclose(D[1].real, rga_steady_state(sys), atol=1e-5)
    G1 = C @ np.linalg.inv(1j * np.eye(2) - A) @ B
    np.testing.assert_allclose(D[2], G1 * np.linalg.inv(G1).T, atol=1e-12)
    np.testing.assert_allclose(D.sum(axis=2), 1.0, atol=1e-10)


def test_singular_values_match_python_control():
    sys = control.ss(
        np.array([[-1.0, 0, 0], [0, -2.0, 0], [0, 0, -5.0]]),
        np.array([[1.0, 0], [0, 1.0], [1.0, 1.0]]),
        np.array([[1.0, 0, 1.0], [0, 2.0, 0.5]]),
        0,
    )
    w = np.logspace(-2, 2, 9)
    ref = np.asarray(control.singular_values_response(sys, w).magnitude)[:, 0, :].T
    np.testing.assert_allclose(singular_values(sys, w), ref, rtol=1e-10)


def test_sensitivity_plus_complementary_is_identity_and_matches_feedback():
    G = control.ss(np.array([[-1.0, 0], [0, -2.0]]), np.eye(2), np.array([[1.0, 0.3], [0.2, 1.0]]), 0)
    K = pi_controller(np.diag([2.0, 1.0]), np.diag([1.0, 0.5]))
    w = np.logspace(-2, 2, 7)
    out = loop_sensitivities(G, K, w)
    np.testing.assert_allclose(out["S"] + out["T"], np.broadcast_to(np.eye(2), out["S"].shape), atol=1e-12)
    Tcl = control.feedback(G * K, np.eye(2))
    ref = np.moveaxis(np.asarray(control.frequency_response(Tcl, w, squeeze=False).complex), -1, 0)
    np.testing.assert_allclose(out["T"], ref, atol=1e-10)
    # integral action: |S| -> 0 at low frequency
    assert out["sigma_max_S"][0] < 0.05


def test_frequency_response_keeps_the_callers_order_of_frequencies():
    """python-control sorts the frequencies it is given; the response comes back in the
    order asked (a repeated frequency too), equal to evaluating G(jw) directly."""
    import control

    from looplab.analysis.interaction import frequency_response

    G = control.tf([[[1], [2]], [[3], [1, 1]]], [[[1, 1], [2, 1]], [[1, 3], [1, 2]]])
    w = np.array([10.0, 0.1, 1.0, 0.1])
    np.testing.assert_allclose(frequency_response(G, w), np.stack([G(1j * x) for x in w]), rtol=1e-12)
