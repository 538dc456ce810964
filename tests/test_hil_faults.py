"""Faults on the HIL link, injected by the transport wrapper (seeded), on a virtual
clock so that every run is deterministic: the controller side never exceeds the
limits, goes to the safe output within two periods of losing the link, and its event
log names every injected fault."""

import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from looplab.cli.rig_birotor import host_case, virtual_rig
from looplab.deploy.hil import protocol as P
from looplab.deploy.hil.bench import run_in_process
from looplab.deploy.hil.host import HostCore
from looplab.deploy.hil.transport import FaultPlan
from looplab.plants.birotor.model import TABLE2
from looplab.plants.birotor.setup import BirotorScenario
from looplab.plants.birotor.system import general_engine_run


def simulate(s, seed):
    """The general engine's run of ``s`` (interpreted): what a fault-free HIL run reproduces."""
    return general_engine_run(s, seed=seed, backend="python")


SC = BirotorScenario(duration=16.0, metric_window=(5.0, 16.0))
UMAX, ULOW = TABLE2.u_max, TABLE2.u_lowest


def run(to_rig=None, to_host=None, seed=3):
    res, rig, (ht, rt) = run_in_process(HostCore(host_case(SC), session=1), virtual_rig(seed=seed), to_rig, to_host)
    return res, rig, ht.log if to_rig else [], rt.log if to_host else []


def injected_ticks(log, kind, typ):
    out = set()
    for _, k, raw in log:
        if k == kind and raw[2] == typ:
            out.add(P.Parser().feed(raw)[0].msg.tick)
    return out


def event_ticks(events, kind):
    return {e["tick"] for e in events if e["event"] == kind}


def assert_within_limits(res, rig):
    u = res["u"][np.isfinite(res["u"])]
    assert np.all(np.abs(u) <= UMAX)
    for sig in ("u1", "u2"):
        v = res[sig][np.isfinite(res[sig])]
        assert np.all((v >= ULOW) & (v <= ULOW + UMAX))
    both = np.vstack([res["u1"], res["u2"]])[:, np.isfinite(res["u"])]
    np.testing.assert_allclose(both.min(axis=0), ULOW, rtol=0, atol=0)  # Fig. 4: one rotor idles
    ap = np.array(rig.applied)
    assert np.all(np.abs(ap[:, 1]) <= UMAX)
    assert np.all(np.minimum(ap[:, 2], ap[:, 3]) == ULOW) and np.all(ap[:, 2:] <= ULOW + UMAX)


def test_no_faults_is_the_simulation():
    res, _rig, _, _ = run()
    sim = simulate(SC, seed=3)
    np.testing.assert_array_equal(res["y"], sim["alpha"])
    assert res.status == "ok" and res.metrics["ticks_missing"] == 0


def test_dropped_frames_are_each_reported_and_held():
    plan = FaultPlan(drop=0.04, seed=11, start_at=0.1)
    res, rig, up, down = run(to_rig=plan, to_host=FaultPlan(drop=0.04, seed=12, start_at=0.1))
    lost_meas = injected_ticks(down, "drop", P.T_MEASUREMENT)
    lost_cmd = injected_ticks(up, "drop", P.T_COMMAND)
    assert len(lost_meas) > 10 and len(lost_cmd) > 10
    assert event_ticks(res.events, "measurement_missing") == lost_meas
    assert event_ticks(rig.events, "command_missing") == lost_cmd
    # no measurement, no control: that tick gets the safe output, the next one is fresh
    for k in lost_meas:
        assert res["cmd_flags"][k] & P.CF_SAFE and res["u"][k] == 0.0
        if k + 1 not in lost_meas and k + 1 < len(res["u"]):
            assert res["cmd_flags"][k + 1] & P.CF_SAFE == 0 and np.isfinite(res["y_meas"][k + 1])
    assert res.status == "degraded"
    assert_within_limits(res, rig)


def test_corrupted_frames_are_rejected_by_crc_never_used():
    res, rig, up, down = run(
        to_rig=FaultPlan(corrupt=0.05, seed=5, start_at=0.1), to_host=FaultPlan(corrupt=0.05, seed=6, start_at=0.1)
    )
    bad_meas = injected_ticks(down, "corrupt", P.T_MEASUREMENT)
    assert len(bad_meas) > 10 and res.metrics["parser"]["crc_errors"] > 0
    assert event_ticks(res.events, "measurement_missing") == bad_meas
    assert event_ticks(rig.events, "command_missing") == injected_ticks(up, "corrupt", P.T_COMMAND)
    # every measurement the host used is bit for bit what the rig sent
    sent = {k: ym for k, ym, _ in rig.measured}
    used = np.nonzero(np.isfinite(res["y_meas"]))[0]
    assert all(res["y_meas"][k] == sent[k] for k in used)
    assert any(e["event"] == "corrupt_frame" for e in res.events)
    assert_within_limits(res, rig)


def test_late_frames_are_discarded_and_logged():
    plan = FaultPlan(delay=0.04, delay_s=0.024, seed=8, start_at=0.1)
    res, rig, up, down = run(to_rig=plan, to_host=FaultPlan(delay=0.04, delay_s=0.024, seed=9, start_at=0.1))
    late_meas = injected_ticks(down, "delay", P.T_MEASUREMENT)
    late_cmd = injected_ticks(up, "delay", P.T_COMMAND)
    assert event_ticks(res.events, "measurement_late") == late_meas
    assert late_meas <= event_ticks(res.events, "measurement_missing")
    assert event_ticks(rig.events, "command_late") == late_cmd
    assert_within_limits(res, rig)


def test_duplicates_change_nothing():
    res, rig, up, down = run(to_rig=FaultPlan(duplicate=0.1, seed=1), to_host=FaultPlan(duplicate=0.1, seed=2))
    clean, _, _, _ = run()
    np.testing.assert_array_equal(res["u"], clean["u"])
    dup_meas = injected_ticks(down, "duplicate", P.T_MEASUREMENT) - {len(res["u"]) - 1}
    assert len(dup_meas) > 10  # (after the last tick the host has hung up)
    assert event_ticks(res.events, "duplicate_frame") == dup_meas
    assert len(event_ticks(rig.events, "command_duplicate")) == len(injected_ticks(up, "duplicate", P.T_COMMAND))
    assert res.status == "ok"


@pytest.mark.parametrize("t_cut", [9.0, 9.0071, 12.5])
def test_disconnect_goes_safe_within_two_periods(t_cut):
    cut = FaultPlan(disconnect_at=t_cut)
    res, rig, _, _ = run(to_rig=cut, to_host=cut)
    assert res.status == "link_lost"
    assert any(e["event"] == "disconnect" for e in res.events)
    have = np.nonzero(np.isfinite(res["y_meas"]))[0]
    k_last = have[-1]  # the last measurement the host received
    commanded = np.nonzero(np.isfinite(res["u"]))[0]
    after = commanded[commanded >= k_last + 1]
    assert len(after) > 10
    assert np.all(res["u"][after] == 0.0) and np.all(res["cmd_flags"][after] & P.CF_SAFE)
    assert np.all(res["u1"][after] == ULOW) and np.all(res["u2"][after] == ULOW)
    safe = [e for e in res.events if e["event"] == "safe_output"]
    assert safe and safe[0]["tick"] == k_last + 1
    assert safe[0]["t"] - t_cut <= 2 * SC.Ts  # in time too, from the cut
    # the rig's watchdog: its output is idle from the second tick without a command
    ap = np.array(rig.applied)
    missing = sorted(event_ticks(rig.events, "command_missing"))
    first_missing = missing[0]
    idle = ap[ap[:, 0] >= first_missing + 1]
    assert len(idle) > 5 and np.all(idle[:, 1] == 0.0) and np.all(idle[:, 2:] == ULOW)
    assert_within_limits(res, rig)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_everything_at_once_stays_within_limits(seed):
    plan = dict(drop=0.03, corrupt=0.03, duplicate=0.03, delay=0.03, start_at=0.1)
    res, rig, _, _ = run(to_rig=FaultPlan(seed=100 + seed, **plan), to_host=FaultPlan(seed=200 + seed, **plan))
    assert res.status == "degraded"
    assert np.isfinite(res.metrics["iae"]) and 0.9 < res.metrics["coverage"] < 1.0
    assert_within_limits(res, rig)
    same, _, _, _ = run(to_rig=FaultPlan(seed=100 + seed, **plan), to_host=FaultPlan(seed=200 + seed, **plan))
    np.testing.assert_array_equal(res["u"], same["u"])  # one seed, one run


def test_killing_the_rig_process_mid_run_is_a_logged_disconnect():
    from looplab.deploy.hil.host import run_serial
    from looplab.deploy.hil.transport import SerialTransport

    proc = subprocess.Popen(
        [sys.executable, "-m", "looplab", "hil", "serve", "--no-realtime", "--seed", "1"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        port = proc.stdout.readline().strip()
        host = HostCore(host_case(BirotorScenario(duration=60.0)), session=2)
        tr = SerialTransport(port)
        ticks = {"n": 0}

        class KillAfter:  # the transport the host sees: kills the rig at tick 300
            def write(self, data):
                tr.write(data)
                if data[2] == P.T_COMMAND:
                    ticks["n"] += 1
                    if ticks["n"] == 300:
                        os.kill(proc.pid, signal.SIGKILL)
                        proc.wait()

            def read(self, timeout):
                return tr.read(timeout)

        res = run_serial(host, KillAfter())
        tr.close()
    finally:
        if proc.poll() is None:
            proc.kill()
    assert res.status == "link_lost"
    assert res.events[-1]["event"] == "disconnect"
    assert 300 <= res.metrics["ticks_commanded"] < 310
    assert np.nanmax(np.abs(res["u"])) <= UMAX


def test_cli_bench_reports_faults_and_stays_deterministic(capsys):
    import json

    from looplab.cli.main import main

    argv = ["hil", "bench", "--duration", "10", "--seed", "2", "--drop", "0.05", "--fault-seed", "4", "--json"]
    assert main(argv) == 0
    a = json.loads(capsys.readouterr().out)
    assert main(argv) == 0
    b = json.loads(capsys.readouterr().out)
    assert a == b and a["status"] == "degraded"
    assert a["event_counts"]["measurement_missing"] == a["metrics"]["ticks_safe"] > 0
    assert main(["hil", "bench", "--duration", "10", "--disconnect-at", "7", "--json"]) == 0
    c = json.loads(capsys.readouterr().out)
    assert c["status"] == "link_lost" and c["iae"] is None and c["metrics"]["iae_partial"] > 0


def test_hold_option_repeats_one_command_then_goes_safe():
    cut = FaultPlan(disconnect_at=9.0)
    res, _, _ = run_in_process(HostCore(host_case(SC), session=1, hold_periods=1), virtual_rig(seed=3), cut, cut)[:3]
    k_last = np.nonzero(np.isfinite(res["y_meas"]))[0][-1]
    assert res["cmd_flags"][k_last + 1] & P.CF_HOLD and res["u"][k_last + 1] == res["u"][k_last]
    after = np.nonzero(np.isfinite(res["u"]))[0]
    after = after[after >= k_last + 2]
    assert len(after) > 10 and np.all(res["u"][after] == 0.0)
    with pytest.raises(ValueError, match="hold_periods=2: allowed 0 or 1"):
        HostCore(host_case(SC), hold_periods=2)


def test_dropped_commands_over_a_pty_are_covered_by_the_rig_watchdog(capsys):
    """Lock-step over a real pseudo-terminal, the host's frames dropped by the CLI's
    fault wrapper: each lost command is held by the rig and reported back."""
    import json

    from looplab.cli.main import main
    from test_hil_protocol import _serve, serve_log

    proc, port = _serve(["--no-realtime", "--lockstep-timeout", "0.05", "--seed", "2", "--once"])
    try:
        rc = main(
            ["hil", "run", "--port", port, "--duration", "7", "--fault-drop", "0.03", "--fault-seed", "5", "--json"]
        )
        out = json.loads(capsys.readouterr().out)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert rc == 0 and out["status"] == "degraded", (out["events"][-3:], serve_log(proc))
    rig_missing = {e["tick"] for e in out["events"] if e["event"] == "rig_command_missing"}
    assert len(rig_missing) >= 3
    assert out["metrics"]["max_abs_u"] <= UMAX
    # the host never lost a measurement: every gap is on the command side
    assert out["metrics"]["ticks_missing"] == 0
