"""A first run in seconds (issue 25): the backend "auto" of a single run (looplab.engine.auto).

Compiled where numba's disk cache holds the loop, else interpreted for a small run, the
binding then compiled by a detached child at exit. The backends are one arithmetic, so a
first run interpreted and a later one compiled give the same bits: checked on the flagship's
Eq. 24 (seed 1) and on Wood-Berry's IAE, the second through the command line and the child's
compile.
"""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import sys
import time
import types

import numpy as np
import pytest

from looplab.core import kernel as KN
from looplab.engine import auto
from looplab.engine import mimo as M
from looplab.plants.birotor.setup import BirotorScenario
from looplab.plants.birotor.setup import simulate as birotor_simulate


def _wood_berry_records():
    from looplab import registry as R

    pm = R.plant("wood-berry")
    cm = R.get_controller("pi", pm)
    p, c, s = R.split_settings({}, pm, cm, pm.scenario_named(None))
    return pm.records(p, cm, c, s)


@pytest.fixture
def empty_cache(monkeypatch, tmp_path):
    """An empty disk cache, the compiles of this process forgotten by "auto"."""
    before = os.environ.get("LOOPLAB_CACHE_DIR")
    monkeypatch.setenv("LOOPLAB_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("LOOPLAB_NUMBA_CACHE", "1")
    monkeypatch.setattr(auto, "_SPENT", {})
    monkeypatch.setattr(auto, "_COMPILED", set())
    monkeypatch.setattr(auto, "_PENDING", {})
    return before


def test_flagship_first_run_interpreted_then_compiled_same_bits(empty_cache, monkeypatch):
    """Eq. 24 of the flagship (CTC, Lambda 2.25, seed 1): "auto" from an empty cache runs
    interpreted; the compiled loop gives the same bits."""
    s = BirotorScenario(controller="ctc")
    first = birotor_simulate(s, seed=1, backend="auto")
    assert auto.last_backend() == "python"
    # the compiled run from the suite's own cache (compiled there once for many tests)
    if empty_cache is None:
        monkeypatch.delenv("LOOPLAB_CACHE_DIR")
    else:
        monkeypatch.setenv("LOOPLAB_CACHE_DIR", empty_cache)
    compiled = birotor_simulate(s, seed=1, backend="numba")
    assert auto.last_backend() == "numba"
    assert first.metrics["status"] == "ok"
    assert first.metrics["iae"].hex() == compiled.metrics["iae"].hex()
    assert first.metrics["outputs"] == compiled.metrics["outputs"]  # iae, ise, itae, max |e|: same bits
    assert first.metrics["inputs"] == compiled.metrics["inputs"]  # saturation, total variation
    assert np.array_equal(first.signals["u"], compiled.signals["u"])
    # now on disk: "auto" loads it
    again = birotor_simulate(s, seed=1, backend="auto")
    assert auto.last_backend() == "numba"
    assert again.metrics["iae"] == first.metrics["iae"]


def test_wood_berry_first_run_interpreted_gives_the_compiled_bits(empty_cache, monkeypatch):
    """Wood-Berry under PI (seed 1): "auto" from an empty cache runs interpreted, with the
    IAE bits of the compiled loop."""
    from looplab import registry as R

    first = R.simulate("wood-berry", "pi", seed=1, backend="auto")
    assert auto.last_backend() == "python"
    if empty_cache is None:
        monkeypatch.delenv("LOOPLAB_CACHE_DIR")
    else:
        monkeypatch.setenv("LOOPLAB_CACHE_DIR", empty_cache)
    compiled = R.simulate("wood-berry", "pi", seed=1, backend="numba")
    assert first.metrics["status"] == "ok"
    assert first.metrics["iae"].hex() == compiled.metrics["iae"].hex()
    assert first.metrics["outputs"] == compiled.metrics["outputs"]
    assert np.array_equal(first.outputs, compiled.outputs)


def test_auto_compiles_a_cached_binding_and_a_long_run(empty_cache, monkeypatch):
    import numba  # noqa: F401 - started in this process

    plant, ctrl, ref, run, sensors, dist = _wood_berry_records()
    pk = M.pack(plant, ctrl, ref, run, sensors, dist, seed=1)
    assert auto.choose(plant, ctrl, ref, pk) == "python"  # ~0.1-0.4 s interpreted, nothing on disk
    monkeypatch.setattr(auto, "BUDGET_S", 1e-6)  # a run longer than the budget: compiled
    assert auto.choose(plant, ctrl, ref, pk) == "numba"
    monkeypatch.setattr(auto, "BUDGET_S", 5.0)
    monkeypatch.setattr(KN, "is_cached", lambda fn, kw: True)  # on disk, numba started: compiled
    assert auto.choose(plant, ctrl, ref, pk) == "numba"
    # a new process, numba not imported: a run shorter than numba's start stays interpreted,
    # a longer one loads the compiled loop
    monkeypatch.setattr(auto, "sys", types.SimpleNamespace(modules={}))
    monkeypatch.setattr(auto, "NUMBA_START_S", 1e3)
    assert auto.choose(plant, ctrl, ref, pk) == "python"
    monkeypatch.setattr(auto, "NUMBA_START_S", 1e-6)
    assert auto.choose(plant, ctrl, ref, pk) == "numba"


def test_auto_in_a_loop_of_calls_ends_up_compiling(empty_cache, monkeypatch):
    """The interpreted seconds "auto" spends on a binding in a process are capped: a script
    that calls it many times compiles after the budget, rather than running slowly for ever."""
    plant, ctrl, ref, run, sensors, dist = _wood_berry_records()
    pk = M.pack(plant, ctrl, ref, run, sensors, dist, seed=1)
    fn, kw = M._binding(plant, ctrl, ref, pk.cfg[M.K.C_METHOD], M.sizes(pk))
    folder = KN.cache_dir(fn, kw)
    est = auto.estimate_python_s(plant, ctrl, ref, pk)
    assert 0 < est < auto.BUDGET_S
    auto._SPENT[folder] = auto.BUDGET_S - est / 100  # what earlier calls ran interpreted
    assert auto.choose(plant, ctrl, ref, pk) == "numba"


def test_the_trial_leaves_the_run_untouched(empty_cache):
    """The trial runs on copies: the run's noise streams and states are what they were."""
    plant, ctrl, ref, run, sensors, dist = _wood_berry_records()
    pk = M.pack(plant, ctrl, ref, run, sensors, dist, seed=1)
    before = [np.array(a, copy=True) for a in pk.per_run]
    auto.estimate_python_s(plant, ctrl, ref, pk)
    assert all(np.array_equal(a, b) for a, b in zip(before, pk.per_run))


def test_a_batch_takes_auto_as_numba(monkeypatch):
    """Sweeps and studies compile: "auto" in a batch asks for the compiled loop."""
    seen = []

    class Stop(Exception):
        pass

    def spy(backend, *args, **kw):
        seen.append(backend)
        raise Stop

    monkeypatch.setattr(M, "_loop", spy)
    rec = _wood_berry_records()
    with pytest.raises(Stop):
        M.run_system_metrics([(*rec, 1)], backend="auto")
    assert seen == ["numba"]


def test_bad_backend_names_the_choices():
    rec = _wood_berry_records()
    with pytest.raises(ValueError, match="allowed auto, python, numba"):
        M.simulate_system(*rec, seed=1, backend="fast")


def test_cli_payload_says_which_backend_ran(cli_json):
    out = cli_json("birotor", "simulate", "--duration", "10", "--backend", "python")
    assert (out["backend"], out["backend_requested"]) == ("python", "python")
    out = cli_json("birotor", "simulate", "--duration", "10")
    assert out["backend_requested"] == "auto" and out["backend"] in ("python", "numba")


def _lock_pids(cache: str) -> list[int]:
    out = []
    for root, _, names in os.walk(cache):
        if auto.LOCK in names:
            with open(os.path.join(root, auto.LOCK)) as fh:
                out.append(int(fh.read().strip() or 0))
    return out


def test_background_compile_fills_the_cache_for_the_next_run(tmp_path):
    """``looplab simulate wood-berry`` from an empty cache: interpreted, the output printed and
    the process gone while a detached child (its own session) compiles; the next process loads
    the compiled loop and prints the same IAE bits. The child writes the cache only. (3000 min:
    ~1-2 s interpreted, more than numba's start, less than the budget; the default 100 min
    would stay interpreted, nothing compiled.)"""
    cache, work = tmp_path / "cache", tmp_path / "work"
    work.mkdir()
    env = {**os.environ, "LOOPLAB_CACHE_DIR": str(cache), "LOOPLAB_BACKGROUND_COMPILE": "1", "LOOPLAB_NUMBA_CACHE": "1"}
    cmd = [sys.executable, "-m", "looplab", "simulate", "wood-berry", "--controller", "pi", "--set", "duration=3000"]
    cmd.append("--json")
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=work, timeout=300)
    assert p.returncode == 0, p.stderr
    first = json.loads(p.stdout)
    assert (first["backend"], first["backend_requested"]) == ("python", "auto")
    pids = _lock_pids(str(cache))  # the parent has left (its pipes closed), the compile runs on
    assert len(pids) == 1 and pids[0] > 0
    with contextlib.suppress(ProcessLookupError):  # already done
        assert os.getsid(pids[0]) == pids[0]  # detached: a session of its own
    deadline = time.time() + 500
    while _lock_pids(str(cache)) and time.time() < deadline:
        time.sleep(0.5)
    assert not _lock_pids(str(cache)), "the background compile did not end"
    files = [os.path.join(r, n) for r, _, ns in os.walk(cache) for n in ns]
    assert any(f.endswith(".nbi") for f in files) and not any(auto.NOCACHE in f for f in files)
    assert not os.listdir(work)  # no plot, trace or store
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=work, timeout=300)
    assert p.returncode == 0, p.stderr
    second = json.loads(p.stdout)
    assert second["backend"] == "numba"
    assert not _lock_pids(str(cache))  # loaded: nothing left to compile
    assert second["iae"] == first["iae"]  # JSON floats round-trip: the same bits
    for y in ("xD", "xB"):
        assert second["outputs"][y] == first["outputs"][y]
