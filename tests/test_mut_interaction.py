"""analysis/interaction.py at its documented edges, against numpy closed forms.

rga() refuses a gain matrix whose condition number exceeds 1e14 (the 2-norm condition of a
diagonal matrix is the ratio of its largest to its smallest |entry|, exactly); the smallest
singular value of S = (I + G K)^-1 on a 3 x 3 loop is the last of three distinct ones;
pi_controller refuses a ki of another shape than kp.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from looplab.analysis.interaction import loop_sensitivities, pi_controller, rga


def test_rga_accepts_a_condition_number_of_exactly_1e14():
    G = np.diag([1e14, 1.0])
    assert np.linalg.cond(G) == 1e14
    np.testing.assert_array_equal(rga(G), np.eye(2))  # a diagonal plant: no interaction


@pytest.mark.parametrize("big", [1e14 + 0.5, 1.05e14])
def test_rga_refuses_a_condition_number_just_above_1e14(big):
    with pytest.raises(ValueError, match=r"^rga: the gain matrix is singular \(condition number 1(\.\d+)?e\+14\)"):
        rga(np.diag([big, 1.0]))


def test_sigma_min_of_s_on_a_three_by_three_loop():
    # G(s) = C (sI + I)^-1: three first-order lags of gains 1, 4, 10; K = I
    gains = np.array([1.0, 4.0, 10.0])
    G = control.ss(-np.eye(3), np.eye(3), np.diag(gains), np.zeros((3, 3)))
    w = np.array([0.0, 0.5, 2.0])
    out = loop_sensitivities(G, np.eye(3), w)
    # S is diagonal: 1 / (1 + g / (j w + 1)), so its singular values are those moduli
    s = np.abs(1.0 / (1.0 + gains[None, :] / (1j * w[:, None] + 1.0)))
    np.testing.assert_allclose(out["sigma_min_S"], s.min(axis=1), rtol=1e-12)
    np.testing.assert_allclose(out["sigma_max_S"], s.max(axis=1), rtol=1e-12)
    assert (np.sort(s, axis=1)[:, 1] > 1.01 * s.min(axis=1)).all()  # the middle one differs


def test_pi_controller_refuses_a_ki_wider_than_kp():
    with pytest.raises(ValueError, match=r"^kp \(2, 2\), ki \(2, 3\): need the same shape"):
        pi_controller(np.eye(2), np.ones((2, 3)))


def test_a_tall_matrix_is_refused_by_rga_itself():
    # numpy's own refusal (LinAlgError, a ValueError that also says "square") must not be what stops it
    with pytest.raises(ValueError, match=r"^rga: need a square gain matrix, got shape \(3, 2\)$"):
        rga(np.array([[1.0, 0.0], [0.0, 2.0], [1.0, 1.0]]))
