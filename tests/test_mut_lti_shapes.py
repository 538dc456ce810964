"""engine/lti.py's held-sample noise covariance with as many disturbance channels as states
not (nw != n), so that a block sized by the wrong dimension of G shows. The reference is the
closed form of a diagonal A: the held sample of channel j over dt moves state i by
Gamma_ij = G_ij (1 - f_i) / a_i with f_i = e^{-a_i dt}, so one inner step adds
Wd = Gamma Gamma' / dt and nsub of them sum geometrically,
W_ij = Wd_ij (1 - (f_i f_j)^nsub) / (1 - f_i f_j)."""

from __future__ import annotations

import numpy as np
import pytest

from looplab.engine.lti import zoh_noise_covariance


def held_sample_closed_form(a: np.ndarray, G: np.ndarray, h: float, nsub: int) -> np.ndarray:
    """W of dx/dt = -diag(a) x + G w with w held over each of nsub steps (variance 1/dt)."""
    dt = h / nsub
    f = np.exp(-a * dt)
    gam = G * ((1.0 - f) / a)[:, None]
    wd = gam @ gam.T / dt
    ff = np.outer(f, f)
    return wd * (1.0 - ff**nsub) / (1.0 - ff)


@pytest.mark.parametrize(
    ("a", "G"),
    [
        # two states, one channel (G is 2 x 1)
        (np.array([1.0, 2.5]), np.array([[0.8], [-0.3]])),
        # one state, two channels (G is 1 x 2)
        (np.array([1.5]), np.array([[0.6, 1.1]])),
        # three states, two channels
        (np.array([0.5, 1.0, 4.0]), np.array([[1.0, 0.0], [0.4, -0.7], [0.0, 0.9]])),
    ],
)
@pytest.mark.parametrize("nsub", [1, 5])
def test_held_sample_noise_with_fewer_or_more_channels_than_states(a, G, nsub):
    h = 0.4
    W = zoh_noise_covariance(-np.diag(a), G, h, nsub)
    assert W.shape == (a.size, a.size)
    want = held_sample_closed_form(a, G, h, nsub)
    # entries that are exactly 0 in the closed form (uncorrelated channels) come out as rounding
    np.testing.assert_allclose(W, want, rtol=1e-12, atol=1e-14 * np.abs(want).max())
