"""LyapunovCheck.stable at its boundaries: P > 0 and every eigenvalue of A strictly in the open
left half plane (Lyapunov's theorem with Q > 0); a zero eigenvalue of P or an eigenvalue of A on
the imaginary axis is not asymptotic stability."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from looplab.controllers.lyapunov import LyapunovCheck, error_matrix, lyapunov_check

HURWITZ = np.array([-1.0, -2.0 + 1.0j, -2.0 - 1.0j])
P_POS = np.array([0.5, 1.0, 3.0])


def check(eig_a, eig_p):
    return LyapunovCheck(np.zeros((3, 3)), np.eye(3), np.asarray(eig_a), np.asarray(eig_p, dtype=float))


@pytest.mark.parametrize(
    ("eig_a", "eig_p", "stable"),
    [
        (HURWITZ, P_POS, True),
        (HURWITZ, [0.0, 1.0, 3.0], False),  # P only semidefinite
        (HURWITZ, [-0.5, 1.0, 3.0], False),  # P indefinite
        (HURWITZ, [-2.0, 1.0, 3.0], False),
        ([-2.0, 1.0j, -1.0j], P_POS, False),  # s^3 + 2 s^2 + s + 2 = (s^2 + 1)(s + 2): an oscillator
        ([-2.0, 0.0, -1.0], P_POS, False),  # an integrator left over
        ([-2.0, 0.5, -1.0], P_POS, False),  # one unstable pole, P > 0 (P alone does not decide)
        ([0.5, 0.5, 0.5], [-1.0, -1.0, -1.0], False),
    ],
)
def test_stable_needs_p_positive_and_a_hurwitz(eig_a, eig_p, stable):
    assert check(eig_a, eig_p).stable is stable


def test_routh_hurwitz_boundary_from_the_gains():
    # the error dynamics s^3 + kd s^2 + kp s + ki: stable iff kd kp > ki (all > 0)
    assert lyapunov_check(1.9, 1.0, 2.0).stable
    assert not lyapunov_check(2.1, 1.0, 2.0).stable
    # on the boundary the poles are +-j and -2
    np.testing.assert_allclose(
        np.sort_complex(np.linalg.eigvals(error_matrix(2.0, 1.0, 2.0))), [-2, -1j, 1j], atol=1e-12
    )


def test_a_check_is_immutable():
    chk = lyapunov_check(1.0, 3.0, 3.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        chk.A = np.eye(3)
