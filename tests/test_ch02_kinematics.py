"""Chapter 2's 3-RRR kinematics (Eqs. 4-14) against geometry and finite differences."""

import numpy as np
import pytest

from looplab.plants import parallel as pm
from looplab.plants.rrr3 import fast
from looplab.plants.rrr3 import kinematics as kin
from looplab.plants.rrr3.params import Rrr3Params

P = Rrr3Params()
A = kin.base_points(P.d)
C0 = kin.centre(P.d)


def grid(n=7, half=0.06):
    """Poses about the centre that every leg reaches on every branch without a singularity."""
    out = []
    for dx in np.linspace(-half, half, n):
        for dy in np.linspace(-half, half, n):
            X = C0 + np.array([dx, dy])
            if kin.reachable(X, A, P.L) and np.all(np.linalg.norm(X - A, axis=1) < 1.95 * P.L):
                out.append(X)
    return out


def test_text_values():
    # L = 0.15 m (text) and the adopted base side 0.9 m x 0.375; the text's a_i + b_i < d
    assert P.L == 0.15 and np.isclose(P.d, 0.3375, rtol=1e-12) and P.d > 2 * P.L
    assert len(kin.BRANCHES) == 8 and len(set(kin.BRANCHES)) == 8


@pytest.mark.parametrize("b", range(8))
def test_fk_of_ik_is_identity_on_every_branch(b):
    worst = 0.0
    for X in grid():
        th, _ = kin.inverse(X, A, P.L, b)
        worst = max(worst, float(np.linalg.norm(kin.forward(th, A, P.L) - X)))
    assert worst < 1e-9


@pytest.mark.parametrize("b", range(8))
def test_ik_closes_every_leg(b):
    # independent of Eqs. 8-10: the proximal and distal links have length L and meet at X
    X = C0 + np.array([0.02, -0.03])
    th, al = kin.inverse(X, A, P.L, b)
    Pp = kin.passive_points(th, A, P.L)
    assert np.allclose(np.linalg.norm(Pp - A, axis=1), P.L, rtol=1e-13)
    assert np.allclose(np.linalg.norm(X - Pp, axis=1), P.L, rtol=1e-12)
    end = Pp + P.L * np.column_stack((np.cos(th + al), np.sin(th + al)))
    assert np.allclose(end, X, atol=1e-14)
    # the branch signs are the elbows' sides: sign of the cross product (P - A) x (X - A)
    cross = (Pp - A)[:, 0] * (X - A)[:, 1] - (Pp - A)[:, 1] * (X - A)[:, 0]
    assert np.array_equal(np.sign(cross), -np.array(kin.BRANCHES[b]))
    # the scalar copy used by the simulation gives the same angles
    q = fast.joints(X[0], X[1], fast.packed(Rrr3Params(branch=b)))
    assert np.allclose(q, np.concatenate((th, al)), atol=1e-13)


def test_the_eight_branches_are_distinct():
    X = C0 + np.array([0.01, 0.015])
    sols = {tuple(np.round(np.concatenate(kin.inverse(X, A, P.L, b)), 9)) for b in range(8)}
    assert len(sols) == 8


def test_fk_is_the_circumcentre_for_any_angles():
    rng = np.random.default_rng(3)
    for _ in range(20):
        th = rng.uniform(-np.pi, np.pi, 3)
        Pp = kin.passive_points(th, A, P.L)
        try:
            X = kin.forward(th, A, P.L)
        except ValueError:
            continue
        r = np.linalg.norm(Pp - X, axis=1)
        assert np.allclose(r, r[0], rtol=1e-9)


def test_ik_out_of_reach_names_the_leg():
    with pytest.raises(ValueError, match="out of reach of leg 2"):
        # past the A1-A3 side's midpoint, away from A2: only leg 2 is short
        mid = 0.5 * (A[0] + A[2])
        kin.inverse(mid + 0.02 * (mid - A[1]) / np.linalg.norm(mid - A[1]), A, P.L)


def test_collinear_passive_points_refused():
    # all three proximal links pointing so that the P_i lie on one line
    th = np.array([np.pi / 2, np.pi / 2, np.pi / 2])
    A_line = np.array([[0.0, 0.0], [0.2, 0.0], [0.4, 0.0]])
    with pytest.raises(ValueError, match="collinear"):
        kin.forward(th, A_line, P.L)


@pytest.mark.parametrize("b", [0, 3, 4, 6])
def test_s_and_h_match_finite_differences(b):
    X = C0 + np.array([0.015, -0.01])
    th, al = kin.inverse(X, A, P.L, b)
    S, H, W = kin.jacobians(th, al, P.L)
    S_fd = pm.finite_difference_jacobian(lambda z: kin.inverse(z, A, P.L, b)[0], X, 1e-7)
    H_fd = pm.finite_difference_jacobian(lambda z: kin.inverse(z, A, P.L, b)[1], X, 1e-7)
    assert np.allclose(S, S_fd, rtol=1e-7, atol=1e-6)
    assert np.allclose(H, H_fd, rtol=1e-7, atol=1e-6)
    assert np.array_equal(W, np.vstack((S, H)))
    # Eq. 11 read backwards: the forward kinematics' Jacobian is S's left inverse
    J_fk = pm.finite_difference_jacobian(lambda t: kin.forward(t, A, P.L), th, 1e-7)
    assert np.allclose(S.T @ S @ (J_fk @ S), S.T @ S, rtol=1e-6, atol=1e-5)


def test_wdot_matches_finite_differences():
    X = C0 + np.array([-0.02, 0.01])
    V = np.array([0.3, -0.45])
    h = 1e-6
    _, Wd = kin.jacobian_rates(*kin.inverse(X, A, P.L), V, P.L)
    Wp = kin.jacobians(*kin.inverse(X + h * V, A, P.L), P.L)[2]
    Wm = kin.jacobians(*kin.inverse(X - h * V, A, P.L), P.L)[2]
    assert np.allclose(Wd, (Wp - Wm) / (2 * h), rtol=1e-6, atol=1e-6)


def test_a_ten_percent_length_error_breaks_fk_of_ik():
    # the identity test above would catch a 10 % error in L in either half
    X = C0 + np.array([0.01, 0.02])
    th, _ = kin.inverse(X, A, P.L)
    assert np.linalg.norm(kin.forward(th, A, 1.1 * P.L) - X) > 1e-3
    th, _ = kin.inverse(X, kin.base_points(1.1 * P.d), P.L)
    assert np.linalg.norm(kin.forward(th, A, P.L) - X) > 1e-3
