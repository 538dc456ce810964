"""The BLDC motor's kernels called directly, and its parameter checks.

Eq. 25 (book ch. 4): ``y(k) = 0.417 y(k-1) + 0.102 y(k-2) + 3.058 u(k-1)``; Eq. 10's output is
the speed omega (the second state). The state-space motor's load-torque DC gain is worked by
hand from Eq. 10 at rest (``0 = -R i - k_v w``, ``0 = k_t i - B w - T_L``):
``w = -T_L / (B + k_t k_v / R)``, and python-control's DC gain of (A, B, C, D) must agree.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from looplab.plants.bldc.model import (
    CHAPTER_MOTOR,
    ARXParams,
    StateSpaceParams,
    arx_plant,
    chapter_motor,
    semi_implicit_euler,
    state_space_plant,
)


def test_arx_next_is_eq25_on_a_state_with_no_zero():
    plant = arx_plant()
    x, dx = np.array([2.0, -3.0]), np.zeros(2)
    plant.deriv(x, np.array([0.5]), np.zeros(0), plant.params, dx)
    np.testing.assert_allclose(dx, [0.417 * 2.0 + 0.102 * -3.0 + 3.058 * 0.5, 2.0], rtol=1e-14)
    y = np.zeros(1)
    plant.output(x, np.array([0.5]), plant.params, y)
    assert y[0] == 2.0


def test_arx_run_has_the_full_length_and_tracks_eq25():
    # a constant command from rest: y(k) follows Eq. 25's recursion (typed) for all 300 samples
    plant = arx_plant()
    x, nxt = np.zeros(2), np.zeros(2)
    ys = []
    for _ in range(300):
        plant.deriv(x, np.array([0.01]), np.zeros(0), plant.params, nxt)
        x = nxt.copy()
        ys.append(x[0])
    ref = [0.0, 0.0]
    for _ in range(300):
        ref.append(0.417 * ref[-1] + 0.102 * ref[-2] + 3.058 * 0.01)
    np.testing.assert_allclose(ys, ref[2:], rtol=1e-12)
    # and its DC gain, b1 / (1 - a1 - a2) = 6.358 rad/s per unit
    assert ys[-1] / 0.01 == pytest.approx(ARXParams().dc_gain(), rel=1e-9)


def test_state_space_output_is_the_speed():
    plant = state_space_plant()
    y = np.zeros(1)
    plant.output(np.array([0.3, -2.0]), np.array([1.5]), plant.params, y)
    assert y[0] == -2.0


def test_state_space_matrices_have_two_inputs_and_the_hand_load_gain():
    import control

    p = StateSpaceParams(R=2.0, L=0.4, kv=0.05, kt=0.07, J=0.02, B=0.3)
    A, B, C, D = p.matrices()
    assert A.shape == (2, 2) and B.shape == (2, 2) and C.shape == (1, 2) and D.shape == (1, 2)
    G = control.ss(A, B, C, D)
    assert G.ninputs == 2 and G.noutputs == 1
    dc = np.atleast_1d(np.squeeze(control.dcgain(G)))
    assert dc[1] == pytest.approx(-1.0 / (0.3 + 0.07 * 0.05 / 2.0), rel=1e-12)
    assert dc[0] == pytest.approx(0.07 / (2.0 * 0.3 + 0.07 * 0.05), rel=1e-12)  # k_t / (R B + k_t k_v)


def test_arx_sample_time_is_the_chapter_motor_period():
    # Eq. 25's period (the default 1 ms) is the T at which the chapter motor's semi-implicit
    # Euler form gives Eq. 25's printed numbers back
    T = ARXParams().sample_time
    assert T == CHAPTER_MOTOR["T"] == 1e-3
    a1, a2, b1 = semi_implicit_euler(chapter_motor(), T)
    assert (a1, a2, b1) == pytest.approx((0.417, 0.102, 3.058), rel=1e-12)


@pytest.mark.parametrize("name", ["R", "L", "kv", "kt", "J"])
@pytest.mark.parametrize("value", [0.0, -1.0, -0.5, math.nan, math.inf])
def test_state_space_positive_fields(name, value):
    with pytest.raises(ValueError, match=name):
        StateSpaceParams(**{name: value})


@pytest.mark.parametrize("value", [-1.0, -0.5, math.nan, math.inf])
def test_friction_must_be_finite_and_not_negative(value):
    with pytest.raises(ValueError, match="B="):
        StateSpaceParams(B=value)


def test_zero_friction_and_small_positive_values_are_allowed():
    p = StateSpaceParams(B=0.0, R=0.5, L=1e-3)
    assert (p.B, p.R, p.L) == (0.0, 0.5, 1e-3)
    assert ARXParams(sample_time=0.5).sample_time == 0.5


@pytest.mark.parametrize("value", [0.0, -1.0, -0.5, math.nan, math.inf])
def test_arx_sample_time_must_be_positive(value):
    with pytest.raises(ValueError, match="sample_time"):
        ARXParams(sample_time=value)


@pytest.mark.parametrize("name", ["a1", "a2", "b1"])
@pytest.mark.parametrize("value", [math.nan, math.inf])
def test_arx_coefficients_must_be_finite(name, value):
    with pytest.raises(ValueError, match=name):
        ARXParams(**{name: value})


def test_parameters_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        ARXParams().a1 = 0.5  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        StateSpaceParams().R = 0.5  # type: ignore[misc]


def test_chapter_motor_is_the_docstrings_small_motor_and_round_trips():
    m = chapter_motor()
    # the module's worked numbers (3 digits): R = 1.103 ohm, k_v = k_t = 0.1537, J = 5.03e-5, B = 5.03e-4
    assert (m.R, m.kv, m.J, m.B) == pytest.approx((1.103, 0.1537, 5.03e-5, 5.03e-4), rel=2e-3)
    assert m.kv == m.kt and m.L == 1e-3 and pytest.approx(10.0, rel=1e-12) == m.B / m.J
    # other assumptions still give Eq. 25 back at their own period
    for T, bj, L in ((2e-3, 0.0, 2e-3), (5e-4, 40.0, 1e-2)):
        p = chapter_motor(T=T, b_over_j=bj, L=L)
        assert semi_implicit_euler(p, T) == pytest.approx((0.417, 0.102, 3.058), rel=1e-10)
        assert p.L == L and pytest.approx(bj * p.J, rel=1e-12, abs=0.0) == p.B


def test_semi_implicit_euler_of_the_tutorial_motor_by_hand():
    p = StateSpaceParams()
    T = 0.01
    al, de = 1 - T * 1.0 / 0.5, 1 - T * 0.1 / 0.01
    be, ep, ga = T * 0.01 / 0.5, T * 0.01 / 0.01, T / 0.5
    assert semi_implicit_euler(p, T) == pytest.approx((al + de - be * ep, -al * de, ga * ep), rel=1e-12)


@pytest.mark.parametrize(
    ("kw", "what"),
    [
        ({"T": 0.0}, "T="),
        ({"T": -1e-3}, "T="),
        ({"T": math.nan}, "T="),
        ({"L": 0.0}, "L="),
        ({"L": -1e-3}, "L="),
        ({"L": math.inf}, "L="),
        ({"b_over_j": -1.0}, "b_over_j="),
        ({"b_over_j": math.nan}, "b_over_j="),
        ({"b_over_j": 1000.0}, "below 1"),  # T B/J = 1
        ({"b_over_j": 2000.0}, "below 1"),
        ({"a1": 3.0}, "no positive k_v"),
    ],
)
def test_chapter_motor_refusals(kw, what):
    with pytest.raises(ValueError, match=what):
        chapter_motor(**kw)


def test_chapter_motor_refuses_a_zero_back_emf_constant():
    # a2 = 0 and a1 = 1 - T B/J = 0.99 give k_v = (al + de - a1)/b1 = 0 exactly
    with pytest.raises(ValueError, match="no positive k_v"):
        chapter_motor(a1=0.99, a2=0.0)
