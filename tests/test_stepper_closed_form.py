"""PlantStepper (one engine lane's plant side, stepped from outside) against closed forms.

Integrators driven by known commands: ``x' = u`` gives ``x((k + 1) Ts) = x(k Ts) + u_k Ts``;
an output dead time of q periods delays the measurement by q periods (the first output
before that); a quantised sensor rounds to its grid; a velocity sensor reads the state;
``advance`` says False once a state is beyond ``x_limit`` (at the limit is still fine); a
plant that reads its command rates sees ``(u_k - u_{k-1}) / Ts``.
"""

from __future__ import annotations

import numpy as np
import pytest

from looplab.core.kernel import kernel
from looplab.engine.stepper import PlantStepper
from looplab.engine.system import Run, Sensors, SystemPlant

TS = 0.25


@kernel
def integrators2(x, uc, w, p, dx):
    dx[0] = uc[0]
    dx[1] = uc[1]


@kernel
def two_states(x, uc, p, y):
    y[0] = x[0]
    y[1] = x[1]


@kernel
def double_integrator(x, uc, w, p, dx):
    dx[0] = x[1]
    dx[1] = uc[0]


@kernel
def rate_reader(x, uc, w, p, dx):
    dx[0] = uc[1]


@kernel
def first_state(x, uc, p, y):
    y[0] = x[0]


def test_two_inputs_an_output_dead_time_and_a_quantised_sensor():
    plant = SystemPlant(
        integrators2,
        two_states,
        np.zeros(1),
        np.zeros(2),
        ("a", "b"),
        ("ua", "ub"),
        ("ya", "yb"),
        output_delay=(0.0, 2 * TS),
    )
    st = PlantStepper(plant, Run(duration=1.0, substeps=2), TS, sensors=Sensors(quantization=[0.0, 0.5]))
    n = 8
    for k in range(n):
        ym = st.measure(k)
        a, b = 1.0 * k * TS, -0.6 * k * TS
        np.testing.assert_allclose(st.y, [a, b], rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(st.output(), [a, b], rtol=1e-12, atol=1e-15)
        bd = -0.6 * (k - 2) * TS if k >= 2 else 0.0
        assert ym[0] == pytest.approx(a, rel=1e-12, abs=1e-15)
        assert ym[1] == 0.5 * np.floor(bd / 0.5 + 0.5)
        st.command(k, [1.0, -0.6])
        assert st.advance(k)
        np.testing.assert_allclose(st.applied, [1.0, -0.6], rtol=0)
    np.testing.assert_allclose(st.state, [n * TS, -0.6 * n * TS], rtol=1e-12)


def test_velocity_sensor_reads_the_state():
    plant = SystemPlant(double_integrator, first_state, np.zeros(1), np.zeros(2), ("pos", "vel"), ("u",), ("y",))
    st = PlantStepper(plant, Run(duration=1.0), TS, sensors=Sensors(velocity={"y": "vel"}))
    plain = PlantStepper(plant, Run(duration=1.0), TS)
    for k in range(4):
        for s in (st, plain):
            s.measure(k)
            s.command(k, 2.0)
            s.advance(k)
    np.testing.assert_allclose(st.velocities(), [2.0 * 4 * TS], rtol=1e-12)  # vel = 2 t
    np.testing.assert_array_equal(plain.velocities(), [0.0])
    assert st.state[0] == pytest.approx((4 * TS) ** 2, rel=1e-12)  # pos = t^2


def test_advance_says_when_a_state_leaves_x_limit():
    plant = SystemPlant(integrators2, two_states, np.zeros(1), np.zeros(2), ("a", "b"), ("ua", "ub"), ("ya", "yb"))
    st = PlantStepper(plant, Run(duration=1.0, x_limit=0.5), TS)
    ok = []
    for k in range(4):
        st.measure(k)
        st.command(k, [0.0, -1.0])  # b = -0.25, -0.5 (at the limit), -0.75, ...
        ok.append(st.advance(k))
    assert ok == [True, True, False, False]


def test_a_rate_reading_plant_sees_the_command_s_backward_difference():
    plant = SystemPlant(rate_reader, first_state, np.zeros(1), np.zeros(1), ("x",), ("u",), ("y",), input_rates=True)
    st = PlantStepper(plant, Run(duration=1.0), TS)
    u = [1.0, 4.0, 9.0, 16.0]
    for k, uk in enumerate(u):
        st.measure(k)
        st.command(k, uk)
        st.advance(k)
        prev = u[k - 1] if k else 0.0
        np.testing.assert_allclose(st.applied, [uk, (uk - prev) / TS], rtol=1e-12)
    assert st.state[0] == pytest.approx(u[-1], rel=1e-12)  # the rate telescopes
