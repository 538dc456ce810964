"""The CTC error obeys (Lambda + d/dt)^3 e_int = 0 (Eq. 9) when the model is exact.

Set-up: the controller's model is the plant itself, no dead time (pure-delay actuator
with tau = 0), no noise, saturation far away (u_max = 1 s of pulse width, over 1000 x the
commands that occur), the true velocity instead of the difference estimate, and a direct
reference with its exact derivatives. In continuous time the inverse dynamics then cancel
the plant, alpha'' = alpha''_des, and e_int(t) = sum_l c_l t^l exp(-Lambda t) (Eqs. 11-12)
with c_0 = e_int(0) = 0, c_1 = e(0), c_2 = (e'(0) + 2 Lambda e(0)) / 2.

The sampled loop differs from that by O(Ts) (the command is held over a period while
F(alpha) and d alpha' change, and the controller integrates with the rectangle rule), so
the test checks a small absolute error at Ts = 1 ms *and* first-order convergence, which
a wrong model (the printed inverse gain, an error of the factor L^2) cannot pass.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from looplab.engine.mimo import simulate_system
from looplab.engine.references import smoothed_start_table
from looplab.engine.system import Sensors
from looplab.plants.birotor.model import TABLE2
from looplab.plants.birotor.setup import BirotorScenario
from looplab.plants.birotor.system import general_engine_records

LAM = 2.25
ALPHA0 = 10.0  # deg, the initial offset
T_END = 8.0  # s: e_int has decayed to < 1e-4 of its peak by then


def run(Ts, ref="constant", inverse_gain="consistent", lam=LAM):
    plant = TABLE2.replace(tau=0.0, actuator="delay", u_max=1.0)
    s = BirotorScenario(
        plant=plant,
        lam=lam,
        inverse_gain=inverse_gain,
        Ts=Ts,
        inner_step=Ts / 4,
        sigma=0.0,
        t_control=0.0,
        alpha0=ALPHA0,
        duration=T_END,
        metric_window=(0.0, T_END),
    )
    p, ctrl, _, loop, _, dist = general_engine_records(s)
    t = np.arange(int(math.floor(T_END / Ts + 1e-9))) * Ts
    if ref == "constant":
        vals = np.zeros((len(t), 3))
    else:  # 20 deg at 0.2 Hz: the reference's own derivatives enter through alpha''_N
        w, a = 2 * math.pi * 0.2, 20.0
        vals = np.column_stack([a * np.sin(w * t), a * w * np.cos(w * t), -a * w * w * np.sin(w * t)])
    ref = smoothed_start_table(p.outputs, vals, Ts)
    sensors = Sensors(velocity={"alpha": "angle_rate"})  # the true velocity
    r = simulate_system(p, ctrl, ref, loop, sensors, dist, seed=None, backend="numba")
    assert r.status == "ok"
    assert np.max(np.abs(r["u"])) < 1e-3  # far from the (removed) saturation
    e = r["alpha_ref"] - r["alpha"]
    # the integral of ref - y, by the trapezoid rule: O(Ts^2), finer than the loop's own O(Ts)
    e_int = cumulative_trapezoid(e, r.time, initial=0.0)
    e0, ed0 = vals[0, 0] - ALPHA0, vals[0, 1] - 0.0  # released at rest
    c = (0.0, e0, (ed0 + 2 * lam * e0) / 2)
    tt = r.time
    analytic = sum(c[l] * tt**l for l in range(3)) * np.exp(-lam * tt)
    return float(np.max(np.abs(e_int - analytic))), float(np.max(np.abs(analytic)))


@pytest.mark.parametrize("ref", ["constant", "sine"])
def test_error_integral_matches_eqs_11_12(ref):
    err1, peak = run(1e-3, ref)
    err2, _ = run(2e-3, ref)
    # tolerance: 1e-2 deg s is 0.6 % of the peak |e_int| (1.6 deg s); measured 5.7e-3 at 1 ms
    assert peak > 1.0
    assert err1 < 1e-2
    # the residual is the sampling error: halving Ts halves it (first order)
    assert 1.7 < err2 / err1 < 2.3


def test_wrong_inverse_gain_breaks_the_analytic_solution():
    # the printed gain 2L/A scales the commanded acceleration by L^2: the test above must see it
    err, _ = run(1e-3, inverse_gain="printed")
    assert err > 0.5
