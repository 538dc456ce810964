"""The spool lags of :mod:`looplab.plants.fluid_power.spool` against python-control: the lag
that settles within 5 % at the rated step time (Table 3 of the book's ch. 10: 60 ms) has
python-control's settling time there, and the hydraulic-cylinder plant's second-order spool
follows python-control's step response of the same transfer function."""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.plants.fluid_power.spool import first_order_tau, second_order_wn, settling_time_unit
from looplab.plants.hydraulic_cylinder import HydraulicCylinderParams, hydraulic_cylinder_plant

T_STEP = 0.060  # Table 3: setting time of a 0-100 % signal jump


def _settling(sys, t_end):
    import control

    t = np.linspace(0.0, t_end, 6001)
    return control.step_info(sys, T=t, SettlingTimeThreshold=0.05)["SettlingTime"], t[1] - t[0]


@pytest.mark.parametrize("zeta", [0.4, 0.7, 1.0, 1.6])
def test_second_order_settles_at_the_rated_step_time(zeta):
    import control

    wn = second_order_wn(T_STEP, zeta)
    ts, dt = _settling(control.tf([wn * wn], [1.0, 2 * zeta * wn, wn * wn]), 4 * T_STEP)
    assert abs(ts - T_STEP) <= 2 * dt
    # and a 10 % slower or faster spool does not
    ts2, _ = _settling(control.tf([(1.1 * wn) ** 2], [1.0, 2 * zeta * 1.1 * wn, (1.1 * wn) ** 2]), 4 * T_STEP)
    assert abs(ts2 - T_STEP) > 0.05 * T_STEP


def test_first_order_settles_at_the_rated_step_time():
    import control

    tau = first_order_tau(T_STEP)
    ts, dt = _settling(control.tf([1.0], [tau, 1.0]), 4 * T_STEP)
    assert abs(ts - T_STEP) <= 2 * dt
    # the plant's assumed 20 ms (t_step / 3) is the same reading to 0.2 %
    assert HydraulicCylinderParams().spool_tau == pytest.approx(tau, rel=2e-3)


def test_critically_damped_settling_time_is_the_closed_form_root():
    # (1 + t) exp(-t) = 0.05 at omega_n = 1: Lambert W's branch -1, t = -1 - W_-1(-0.05 / e)
    from scipy.special import lambertw

    want = -1.0 - lambertw(-0.05 / math.e, -1).real
    assert settling_time_unit(1.0) == pytest.approx(want, rel=1e-9)


def test_bad_spool_settings_are_one_line():
    with pytest.raises(ValueError, match="zeta"):
        settling_time_unit(0.0)
    with pytest.raises(ValueError, match="t_s"):
        first_order_tau(-1.0)


def test_plant_spool_follows_python_controls_step_response():
    """The fluid-power plant with ``spool="second-order"``: its spool states (x_v, its velocity)
    under a constant command integrated from its right-hand side equal python-control's step
    response of wn^2 / (s^2 + 2 zeta wn s + wn^2), wn from Table 3's 60 ms."""
    import control
    from scipy.integrate import solve_ivp

    prm = HydraulicCylinderParams(model="fluid-power", spool="second-order")
    plant = hydraulic_cylinder_plant(prm)
    assert plant.states[5] == "xd_v" and len(plant.x0) == 6
    wn = second_order_wn(T_STEP, prm.spool_zeta)
    u = 6.0  # V: the spool's target 0.6
    x = np.array(plant.x0, float)
    dx = np.zeros(6)

    def rhs(_t, z):
        x[0], x[5] = z
        plant.deriv(x, np.array([u]), np.zeros(1), plant.params, dx)
        return [dx[0], dx[5]]

    t = np.linspace(0.0, 0.15, 301)
    sol = solve_ivp(rhs, (0.0, 0.15), [0.0, 0.0], t_eval=t, rtol=1e-11, atol=1e-13, method="DOP853")
    zeta = prm.spool_zeta
    _, ref = control.step_response(control.tf([wn * wn], [1.0, 2 * zeta * wn, wn * wn]), T=t)
    assert np.max(np.abs(sol.y[0] - 0.6 * np.ravel(ref))) < 1e-8
    # the spool alone moves: it does not depend on the cylinder's states
    x[1:5] = [0.15, 0.03, 40e5, 10e5]
    assert rhs(0.0, [0.2, 1.5]) == pytest.approx([1.5, wn * wn * (0.6 - 0.2) - 2 * zeta * wn * 1.5], rel=1e-12)


def test_second_order_spool_runs_in_the_loop():
    from looplab.registry import simulate

    r = simulate(
        "hydraulic-cylinder",
        "pid",
        backend="python",
        **{"plant.model": "fluid-power", "plant.spool": "second-order", "scenario.duration": 1.0},
    )
    assert r.metrics["status"] == "ok"
    assert abs(np.asarray(r.signals["y_pot"])[-1] - 7.0) < 0.5
