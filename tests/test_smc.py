"""The sliding-mode controller of Eq. 13 against the analytic solution of Eq. 13b."""

from dataclasses import replace

import numpy as np
import pytest

from looplab.engine.mimo import simulate_system
from looplab.engine.references import smoothed_start_table
from looplab.engine.system import Sensors
from looplab.plants.birotor.beyond import SMC, build_with, simulate_with
from looplab.plants.birotor.model import TABLE2
from looplab.plants.birotor.setup import BirotorScenario
from looplab.plants.birotor.smc import SMCParams, boundary_layer_solution

LAM, K, W, TS = 2.25, 60.0, 6.0, 1e-3


def _exact_run(k=K, w=W, step=30.0, duration=6.0):
    """Exact model, no delay, noise or saturation; the velocity is the plant's (no
    difference), a constant reference ``step`` deg away from the start."""
    plant = TABLE2.replace(tau=0.0, u_max=1.0)
    s = BirotorScenario(plant=plant, sigma=0.0, Ts=TS, inner_step=TS / 2, t_control=0.0, duration=duration)
    pl, ctrl, _, loop, _, dist = build_with(s, SMC(lam=LAM, k=k, w=w))
    n = int(round(duration / TS))
    ref = smoothed_start_table(pl.outputs, np.tile([step, 0.0, 0.0], (n, 1)), TS)
    pl = replace(pl, u_min=(-1e9,), u_max=(1e9,))
    sensors = Sensors(velocity={"alpha": "angle_rate"})  # the plant's velocity
    r = simulate_system(pl, ctrl, ref, loop, sensors, dist, seed=None, backend="python")
    e = r["alpha_ref"] - r["alpha"]
    # Eq. 13a, the controller's e_int
    S = (r["alpha_ref_d"] - r["alpha_meas_rate"]) + 2 * LAM * e + LAM**2 * np.cumsum(e) * TS
    return r.time - r.time[0], S


def test_S_follows_eq13b_into_the_boundary_layer():
    t, S = _exact_run()
    an = boundary_layer_solution(S[0], t, K, W)
    assert S[0] > 20 * W  # starts far outside the boundary layer: the reaching phase at rate K
    np.testing.assert_allclose(S, an, atol=0.005 * S[0])
    # reaching time (|S| = w) as Eq. 13b predicts: w asinh(sinh(S0/w) e^{-K t/w}) = w
    t_reach = W / K * (np.log(np.sinh(S[0] / W)) - np.log(np.sinh(1.0)))
    inside = t[np.argmax(np.abs(S) <= W)]
    assert abs(inside - t_reach) < 0.01
    # then held in the layer and decaying at the rate K / w
    assert np.all(np.abs(S[t > t_reach + 0.05]) < W)


def test_a_10_percent_error_in_K_is_seen():
    t, S = _exact_run(k=1.1 * K)
    an = boundary_layer_solution(S[0], t, K, W)
    assert np.max(np.abs(S - an)) > 0.02 * S[0]


def test_boundary_layer_solution_overflow_safe():
    t = np.linspace(0, 2, 5)
    a = boundary_layer_solution(5000.0, t, 100.0, 1.0)
    np.testing.assert_allclose(a, 5000.0 - 100.0 * t, rtol=1e-9)


@pytest.mark.parametrize("field, value", [("k", 0.0), ("w", -1.0), ("lam", float("nan"))])
def test_bad_parameters(field, value):
    with pytest.raises(ValueError, match=field):
        SMCParams(**{field: value})


def test_backends_bit_identical():
    s = BirotorScenario(duration=20.0)
    a = simulate_with(s, SMC(), seed=3, backend="python", record=False)
    b = simulate_with(s, SMC(), seed=3, backend="numba", record=False)
    assert a.metrics == b.metrics
    assert a.metrics["status"] == "ok"


def test_exported_program_steps_equal_the_simulator_in_micropython():
    """The board program's controller step (looplab export micropython --controller smc),
    in a real MicroPython interpreter, on the inputs of a simulated run: equal to CPython's
    to 1e-9 and, where unsaturated, to the engine's command bit for bit."""
    _exported_steps_equal("smc", SMC(lam=2.5, k=300.0, w=100.0))


def _exported_steps_equal(controller, spec):
    from looplab.deploy.export import ExportSpec, generate
    from looplab.deploy.export.micropython import unavailable_reason
    from looplab.deploy.export.replay import load_program, micropython_steps

    why = unavailable_reason()
    if why is not None:
        pytest.skip(why)
    s = BirotorScenario(duration=40.0, metric_window=(5.0, 40.0))
    res = simulate_with(s, spec, seed=1)
    k0 = int(np.ceil(s.t_control / s.Ts - 1e-9))
    rows = np.column_stack(
        [res[n][k0:] for n in ("alpha_meas", "alpha_meas_rate", "alpha_ref", "alpha_ref_d", "alpha_ref_dd")]
    )
    src = generate(ExportSpec(target="micropython", controller=controller, beyond=spec, lam=spec.lam))
    ns = load_program(src)
    st = list(ns["CTRL_STATE0"])
    u_cpy = np.array([ns["CONTROLLER_STEP"](st, ns["CTRL_PARAMS"], *map(float, r)) for r in rows])
    u_mpy = micropython_steps(src, rows)
    assert len(u_mpy) == len(rows) > 2000
    assert np.max(np.abs(u_mpy - u_cpy)) / np.max(np.abs(u_cpy)) <= 1e-9
    free = np.abs(u_cpy) < s.plant.u_max
    np.testing.assert_array_equal(u_cpy[free], res["u"][k0:][free])
