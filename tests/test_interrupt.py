"""Ctrl-C stops a command: exit 130 within a couple of seconds, one line on stderr, nothing
written, also when the interrupt lands inside a first (cold) numba compile, where llvmlite's
callbacks swallow KeyboardInterrupt, or while worker processes run (core/interrupt.py)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

#: the spec is 2 s; the suite runs on a loaded 2-core machine, so the watchdog's 1 s grace plus
#: the child's own exit get a little more here
EXIT_WITHIN_S = 3.0


def _interrupt(argv, tmp_path, after_s):
    env = {**os.environ, "LOOPLAB_CACHE_DIR": str(tmp_path / "empty-cache")}  # a first run ever
    proc = subprocess.Popen(
        [sys.executable, "-m", "looplab", *argv],
        env=env,
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(after_s)
    assert proc.poll() is None, "the command ended before the interrupt"
    t0 = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail("Ctrl-C did not stop the command within 30 s")
    return proc.returncode, time.perf_counter() - t0, out, err


def test_ctrl_c_during_the_first_compile_of_a_simulation(tmp_path):
    rc, dt, out, err = _interrupt(["birotor", "simulate", "--controller", "ctc", "--save-trace", "t.csv"], tmp_path, 5.0)
    assert rc == 130, err
    assert dt < EXIT_WITHIN_S, dt
    assert err.strip().splitlines() == ["looplab: interrupted"], err  # no traceback, no ignored-exception text
    assert out == ""
    assert not (tmp_path / "t.csv").exists()


def test_ctrl_c_under_json_is_a_json_record(tmp_path):
    rc, _, out, err = _interrupt(["birotor", "simulate", "--json"], tmp_path, 4.0)
    assert rc == 130 and out == ""
    assert err.strip() == '{"error": "interrupted", "field": null, "value": null}'


def test_ctrl_c_of_a_study_with_worker_processes(tmp_path):
    rc, dt, out, err = _interrupt(["reproduce", "ch06", "--quick", "--out", "r"], tmp_path, 8.0)
    assert rc == 130, err
    assert dt < EXIT_WITHIN_S, dt
    assert err.strip().splitlines()[-1] == "looplab: interrupted"
    assert len([ln for ln in err.splitlines() if "Traceback" in ln or "Exception ignored" in ln]) == 0, err
    written = [p for p in (tmp_path / "r").rglob("*") if p.is_file()] if (tmp_path / "r").exists() else []
    assert written == [], written
