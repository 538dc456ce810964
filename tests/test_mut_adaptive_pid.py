"""AdaptivePID.build (the registry's adaptive-pid for any square plant): its refusals; and the
defaults of AdaptivePIDParams, which are the chapter's Example 1.

The docstring: the plant must be square (as many inputs as outputs); Case B with
loop="solve" and no cb takes the plant's CB (plant_cb: from_lti plants only); Case A has no
algebraic loop, so loop="solve" is refused for Case A whatever the plant.
"""

from __future__ import annotations

import numpy as np
import pytest

from looplab.controllers.adaptive_pid import AdaptivePID, AdaptivePIDParams, adaptive_pid
from looplab.core.kernel import kernel
from looplab.engine.frame import F_R, F_RD, F_V, F_Y
from looplab.engine.system import SystemPlant


@kernel
def _lag2(x, uc, w, p, dx):
    dx[0] = -x[0] + uc[0]
    dx[1] = -x[1] + uc[-1]


@kernel
def _states(x, uc, p, y):
    y[0] = x[0]
    y[1] = x[1]


def _plant(inputs):
    return SystemPlant(_lag2, _states, np.zeros(1), np.zeros(2), ("a", "b"), inputs, ("ya", "yb"), name="lags")


def test_a_plant_with_fewer_inputs_than_outputs_is_refused():
    with pytest.raises(
        ValueError, match=r"^controller adaptive-pid: needs as many inputs as outputs, plant 'lags' has 1 and 2$"
    ):
        AdaptivePID().build(AdaptivePIDParams(), _plant(("u",)), 0.01)


def test_case_a_with_the_solved_loop_is_refused_as_case_a_not_for_its_cb():
    # not a from_lti plant: plant_cb would refuse it; Case A must not get that far
    with pytest.raises(ValueError, match=r"^loop='solve': only Case B has the algebraic loop"):
        AdaptivePID().build(AdaptivePIDParams(case="A", loop="solve"), _plant(("u1", "u2")), 0.01)


def test_a_square_plant_builds():
    ctrl = AdaptivePID().build(AdaptivePIDParams(), _plant(("u1", "u2")), 0.01)
    assert ctrl.Ts == 0.01


def test_the_defaults_are_example_1s_settings():
    # the book, ch. 9, Sect. 5, Example 1 (Case A, the missile), typed: "H1 = [[0.5, 0], [0, 0.5]],
    # H2 = [[0.5, 0], [0, 0.5]] ... Gamma_P1 = Gamma_P2 = Gamma_D1 = Gamma_D2 = I_2 and gamma_I = 1 ...
    # K_Pi(0) = K_Di(0) = 0". The default controller (m = 2) runs Eq. 5 with the laws (19a-d) at
    # exactly these settings: Case A, no algebraic loop, e_y' = y_M' - y' (the rate channel)
    m, ts = 2, 0.05
    h1, h2, gamma_i, gam = 0.5 * np.eye(m), 0.5 * np.eye(m), 1.0, np.eye(m)
    rng = np.random.default_rng(5)
    n = 25
    t = np.arange(n)[:, None] * 0.1
    fr = np.zeros((n, 5, m))
    fr[:, F_R] = np.sin(t + np.array([0.0, 1.0]))
    fr[:, F_RD] = np.cos(t + np.array([0.0, 1.0]))
    fr[:, F_Y] = rng.normal(0, 0.5, (n, m))
    fr[:, F_V] = rng.normal(0, 2.0, (n, m))
    kp1, kd1, kp2, kd2 = (np.zeros((m, m)) for _ in range(4))
    integ = np.zeros(m)
    ref = []
    for f in fr:
        ym, ymd, y, rate = f[F_R], f[F_RD], f[F_Y], f[F_V]
        e, ed = ym - y, ymd - rate
        integ = integ + ts * e
        ref.append(gamma_i * h1 @ integ + gamma_i * h2 @ e + kp1 @ e + kd1 @ ed + kp2 @ ym + kd2 @ ymd)
        sv = h1 @ e + h2 @ ed
        kp1 = kp1 + ts * np.outer(gam @ sv, e)
        kd1 = kd1 + ts * np.outer(gam @ sv, ed)
        kp2 = kp2 + ts * np.outer(gam @ sv, ym)
        kd2 = kd2 + ts * np.outer(gam @ sv, ymd)
    ctrl = adaptive_pid(AdaptivePIDParams(), m, ts)
    s = ctrl.state0.copy()
    ours = []
    for f in fr:
        u = np.zeros(m)
        ctrl.step(s, ctrl.params, f, u)
        ours.append(u.copy())
    np.testing.assert_allclose(ours, ref, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(s[: 4 * m * m].reshape(4, m, m), np.stack([kp1, kd1, kp2, kd2]), rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize(
    ("m", "gamma", "message"),
    [
        # m = 2: 1, 2 or 4 values; 3 is none of them
        (2, (1.0, 2.0, 3.0), r"^Gamma_D1=\[1.0, 2.0, 3.0\]: need 1, 2 \(a diagonal\) or 4 \(row major\) values$"),
        # m = 3: 1, 3 or 9; 6 (= m + m) and 4 (< m * m) are not
        (
            3,
            (1.0,) * 6,
            r"^Gamma_D1=\[1.0, 1.0, 1.0, 1.0, 1.0, 1.0\]: need 1, 3 \(a diagonal\) or 9 \(row major\) values$",
        ),
        (
            3,
            (1.0, 0.0, 0.0, 1.0),
            r"^Gamma_D1=\[1.0, 0.0, 0.0, 1.0\]: need 1, 3 \(a diagonal\) or 9 \(row major\) values$",
        ),
    ],
)
def test_a_gamma_of_the_wrong_count_is_refused_naming_the_counts(m, gamma, message):
    with pytest.raises(ValueError, match=message):
        adaptive_pid(AdaptivePIDParams(Gamma_D1=gamma), m, 0.01)


def test_a_full_gamma_of_m_by_m_values_builds_for_m_3():
    # 9 values, row major: a symmetric positive definite 3 x 3 (eigenvalues 1, 1, 3)
    g = np.array([[2.0, 1.0, 0.0], [1.0, 2.0, 0.0], [0.0, 0.0, 1.0]])
    ctrl = adaptive_pid(AdaptivePIDParams(Gamma_P1=tuple(g.ravel())), 3, 0.01)
    assert ctrl.params[0] == 3
