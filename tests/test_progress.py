"""Progress bars (issue 26, item 7): ``sweep`` and ``reproduce`` show a tqdm bar on a terminal
and none under ``--json`` or when stderr is not a terminal; the sweep's one compiled batch runs
in chunks so that the bar moves (and Ctrl-C is seen), and chunking changes no number: every lane
of the batch is its own run (core/progress.py, engine/mimo.py's ``_batch_groups``)."""

from __future__ import annotations

import fcntl
import io
import math
import os
import pty
import re
import select
import struct
import subprocess
import sys
import termios
import time

import pytest

from looplab import registry as R
from looplab.core import progress

SWEEP = ["sweep", "wood-berry", "--vary", "kp=0.375,-0.075;0.3,-0.06"]


def _bits(x):
    """``x`` with every float as its 64 bits: equality means bit for bit (and NaN equals NaN)."""
    if isinstance(x, float):
        return ("f", struct.pack("<d", x))
    if isinstance(x, dict):
        return {k: _bits(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_bits(v) for v in x]
    if hasattr(x, "tolist"):  # numpy scalars and arrays
        return _bits(x.tolist())
    return x


def _points(pm, cm, kps):
    out = []
    for kp in kps:
        p, c, s = R.split_settings({"kp": kp, "duration": "60", "sigma": "0.01"}, pm, cm, pm.scenario_named(None))
        out.append((p, cm, c, s))
    return out


def test_a_chunked_sweep_equals_the_unchunked_one_bit_for_bit():
    pm = R.plant("wood-berry")
    cm = R.get_controller(pm.default_controller, pm)
    # the third point runs away (loop S with the wrong sign): runs far from the others, in lanes
    # beside them, must not move a bit either
    points = _points(pm, cm, ["0.375,-0.075", "0.3,-0.06", "0.4,0.4"])
    seeds = list(range(1, 38))  # 111 runs: not a multiple of the 8 lanes or of any chunk below
    whole = pm.batch(points, seeds, chunk=10**6)  # one call of the compiled loop per stack
    assert len(whole) == 3 and all(len(r) == len(seeds) for r in whole)
    assert len({m["iae"] for m in whole[0]}) > 1  # the seeds matter: the comparison is not vacuous
    ref = _bits(whole)
    for chunk in (None, 1, 3, 7, 8, 50):  # None: sized by time as it goes (what `sweep` runs)
        assert _bits(pm.batch(points, seeds, chunk=chunk)) == ref, chunk
    # and each lane is the run alone (engine/mimo.py's claim the chunking rests on)
    for i, seed in ((0, 1), (1, 17), (2, 37)):
        single = pm.simulate(*points[i], seed=seed).metrics
        assert _bits({k: single[k] for k in whole[i][seed - 1]}) == _bits(whole[i][seed - 1])


def test_chunk_is_checked():
    pm = R.plant("wood-berry")
    cm = R.get_controller(pm.default_controller, pm)
    for bad in (0, -1, 2.5, True):
        with pytest.raises(ValueError, match="chunk"):
            pm.batch(_points(pm, cm, ["0.375,-0.075"]), [1], chunk=bad)


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_bars_only_where_the_command_line_turned_them_on(monkeypatch):
    monkeypatch.setattr(progress, "_state", {"on": False, "stream": None, "pid": None})
    assert progress.bar(10) is None  # a library call: no bar unless asked
    tty = _Tty()
    progress.enable(True, stream=tty)
    assert progress.enabled()
    progress.enable(True, stream=io.StringIO())  # stderr not a terminal
    assert not progress.enabled() and progress.bar(10) is None
    progress.enable(True, stream=tty)
    assert progress.bar(10, progress=False) is None
    import multiprocessing

    with multiprocessing.get_context("fork").Pool(1) as pool:  # a study's forked worker draws none
        assert pool.apply(progress.enabled) is False
    monkeypatch.setattr(progress, "DELAY_S", 0.0)
    with progress.label("sweep x"):
        b = progress.bar(5)
        b.update(5)
        b.close()
    assert "sweep x" in tty.getvalue() and "/5 [" in tty.getvalue()
    with progress.label("outer"):  # a bar over runs already open (a study's own): no second one
        b = progress.bar(3, progress=True)
        assert progress.bar(3) is None
        b.close()


def test_run_system_batch_moves_a_bar_per_chunk(monkeypatch):
    from looplab.engine.mimo import run_system_batch

    tty = _Tty()
    monkeypatch.setattr(progress, "_state", {"on": True, "stream": tty, "pid": os.getpid()})
    monkeypatch.setattr(progress, "DELAY_S", 0.0)
    pm = R.plant("wood-berry")
    cm = R.get_controller(pm.default_controller, pm)
    rec = pm.records(*_points(pm, cm, ["0.375,-0.075"])[0])
    jobs = [(*rec, s) for s in range(1, 8)]
    updates = []
    import tqdm as _tqdm

    orig = _tqdm.tqdm.update
    monkeypatch.setattr(_tqdm.tqdm, "update", lambda self, n=1: (updates.append(n), orig(self, n))[1])
    with progress.label("sweep wood-berry"):
        res = run_system_batch(jobs, backend="python", chunk=2)
    assert updates == [2, 2, 2, 1], updates  # one step per chunk of the interpreted loop
    assert "sweep wood-berry" in tty.getvalue() and "/7 [" in tty.getvalue()  # tqdm draws at most every 0.1 s
    assert all(r.status == "ok" and math.isfinite(r.metrics["iae"]) for r in res)


def test_lines_of_a_study_land_above_the_bar(monkeypatch):
    tty = _Tty()
    monkeypatch.setattr(progress, "_state", {"on": True, "stream": None, "pid": os.getpid()})
    monkeypatch.setattr(sys, "stderr", tty)
    with progress.lines_above_bars():
        b = progress.bar(2, progress=True, desc="reproduce all", unit="study")
        b.update(1)
        print("looplab reproduce ch09: example 1", file=sys.stderr)
        b.close()
    assert sys.stderr is tty
    lines = re.split(r"[\r\n]", tty.getvalue())
    assert "looplab reproduce ch09: example 1" in [ln.strip() for ln in lines]  # a line of its own


def _run_with_stderr_on_a_pty(argv, timeout=240):
    """Run the CLI in a child with stderr on a pseudo-terminal; returns (rc, stdout, stderr).
    Its bars show from the start (not after a second: a fast machine ends the sweep sooner)."""
    master, slave = pty.openpty()
    # a terminal of 120 columns (a new pty has 0, where tqdm draws nothing)
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 40, 120, 0, 0))
    proc = subprocess.Popen(
        [sys.executable, "-m", "looplab", *argv],
        stdout=subprocess.PIPE,
        stderr=slave,
        stdin=subprocess.DEVNULL,
        env={**os.environ, "LOOPLAB_PROGRESS_DELAY": "0"},
    )
    os.close(slave)
    err = b""
    t0 = time.monotonic()
    while True:
        r, _, _ = select.select([master], [], [], 0.2)
        if r:
            try:
                chunk = os.read(master, 65536)
            except OSError:  # the child closed its end
                chunk = b""
            if not chunk and proc.poll() is not None:
                break
            err += chunk
        elif proc.poll() is not None:
            break
        if time.monotonic() - t0 > timeout:
            proc.kill()
            pytest.fail(f"{argv} ran over {timeout} s")
    out = proc.stdout.read().decode()
    proc.wait()
    os.close(master)
    return proc.returncode, out, err.decode(errors="replace")


def test_sweep_shows_a_bar_at_a_terminal_and_none_under_json_or_a_pipe():
    argv = [*SWEEP, "--seeds", "1500"]  # 3000 runs (that the bar moves per chunk: the test above)
    rc, out, err = _run_with_stderr_on_a_pty(argv)
    assert rc == 0, err
    assert re.search(r"sweep wood-berry: +\d+%\|", err), err[-2000:]  # the bar, named, with a percentage
    assert "/3000 [" in err  # over the runs
    assert "IAE mean" in out  # the table itself on stdout, untouched
    rc, out, err = _run_with_stderr_on_a_pty([*argv, "--json"])
    assert rc == 0 and "sweep wood-berry" not in err and "/3000" not in err, err
    proc = subprocess.run([sys.executable, "-m", "looplab", *argv], capture_output=True, text=True, timeout=240)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr  # stderr a pipe: not a character of a bar


def test_reproduce_all_has_a_bar_over_the_studies(monkeypatch, tmp_path):
    from pathlib import Path

    from looplab.cli.main import main
    from looplab.core import kernel
    from looplab.report.document import Document, to_html, to_markdown

    class Quick(R.Study):
        summary, default_out = "a study that works", "results/x"

        def __init__(self, name):
            self.name = name

        def run(self, args):
            print(f"looplab reproduce {self.name}: working", file=sys.stderr)
            out = Path(args.out)
            out.mkdir(parents=True, exist_ok=True)
            doc = Document(self.name)
            doc.p("ok")
            (out / "report.md").write_text(to_markdown(doc))
            (out / "report.html").write_text(to_html(doc, out))
            return {"claims": [{"verdict": "matched"}]}, "done"

    for n in ("zz-one", "zz-two"):
        monkeypatch.setitem(R._STUDIES, n, Quick(n))
    tty = _Tty()
    monkeypatch.setattr(sys, "stderr", tty)
    monkeypatch.setattr(kernel, "COMPILE_NOTICE", None)  # main() sets it at a terminal: put it back after
    monkeypatch.setattr(progress, "_state", {"on": False, "stream": None, "pid": None})
    out = tmp_path / "results"
    assert main(["reproduce", "all", "--only", "zz-one,zz-two", "--out", str(out)]) == 0
    err = tty.getvalue()
    assert re.search(r"reproduce all: +100%\|.*\| 2/2", err), err
    assert "study" in err
    lines = [ln.strip() for ln in re.split(r"[\r\n]", err)]
    assert "looplab reproduce zz-two: working" in lines  # the study's own line, whole, above the bar
    # and each report links back to the index written beside them
    assert "href='../index.html'" in (out / "zz-one" / "report.html").read_text()
    tty2 = _Tty()
    monkeypatch.setattr(sys, "stderr", tty2)
    assert main(["reproduce", "all", "--only", "zz-one", "--out", str(out), "--json"]) == 0
    assert "reproduce all" not in tty2.getvalue()
