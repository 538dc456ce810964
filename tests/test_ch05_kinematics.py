"""Chapter 5's Gough-Stewart platform: geometry, inverse kinematics (Eq. 1), the leg Jacobian
with the angular velocity kept apart from the Euler rates, and Newton-Raphson forward
kinematics (Eq. 3).

References: the digest's derived numbers (../shared/notes/book-ch04-06.md: horizontal leg
projection 0.8143 m, neutral height 1.6388 m; the sources note: cond(J) = 4.17), Table 1's
numbers typed here, scipy's rotations, and central differences of the lengths computed from
rotated points (no Euler angles involved)."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from looplab.plants.stewart.kinematics import Geometry, omega_from_rates
from looplab.plants.stewart.params import StewartParams

GEO = Geometry()


def _grid():
    """Poses over the workspace: 3^6 corners of a box within the stroke, plus home."""
    lin = (-0.1, 0.0, 0.12)
    ang = (-0.12, 0.0, 0.15)  # rad
    for q in itertools.product(lin, lin, lin, ang, ang, ang):
        yield np.array(q)


def test_table1_geometry_gives_the_digests_home_height_and_reach():
    # typed from the digest (derived there from Table 1 and the same assumed layout)
    assert GEO.horizontal == pytest.approx(0.8143, abs=5e-5)
    assert GEO.h0 == pytest.approx(1.6388, abs=5e-5)
    np.testing.assert_allclose(GEO.lengths(np.zeros(6)), 1.830, rtol=1e-13)
    # joints on Table 1's circles and chords (R_u 0.560, R_d 1.200, d_u 0.260, d_d 0.450)
    np.testing.assert_allclose(np.hypot(GEO.A[:, 0], GEO.A[:, 1]), 0.560, rtol=1e-13)
    np.testing.assert_allclose(np.hypot(GEO.B[:, 0], GEO.B[:, 1]), 1.200, rtol=1e-13)
    assert np.linalg.norm(GEO.A[0] - GEO.A[5]) == pytest.approx(0.260, rel=1e-12)  # a pair on the platform
    assert np.linalg.norm(GEO.B[0] - GEO.B[1]) == pytest.approx(0.450, rel=1e-12)
    assert np.linalg.cond(GEO.jacobian(np.zeros(6))) == pytest.approx(4.17, abs=5e-3)


@pytest.mark.parametrize("field", ["R_u", "R_d", "d_u", "d_d", "l0"])
def test_a_10_percent_geometry_error_moves_the_home_height_off_the_digest(field):
    p = StewartParams()
    g = Geometry(replace(p, **{field: getattr(p, field) * 1.1}))
    # the digest's figures to their printed digits: the default passes (test above), this fails
    assert abs(g.h0 - 1.6388) > 5e-5 or abs(g.horizontal - 0.8143) > 5e-5


def test_rotation_is_eq2_zyx_as_scipy_builds_it():
    for roll, pitch, yaw in [(0.1, -0.2, 0.3), (-0.4, 0.3, 1.2), (0.0, 0.0, 0.0)]:
        R_ref = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()
        _L, r = GEO.legs(np.array([0, 0, 0, roll, pitch, yaw]))
        np.testing.assert_allclose(r, GEO.A @ R_ref.T, atol=1e-15)


def test_inverse_kinematics_against_points_moved_by_scipy():
    q = np.array([0.05, -0.03, 0.1, 0.1, -0.08, 0.2])
    R = Rotation.from_euler("ZYX", q[[5, 4, 3]]).as_matrix()
    upper = (R @ GEO.A.T).T + q[:3]
    np.testing.assert_allclose(GEO.lengths(q), np.linalg.norm(upper - GEO.B, axis=1), rtol=1e-14)


def test_forward_of_inverse_is_the_identity_over_the_workspace():
    worst, iters = 0.0, 0
    for q in _grid():
        qf, it, _res = GEO.forward(GEO.lengths(q))
        worst = max(worst, float(np.max(np.abs(qf - q))))
        iters = max(iters, it)
    assert worst < 1e-9  # the chapter cites < 1e-7 m
    assert iters <= 8  # Newton with dl/dq: quadratic


def test_literal_eq3_with_the_twist_jacobian_also_converges_but_slower():
    q = np.array([0.05, -0.03, 0.1, 0.1, -0.08, 0.2])
    _qa, ia, _ = GEO.forward(GEO.lengths(q))
    ql, il, _ = GEO.forward(GEO.lengths(q), literal=True, max_iter=60)
    np.testing.assert_allclose(ql, q, atol=1e-9)
    assert il > ia


def test_pose_jacobian_matches_finite_differences():
    from looplab.plants.parallel import finite_difference_jacobian

    for q in [
        np.zeros(6),
        np.array([0.05, -0.03, 0.1, 0.1, -0.08, 0.2]),
        np.array([-0.1, 0.1, -0.1, -0.12, 0.15, -0.3]),
    ]:
        fd = finite_difference_jacobian(GEO.lengths, q, h=1e-6)
        np.testing.assert_allclose(GEO.jacobian_q(q), fd, atol=1e-8)


def test_twist_jacobian_gives_ldot_of_a_rotation_about_omega_not_of_euler_rates():
    """``ldot = J_l (cdot, omega)`` with omega an angular velocity in {L}: the platform's points
    are turned by exp(skew(omega) t) (scipy's rotation vector), no Euler angle involved."""
    q = np.array([0.05, -0.03, 0.1, 0.3, -0.25, 0.4])
    cd = np.array([0.1, -0.2, 0.3])
    w = np.array([0.4, -0.7, 0.5])
    R0 = Rotation.from_euler("ZYX", q[[5, 4, 3]]).as_matrix()

    def lengths_at(t):
        R = Rotation.from_rotvec(w * t).as_matrix() @ R0
        return np.linalg.norm((R @ GEO.A.T).T + q[:3] + cd * t - GEO.B, axis=1)

    h = 1e-6
    ldot = (lengths_at(h) - lengths_at(-h)) / (2 * h)
    np.testing.assert_allclose(GEO.jacobian(q) @ np.concatenate([cd, w]), ldot, atol=1e-9)
    # the same omega read as Euler rates gives other lengths' rates: the distinction matters
    assert np.max(np.abs(GEO.jacobian_q(q) @ np.concatenate([cd, w]) - ldot)) > 1e-2
    # and omega_from_rates is the map between the two
    rates = np.linalg.solve(GEO.jacobian_q(q), ldot)
    np.testing.assert_allclose(omega_from_rates(q, rates), np.concatenate([cd, w]), atol=1e-9)


def test_bad_geometry_is_refused_naming_the_field():
    with pytest.raises(ValueError, match="l0"):
        Geometry(StewartParams(l0=0.5, stroke=0.1))
    with pytest.raises(ValueError, match="R_u"):
        StewartParams(R_u=-1.0)
    with pytest.raises(ValueError, match="d_d"):
        StewartParams(d_d=3.0)


def test_stroke_limits_of_table1():
    assert GEO.in_stroke(np.zeros(6))
    assert not GEO.in_stroke(np.array([0, 0, 0.45, 0, 0, 0]))  # every leg past l0 + 0.37
    assert math.isclose(StewartParams().l_max - StewartParams().l_min, 0.74)
