"""engine/lti_mimo.py's kernels and packing, on sizes that are all different (nx=3, nc=2, nw=1,
ny=2), so that an index read from the wrong block or a stride of the wrong size shows. The
reference is numpy's matrix products and, for a built plant, python-control's own matrices."""

from __future__ import annotations

import control
import numpy as np
import pytest

from looplab.engine.lti_mimo import lti_matrices, lti_mimo_deriv, lti_mimo_output, pack_lti
from looplab.plants.lti import from_lti

A = np.array([[-1.0, 0.2, 0.3], [0.4, -3.0, 0.1], [-0.6, 0.7, -0.5]])
B = np.array([[1.0, -0.8], [0.5, 2.0], [-1.3, 1.1]])
G = np.array([[0.9], [-0.4], [0.25]])
C = np.array([[1.0, -0.7, 0.4], [0.3, 1.2, -2.1]])
D = np.array([[0.15, -0.35], [0.45, 0.05]])
X = np.array([0.4, -1.2, 0.9])
UC = np.array([0.7, -1.6])
W = np.array([1.5])


def test_the_packed_vector_is_the_header_then_the_matrices_row_by_row():
    p = pack_lti(A, B, G, C, D)
    assert p[:4].tolist() == [3.0, 2.0, 1.0, 2.0]
    np.testing.assert_array_equal(p[4:], np.concatenate([A.ravel(), B.ravel(), G.ravel(), C.ravel(), D.ravel()]))
    # no disturbance channels: nw = 0 and no G block
    q = pack_lti(A, B, None, C, D)
    assert q[:4].tolist() == [3.0, 2.0, 0.0, 2.0]
    assert q.size == 4 + 9 + 6 + 6 + 4


def test_the_derivative_is_a_x_plus_b_uc_plus_g_w():
    dx = np.full(3, np.nan)
    lti_mimo_deriv(X, UC, W, pack_lti(A, B, G, C, D), dx)
    np.testing.assert_allclose(dx, A @ X + B @ UC + G @ W, rtol=1e-14)
    # without G the disturbance vector (the engine's placeholder) is not read
    lti_mimo_deriv(X, UC, np.array([5.0]), pack_lti(A, B, None, C, D), dx)
    np.testing.assert_allclose(dx, A @ X + B @ UC, rtol=1e-14)


def test_two_disturbance_channels():
    G2 = np.array([[0.9, -0.2], [-0.4, 0.6], [0.25, 1.4]])
    w2 = np.array([1.5, -0.75])
    dx = np.zeros(3)
    lti_mimo_deriv(X, UC, w2, pack_lti(A, B, G2, C, D), dx)
    np.testing.assert_allclose(dx, A @ X + B @ UC + G2 @ w2, rtol=1e-14)


def test_the_output_is_c_x_plus_d_uc_with_g_in_the_vector():
    for g in (G, None):
        y = np.full(2, np.nan)
        lti_mimo_output(X, UC, pack_lti(A, B, g, C, D), y)
        np.testing.assert_allclose(y, C @ X + D @ UC, rtol=1e-14)


def test_the_matrices_read_back_from_a_built_plant_are_python_controls():
    sys = control.ss(A, B, C, D)
    plant = from_lti(sys)
    a, b, g, c, d = lti_matrices(plant)
    np.testing.assert_array_equal(a, A)
    np.testing.assert_array_equal(b, B)
    np.testing.assert_array_equal(c, C)
    np.testing.assert_array_equal(d, D)
    assert g.shape == (3, 0)


def test_the_matrices_read_back_from_a_packed_vector_with_g():
    class _P:  # lti_matrices reads .params only
        params = pack_lti(A, B, G, C, D)

    for got, want in zip(lti_matrices(_P()), (A, B, G, C, D)):
        np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize(
    ("which", "bad"),
    [
        ("D", np.zeros((3, 1))),
        ("D", np.zeros((2, 2))),
        ("C", np.zeros((2, 3))),
        ("B", np.zeros((3, 1))),
        ("A", np.zeros((2, 3))),
    ],
)
def test_a_matrix_of_another_shape_is_refused_naming_it(which, bad):
    """The packed layout is read back by the head's sizes (nx, nc, nw, ny) alone, so a matrix of
    another shape would be read misaligned: refused, naming the matrix and both shapes."""
    mats = {"A": -np.eye(2), "B": np.ones((2, 1)), "C": np.eye(2), "D": np.zeros((2, 1))}
    mats[which] = bad
    with pytest.raises(ValueError, match=rf"^{which}: shape \({bad.shape[0]}, {bad.shape[1]}\), expected"):
        pack_lti(mats["A"], mats["B"], None, mats["C"], mats["D"])
    ok = {"A": -np.eye(2), "B": np.ones((2, 1)), "C": np.eye(2), "D": np.zeros((2, 1))}
    assert pack_lti(ok["A"], ok["B"], None, ok["C"], ok["D"]).shape == (4 + 4 + 2 + 0 + 4 + 2,)


def test_a_non_square_a_is_refused_naming_a_and_the_state_size_of_b_and_c():
    """The state size is A's rows, the size B's rows and C's columns are checked against: a
    non-square A (2 x 3, with B, G and C of two states) is refused in one line naming A, its
    shape and the (2, 2) those two states allow, before G is laid out by that size."""
    with pytest.raises(ValueError, match=r"^A: shape \(2, 3\), expected \(2, 2\) "):
        pack_lti(np.zeros((2, 3)), np.ones((2, 1)), np.ones((2, 1)), np.eye(2), np.zeros((2, 1)))
    with pytest.raises(ValueError, match=r"^A: shape \(2, 3\), expected \(2, 2\) "):
        pack_lti(np.zeros((2, 3)), np.ones((2, 1)), None, np.eye(2), np.zeros((2, 1)))
