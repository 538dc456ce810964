"""plants/birotor/system.py on small inputs, fast interpreted (the mutation run's first file):
the plant's adapters against the model's Eq. 20 kernel, the plant record against Table 2 and
the scenario it was made from, the four controller adapters against the controllers' own
steps, and the general engine's records of a scenario field by field."""

import types
from dataclasses import replace

import numpy as np
import pytest

from looplab.engine.frame import F_R, F_RD, F_RDD, F_V, F_Y, N_FRAME
from looplab.engine.mimo import simulate_system
from looplab.engine.references import smoothed_start_chirp, smoothed_steps
from looplab.plants.birotor import ctc, pid_ff, rfpt, smc
from looplab.plants.birotor import system as S
from looplab.plants.birotor.beyond import CTCRFPT, SMC
from looplab.plants.birotor.model import TABLE2, deriv, initial_state
from looplab.plants.birotor.setup import CTC_TS, SENSOR_RANGE, BirotorScenario
from looplab.signals.reference import PAPER_SCHEDULE, Chirp

X = np.array([12.0, -30.0, 2.1e-4, 1.7e-4])  # angle deg, rate deg/s, the two lag states s


@pytest.mark.parametrize("actuator", ["delay", "lag", "taylor"])
def test_plant_adapters_are_eq20_with_the_delayed_command(actuator):
    params = replace(TABLE2, actuator=actuator)
    p = params.pack()
    w = np.array([3e-3])
    plant = S.birotor_system(params)
    want = np.zeros(4)
    got = np.zeros(4)
    if actuator == "taylor":
        # the Taylor reading reads the command's rate: the plant declares it and passes uc[1]
        assert plant.deriv is S.birotor_deriv_rate and plant.input_rates
        deriv(X, 4.1e-4, -2e-3, w, p, want)
        S.birotor_deriv_rate(X, np.array([4.1e-4, -2e-3]), w, p, got)
        assert got[1] != 0.0
    else:
        assert plant.deriv is S.birotor_deriv and not plant.input_rates
        deriv(X, 4.1e-4, 0.0, w, p, want)
        # a second entry (a rate the engine would not pass here) is not read
        S.birotor_deriv(X, np.array([4.1e-4, 5e-4]), w, p, got)
    np.testing.assert_array_equal(got, want)
    y = np.zeros(1)
    S.birotor_output(X, np.zeros(1), p, y)
    assert y[0] == X[0]  # the tilt angle, deg


def test_plant_record_is_table2_and_the_sensor_range():
    plant = S.birotor_system(TABLE2)
    np.testing.assert_array_equal(plant.params, TABLE2.pack())
    np.testing.assert_array_equal(plant.x0, initial_state(TABLE2))
    assert plant.states == ("angle", "angle_rate", "a1", "a2")
    assert plant.inputs == ("u",) and plant.outputs == ("alpha",) and plant.disturbances == ("torque",)
    assert tuple(tuple(c) for c in plant.channels) == ((0, 0.08),)  # Table 2's dead time
    assert tuple(plant.u_min) == (-6e-4,) and tuple(plant.u_max) == (6e-4,)  # Table 2's u_max
    assert tuple(plant.y_limit) == (SENSOR_RANGE,) == (90.0,)
    assert plant.name == "birotor" and plant.units["alpha"] == "deg" and plant.units["torque"] == "N m"


def _frame(y, v, r, rd, rdd):
    """A frame of two outputs: the birotor's in column 0, another signal's in column 1 (a plant
    that also measures something else): the adapters read column 0 only."""
    fr = np.zeros((N_FRAME, 2))
    fr[F_Y], fr[F_V], fr[F_R], fr[F_RD], fr[F_RDD] = (y, -5.0), (v, 9.0), (r, 31.0), (rd, -2.0), (rdd, 7.0)
    return fr


def _controllers():
    model, Ts = TABLE2, CTC_TS
    return [
        (S.ctc_frame, ctc.ctc_step, ctc.ctc_params(2.25, model, Ts), np.zeros(ctc.N_STATE)),
        (
            S.pid_ff_frame,
            pid_ff.pid_ff_step,
            pid_ff.pid_ff_params(pid_ff.TABLE3, model),
            pid_ff.pid_ff_state(pid_ff.TABLE3),
        ),
        (S.smc_frame, smc.smc_step, smc.smc_params(smc.SMCParams(), model, Ts), np.zeros(smc.N_STATE)),
        (S.ctc_rfpt_frame, rfpt.ctc_rfpt_step, rfpt.rfpt_params(rfpt.RFPTParams(), model, Ts), np.zeros(rfpt.N_STATE)),
    ]


@pytest.mark.parametrize("k", range(4))
def test_controller_adapters_read_output_0_of_the_frame(k):
    """Each adapter is its controller's step on column 0's y, rate, reference and its two
    derivatives: periods with every row's value its own, a second output beside it."""
    frame_fn, step, p, s0 = _controllers()[k]
    # a second command slot beside it (a plant of two inputs): the adapter writes command 0 only
    s1, s2, u = s0.copy(), s0.copy(), np.array([0.0, -123.0])
    for i, (y, v, r, rd, rdd) in enumerate(
        [(1.0, 0.5, 3.0, 2.0, -1.0), (2.5, 8.0, 6.0, 1.5, 0.25), (4.0, 3.0, 7.0, -0.5, 4.0)]
    ):
        frame_fn(s1, p, _frame(y, v, r, rd, rdd), u)
        assert u[0] == step(s2, p, y, v, r, rd, rdd) and u[1] == -123.0, i
        np.testing.assert_array_equal(s1, s2)
    assert u[0] != 0.0


def test_controller_record_is_the_scenarios_ctc_or_pid_ff():
    s = BirotorScenario(lam=2.5, inverse_gain="printed", model=replace(TABLE2, A=2000.0))
    c = S.controller_record(s)
    assert c.step is S.ctc_frame and c.Ts == CTC_TS and c.name == "ctc"
    np.testing.assert_array_equal(c.params, ctc.ctc_params(2.5, s.model, CTC_TS, "printed"))
    np.testing.assert_array_equal(c.state0, np.zeros(ctc.N_STATE))
    assert c.info == {"lambda": 2.5, "inverse_gain": "printed"}
    s = s.replace(controller="pid-ff")
    c = S.controller_record(s)
    g = pid_ff.TABLE3
    assert c.step is S.pid_ff_frame and c.Ts == g.Ts == 0.008 and c.name == "pid-ff"
    np.testing.assert_array_equal(c.params, pid_ff.pid_ff_params(g, s.model))
    np.testing.assert_array_equal(c.state0, pid_ff.pid_ff_state(g))
    assert c.info == {"kp": g.kp, "ki": g.ki, "kd": g.kd, "td": g.td}
    # a scenario-like record with another controller (BirotorScenario refuses it itself)
    for name in ("smc", "bang-bang", "pid"):  # after, before and between the two in sort order
        other = types.SimpleNamespace(controller=name, period=0.016)
        with pytest.raises(ValueError, match=rf"^controller='{name}': allowed ctc, pid-ff$"):
            S.controller_record(other)


def test_records_of_the_paper_scenario():
    s = BirotorScenario(alpha0=3.0, disturbance=((10.0, 11.0, 2e-3),), sigma=0.3, oversample=2, quantization=0.01)
    plant, ctrl, ref, run, sensors, dist = S.general_engine_records(s)
    np.testing.assert_array_equal(plant.x0, [3.0, 0.0, 1.3e-4, 1.3e-4])  # at rest, rotors idling
    assert ctrl.step is S.ctc_frame and ctrl.Ts == CTC_TS
    want = smoothed_steps(("alpha",), {"alpha": [tuple(x) for x in PAPER_SCHEDULE]}, CTC_TS)
    assert ref.kernel is want.kernel
    np.testing.assert_array_equal(ref.params, want.params)
    assert run.duration == 85.0 and run.substeps == 4 and run.integrator == "rk4"  # 0.016 / 0.004
    assert run.t_control == 5.0 and tuple(run.metric_window) == (5.0, 85.0)
    assert (sensors.sigma, sensors.oversample, sensors.quantization) == (0.3, 2, 0.01)
    assert tuple(tuple(w) for w in dist.windows) == ((10.0, 11.0, 2e-3, "torque"),)
    assert S.general_engine_records(s) is S.general_engine_records(s)  # memoised
    # the paper's reference is the paper's schedule, whatever the steps field holds
    _, _, ref, _, _, _ = S.general_engine_records(s.replace(steps=((0.0, 0.0), (6.0, 10.0))))
    np.testing.assert_array_equal(ref.params, want.params)


def test_records_of_steps_and_chirp_and_a_coarse_inner_step():
    steps = ((0.0, 0.0), (6.0, 10.0))
    s = BirotorScenario(
        reference="steps", steps=steps, duration=9.0, metric_window=(6.0, 9.0), inner_step=0.05, integrator="euler"
    )
    _, _, ref, run, _, dist = S.general_engine_records(s)
    np.testing.assert_array_equal(ref.params, smoothed_steps(("alpha",), {"alpha": list(steps)}, CTC_TS).params)
    assert run.substeps == 1 and run.integrator == "euler"  # an inner step beyond the period: one
    assert tuple(run.metric_window) == (6.0, 9.0) and dist.windows == ()
    c = Chirp(f0=0.01, f1=0.2, duration=12.0, amplitude=15.0)
    s = BirotorScenario(reference="chirp", chirp=c, t_control=2.0)
    _, _, ref, run, _, _ = S.general_engine_records(s)
    want = smoothed_start_chirp(("alpha",), 0.01, 0.2, 12.0, 15.0, CTC_TS)
    assert ref.kernel is want.kernel
    np.testing.assert_array_equal(ref.params, want.params)
    assert run.duration == 14.0 and tuple(run.metric_window) == (2.0, 14.0)  # control start to the end


@pytest.mark.parametrize("spec", [SMC(), CTCRFPT()])
def test_records_of_a_beyond_controller_run_on_the_ctcs_scenario(spec):
    s = BirotorScenario(controller="pid-ff", duration=9.0, metric_window=(5.0, 9.0))
    _, ctrl, _, run, _, _ = S.general_engine_records(s, spec)
    assert ctrl.Ts == CTC_TS and run.substeps == 4  # the CTC's period, not the PID-FF's 0.008
    np.testing.assert_array_equal(ctrl.params, spec.record(TABLE2, CTC_TS, "consistent").params)


def test_run_is_the_records_run_with_seed_1():
    s = BirotorScenario(duration=1.0, t_control=0.5, metric_window=(0.5, 1.0), sigma=0.5)
    rec = S.general_engine_records(s)
    a = S.general_engine_run(s, backend="python")
    b = simulate_system(*rec, seed=1, backend="python")
    c = simulate_system(*rec, seed=2, backend="python")
    np.testing.assert_array_equal(a["alpha"], b["alpha"])
    np.testing.assert_array_equal(a["u"], b["u"])
    assert not np.array_equal(a["u"], c["u"])
