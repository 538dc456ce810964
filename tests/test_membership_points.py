"""The membership kernels against scikit-fuzzy's trimf, trapmf and gaussmf at every corner,
just beside each corner, inside and outside, for regular terms and shoulders (a == b, b == c)."""

from __future__ import annotations

import numpy as np
import pytest

from looplab.controllers.fuzzy.membership import MF_GAUSS, MF_TRAP, MF_TRI, N_TERM, mf_at, trap_value, tri_value

fuzz = pytest.importorskip("skfuzzy")


def points(*corners):
    c = np.array(corners, float)
    d = 1e-3
    return np.unique(np.concatenate([c, c - d, c + d, c - 0.3, c + 0.3, np.linspace(c.min() - 1, c.max() + 1, 23)]))


@pytest.mark.parametrize("abc", [(-1.0, 0.5, 2.0), (0.0, 0.0, 1.5), (-2.0, 1.0, 1.0), (0.0, 2.0, 2.5), (1.0, 1.0, 1.0)])
def test_triangle_is_trimf(abc):
    x = points(*abc)
    ours = np.array([tri_value(v, *abc) for v in x])
    np.testing.assert_allclose(ours, fuzz.trimf(x, list(abc)), rtol=0, atol=1e-15)
    p = np.array([7.0, MF_TRI, *abc, 0.0])  # a term packed at offset 1
    np.testing.assert_allclose([mf_at(p, 1, v) for v in x], ours, rtol=0, atol=0)


@pytest.mark.parametrize(
    "abcd",
    [(-1.0, 0.0, 1.0, 3.0), (0.0, 0.0, 1.0, 2.0), (-1.0, 0.5, 2.0, 2.0), (0.0, 1.0, 1.0, 2.0), (-3.0, -1.0, 2.0, 2.5)],
)
def test_trapezoid_is_trapmf(abcd):
    x = points(*abcd)
    ours = np.array([trap_value(v, *abcd) for v in x])
    np.testing.assert_allclose(ours, fuzz.trapmf(x, list(abcd)), rtol=0, atol=1e-15)
    p = np.array([MF_TRAP, *abcd])
    assert len(p) == N_TERM
    np.testing.assert_allclose([mf_at(p, 0, v) for v in x], ours, rtol=0, atol=0)


@pytest.mark.parametrize(("mean", "sigma"), [(0.0, 1.0), (1.5, 0.3), (-2.0, 2.5)])
def test_gaussian_is_gaussmf(mean, sigma):
    x = points(mean, mean - sigma, mean + 2 * sigma)
    p = np.array([MF_GAUSS, mean, sigma, 0.0, 0.0])
    np.testing.assert_allclose([mf_at(p, 0, v) for v in x], fuzz.gaussmf(x, mean, sigma), rtol=1e-14, atol=1e-300)
