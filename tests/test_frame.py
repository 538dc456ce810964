"""One controller frame (looplab.engine.frame) in the engine, the HIL host and the board
program: fed the same measurements, the three issue the same commands bit for bit,
including a tick without a measurement (the velocity spans the gap) and a measurement
beyond the angle limit (safe output before commanding)."""

import binascii
import math
import shutil

import numpy as np
import pytest

from looplab.core.kernel import compiled
from looplab.engine import loop as L
from looplab.engine.frame import FAULT_ANGLE, FAULT_NONE, N_FRAME, controller_frame, frame_reset, frame_skip
from looplab.engine.simulate import noise_for, pack_config, reference_array
from looplab.deploy.hil import protocol as P
from looplab.deploy.hil.host import HostCore
from looplab.deploy.export import ExportSpec, generate
from looplab.deploy.export.micropython import find_port, run_micropython
from looplab.deploy.export.replay import load_program
from looplab.setups.birotor import SENSOR_RANGE, BirotorScenario, build, simulate
from looplab.core.pcg64 import pcg64_state, quiet
from looplab.signals.reference import smoother_matrices

KSTART = 313  # 5 s of spin-up at 16 ms


def _host(s, ys, skip=()):
    """Commands {tick: (u, flags)} of a lock-step HostCore fed ``ys`` (ticks in ``skip``
    never arrive), and the host."""
    host = HostCore(s, session=7)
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
    """The frame kernel itself, driven as the host drives it (python or its numba twin)."""
    plant, ctrl, ref, loop, sensor, _ = build(s)
    cfg = pack_config(plant, ctrl, ref, loop, sensor)
    n = int(cfg[L.E_NCTRL])
    refv = reference_array(ref, n)[:, 0]
    phi, gam = smoother_matrices(ctrl.Ts, ref.T)
    frame, skipf, step = controller_frame, frame_skip, ctrl.step
    if numba:
        frame, skipf, step = compiled(controller_frame), compiled(frame_skip), compiled(ctrl.step)
    cs = np.array(ctrl.state0, float)
    cp = np.asarray(ctrl.params, float)
    fs, sm, tmp = np.zeros(N_FRAME), np.zeros(4), np.zeros(4)
    frame_reset(fs)
    u, v, faults = [], [], []
    for k, y in enumerate(ys):
        if k in skip:
            skipf(fs, sm, tmp, k, refv[k], int(cfg[L.E_KSTART]), cfg[L.E_SMT], phi, gam)
            u.append(math.nan)
            v.append(math.nan)
            faults.append(FAULT_NONE)
            continue
        out = frame(
            step,
            cs,
            cp,
            fs,
            sm,
            tmp,
            k,
            float(y),
            False,
            0.0,
            refv[k],
            True,
            0.0,
            0.0,
            0.0,
            int(cfg[L.E_KSTART]),
            cfg[L.E_TS],
            cfg[L.E_SMT],
            phi,
            gam,
            cfg[L.E_UMIN],
            cfg[L.E_UMAX],
            cfg[L.E_YLIM],
        )
        u.append(out[0])
        v.append(out[2])
        faults.append(out[6])
    return np.array(u), np.array(v), np.array(faults)


def _host_u(cmds, n):
    return np.array([cmds[k][0] if k in cmds else math.nan for k in range(n)])


def test_engine_host_and_board_issue_the_same_commands():
    """The engine's measured angles through the host and the board (CPython and
    MicroPython): the engine's commands, bit for bit, spin-up and saturation included."""
    s = BirotorScenario(controller="ctc", lam=2.25, duration=12.0, metric_window=(5.0, 12.0))
    nat = simulate(s, seed=3, backend="numba")
    ys, u_eng = nat["y_meas"], nat["u"]
    src = generate(ExportSpec(lam=2.25, setpoint="schedule"))
    cmds, host = _host(s, ys)
    np.testing.assert_array_equal(_host_u(cmds, len(ys)), u_eng)
    np.testing.assert_array_equal(host.result().signals["v_est"], nat["v_est"])
    np.testing.assert_array_equal(_board(src, ys)[0], u_eng)
    np.testing.assert_array_equal(_frame_direct(s, ys, numba=True)[0], u_eng)
    u_mpy, fault = _micropython_board(src, ys)
    np.testing.assert_array_equal(u_mpy, u_eng)
    assert fault == "" and np.all(u_eng[:KSTART] == 0.0) and np.any(np.abs(u_eng) == s.plant.u_max)


def test_a_tick_without_measurement_the_velocity_spans_the_gap():
    """Tick 400 lost (host) or overrun (board): the smoother still advances, the next
    velocity is (y401 - y399) / (2 Ts); host, board (CPython, MicroPython) and the frame
    kernel (interpreted and compiled) agree bit for bit."""
    s = BirotorScenario(controller="ctc", lam=2.25, duration=8.0, metric_window=(5.0, 8.0))
    ys = simulate(s, seed=5, backend="numba")["y_meas"]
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


def _engine_with_final_state(s, seed):
    """simulate() of ``s`` on the numba backend, also returning the final plant state."""
    from looplab.engine.simulate import kernels_for

    plant, ctrl, ref, loop, sensor, dist = build(s)
    cfg = pack_config(plant, ctrl, ref, loop, sensor)
    cfg[L.E_WDT] = 1.0
    n = int(cfg[L.E_NCTRL])
    phi, gam = smoother_matrices(ctrl.Ts, ref.T)
    nx = len(plant.x0)
    trace, met = np.zeros((n, L.N_TR + nx)), np.zeros(L.N_MET)
    x, cs = np.array(plant.x0, float), np.array(ctrl.state0, float)
    run, deriv, output, step = kernels_for("numba", plant, ctrl)
    one = np.zeros(1, dtype=np.int64)
    with quiet():
        run(
            deriv,
            output,
            step,
            np.asarray(plant.params, float)[None],
            np.asarray(ctrl.params, float)[None],
            cs[None],
            x[None],
            cfg,
            reference_array(ref, n)[None],
            one,
            phi,
            gam,
            np.ascontiguousarray(dist, float).reshape(-1, 3)[None],
            np.zeros((1, 0, 1)),
            one,
            pcg64_state(seed)[None],
            trace[None],
            met[None],
        )
    return trace[: int(met[L.M_NREC])], met, x, plant, sensor, n


def test_a_measurement_beyond_the_limit_trips_all_three_at_the_same_tick():
    """CTC at Lambda = 10 diverges. The engine stops at the first tick whose MEASUREMENT
    (noise included) is beyond the sensor range; the host and the board, fed the engine's
    measurements and that one, issue the engine's commands until then and the safe
    output u = 0 at that tick."""
    s = BirotorScenario(controller="ctc", lam=10.0, duration=12.0, metric_window=(5.0, 12.0))
    tr, met, x, plant, sensor, n = _engine_with_final_state(s, seed=1)
    assert met[L.M_STATUS] == L.STATUS_DIVERGED
    K = len(tr)
    assert met[L.M_TSTOP] == K * s.period
    # the measurement of tick K, as the engine's sensor took it (one reading, no quantisation)
    ym_k = (0.0 + (plant.output(x, np.asarray(plant.params, float)) + sensor.sigma * noise_for(1, n, sensor)[K, 0])) / 1
    assert abs(ym_k) > SENSOR_RANGE and np.all(np.abs(tr[:, L.TR_YM]) <= SENSOR_RANGE)
    ys = np.append(tr[:, L.TR_YM], ym_k)
    u_eng = tr[:, L.TR_U]
    cmds, host = _host(s, ys)
    u_host = _host_u(cmds, len(ys))
    np.testing.assert_array_equal(u_host[:K], u_eng)
    assert cmds[K] == (0.0, P.CF_SAFE) and host.status == "diverged"
    assert any(e["event"] == "diverged" and e["tick"] == K for e in host.events)
    u_f, _, faults = _frame_direct(s, ys, numba=True)
    np.testing.assert_array_equal(u_f[:K], u_eng)
    assert u_f[K] == 0.0 and faults[K] == FAULT_ANGLE and np.all(faults[:K] == FAULT_NONE)
    src = generate(ExportSpec(lam=10.0, setpoint="schedule"))
    u_b, loop = _board(src, ys)
    np.testing.assert_array_equal(u_b[:K], u_eng)
    assert u_b[K] == 0.0 and loop.fault.startswith("angle")
    u_mpy, fault = _micropython_board(src, np.append(ys, [0.0, 0.0]))  # latched: 0 after it too
    np.testing.assert_array_equal(u_mpy[:K], u_eng)
    assert np.all(u_mpy[K:] == 0.0) and fault.startswith("angle")


def test_board_limits_are_the_engines():
    """The program saturates to the loop's limits and trips at the sensor range, as the
    engine does; an angle limit beyond the sensor's range is refused."""
    s = BirotorScenario()
    plant, ctrl, ref, loop, sensor, _ = build(s)
    ns = load_program(generate(ExportSpec()))
    assert (ns["U_SAT_MIN"], ns["U_SAT_MAX"]) == (loop.u_min, loop.u_max)
    assert ns["ANGLE_LIMIT"] == plant.y_limit == SENSOR_RANGE
    with pytest.raises(ValueError, match="sensor's range"):
        ExportSpec(angle_limit=95.0)
