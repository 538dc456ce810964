"""One controller frame (looplab.engine.frame) in the general engine, the HIL host and the
board programs: fed the same measurements, the three issue the same commands bit for bit,
including a tick without a measurement (the rate spans the gap) and a measurement beyond
the angle limit (safe output before commanding). The engine is the general one
(:func:`looplab.plants.birotor.system.general_engine_run`, interpreted: the kernels as
written), the board program runs in CPython and in the real MicroPython."""

import binascii
import math
import shutil

import numpy as np
import pytest

from looplab.cli.rig_birotor import host_case, virtual_rig
from looplab.core.kernel import compiled
from looplab.deploy.export import ExportSpec, generate
from looplab.deploy.export.micropython import find_port, run_micropython
from looplab.deploy.export.replay import load_program
from looplab.deploy.hil import protocol as P
from looplab.deploy.hil.bench import run_in_process
from looplab.deploy.hil.host import HostCore
from looplab.engine.frame import (
    F_R,
    F_RDD,
    F_V,
    FAULT_LIMIT,
    FAULT_NONE,
    N_FRAME,
    N_FS,
    controller_frame,
    frame_reset,
    frame_skip,
)
from looplab.engine.stepper import PlantStepper
from looplab.plants.birotor.model import TABLE2
from looplab.plants.birotor.setup import SENSOR_RANGE, BirotorScenario
from looplab.plants.birotor.system import general_engine_records, general_engine_run

KSTART = 313  # 5 s of spin-up at 16 ms


def _engine(s, seed):
    return general_engine_run(s, seed=seed, backend="python")


def _host(s, ys, skip=()):
    """Commands {tick: (u, flags)} of a lock-step HostCore fed ``ys`` (ticks in ``skip``
    never arrive), and the host."""
    host = HostCore(host_case(s), session=7)
    host.hello(0.0)
    m = s.controller_model
    host.receive(P.encode(P.Params(7, host.ts, m.u_lowest, m.u_max, host.n, flags=P.PF_LOCKSTEP), 0), 0.0)
    parser, out = P.Parser(), {}
    for k, y in enumerate(ys):
        if k in skip:
            continue
        for fr in parser.feed(b"".join(host.receive(P.encode(P.Measurement(k, float(y)), k + 1), k * host.ts))):
            if isinstance(fr.msg, P.Command):
                out[fr.msg.tick] = (fr.msg.u, fr.msg.flags)
    return out, host


def _board(src, ys, skip=()):
    """Commands of the exported program's Loop (CPython) fed ``ys``; and the loop."""
    ns = load_program(src)
    loop = ns["Loop"]()
    u = []
    for k, y in enumerate(ys):
        sp = ns["schedule_level"](loop.k * ns["TS"])
        if k in skip:
            loop.skip(sp)
            u.append(math.nan)
        else:
            u.append(loop.step(float(y), sp)[0])
    return np.array(u), loop


BOARD_REPLAY = """
import prog, struct, binascii
raw = binascii.unhexlify(open('/y.hex').read())
skip = SKIP
loop = prog.Loop()
out = []
for i in range(len(raw) // 8):
    y = struct.unpack_from('<d', raw, 8 * i)[0]
    sp = prog.schedule_level(loop.k * prog.TS)
    if i in skip:
        loop.skip(sp)
        out.append(struct.pack('<d', float('nan')))
    else:
        out.append(struct.pack('<d', loop.step(y, sp)[0]))
print(binascii.hexlify(b''.join(out)).decode())
print(loop.fault)
"""


def _micropython_board(src, ys, skip=()):
    if shutil.which("node") is None or find_port() is None:
        pytest.skip("MicroPython (npm WebAssembly port under Node.js) is not installed: run `npm ci`")
    hexin = binascii.hexlify(np.ascontiguousarray(ys, dtype="<f8").tobytes()).decode()
    out = run_micropython(
        BOARD_REPLAY.replace("SKIP", repr(set(skip)) if skip else "set()"), files={"/lib/prog.py": src, "/y.hex": hexin}
    ).splitlines()
    return np.frombuffer(binascii.unhexlify(out[0].strip()), dtype="<f8"), (out[1] if len(out) > 1 else "")


def _frame_direct(s, ys, skip=(), numba=False):
    """The general frame kernel itself with the engine's records, driven as the host drives
    it (interpreted, or its numba twin): commands, rates and faults per tick."""
    plant, ctrl, ref, run, _, _ = general_engine_records(s)
    kstart = int(math.ceil(run.t_control / ctrl.Ts - 1e-9))
    frame, skipf, step, refk = controller_frame, frame_skip, ctrl.step, ref.kernel
    if numba:
        frame, skipf, step, refk = compiled(frame), compiled(skipf), compiled(step), compiled(refk)
    cs, rs = ctrl.state0.copy(), ref.state0.copy()
    fs, fr = np.zeros(N_FS + 1), np.zeros((N_FRAME, 1))
    frame_reset(fs)
    u, uc = np.zeros(1), np.zeros(1)
    vsrc = np.full(1, -1, dtype=np.int64)
    umin, umax, ylim = np.array(plant.u_min), np.array(plant.u_max), np.array(plant.y_limit)
    out_u, out_v, faults = [], [], []
    for k, y in enumerate(ys):
        if k in skip:
            skipf(refk, rs, ref.params, fs, fr, k, ctrl.Ts, k >= kstart)
            out_u.append(math.nan)
            out_v.append(math.nan)
            faults.append(FAULT_NONE)
            continue
        f = frame(
            step, refk, cs, ctrl.params, rs, ref.params, fs, fr, np.array([float(y)]), np.zeros(1), vsrc, u, uc, k,
            ctrl.Ts, k >= kstart, umin, umax, ylim, 1, 1,
        )  # fmt: skip
        out_u.append(uc[0])
        out_v.append(fr[F_V, 0])
        faults.append(f)
    return np.array(out_u), np.array(out_v), np.array(faults)


def _host_u(cmds, n):
    return np.array([cmds[k][0] if k in cmds else math.nan for k in range(n)])


def test_engine_host_and_board_issue_the_same_commands():
    """The general engine's measured angles through the host, the board (CPython and
    MicroPython) and the frame kernel's numba twin: the engine's commands, bit for bit,
    spin-up and saturation included; the host's rates and references are the engine's."""
    s = BirotorScenario(controller="ctc", lam=2.25, duration=12.0, metric_window=(5.0, 12.0))
    nat = _engine(s, seed=3)
    ys, u_eng = nat["alpha_meas"], nat["u"]
    src = generate(ExportSpec(lam=2.25, setpoint="schedule"))
    cmds, host = _host(s, ys)
    np.testing.assert_array_equal(_host_u(cmds, len(ys)), u_eng)
    rec = host.result().signals
    for ours, theirs in (("v_est", "meas_rate"), ("ref", "ref"), ("ref_d", "ref_d"), ("ref_dd", "ref_dd")):
        np.testing.assert_array_equal(rec[ours], nat[f"alpha_{theirs}"], err_msg=ours)
    u_b, loop = _board(src, ys)
    np.testing.assert_array_equal(u_b, u_eng)
    assert loop.fr[F_R, 0] == nat["alpha_ref"][-1] and loop.fr[F_RDD, 0] == nat["alpha_ref_dd"][-1]
    np.testing.assert_array_equal(_frame_direct(s, ys, numba=True)[0], u_eng)
    u_mpy, fault = _micropython_board(src, ys)
    np.testing.assert_array_equal(u_mpy, u_eng)
    assert fault == "" and np.all(u_eng[:KSTART] == 0.0) and np.any(np.abs(u_eng) == s.plant.u_max)


def test_pid_ff_board_and_host_issue_the_engines_commands():
    """The PID-FF (its own 8 ms period, Table 3) through the same frame: host and board
    (CPython, MicroPython) equal the general engine bit for bit."""
    s = BirotorScenario(controller="pid-ff", duration=8.0, metric_window=(5.0, 8.0))
    nat = _engine(s, seed=2)
    ys, u_eng = nat["alpha_meas"], nat["u"]
    cmds, _ = _host(s, ys)
    np.testing.assert_array_equal(_host_u(cmds, len(ys)), u_eng)
    src = generate(ExportSpec(controller="pid-ff", setpoint="schedule", target="micropython"))
    np.testing.assert_array_equal(_board(src, ys)[0], u_eng)
    np.testing.assert_array_equal(_micropython_board(src, ys)[0], u_eng)
    assert np.all(u_eng[:625] == 0.0) and u_eng[625] != 0.0


def test_a_tick_without_measurement_the_rate_spans_the_gap():
    """Tick 400 lost (host) or overrun (board): the reference still advances, the next rate
    is (y401 - y399) / (2 Ts); host, board (CPython, MicroPython) and the frame kernel
    (interpreted and compiled) agree bit for bit."""
    s = BirotorScenario(controller="ctc", lam=2.25, duration=8.0, metric_window=(5.0, 8.0))
    ys = _engine(s, seed=5)["alpha_meas"]
    skip = (400,)
    u_py, v_py, _ = _frame_direct(s, ys, skip)
    u_nb, v_nb, _ = _frame_direct(s, ys, skip, numba=True)
    np.testing.assert_array_equal(u_nb, u_py)
    np.testing.assert_array_equal(v_nb, v_py)
    assert v_py[401] == (ys[401] - ys[399]) / (2 * s.period)
    assert v_py[402] == (ys[402] - ys[401]) / s.period
    cmds, host = _host(s, ys, skip)
    u_host = _host_u(cmds, len(ys))
    np.testing.assert_array_equal(np.delete(u_host, skip), np.delete(u_py, skip))
    np.testing.assert_array_equal(np.delete(host.result().signals["v_est"], skip), np.delete(v_py, skip))
    src = generate(ExportSpec(lam=2.25, setpoint="schedule"))
    np.testing.assert_array_equal(_board(src, ys, skip)[0], u_py)
    np.testing.assert_array_equal(_micropython_board(src, ys, skip)[0], u_py)
    # without the gap the commands after it differ: the test sees the rule
    assert not np.array_equal(_frame_direct(s, ys)[0][401:], u_py[401:])


def test_a_measurement_beyond_the_limit_trips_all_three_at_the_same_tick():
    """CTC at Lambda = 10 diverges. The engine stops at the first tick K whose MEASUREMENT
    (noise included) is beyond the sensor range, before commanding. That measurement is
    the plant stepper's (the engine's plant, driven with the engine's commands, measures
    what the engine's loop measured up to K); the host and the board, fed the engine's
    measurements and that one, issue the engine's commands until K and the safe output
    u = 0 at K (latched after it)."""
    s = BirotorScenario(controller="ctc", lam=10.0, duration=12.0, metric_window=(5.0, 12.0))
    nat = _engine(s, seed=1)
    assert nat.status == "diverged"
    K = len(nat.time)
    assert nat.metrics["t_stop"] == K * s.period  # the period of the tripping measurement: not recorded
    plant, ctrl, _, run, sensors, dist = general_engine_records(s)
    st = PlantStepper(plant, run, ctrl.Ts, sensors, seed=1, dist=dist)
    for k in range(K):
        assert st.measure(k)[0] == nat["alpha_meas"][k] and st.y[0] == nat["alpha"][k]
        st.command(k, [nat["u"][k]])
        st.advance(k)
    ym_k = st.measure(K)[0]
    assert abs(ym_k) > SENSOR_RANGE and np.all(np.abs(nat["alpha_meas"]) <= SENSOR_RANGE)
    ys = np.append(nat["alpha_meas"], ym_k)
    u_eng = nat["u"]
    cmds, host = _host(s, ys)
    np.testing.assert_array_equal(_host_u(cmds, len(ys))[:K], u_eng)
    assert cmds[K] == (0.0, P.CF_SAFE) and host.status == "diverged"
    assert any(e["event"] == "diverged" and e["tick"] == K for e in host.events)
    u_f, _, faults = _frame_direct(s, ys)
    np.testing.assert_array_equal(u_f[:K], u_eng)
    assert u_f[K] == 0.0 and faults[K] == FAULT_LIMIT and np.all(faults[:K] == FAULT_NONE)
    src = generate(ExportSpec(lam=10.0, setpoint="schedule"))
    u_b, loop = _board(src, ys)
    np.testing.assert_array_equal(u_b[:K], u_eng)
    assert u_b[K] == 0.0 and loop.fault.startswith("angle")
    u_mpy, fault = _micropython_board(src, np.append(ys, [0.0, 0.0]))  # latched: 0 after it too
    np.testing.assert_array_equal(u_mpy[:K], u_eng)
    assert np.all(u_mpy[K:] == 0.0) and fault.startswith("angle")


@pytest.mark.parametrize("controller, actuator", [("ctc", "delay"), ("pid-ff", "lag"), ("ctc", "taylor")])
def test_lockstep_rig_and_host_reproduce_the_general_engine(controller, actuator):
    """The virtual rig (the engine's plant through engine.stepper) and the host (the engine's
    frame) in lock-step: every trace of the general engine's run, bit for bit, the Taylor
    reading of the actuator (it reads the command's rate) included."""
    plant = TABLE2.replace(actuator=actuator)
    s = BirotorScenario(plant=plant, controller=controller, duration=7.0, metric_window=(5.0, 7.0))
    nat = _engine(s, seed=4)
    res, rig, _ = run_in_process(HostCore(host_case(s)), virtual_rig(plant, seed=4, lockstep=True))
    assert res.status == "ok" and nat.status == "ok"
    for ours, theirs in (
        ("y", "alpha"),
        ("y_meas", "alpha_meas"),
        ("v_est", "alpha_meas_rate"),
        ("ref", "alpha_ref"),
        ("ref_d", "alpha_ref_d"),
        ("ref_dd", "alpha_ref_dd"),
        ("u", "u"),
    ):
        np.testing.assert_array_equal(res[ours], nat[theirs], err_msg=ours)
    applied = [a[1] for a in rig.applied]  # the last command may still be on the wire at BYE
    assert len(applied) >= len(nat.time) - 1
    np.testing.assert_array_equal(applied, nat["u"][: len(applied)])
    assert res.metrics["iae"] == pytest.approx(nat.metrics["iae"], rel=1e-12)


def test_board_limits_are_the_engines():
    """The program saturates to the general engine's command limits and trips at the sensor
    range, as the engine does; an angle limit beyond the sensor's range is refused."""
    plant = general_engine_records(BirotorScenario())[0]
    ns = load_program(generate(ExportSpec()))
    assert ([ns["U_SAT_MIN"]], [ns["U_SAT_MAX"]]) == (list(plant.u_min), list(plant.u_max))
    assert [ns["ANGLE_LIMIT"]] == list(plant.y_limit) == [SENSOR_RANGE]
    with pytest.raises(ValueError, match="sensor's range"):
        ExportSpec(angle_limit=95.0)
