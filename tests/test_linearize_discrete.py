"""Linearisation of discrete plants, and the operating point's refusals.

A discrete plant ``x+ = f(x, u)`` linearises to ``x+ = A x + B u`` on its own sample time:
its equilibrium is ``x+ = x``, its frequency response lies on the unit circle (``z = e^{j w
dt}``), a state that holds its value (``x+ = x``) takes no part in the input-output map. The
references are worked by hand: ``x+ = 0.8 x + 0.5 u`` has the equilibrium ``u = 0.4`` at
``x = 1`` and the transfer function ``0.5 / (z - 0.8)``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from looplab.engine.frame import F_R, F_Y
from looplab.engine.linearize import linearize_controller, linearize_plant, operating_point
from looplab.engine.system import SystemController
from looplab.plants.function import from_function

DT = 0.1


def first_order(x, u, a=0.8, b=0.5):
    return (a * x[0] + b * u[0],)


def biased(x, u, a=0.8, b=0.5, c=0.3):
    """x+ = a x + b u + c beta, beta+ = beta: a held bias the output reads through x."""
    return (a * x[0] + b * u[0] + c * x[1], x[1])


def _discrete(f, states=("x",)):
    return from_function(f, states, ["u"], ["x"], kind="discrete", sample_time=DT)


def test_a_discrete_plant_s_equilibrium_is_a_fixed_point():
    x, u = operating_point(_discrete(first_order), {"x": 1.0})
    assert x == pytest.approx([1.0], rel=1e-12)
    assert u == pytest.approx([(1.0 - 0.8) / 0.5], rel=1e-9)  # 0.4, not -1.6 (dx = 0)


def test_a_discrete_plant_linearises_on_its_sample_time():
    lp = linearize_plant(_discrete(first_order), at={"x": 1.0})
    assert lp.dt == DT
    np.testing.assert_allclose(lp.A, [[0.8]], rtol=1e-8)
    np.testing.assert_allclose(lp.B, [[0.5]], rtol=1e-8)
    np.testing.assert_allclose(lp.C, [[1.0]], rtol=1e-8)
    w = np.array([0.1, 3.0, 20.0, 31.0])
    z = np.exp(1j * w * DT)
    np.testing.assert_allclose(lp.frequency_response(w)[:, 0, 0], 0.5 / (z - 0.8), rtol=1e-7)
    assert lp.channel_ss().dt == DT and lp.ss.dt == DT


def test_a_held_state_of_a_discrete_plant_is_pruned():
    """beta+ = beta moves with nothing: the map u -> y is 0.5 / (z - 0.8) alone."""
    lp = linearize_plant(_discrete(biased, ("x", "beta")), x0=[1.0, 0.0], u0=[0.4])
    assert lp.states == ("x",)
    np.testing.assert_allclose(lp.A, [[0.8]], rtol=1e-8)
    full = linearize_plant(_discrete(biased, ("x", "beta")), x0=[1.0, 0.0], u0=[0.4], prune_states=False)
    np.testing.assert_allclose(full.A, [[0.8, 0.3], [0.0, 1.0]], rtol=1e-8, atol=1e-12)


def test_a_discrete_plant_is_sampled_already():
    lp = linearize_plant(_discrete(first_order), at={"x": 1.0})
    with pytest.raises(ValueError, match=r"^discretize: the plant is discrete already; use channel_ss\(\)$"):
        lp.discretize(0.3)
    with pytest.raises(ValueError, match=r"^Ts=0\.25: not a whole multiple of the plant's sample time 0\.1$"):
        lp.discretize(0.25)
    with pytest.raises(ValueError, match="pade: the plant is discrete"):
        lp.pade()


def test_the_linear_plant_is_a_frozen_record_with_the_plant_s_state_names():
    lp = linearize_plant(_discrete(first_order), at={"x": 1.0})
    with pytest.raises(dataclasses.FrozenInstanceError):
        lp.dt = 0.0
    assert list(lp.ss.state_labels) == ["x"]


# -- continuous plants: the point given, the refusals -------------------------------------------


def no_rest(x, u):
    """dx/dt = 1 + u^2 > 0: no equilibrium anywhere."""
    return (1.0 + u[0] * u[0],)


def no_rest_w(x, u, w):
    return (1.0 + u[0] * u[0] + w[0] * w[0],)


def lag(x, u):
    return (u[0] - x[0],)


def test_a_given_point_need_not_be_an_equilibrium():
    plant = from_function(no_rest, ["x"], ["u"], ["x"])
    lp = linearize_plant(plant, x0=[0.0], u0=[1.5])
    np.testing.assert_allclose(lp.B, [[2.0 * 1.5]], rtol=1e-8)
    assert lp.A[0, 0] == 0.0 and lp.dt == 0.0
    assert lp.channel_ss().dt == 0


def test_no_equilibrium_names_the_point():
    plant = from_function(no_rest, ["x"], ["u"], ["x"])
    with pytest.raises(ValueError) as err:
        operating_point(plant)
    assert str(err.value) == "--at the plant's initial state: no equilibrium of no_rest found there (is it reachable?)"
    with pytest.raises(ValueError) as err:
        operating_point(plant, {"x": 2.0})
    assert str(err.value) == "--at x=2: no equilibrium of no_rest found there (is it reachable?)"
    plant_w = from_function(no_rest_w, ["x"], ["u"], ["x"], disturbances=["d"])
    with pytest.raises(ValueError) as err:
        operating_point(plant_w, w0={"d": 0.5})
    assert str(err.value) == (
        "--at the plant's initial state with disturbances d=0.5: no equilibrium of no_rest_w found there (is it reachable?)"
    )


def test_w0_for_a_plant_without_disturbances_is_refused():
    plant = from_function(lag, ["x"], ["u"], ["x"])
    with pytest.raises(ValueError) as err:
        operating_point(plant, {"x": 1.0}, w0=[1.0])
    assert str(err.value) == "w0: 1 value(s) for the 0 disturbance input(s) of lag (none)"


def test_an_equilibrium_at_a_limit_is_taken_one_beyond_is_refused():
    plant = from_function(lag, ["x"], ["u"], ["x"], u_min=[-1.0], u_max=[2.0])
    for level in (2.0, -1.0):  # u = x at rest: exactly at the limit
        _x, u = operating_point(plant, {"x": level})
        assert u == pytest.approx([level], abs=1e-12)
    for level in (2.5, -1.5):
        with pytest.raises(
            ValueError, match=r"^--at: the equilibrium needs inputs \[.*\] beyond the limits \[-1\.0\]\.\.\[2\.0\]$"
        ):
            operating_point(plant, {"x": level})


def test_a_large_equilibrium_is_accepted_relative_to_its_size():
    """x = 12345.678 needs u = (0.3 x^2 + x) / 0.7 ~ 6.5e7: the residual's rounding (~3e-9
    here) is judged against the size of the point."""

    def quad(x, u):
        return (u[0] * 0.7 - x[0] * x[0] * 0.3 - x[0],)

    _x, u = operating_point(from_function(quad, ["x"], ["u"], ["x"]), {"x": 12345.678})
    assert u[0] == pytest.approx((0.3 * 12345.678**2 + 12345.678) / 0.7, rel=1e-12)


def test_a_controller_s_held_constant_is_no_mode_of_its_transfer_function():
    """u = g (1 + r - y) with the gain g kept in the controller's state (s+ = s): K(z) = -g,
    a static gain; the held state is a mode at z = 1 that K does not have."""

    def step(s, p, frame, u):
        u[0] = s[0] * (1.0 + frame[F_R, 0] - frame[F_Y, 0])

    ctrl = SystemController(step=step, params=np.zeros(1), state0=np.array([2.5]), Ts=0.1)
    K = linearize_controller(ctrl, [1.0])
    assert K.nstates == 0
    np.testing.assert_allclose(np.asarray(K.D), [[-2.5]], rtol=1e-8)


def test_an_input_given_in_at_is_held_there():
    """x' = u - x with u = 0.5 given: the equilibrium is x = 0.5 (no input left free)."""
    x, u = operating_point(from_function(lag, ["x"], ["u"], ["x"]), {"u": 0.5})
    assert x == pytest.approx([0.5], rel=1e-9) and u == pytest.approx([0.5], rel=1e-12)


def test_the_controller_is_linearised_after_its_start_up():
    """A controller whose gain is 1 in its first three periods and 4 after (a start-up of
    three periods, as a filter that fills its buffer): the default warm-up passes it, K = -4."""

    def step(s, p, frame, u):
        g = 1.0 if s[0] < 3.0 else 4.0
        s[0] = min(s[0] + 1.0, 3.0)
        u[0] = g * (frame[F_R, 0] - frame[F_Y, 0])

    ctrl = SystemController(step=step, params=np.zeros(1), state0=np.zeros(1), Ts=0.1)
    K = linearize_controller(ctrl, [1.0])
    np.testing.assert_allclose(np.asarray(K.D), [[-4.0]], rtol=1e-8)
    K0 = linearize_controller(ctrl, [1.0], warmup=0)
    np.testing.assert_allclose(np.asarray(K0.D), [[-1.0]], rtol=1e-8)
