"""kalman_gain's acceptance of the Riccati solver's answer, at its boundaries.

kalman_gain takes ``Sigma`` from scipy's solve_discrete_are and accepts it only when it is
finite, ``d' Sigma d > 0`` and the residual of the filter Riccati equation
``W + F (Sigma - Sigma d d' Sigma / d' Sigma d) F' - Sigma`` is at most ``1e-8 max(1, |Sigma|)``.
Real solver answers never sit on those boundaries, so here the solver is replaced by one that
returns a chosen ``Sigma``; with ``F = 0`` the residual is ``W - Sigma`` exactly, and each case
puts it (or ``d' Sigma d``) on one side of a boundary.
"""

from __future__ import annotations

import types

import numpy as np
import pytest

from looplab.controllers import lqg

D = np.array([1.0, 0.0])
F0 = np.zeros((2, 2))
REFUSED = "^kalman_gain: the filter Riccati equation has no reliable solution"


def _with_sigma(monkeypatch, S):
    monkeypatch.setattr(lqg, "sla", types.SimpleNamespace(solve_discrete_are=lambda *a, **k: np.array(S, float)))


def _w(S, off):
    W = np.array(S, float)
    W[0, 1] = W[1, 0] = off  # Sigma's off-diagonal is 0: the residual there is `off` exactly
    return W


def test_a_negative_d_sigma_d_with_zero_residual_is_refused(monkeypatch):
    S = np.array([[-1.0, 0.0], [0.0, -1.0]])  # finite, the residual 0, but d' Sigma d = -1
    _with_sigma(monkeypatch, S)
    with pytest.raises(ValueError, match=REFUSED):
        lqg.kalman_gain(F0, _w(S, 0.0), D)


def test_a_residual_at_the_tolerance_is_accepted_and_the_gain_is_sigma_d_over_d_sigma_d(monkeypatch):
    S = np.diag([1.0, 0.0])  # max(1, |Sigma|) = 1: the tolerance is 1e-8
    _with_sigma(monkeypatch, S)
    np.testing.assert_array_equal(lqg.kalman_gain(F0, _w(S, 1e-8), D), [1.0, 0.0])


def test_the_tolerance_s_floor_is_one_for_a_small_sigma(monkeypatch):
    S = np.diag([0.5, 0.0])  # |Sigma| = 0.5 < 1: the tolerance is 1e-8 (not 5e-9)
    _with_sigma(monkeypatch, S)
    np.testing.assert_array_equal(lqg.kalman_gain(F0, _w(S, 1e-8), D), [1.0, 0.0])
    with pytest.raises(ValueError, match=REFUSED):
        lqg.kalman_gain(F0, _w(S, 1.05e-8), D)  # beyond 1e-8 (within 1.1e-8)


def test_the_tolerance_scales_with_a_large_sigma(monkeypatch):
    S = np.diag([4.0, 0.0])  # the tolerance is 4e-8
    _with_sigma(monkeypatch, S)
    np.testing.assert_array_equal(lqg.kalman_gain(F0, _w(S, 4e-8), D), [1.0, 0.0])
    with pytest.raises(ValueError, match=REFUSED):
        lqg.kalman_gain(F0, _w(S, 4.2e-8), D)
