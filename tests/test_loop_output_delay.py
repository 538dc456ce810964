"""The general loop's measurement path and input channels against closed forms.

Open-loop commands (the controller applies its recorded reference, ``u_k = r_k``) on
integrators, so every trace is worked by hand: RK4 is exact on piecewise-constant slopes
when every switch of a channel is an inner-step boundary (the loop splits steps there).

* an output dead time of q whole periods: the measurement of period k is the output of
  period k - q (the first output before that);
* a quantised sensor without noise reads ``quant * floor(y / quant + 1/2)``;
* a velocity sensor gives the controller the state itself as the measurement's rate;
* two inputs with different fractional dead times: each switch is its own step boundary;
* a command-rate channel through a fractional dead time: its value over each part of the
  period is the backward difference of the commands held then.
"""

from __future__ import annotations

import numpy as np
import pytest

from looplab.core.kernel import kernel
from looplab.engine.frame import F_R
from looplab.engine.mimo import simulate_system
from looplab.engine.references import recorded
from looplab.engine.system import Run, Sensors, SystemController, SystemPlant


@kernel
def integrator(x, uc, w, p, dx):
    dx[0] = uc[0]


@kernel
def two_integrators(x, uc, w, p, dx):
    dx[0] = uc[0]
    dx[1] = uc[1]


@kernel
def double_integrator(x, uc, w, p, dx):
    dx[0] = x[1]
    dx[1] = uc[0]


@kernel
def rate_and_value(x, uc, w, p, dx):
    """x0' = the channel's rate, x1' = the channel: x0 telescopes, x1 integrates."""
    dx[0] = uc[1]
    dx[1] = uc[0]


@kernel
def first_state(x, uc, p, y):
    y[0] = x[0]


@kernel
def first_two_states(x, uc, p, y):
    y[0] = x[0]
    y[1] = x[1]


@kernel
def apply_reference(s, p, frame, u):
    for j in range(u.shape[0]):
        u[j] = frame[F_R, 0]


@kernel
def apply_reference_each(s, p, frame, u):
    u[0] = frame[F_R, 0]
    u[1] = frame[F_R, 1]


def _ctrl(ts, step=apply_reference):
    return SystemController(step, np.zeros(1), np.zeros(1), ts)


@pytest.mark.parametrize("q", [1, 2, 3])
def test_an_output_dead_time_delays_the_measurement_by_whole_periods(q):
    ts, n = 0.25, 10
    plant = SystemPlant(
        integrator, first_state, np.zeros(1), np.zeros(1), ("x",), ("u",), ("y",), output_delay=(q * ts,)
    )
    res = simulate_system(plant, _ctrl(ts), recorded(("y",), np.ones(n), ts), Run(duration=n * ts), backend="python")
    t = np.arange(n) * ts
    np.testing.assert_allclose(res["y"], t, rtol=1e-12)  # the true output: x(t) = t
    want = np.array([(k - q) * ts if k >= q else 0.0 for k in range(n)])
    np.testing.assert_allclose(res["y_meas"], want, rtol=1e-12, atol=1e-15)


def test_a_quantised_sensor_without_noise_rounds_to_its_grid():
    ts, n, quant = 0.125, 12, 0.5
    plant = SystemPlant(integrator, first_state, np.zeros(1), np.zeros(1), ("x",), ("u",), ("y",))
    res = simulate_system(
        plant,
        _ctrl(ts),
        recorded(("y",), np.full(n, 1.3), ts),  # x(t) = 1.3 t
        Run(duration=n * ts),
        sensors=Sensors(quantization=quant),
        backend="python",
    )
    y = 1.3 * np.arange(n) * ts
    np.testing.assert_allclose(res["y"], y, rtol=1e-12)
    np.testing.assert_allclose(res["y_meas"], quant * np.floor(y / quant + 0.5), rtol=0, atol=0)


def test_a_velocity_sensor_gives_the_state_as_the_rate():
    """x'' = u with u = 1: the measured rate is v(t) = t, not the difference quotient, and the
    measurement stays the position t^2 / 2 (the rate does not overwrite it)."""
    ts, n = 0.25, 8
    plant = SystemPlant(double_integrator, first_state, np.zeros(1), np.zeros(2), ("pos", "vel"), ("u",), ("y",))
    res = simulate_system(
        plant,
        _ctrl(ts),
        recorded(("y",), np.ones(n), ts),
        Run(duration=n * ts),
        sensors=Sensors(velocity={"y": "vel"}),
        backend="python",
    )
    t = np.arange(n) * ts
    np.testing.assert_allclose(res["y_meas_rate"], t, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(res["y"], t * t / 2, rtol=1e-12)
    np.testing.assert_allclose(res["y_meas"], t * t / 2, rtol=1e-12, atol=1e-15)


def test_two_fractional_dead_times_each_switch_at_its_instant():
    """Unit commands from t = 0 through dead times 0.1 and 0.3 (Ts = 0.5, one inner step):
    x_i(t) = t - d_i after d_i, exactly."""
    ts, n, d = 0.5, 6, (0.1, 0.3)
    plant = SystemPlant(
        two_integrators,
        first_two_states,
        np.zeros(1),
        np.zeros(2),
        ("x0", "x1"),
        ("u0", "u1"),
        ("y0", "y1"),
        channels=((0, d[0]), (1, d[1])),
    )
    ref = recorded(("y0", "y1"), np.ones((n, 2)), ts)
    res = simulate_system(plant, _ctrl(ts, apply_reference_each), ref, Run(duration=n * ts), backend="python")
    T = n * ts
    assert res.final_state["x0"] == pytest.approx(T - d[0], rel=1e-12)
    assert res.final_state["x1"] == pytest.approx(T - d[1], rel=1e-12)
    t = np.arange(n) * ts
    np.testing.assert_allclose(res["x1"], np.maximum(t - d[1], 0.0), rtol=1e-12, atol=1e-15)


def test_the_rate_channel_through_a_fractional_dead_time():
    """Commands u_k = (k + 1)^2; dead time d = 0.25 Ts... over period k the channel holds
    u_{k-1} on [k Ts, k Ts + d) and u_k after, its rate (u_{k-1} - u_{k-2}) / Ts and
    (u_k - u_{k-1}) / Ts (u before the first command 0)."""
    ts, n, d = 0.5, 7, 0.125
    u = (np.arange(n) + 1.0) ** 2
    plant = SystemPlant(
        rate_and_value,
        first_state,
        np.zeros(1),
        np.zeros(2),
        ("x", "z"),
        ("u",),
        ("y",),
        channels=((0, d),),
        input_rates=True,
    )
    res = simulate_system(plant, _ctrl(ts), recorded(("y",), u, ts), Run(duration=n * ts, substeps=2), backend="python")

    def held(k):
        return u[k] if k >= 0 else 0.0

    def rate(k):
        return (held(k) - held(k - 1)) / ts

    x = sum(d * rate(k - 1) + (ts - d) * rate(k) for k in range(n))
    z = sum(d * held(k - 1) + (ts - d) * held(k) for k in range(n))
    assert res.final_state["x"] == pytest.approx(x, rel=1e-12)
    assert res.final_state["z"] == pytest.approx(z, rel=1e-12)
    # the rate telescopes: x(n Ts) = u_{n-2} (d/Ts) + u_{n-1} (1 - d/Ts)
    assert x == pytest.approx(u[n - 2] * d / ts + u[n - 1] * (1 - d / ts), rel=1e-12)
