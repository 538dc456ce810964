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

from ctrl_c import exit_within_s


def _interrupt(argv, tmp_path, after_s, cold=True):
    # cold: a first run ever (an empty compile cache); else the machine's cache
    env = {**os.environ, "LOOPLAB_CACHE_DIR": str(tmp_path / "empty-cache")} if cold else dict(os.environ)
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
    rc, dt, out, err = _interrupt(
        ["birotor", "simulate", "--controller", "ctc", "--backend", "numba", "--save-trace", "t.csv"], tmp_path, 5.0
    )
    assert rc == 130, err
    assert dt < exit_within_s(), dt
    assert err.strip().splitlines() == ["looplab: interrupted"], err  # no traceback, no ignored-exception text
    assert out == ""
    assert not (tmp_path / "t.csv").exists()


def test_ctrl_c_under_json_is_a_json_record(tmp_path):
    rc, _, out, err = _interrupt(["birotor", "simulate", "--backend", "numba", "--json"], tmp_path, 4.0)
    assert rc == 130 and out == ""
    assert err.strip() == '{"error": "interrupted", "field": null, "value": null}'


def test_ctrl_c_of_a_study_with_worker_processes(tmp_path):
    rc, dt, _out, err = _interrupt(["reproduce", "ch06", "--quick", "--out", "r"], tmp_path, 8.0)
    assert rc == 130, err
    assert dt < exit_within_s(), dt
    assert err.strip().splitlines()[-1] == "looplab: interrupted"
    assert len([ln for ln in err.splitlines() if "Traceback" in ln or "Exception ignored" in ln]) == 0, err
    written = [p for p in (tmp_path / "r").rglob("*") if p.is_file()] if (tmp_path / "r").exists() else []
    assert written == [], written


SWEEP = ["sweep", "wood-berry", "--vary", "kp=0.375,-0.075;0.3,-0.06"]


def _files(folder):
    """The files under ``folder`` but the compile cache the child was given (``empty-cache``)."""
    rel = (p.relative_to(folder) for p in folder.rglob("*") if p.is_file())
    return sorted(str(r) for r in rel if r.parts[0] != "empty-cache")


def test_ctrl_c_of_a_sweep_in_its_first_compile(tmp_path):
    rc, dt, out, err = _interrupt([*SWEEP, "--seeds", "200"], tmp_path, 5.0)
    assert rc == 130, err
    assert dt < exit_within_s(), dt
    assert err.strip().splitlines() == ["looplab: interrupted"], err
    assert out == ""  # no table of a sweep that did not end
    assert _files(tmp_path) == []


def test_ctrl_c_of_a_sweep_while_its_compiled_batch_runs(tmp_path):
    """The batch is one compiled call per stack, and Python sees a signal only between calls: a
    sweep of 2000 runs of 5000 min (~25 s on 2 loaded cores) stopped only when its batch ended
    (8-15 s after Ctrl-C) when the batch ran whole; it runs in chunks of about 0.4 s now
    (engine/mimo.py's CHUNK_S; at least one group of lanes per core, ~0.2 s of these runs). The
    interrupt comes 12 s in, after the compiled loop is loaded from the cache (~3-7 s)."""
    argv = [*SWEEP, "--set", "duration=5000"]  # runs of 0.02 s: packed in a blink, a lane group in 0.2 s
    warm = subprocess.run(
        [sys.executable, "-m", "looplab", *SWEEP, "--seeds", "1"], capture_output=True, text=True, timeout=600
    )
    assert warm.returncode == 0, warm.stderr  # the loop compiled and cached: the next run only loads it
    rc, dt, out, err = _interrupt([*argv, "--seeds", "6000"], tmp_path, 12.0, cold=False)  # far longer than 12 s
    assert rc == 130, err
    assert dt < exit_within_s(), dt
    assert err.strip().splitlines() == ["looplab: interrupted"], err
    assert out == ""
    assert _files(tmp_path) == []


def _alive_with(marker: str) -> list[int]:
    """Pids of the processes whose environment holds ``marker`` (Linux /proc)."""
    pids = []
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/environ", "rb") as f:
                if marker.encode() in f.read():
                    pids.append(int(d))
        except OSError:
            continue
    return pids


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="reads /proc for the left-over processes")
def test_ctrl_c_of_the_flagship_study_ends_its_reading_processes(tmp_path):
    # `reproduce birotor` measures its reading families in two spawned processes (core/parallel.py);
    # Ctrl-C must end them too, not leave two compiles running behind the shell's prompt
    old = os.environ.get("LOOPLAB_JOBS")
    os.environ["LOOPLAB_JOBS"] = "2"
    try:
        rc, dt, _out, err = _interrupt(["reproduce", "birotor", "--quick", "--out", "r"], tmp_path, 10.0)
    finally:
        if old is None:
            os.environ.pop("LOOPLAB_JOBS")
        else:
            os.environ["LOOPLAB_JOBS"] = old
    # 130, or the signal itself after the line where it lands inside a compile (the shell shows 130 for both)
    assert rc in (130, -signal.SIGINT), err
    assert dt < exit_within_s(), dt
    assert err.strip().splitlines()[-1] == "looplab: interrupted"
    assert not [ln for ln in err.splitlines() if "Traceback" in ln or "Exception ignored" in ln], err
    time.sleep(1.0)
    assert _alive_with(str(tmp_path / "empty-cache")) == []
