"""PlantStepper's noise streams, output dead times and velocity sensors against closed forms.

References typed independently of the stepper: the sensor stream is numpy's
``default_rng(seed).standard_normal()`` (seed 0 when none is given, as simulate_system), the
process stream numpy's ``default_rng(SeedSequence(seed).spawn(1)[0])`` (looplab.engine.mimo's
process_seed), white noise of intensity q held over each inner step h as sqrt(q / h) n; an
output dead time of q periods shows y((k - q) Ts), and y(0) before the first q periods.
"""

from __future__ import annotations

import numpy as np
import pytest

from looplab.core.kernel import kernel
from looplab.engine.stepper import PlantStepper
from looplab.engine.system import Disturbances, Run, Sensors, SystemPlant

TS = 0.25


@kernel
def held(x, uc, w, p, dx):
    dx[0] = 0.0


@kernel
def integrator(x, uc, w, p, dx):
    dx[0] = uc[0]


@kernel
def noise_integrator(x, uc, w, p, dx):
    dx[0] = w[0]


@kernel
def rate_pair(x, uc, w, p, dx):
    dx[0] = uc[0]
    dx[1] = 0.0


@kernel
def first_state(x, uc, p, y):
    y[0] = x[0]


@kernel
def first_state_twice(x, uc, p, y):
    y[0] = x[0]
    y[1] = x[0]


def test_default_seed_is_numpy_s_default_rng_0():
    # a constant output y = 1.5 through a sensor of sigma 0.1: each period one draw
    plant = SystemPlant(held, first_state, np.zeros(1), np.array([1.5]), ("x",), ("u",), ("y",))
    sens = Sensors(sigma=0.1)
    st = PlantStepper(plant, Run(duration=1.0), TS, sensors=sens)
    st7 = PlantStepper(plant, Run(duration=1.0), TS, sensors=sens, seed=7)
    n = 6
    got = np.array([st.measure(k)[0] for k in range(n)])
    got7 = np.array([st7.measure(k)[0] for k in range(n)])
    np.testing.assert_allclose(got, 1.5 + 0.1 * np.random.default_rng(0).standard_normal(n), rtol=1e-12)
    np.testing.assert_allclose(got7, 1.5 + 0.1 * np.random.default_rng(7).standard_normal(n), rtol=1e-12)


@pytest.mark.parametrize("q", [1, 3])
def test_one_period_and_three_period_output_dead_times_with_a_nonzero_start(q):
    # x' = u = 1 from x(0) = 2: y(k Ts) = 2 + k Ts; the second output is delayed q periods,
    # the first not (q = 0 beside q > 0), and shows y(0) = 2 until k = q
    plant = SystemPlant(
        integrator,
        first_state_twice,
        np.zeros(1),
        np.array([2.0]),
        ("x",),
        ("u",),
        ("y0", "yq"),
        output_delay=(0.0, q * TS),
    )
    st = PlantStepper(plant, Run(duration=1.0), TS)
    for k in range(10):
        ym = st.measure(k)
        assert ym[0] == pytest.approx(2.0 + k * TS, rel=1e-12)
        assert ym[1] == pytest.approx(2.0 + max(k - q, 0) * TS, rel=1e-12)
        st.command(k, 1.0)
        assert st.advance(k)


def test_a_velocity_sensor_on_the_first_state():
    # the rate of output y is state 0 (x0' = u = 3 from x0(0) = 0.5): it reads x0 itself
    plant = SystemPlant(rate_pair, first_state, np.zeros(1), np.array([0.5, 0.0]), ("a", "b"), ("u",), ("y",))
    st = PlantStepper(plant, Run(duration=1.0), TS, sensors=Sensors(velocity={"y": "a"}))
    np.testing.assert_array_equal(st.velocities(), [0.5])
    for k in range(3):
        st.measure(k)
        st.command(k, 3.0)
        st.advance(k)
    np.testing.assert_allclose(st.velocities(), [0.5 + 3.0 * 3 * TS], rtol=1e-12)


def test_process_noise_is_the_process_stream_held_per_inner_step():
    # x' = w, white noise of intensity qn: each inner step h adds h sqrt(qn / h) n_i
    plant = SystemPlant(
        noise_integrator, first_state, np.zeros(1), np.zeros(1), ("x",), ("u",), ("y",), disturbances=("d",)
    )
    qn, nsub, seed = 0.8, 4, 5
    st = PlantStepper(plant, Run(duration=1.0, substeps=nsub), TS, seed=seed, dist=Disturbances(noise={"d": qn}))
    h = TS / nsub
    draws = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0]).standard_normal(3 * nsub)
    for k in range(3):
        st.measure(k)
        st.command(k, 0.0)
        assert st.advance(k)
        want = h * np.sqrt(qn / h) * draws[: (k + 1) * nsub].sum()
        assert st.state[0] == pytest.approx(want, rel=1e-12, abs=1e-15)
