"""Eq. 35 of the data-driven loop shaping (book chapter 7) on its boundary.

For gamma_2 = 1, (18) ``||u|| < ||e + u||`` expands to (34) ``2 <e, u> + <e, e> > 0`` and, with
``u = sum_i Phi_i x_i``, to the linear constraint (35) ``2 sum_i P_i x_i + c > 0``,
``P_i = [<e_i, y_i>, <e_i, y_Ii>, <e_i, y_Di>]``, ``c = <e, e>``. The gains are scaled along
a ray onto the boundary (where ``2 <e, u> = -<e, e>``, found here from the data alone, in
numpy) and probed just inside and just outside it: the constraint must hold inside and fail
outside, as the defining inequality (18) does.
"""

from __future__ import annotations

import numpy as np
import pytest

from looplab.tuning.ddls import constraints as C

REL = (1e-6, 1e-3, 1e-2)  # distances from the boundary, relative to the scale


def _data(seed, n=300, m=2, v=3):
    rng = np.random.default_rng(seed)
    e = rng.normal(size=(n, m))
    Phi = rng.normal(size=(m, n, v))
    # a trapezoid rule on an uneven grid: weights that are not all equal
    t = np.cumsum(rng.uniform(0.02, 0.08, size=n))
    w = np.gradient(t)
    return C.DataSet(e, Phi, w), e, Phi, w


def _ip(w, a, b):
    return float(np.sum(w[:, None] * a * b))


def _u(Phi, x):
    m, _, v = Phi.shape
    X = np.asarray(x).reshape(m, v)
    return np.stack([Phi[i] @ X[i] for i in range(m)], axis=1)


def _ratio18(e, Phi, w, x):
    u = _u(Phi, x)
    return np.sqrt(_ip(w, u, u) / _ip(w, e + u, e + u))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_eq35_holds_just_inside_and_fails_just_outside_its_boundary(seed):
    d, e, Phi, w = _data(seed)
    lin = C.theorem2_linear(d)
    rng = np.random.default_rng(100 + seed)
    n_rays = 0
    while n_rays < 5:
        x0 = rng.normal(size=Phi.shape[0] * Phi.shape[2])
        eu = _ip(w, e, _u(Phi, x0))
        if eu >= 0:
            continue  # along this ray (34) holds for every s > 0: no boundary
        n_rays += 1
        s_star = -_ip(w, e, e) / (2 * eu)  # 2 s <e, u(x0)> + <e, e> = 0
        # on the boundary, (18) is an equality
        assert _ratio18(e, Phi, w, s_star * x0) == pytest.approx(1.0, rel=1e-9)
        for rel in REL:
            inside, outside = (1 - rel) * s_star * x0, (1 + rel) * s_star * x0
            assert _ratio18(e, Phi, w, inside) < 1 < _ratio18(e, Phi, w, outside)
            assert lin.a @ inside > lin.b, f"Eq. 35 fails just inside its boundary (rel {rel})"
            assert not lin.a @ outside > lin.b, f"Eq. 35 holds just outside its boundary (rel {rel})"
            # the module's own (18) agrees
            assert C.ratio_18(d, inside) < 1 < C.ratio_18(d, outside)


@pytest.mark.parametrize("seed", [1, 4])
def test_eq35_coefficients_are_the_printed_definitions(seed):
    """``a = 2 [P_1, ..., P_m]`` and ``b = -c = -<e, e>`` (the text's ``> 0`` moved across)."""
    d, e, Phi, w = _data(seed)
    lin = C.theorem2_linear(d)
    P = np.concatenate([[_ip(w, e[:, [i]], Phi[i][:, [k]]) for k in range(Phi.shape[2])] for i in range(Phi.shape[0])])
    np.testing.assert_allclose(lin.a, 2 * P, rtol=1e-12)
    assert lin.b == pytest.approx(-_ip(w, e, e), rel=1e-12)


def test_eq35_margin_is_the_defining_quantity():
    """The constraint's slack ``a . x - b`` is (34)'s left side ``2 <e, u> + <e, e>``, i.e.
    ``||e + u||^2 - ||u||^2``, for any gains: not only its sign."""
    d, e, Phi, w = _data(7)
    lin = C.theorem2_linear(d)
    rng = np.random.default_rng(8)
    for _ in range(20):
        x = rng.normal(scale=0.7, size=6)
        u = _u(Phi, x)
        want = _ip(w, e + u, e + u) - _ip(w, u, u)
        assert lin.a @ x - lin.b == pytest.approx(want, rel=1e-9, abs=1e-9 * _ip(w, e, e))
