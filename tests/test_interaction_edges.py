"""analysis.interaction's refusals and the parts test_interaction leaves out, against numpy's
closed forms: the 2 x 2 RGA ``lambda_11 = 1/(1 - g12 g21/(g11 g22))`` at a complex G(jw), a
constant controller's S and T, the PI controller's ``Kp + Ki/s`` and the smallest singular value."""

from __future__ import annotations

import control
import numpy as np
import pytest

from looplab.analysis import interaction as I


def _wood_berry_rational():
    s = control.tf("s")
    return control.tf([[[12.8], [-18.9]], [[6.6], [-19.4]]], [[[16.7, 1], [21.0, 1]], [[10.9, 1], [14.4, 1]]]), s


@pytest.mark.parametrize(
    "G", [np.ones(3), np.ones((2, 3)), np.ones((0, 0)), np.array([[1.0, np.nan], [0.0, 1.0]]), np.ones((2, 2, 2))]
)
def test_rga_refuses_what_is_not_a_square_finite_matrix(G):
    with pytest.raises(ValueError, match="rga"):
        I.rga(G)


def test_a_tall_or_wide_regular_matrix_is_refused_as_not_square():
    for G in (np.array([[1.0, 0.0], [0.0, 2.0], [1.0, 1.0]]), np.array([[1.0, 0.0, 1.0], [0.0, 2.0, 1.0]])):
        with pytest.raises(ValueError, match="square"):
            I.rga(G)


def test_rga_refuses_a_singular_matrix_and_takes_a_1x1_and_an_ill_conditioned_one():
    with pytest.raises(ValueError, match="singular"):
        I.rga(np.array([[1.0, 2.0], [2.0, 4.0]]))
    with pytest.raises(ValueError, match="singular"):
        I.rga(np.array([[1.0, 1.0], [1.0, 1.0 + 1e-15]]))  # cond ~ 4e15 > 1e14
    assert I.rga(np.array([[-3.0]])) == pytest.approx(np.array([[1.0]]))
    L = I.rga(np.array([[1.0, 1.0], [1.0, 1.0 + 1e-12]]))  # cond ~ 4e12: still defined
    assert L[0, 0] == pytest.approx(1.0 / (1.0 - 1.0 / (1.0 + 1e-12)), rel=1e-3)


def test_dynamic_rga_of_wood_berry_is_the_2x2_closed_form_at_each_frequency():
    G, _ = _wood_berry_rational()
    w = np.array([0.0, 0.05, 0.3, 2.0])
    L = I.dynamic_rga(G, w)
    for k, wk in enumerate(w):
        s = 1j * wk
        g = np.array([[12.8 / (16.7 * s + 1), -18.9 / (21.0 * s + 1)], [6.6 / (10.9 * s + 1), -19.4 / (14.4 * s + 1)]])
        lam = 1.0 / (1.0 - g[0, 1] * g[1, 0] / (g[0, 0] * g[1, 1]))
        np.testing.assert_allclose(L[k], [[lam, 1 - lam], [1 - lam, lam]], rtol=1e-10)
    assert L[0, 0, 0].real == pytest.approx(2.0094, abs=1e-4)


def test_steady_state_gain_of_lists_and_of_a_transfer_matrix():
    np.testing.assert_array_equal(I.steady_state_gain([[1, 2], [3, 4]]), [[1.0, 2.0], [3.0, 4.0]])
    np.testing.assert_array_equal(I.steady_state_gain((5.0,)), [[5.0]])
    G, _ = _wood_berry_rational()
    np.testing.assert_allclose(I.steady_state_gain(G), [[12.8, -18.9], [6.6, -19.4]], rtol=1e-12)
    # a 1 x 2 system keeps its shape
    g = control.tf([[[2.0], [3.0]]], [[[1.0, 1.0], [2.0, 1.0]]])
    assert I.steady_state_gain(g).shape == (1, 2)


@pytest.mark.parametrize("omega", [[-1.0, 1.0], [np.nan], [np.inf]])
def test_frequencies_must_be_finite_and_not_negative(omega):
    G, _ = _wood_berry_rational()
    with pytest.raises(ValueError, match="omega"):
        I.frequency_response(G, omega)


def test_zero_frequency_is_allowed():
    G, _ = _wood_berry_rational()
    np.testing.assert_allclose(I.frequency_response(G, [0.0])[0].real, [[12.8, -18.9], [6.6, -19.4]], rtol=1e-12)


def test_constant_controller_loop_against_the_matrix_formulas():
    G, _ = _wood_berry_rational()
    K = np.array([[0.2, 0.0], [0.0, -0.1]])
    w = np.array([0.01, 0.1, 1.0])
    out = I.loop_sensitivities(G, K, w)
    for k, wk in enumerate(w):
        g = I.frequency_response(G, [wk])[0]
        S = np.linalg.inv(np.eye(2) + g @ K)
        np.testing.assert_allclose(out["S"][k], S, rtol=1e-12)
        np.testing.assert_allclose(out["T"][k], g @ K @ S, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(out["SG"][k], S @ g, rtol=1e-12)
        sv = np.linalg.svd(S, compute_uv=False)
        assert out["sigma_max_S"][k] == pytest.approx(sv[0], rel=1e-12)
        assert out["sigma_min_S"][k] == pytest.approx(sv[-1], rel=1e-12)
        assert out["sigma_max_T"][k] == pytest.approx(np.linalg.svd(g @ K @ S, compute_uv=False)[0], rel=1e-10)
        assert out["sigma_max_SG"][k] == pytest.approx(np.linalg.svd(S @ g, compute_uv=False)[0], rel=1e-12)
    for bad in (np.eye(3), np.array([[0.2]])):  # too large, and one a broadcast would hide
        with pytest.raises(ValueError, match="K: shape"):
            I.loop_sensitivities(G, bad, w)


def test_pi_controller_is_kp_plus_ki_over_s():
    kp = np.array([[0.2, 0.05], [0.0, -0.1]])
    ki = np.array([[0.01, 0.0], [0.002, -0.004]])
    K = I.pi_controller(kp, ki)
    for wk in (0.03, 0.7):
        got = I.frequency_response(K, [wk])[0]
        np.testing.assert_allclose(got, kp + ki / (1j * wk), rtol=1e-12)
    assert (K.ninputs, K.noutputs, K.nstates) == (2, 2, 2)
    with pytest.raises(ValueError, match="same shape"):
        I.pi_controller(kp, ki[:1])
    # a 1-input 2-output plant's controller: 1 x 2 gains
    K12 = I.pi_controller([[1.0, 2.0]], [[0.5, 0.25]])
    assert (K12.ninputs, K12.noutputs) == (2, 1)


def test_singular_values_of_a_diagonal_plant_are_its_sorted_magnitudes():
    s = control.tf("s")
    G = control.append(control.ss(3 / (s + 1)), control.ss(1 / (2 * s + 1)))
    w = np.array([0.0, 1.0, 10.0])
    sv = I.singular_values(G, w)
    ref = np.sort(np.stack([3 / np.abs(1j * w + 1), 1 / np.abs(2j * w + 1)], axis=1), axis=1)[:, ::-1]
    np.testing.assert_allclose(sv, ref, rtol=1e-12)
