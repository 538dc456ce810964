"""The general loop's kernels (engine/mimo_loop.py) on what its first tests left open, each
against a closed form worked by hand.

Open-loop commands (the controller applies its recorded reference, ``u_k = r_k``) on
integrators, so every command, state and metric is a sum written out below:

* ``ring_index(m, h)`` is ``m mod h`` for every ring size, not only powers of two;
* a quantised sensor rounds to the nearest step (a reading 0.47 steps above one is that step);
* a velocity sensor replaces the measurement's rate only: the measurement stays the output;
* with two inputs, the second input's command is traced in its own column and its total
  variation counted under its own name;
* the second of two rate channels, through a fractional dead time, holds the backward
  difference of the commands (not their value) before its switch;
* a measurement beyond its limit stops the run before that period's command: the saturated
  fraction counts the commands applied, not that period;
* a lane that stops leaves the lanes after it in the same call running that period.
"""

from __future__ import annotations

import numpy as np
import pytest

from looplab.core.kernel import kernel
from looplab.engine import mimo as M
from looplab.engine import mimo_loop as K
from looplab.engine.frame import F_R
from looplab.engine.mimo import simulate_system
from looplab.engine.references import recorded
from looplab.engine.system import Run, Sensors, SystemController, SystemPlant

# the plants of test_loop_output_delay (one copy): integrators and their outputs
from test_loop_output_delay import first_state, first_two_states, integrator, two_integrators


@kernel
def second_rate_and_value(x, uc, w, p, dx):
    """uc = (ch0, ch1, rate0, rate1): x0' = ch1's rate (x0 telescopes), x1' = ch1."""
    dx[0] = uc[3]
    dx[1] = uc[1]


@kernel
def apply_reference(s, p, frame, u):
    u[0] = frame[F_R, 0]


@kernel
def apply_reference_each(s, p, frame, u):
    u[0] = frame[F_R, 0]
    u[1] = frame[F_R, 1]


@kernel
def gain_times_reference(s, p, frame, u):
    u[0] = p[0] * frame[F_R, 0]


def _ctrl(ts, step=apply_reference, params=None):
    return SystemController(step, np.zeros(1) if params is None else np.asarray(params, float), np.zeros(1), ts)


def test_ring_index_is_m_mod_h_for_every_ring_size():
    """The docstring's contract, ``m mod h`` for ``m >= 0``, for rings of 1 to 17 slots: the
    bit mask is only a shortcut for powers of two (3, 7, 15 take the division too)."""
    for h in range(1, 18):
        for m in range(0, 40):
            assert K.ring_index(m, h) == m % h, (m, h)


def test_a_quantised_sensor_reads_the_nearest_step():
    """x(t) = 1.88 t sampled every 0.125: y_k = 0.235 k, i.e. 0, 0.47, 0.94, 1.41, 1.88, 2.35,
    2.82, 3.29 steps of 0.5; the nearest steps (typed): 0, 0, 1, 1, 2, 2, 3, 3."""
    ts, n, quant = 0.125, 8, 0.5
    plant = SystemPlant(integrator, first_state, np.zeros(1), np.zeros(1), ("x",), ("u",), ("y",))
    res = simulate_system(
        plant,
        _ctrl(ts),
        recorded(("y",), np.full(n, 1.88), ts),
        Run(duration=n * ts),
        sensors=Sensors(quantization=quant),
        backend="python",
    )
    np.testing.assert_allclose(res["y"], 0.235 * np.arange(n), rtol=1e-12)
    np.testing.assert_array_equal(res["y_meas"], [0.0, 0.0, 0.5, 0.5, 1.0, 1.0, 1.5, 1.5])


def test_the_second_input_is_traced_and_its_total_variation_counted():
    """u0 = 1 and u1 = r1 below on x_i' = u_i: u1's trace is r1, its total variation
    sum |r1_k - r1_{k-1}| (k >= 1) = 2 + 3 + 4 + 0 + 3 + 1 = 13, u0's 0; y1's IAE over the
    controlled periods sum |r1_k - y1_k| Ts with y1_k = Ts sum_{i<k} r1_i."""
    ts = 0.25
    r1 = np.array([0.0, 2.0, -1.0, 3.0, 3.0, 0.0, 1.0])
    n = r1.size
    ref = recorded(("y0", "y1"), np.column_stack([np.ones(n), r1]), ts)
    plant = SystemPlant(
        two_integrators, first_two_states, np.zeros(1), np.zeros(2), ("x0", "x1"), ("u0", "u1"), ("y0", "y1")
    )
    res = simulate_system(plant, _ctrl(ts, apply_reference_each), ref, Run(duration=n * ts), backend="python")
    np.testing.assert_array_equal(res["u1"], r1)
    np.testing.assert_array_equal(res["u0"], np.ones(n))
    mi = res.metrics["inputs"]
    assert mi["u1"]["total_variation"] == pytest.approx(13.0, rel=1e-12)
    assert mi["u0"]["total_variation"] == 0.0
    y1 = ts * np.concatenate([[0.0], np.cumsum(r1)[:-1]])  # 0, 0, 0.5, 0.25, 1.0, 1.75, 1.75
    np.testing.assert_allclose(res["y1"], y1, rtol=1e-12, atol=1e-15)
    iae1 = sum(abs(r1[k] - y1[k]) for k in range(n)) * ts
    assert res.metrics["outputs"]["y1"]["iae_control"] == pytest.approx(iae1, rel=1e-12)


def test_the_second_rate_channel_through_a_fractional_dead_time():
    """Channel 0 (u0) without dead time, channel 1 (u1) through d = Ts / 4; u1_k = (k + 1)^2.
    Over period k, channel 1 holds u1_{k-1} on [k Ts, k Ts + d) and u1_k after, its rate
    (u1_{k-1} - u1_{k-2}) / Ts and (u1_k - u1_{k-1}) / Ts (0 before the first command)."""
    ts, n, d = 0.5, 7, 0.125
    u1 = (np.arange(n) + 1.0) ** 2
    plant = SystemPlant(
        second_rate_and_value,
        first_two_states,
        np.zeros(1),
        np.zeros(2),
        ("x", "z"),
        ("u0", "u1"),
        ("y0", "y1"),
        channels=((0, 0.0), (1, d)),
        input_rates=True,
    )
    ref = recorded(("y0", "y1"), np.column_stack([np.full(n, 5.0), u1]), ts)
    res = simulate_system(
        plant, _ctrl(ts, apply_reference_each), ref, Run(duration=n * ts, substeps=2), backend="python"
    )

    def held(k):
        return u1[k] if k >= 0 else 0.0

    def rate(k):
        return (held(k) - held(k - 1)) / ts

    x = sum(d * rate(k - 1) + (ts - d) * rate(k) for k in range(n))
    z = sum(d * held(k - 1) + (ts - d) * held(k) for k in range(n))
    # the rate telescopes: x(n Ts) = u1_{n-2} (d / Ts) + u1_{n-1} (1 - d / Ts) = 36/4 + 49 * 3/4
    assert x == pytest.approx(45.75, rel=1e-12)
    assert res.final_state["x"] == pytest.approx(x, rel=1e-12)
    assert res.final_state["z"] == pytest.approx(z, rel=1e-12)


def test_a_measurement_beyond_its_limit_stops_the_run_before_that_command():
    """Commands 5 clipped to 2 on x' = u: y_k = 0.5 k passes the limit 1.2 at k = 3 (1.5), which
    stops the run at t = 0.75 before that period's command; the three commands applied (k = 0,
    1, 2) were all clipped: saturated fraction 3 / 3."""
    ts = 0.25
    plant = SystemPlant(
        integrator, first_state, np.zeros(1), np.zeros(1), ("x",), ("u",), ("y",), u_max=(2.0,), y_limit=(1.2,)
    )
    res = simulate_system(plant, _ctrl(ts), recorded(("y",), np.full(8, 5.0), ts), Run(duration=2.0), backend="python")
    assert res.status == "diverged"
    assert res.metrics["t_stop"] == pytest.approx(0.75, rel=1e-12)
    assert res.metrics["inputs"]["u"]["saturated_fraction"] == 1.0


def test_a_lane_that_stops_leaves_the_next_lane_running():
    """Two lanes in one call of the loop (as the compiled batch runs them): lane 0's gain is
    NaN, so its first command stops it (status bad command at t = 0); lane 1 (gain 1, r = 1 on
    x' = u) must still run every period: x(k Ts) = k Ts, x(T) = T, all n periods recorded."""
    ts, n = 0.25, 6
    plant = SystemPlant(integrator, first_state, np.zeros(1), np.zeros(1), ("x",), ("u",), ("y",))
    ctrl = _ctrl(ts, gain_times_reference, [1.0])
    ref = recorded(("y",), np.ones(n), ts)
    pk = M.pack(plant, ctrl, ref, Run(duration=n * ts), seed=0)
    per = [np.ascontiguousarray(np.stack([a, a])) for a in pk.per_run]
    per[K.R_CP][0, 0] = np.nan
    trace = np.zeros((2, pk.nrec, pk.ncol))
    met = np.zeros((2, pk.nmet))
    runs = (*per, trace, met)
    kw = M.sizes(pk, per)
    K.run_lanes(
        M.INTEGRATORS[pk.cfg[K.C_METHOD]],
        plant.deriv,
        plant.output,
        ctrl.step,
        ref.kernel,
        kw["nx"],
        kw["ny"],
        kw["nu"],
        kw["nc"],
        kw["nw"],
        kw["nb"],
        kw["driven"],
        kw["odelay"],
        kw["rates"],
        runs,
        pk.cfg,
        pk.shared,
    )
    assert met[0, K.MH_STATUS] == K.STATUS_BAD_COMMAND
    assert met[0, K.MH_TSTOP] == 0.0
    assert met[1, K.MH_STATUS] == K.STATUS_OK
    assert met[1, K.MH_NREC] == n
    assert per[K.R_X][1, 0] == pytest.approx(n * ts, rel=1e-12)
    np.testing.assert_allclose(trace[1, :, 0], np.arange(n) * ts, rtol=1e-12)  # every period's time
