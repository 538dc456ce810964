"""HIL frames: CRC against its published check value, round trips, resync, and a
fault-free lock-step run over a real pseudo-terminal equal to the simulation."""

import math
import os
import struct
import subprocess
import sys

import numpy as np
import pytest

from looplab.cli.rig_birotor import host_case, virtual_rig
from looplab.deploy.hil import protocol as P
from looplab.deploy.hil.bench import run_in_process
from looplab.deploy.hil.host import HostCore
from looplab.plants.birotor.setup import BirotorScenario
from looplab.plants.birotor.system import general_engine_run


def simulate(s, seed):
    """The general engine's run of ``s`` (interpreted): what a fault-free HIL run reproduces."""
    return general_engine_run(s, seed=seed, backend="python")


def crc16_bitwise(data: bytes) -> int:
    """CRC-16/CCITT-FALSE from its definition (poly 0x1021, init 0xFFFF), bit by bit."""
    crc = 0xFFFF
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
    return crc


def test_crc_is_ccitt_false_check_value():
    # the catalogue check value of CRC-16/CCITT-FALSE over "123456789"
    assert P.crc16(b"123456789") == 0x29B1 == crc16_bitwise(b"123456789")


def test_frame_layout_byte_by_byte():
    f = P.encode(P.Measurement(tick=7, alpha=1.5, alpha_true=-2.0, flags=3), seq=0x1234)
    assert f[:2] == b"\xa5\x5a"
    assert f[2] == P.T_MEASUREMENT
    assert f[3:5] == b"\x34\x12"  # little-endian seq
    assert f[5] == 21 == len(f) - 8
    assert struct.unpack("<IddB", f[6:27]) == (7, 1.5, -2.0, 3)
    assert struct.unpack("<H", f[27:29])[0] == crc16_bitwise(f[2:27])


@pytest.mark.parametrize(
    "msg",
    [
        P.Hello(session=513, ts=0.016, n_ticks=5312),
        P.Params(session=9, ts=0.008, u_lowest=1.3e-4, u_max=6e-4, n_ticks=0, flags=P.PF_LOCKSTEP),
        P.Measurement(tick=2**32 - 1, alpha=-39.99, alpha_true=math.inf, flags=0xFF),
        P.Command(tick=12, u=-6e-4, u1=1.3e-4, u2=7.3e-4, flags=P.CF_SAFE),
        P.Bye(),
    ],
)
def test_round_trip_each_message(msg):
    frames = P.Parser().feed(P.encode(msg, 65535))
    assert len(frames) == 1 and frames[0].msg == msg and frames[0].seq == 65535


def test_resync_after_garbage_truncation_and_bad_crc():
    a = P.encode(P.Command(1, 1e-4, 2.3e-4, 1.3e-4), 1)
    b = P.encode(P.Command(2, 2e-4, 3.3e-4, 1.3e-4), 2)
    bad = bytearray(P.encode(P.Command(3, 0.0, 1.3e-4, 1.3e-4), 3))
    bad[10] ^= 0x40
    stream = b"\x00\xa5\xa5\x5a\xff" + a[:9] + bytes(bad) + b"junk" + a + b
    p = P.Parser()
    # fed one byte at a time: the parser must not depend on read boundaries
    got = [fr for i in range(len(stream)) for fr in p.feed(stream[i : i + 1])]
    assert [fr.msg.tick for fr in got] == [1, 2]
    assert p.crc_errors >= 1


def test_wrong_length_for_type_is_malformed_not_returned():
    body = bytes([P.T_COMMAND]) + struct.pack("<HB", 0, 4) + b"\x00" * 4
    frame = P.SYNC + body + struct.pack("<H", P.crc16(body))
    p = P.Parser()
    assert p.feed(frame) == [] and p.malformed == 1


def test_in_process_run_reproduces_the_simulation_exactly():
    s = BirotorScenario(duration=12.0, metric_window=(5.0, 12.0))
    sim = simulate(s, seed=5)
    res, _, _ = run_in_process(HostCore(host_case(s)), virtual_rig(seed=5))
    assert res.status == "ok" and res.events[-1]["event"] == "run_complete"
    np.testing.assert_array_equal(res["y"], sim["alpha"])
    np.testing.assert_array_equal(res["u"], sim["u"])
    np.testing.assert_array_equal(res["y_meas"], sim["alpha_meas"])
    assert res.metrics["iae"] == pytest.approx(sim.metrics["iae"], rel=1e-12)


def test_pid_ff_in_process_matches_simulation():
    s = BirotorScenario(controller="pid-ff", duration=8.0, metric_window=(5.0, 8.0))
    sim = simulate(s, seed=2)
    res, _, _ = run_in_process(HostCore(host_case(s)), virtual_rig(seed=2))
    assert res.status == "ok"
    np.testing.assert_array_equal(res["u"], sim["u"])


def _serve(args):
    import tempfile

    env = dict(os.environ, PYTHONUNBUFFERED="1")
    log = tempfile.NamedTemporaryFile("w+", suffix=".log", delete=False)  # noqa: SIM115 - the server's stderr, read after it ends
    proc = subprocess.Popen(
        [sys.executable, "-m", "looplab", "hil", "serve", "--verbose", *args],
        stdout=subprocess.PIPE,
        stderr=log,
        text=True,
        env=env,
    )
    proc.log = log.name
    port = proc.stdout.readline().strip()
    assert port.startswith("/dev/"), port
    return proc, port


def serve_log(proc):
    with open(proc.log) as fh:
        return fh.read()[-1500:]


def test_lockstep_over_a_pseudo_terminal_equals_the_simulation():
    from looplab.deploy.hil.host import run_serial
    from looplab.deploy.hil.transport import SerialTransport

    proc, port = _serve(["--no-realtime", "--seed", "4", "--once"])
    try:
        s = BirotorScenario(duration=8.0, metric_window=(5.0, 8.0))
        tr = SerialTransport(port)
        res = run_serial(HostCore(host_case(s)), tr)
        tr.close()
        assert proc.wait(timeout=30) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
    sim = simulate(s, seed=4)
    assert res.status == "ok" and res.meta["lockstep"]
    np.testing.assert_array_equal(res["y"], sim["alpha"])
    np.testing.assert_array_equal(res["u"], sim["u"])


def test_cli_hil_run_saves_a_lockstep_run(tmp_path, capsys):
    import json

    from looplab.cli.main import main
    from looplab.store import RunStore

    proc, port = _serve(["--no-realtime", "--seed", "6", "--once"])
    try:
        rc = main(
            [
                "hil",
                "run",
                "--port",
                port,
                "--controller",
                "ctc",
                "--lambda",
                "2.5",
                "--duration",
                "7",
                "--save",
                "--store",
                str(tmp_path),
                "--json",
            ]
        )
        out = json.loads(capsys.readouterr().out)
        assert proc.wait(timeout=30) == 0, serve_log(proc)
    finally:
        if proc.poll() is None:
            proc.kill()
    sim = simulate(BirotorScenario(lam=2.5, duration=7.0, metric_window=(5.0, 7.0)), seed=6)
    assert rc == 0 and out["status"] == "ok", (out["events"][-4:], serve_log(proc))
    assert out["iae"] == pytest.approx(sim.metrics["iae"], rel=1e-12)
    rec = RunStore(tmp_path).get(out["run_id"])
    assert rec["kind"] == "hil" and rec["iae"] == out["iae"]


def test_cli_hil_errors_are_one_line(capsys, tmp_path):
    from looplab.cli.main import main

    assert main(["hil", "run", "--port", str(tmp_path / "no-such-tty")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--port" in err and "cannot open" in err
    assert main(["hil", "run", "--port", "/dev/null", "--fault-drop", "1.5"]) == 2
    assert "--fault-drop='1.5': must be a probability in [0, 1]" in capsys.readouterr().err
    assert main(["hil", "run", "--port", "/dev/null", "--duration", "3"]) == 2
    assert "--duration=3.0: must be > 5 s" in capsys.readouterr().err


def test_realtime_smoke(capsys):
    """Real time, 6 s: bounds generous enough for a loaded machine (no timing asserted)."""
    import json

    from looplab.cli.main import main

    proc, port = _serve(["--seed", "1", "--once"])
    try:
        rc = main(["hil", "run", "--port", port, "--duration", "6", "--disconnect-after", "5", "--json"])
        out = json.loads(capsys.readouterr().out)
    finally:
        proc.kill()
        proc.wait()
    assert rc == 0 and out["status"] in ("ok", "degraded")
    assert out["metrics"]["coverage"] > 0.5 and out["metrics"]["max_abs_u"] <= 6e-4


def test_rig_params_file_is_the_plant_and_host_params_the_model(tmp_path, capsys):
    """serve --params: the simulated plant; run --params: the controller's model (as the
    simulation's plant/model split of the robustness study)."""
    import json

    from looplab.cli.main import main
    from looplab.plants.birotor.model import TABLE2
    from looplab.plants.birotor.params_io import save_params

    true = TABLE2.replace(theta=0.022, d=8e-7)
    save_params(tmp_path / "rig.toml", true)
    save_params(tmp_path / "model.toml", TABLE2)
    proc, port = _serve(["--no-realtime", "--seed", "3", "--once", "--params", str(tmp_path / "rig.toml")])
    try:
        rc = main(["hil", "run", "--port", port, "--duration", "7", "--params", str(tmp_path / "model.toml"), "--json"])
        out = json.loads(capsys.readouterr().out)
        assert rc == 0, (out["events"][-4:], serve_log(proc))
    finally:
        proc.wait(timeout=30) if proc.poll() is None else None
        if proc.poll() is None:
            proc.kill()
    mismatch = simulate(BirotorScenario(plant=true, model=TABLE2, duration=7.0, metric_window=(5.0, 7.0)), seed=3)
    exact = simulate(BirotorScenario(plant=true, duration=7.0, metric_window=(5.0, 7.0)), seed=3)
    assert rc == 0
    assert out["iae"] == pytest.approx(mismatch.metrics["iae"], rel=1e-12)
    assert abs(out["iae"] - exact.metrics["iae"]) > 1e-6


# -- the board side (looplab.deploy.hil.board), in CPython and in a real MicroPython --------------
from looplab.deploy.hil import board as B  # noqa: E402

STREAM_MSGS = [
    P.Hello(7, 0.016, 5312),
    P.Params(7, 0.016, 1.3e-4, 6e-4, 5312, 1),
    P.Measurement(3, -12.5, math.nan, 1),
    P.Command(3, -2e-4, 1.3e-4, 3.3e-4, 0),
    P.Bye(),
]


def _stream():
    frames = [P.encode(m, 100 + i) for i, m in enumerate(STREAM_MSGS)]
    bad = bytearray(frames[2])
    bad[9] ^= 4
    return b"\x00\xa5" + frames[0] + b"xy" + bytes(bad) + b"".join(frames[1:]), frames


def test_board_codec_matches_the_host_byte_for_byte():
    rng = np.random.default_rng(0)
    for n in (0, 1, 9, 40):
        data = bytes(rng.integers(0, 256, n, dtype=np.uint8))
        assert B.crc16(data) == P.crc16(data)
    for i, m in enumerate(STREAM_MSGS):
        assert B.encode(m.TYPE, 100 + i, struct.unpack(m.FMT.format, m.pack())) == P.encode(m, 100 + i)
    stream, frames = _stream()
    p = B.Parser()
    got = [B.encode(t, s, v) for t, s, v in p.feed(stream[:13]) + p.feed(stream[13:])]
    assert got == frames and p.errors >= 1


def test_board_watchdog_holds_once_then_goes_safe():
    from looplab.plants.birotor.model import distribute

    w = B.Watchdog(1.3e-4, 6e-4, distribute)
    cmd = lambda k, u: (k, u, *distribute(u, 1.3e-4, 6e-4), 0)  # noqa: E731
    w.offer(cmd(0, 2e-4), 0)
    assert w.close(0) == (2e-4, 3.3e-4, 1.3e-4, 0)
    u, _, _, f = w.close(1)
    assert u == 2e-4 and f == B.MF_CMD_MISSING  # held
    u, u1, u2, f = w.close(2)
    assert u == 0.0 and u1 == u2 == 1.3e-4 and f == B.MF_CMD_MISSING | B.MF_RIG_SAFE
    w.offer((3, 7e-4, 1.3e-4, 8.3e-4, 0), 3)  # beyond u_max: refused
    w.offer(cmd(2, 1e-4), 3)  # for a closed tick: late
    u, _, _, f = w.close(3)
    assert u == 0.0 and f & B.MF_CMD_BAD and f & B.MF_CMD_LATE


def test_board_codec_in_micropython():
    import binascii
    import inspect

    from looplab.deploy.export.kernels import kernel_source
    from looplab.deploy.export.micropython import run_micropython, unavailable_reason
    from looplab.plants.birotor.model import distribute

    why = unavailable_reason()
    if why:
        pytest.skip(f"MicroPython: {why}")
    stream, frames = _stream()
    code = f"""
import binascii
import looplab_hil as H
from looplab_kernels import distribute
print(hex(H.crc16(b"123456789")))
p = H.Parser()
data = binascii.unhexlify({binascii.hexlify(stream).decode()!r})
for t, s, v in p.feed(data[:13]) + p.feed(data[13:]):
    print(binascii.hexlify(H.encode(t, s, v)).decode())
print(binascii.hexlify(H.encode(H.T_MEASUREMENT, 5, (9, 1.25, -3.5, 2))).decode())
w = H.Watchdog(1.3e-4, 6e-4, distribute)
w.offer((0, 2e-4) + distribute(2e-4, 1.3e-4, 6e-4) + (0,), 0)
print(w.close(0)[3], w.close(1)[3], w.close(2)[0])
"""
    out = run_micropython(
        code,
        files={"/lib/looplab_hil.py": inspect.getsource(B), "/lib/looplab_kernels.py": kernel_source([distribute])},
    ).split()
    assert out[0] == "0x29b1"
    assert out[1:6] == [binascii.hexlify(f).decode() for f in frames]
    assert out[6] == binascii.hexlify(P.encode(P.Measurement(9, 1.25, -3.5, 2), 5)).decode()
    assert out[7:] == ["0", str(B.MF_CMD_MISSING), "0.0"]
