"""numba's on-disk cache of bound kernels (looplab.core.kernel.bound): keyed by what is compiled,
and loaded, not recompiled, by a new process."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from looplab.core import kernel as K

TINY = """
from looplab.core.kernel import kernel

GAIN = {gain}


@kernel
def double(x):
    return {body}


@kernel(inline="never", _nrt=False)
def inner(g, x, out):
    for i in range(x.shape[0]):
        out[i] = g(x[i])


@kernel
def outer(g, x, out):
    inner(g, x, out)


@kernel(inline="never", _nrt=False)
def inner_n(g, n, x, out):
    for i in range(n):
        out[i] = g(x[i])


@kernel
def outer_n(g, n, x, out):
    inner_n(g, n, x, out)
"""


def _load(path, name, gain="2.0", body="GAIN * x"):
    path.write_text(TINY.format(gain=gain, body=body))
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_cache_folder_is_keyed_by_kernel_code_and_module_constants(tmp_path, monkeypatch):
    monkeypatch.setenv("LOOPLAB_CACHE_DIR", str(tmp_path / "cache"))
    f = tmp_path / "tiny_kernels.py"
    a = _load(f, "tiny_a")
    d1 = K.cache_dir(a.outer, {"g": a.double})
    assert d1.startswith(str(tmp_path / "cache"))
    assert K.cache_dir(_load(f, "tiny_a").outer, {"g": _load(f, "tiny_a").double}) == d1  # same code: same folder
    assert K.cache_dir(a.outer, {"g": _load(f, "tiny_a", gain="3.0").double}) != d1  # a constant a kernel reads
    assert K.cache_dir(a.outer, {"g": _load(f, "tiny_a", body="GAIN + x").double}) != d1  # a kernel's body
    assert K.cache_dir(a.inner, {"g": a.double}) != d1  # another function
    monkeypatch.setenv("LOOPLAB_INLINE", "1" if os.environ.get("LOOPLAB_INLINE", "1") == "0" else "0")
    assert K.cache_dir(a.outer, {"g": a.double}) != d1  # the other inlining
    assert K._code_bytes(a.outer.__code__) != K._code_bytes(a.inner.__code__)


def test_bound_is_a_function_of_the_other_arguments_on_both_backends(tmp_path, monkeypatch):
    monkeypatch.setenv("LOOPLAB_CACHE_DIR", str(tmp_path / "cache"))
    m = _load(tmp_path / "tiny_kernels2.py", "tiny_f")
    x = np.arange(4.0)
    for backend in ("python", "numba"):
        out = np.zeros(4)
        K.bound(m.outer, backend, g=m.double)(x, out)
        assert out.tolist() == [0.0, 2.0, 4.0, 6.0]
        assert K.bound(m.outer, backend, g=m.double) is K.bound(m.outer, backend, g=m.double)
    with pytest.raises(TypeError, match="no argument 'h'"):
        K.bound(m.outer, "numba", h=m.double)
    with pytest.raises(TypeError, match="not a looplab kernel"):
        K.bound(m.outer, "numba", g=len)
    with pytest.raises(ValueError, match="backend='cuda'"):
        K.bound(m.outer, "cuda", g=m.double)


def test_numbers_bind_as_constants_keyed_into_the_folder(tmp_path, monkeypatch):
    """A number bound with the kernels (a loop's size) is a constant of the compiled code,
    handed on through a callee that is not inlined; each value is a binding and a cache
    folder of its own (an int and the equal float too); interpreted, it is the argument."""
    monkeypatch.setenv("LOOPLAB_CACHE_DIR", str(tmp_path / "cache"))
    m = _load(tmp_path / "tiny_kernels4.py", "tiny_n")
    x = np.arange(4.0)
    for backend in ("python", "numba"):
        for n in (2, 3):
            out = np.zeros(4)
            K.bound(m.outer_n, backend, g=m.double, n=n)(x, out)
            assert out.tolist() == [2.0 * v if i < n else 0.0 for i, v in enumerate(x)]
        assert K.bound(m.outer_n, backend, g=m.double, n=2) is K.bound(m.outer_n, backend, g=m.double, n=2)
        assert K.bound(m.outer_n, backend, g=m.double, n=2) is not K.bound(m.outer_n, backend, g=m.double, n=3)
    dirs = {K.cache_dir(m.outer_n, {"g": m.double, "n": v}) for v in (2, 3, 2.0, True)}
    assert len(dirs) == 4
    with pytest.raises(TypeError, match="nor a number"):
        K.bound(m.outer_n, "numba", g=m.double, n="2")


CHILD = """
import json, sys, warnings
import numba
warnings.simplefilter("error", numba.NumbaWarning)  # "cannot cache" fails the run
import numpy as np
from looplab.core import kernel as K
sys.path.insert(0, sys.argv[1])
import tiny_kernels3 as m
out = np.zeros(3)
run = K.bound(m.outer, "numba", g=m.double)
run(np.arange(3.0), out)
core = K.bound(m.inner, "numba", g=m.double)  # what outer calls: in the cached code already
report = {"out": out.tolist(), "hits": sum(run.stats.cache_hits.values()),
          "misses": sum(run.stats.cache_misses.values()), "core_compiled": len(core.signatures)}
if len(sys.argv) > 2:  # the engine's own single run and batch
    from looplab.engine.mimo import loop_for, run_system_metrics, simulate_system
    from looplab.plants.birotor.setup import BirotorScenario
    from looplab.plants.birotor.system import general_engine_records
    s = BirotorScenario(duration=6.0)
    recs = general_engine_records(s)
    report["iae"] = simulate_system(*recs, seed=1, backend="numba").metrics["iae"]
    report["batch"] = [r["iae"] for r in run_system_metrics([(*recs, seed) for seed in (1, 2)], backend="numba")]
    for name, d in (("loop", loop_for("numba", *recs)), ("batch", loop_for("numba", *recs, batch=True))):
        report[name + "_hits"] = sum(d.stats.cache_hits.values())
        report[name + "_misses"] = sum(d.stats.cache_misses.values())
print(json.dumps(report))
"""


def _child(tmp_path, *extra):
    env = {**os.environ, "LOOPLAB_CACHE_DIR": str(tmp_path / "cache"), "LOOPLAB_NUMBA_CACHE": "1"}
    env.pop("LOOPLAB_INLINE", None)
    r = subprocess.run(
        [sys.executable, "-c", CHILD, str(tmp_path), *extra], env=env, capture_output=True, text=True, timeout=600
    )
    assert r.returncode == 0, r.stderr[-3000:]
    assert "NumbaWarning" not in r.stderr, r.stderr[-3000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_a_second_process_loads_a_bound_kernel_from_the_cache(tmp_path):
    (tmp_path / "tiny_kernels3.py").write_text(TINY.format(gain="2.0", body="GAIN * x"))
    first = _child(tmp_path)
    assert first["out"] == [0.0, 2.0, 4.0] and first["hits"] == 0 and first["misses"] == 1
    second = _child(tmp_path)
    assert second["out"] == first["out"]
    assert second["hits"] == 1 and second["misses"] == 0
    assert second["core_compiled"] == 0  # the non-inlined callee came with the cached code
    # an edited kernel selects another folder: compiled again, not a stale entry
    (tmp_path / "tiny_kernels3.py").write_text(TINY.format(gain="3.0", body="GAIN * x"))
    third = _child(tmp_path)
    assert third["out"] == [0.0, 3.0, 6.0] and third["hits"] == 0 and third["misses"] == 1
    assert len(os.listdir(tmp_path / "cache")) == 4  # outer and inner, for each version


def test_a_second_process_loads_the_engine_loop_and_batch_from_the_cache(tmp_path):
    (tmp_path / "tiny_kernels3.py").write_text(TINY.format(gain="2.0", body="GAIN * x"))
    first = _child(tmp_path, "engine")
    assert first["loop_misses"] == 1 and first["batch_misses"] == 1
    second = _child(tmp_path, "engine")
    assert second["loop_hits"] == 1 and second["loop_misses"] == 0
    assert second["batch_hits"] == 1 and second["batch_misses"] == 0
    assert second["iae"] == first["iae"] and second["batch"] == first["batch"]
    assert second["batch"][0] == first["iae"]  # a batch lane computes what the single run does


def test_cli_modules_declare_the_commands_they_register():
    # the command line imports only the module that declares a command (start-up time)
    import argparse
    import importlib

    from looplab.cli import main as cli

    for _, modname, cmds in cli.MODULES:
        if cmds is None or importlib.util.find_spec(modname) is None:
            continue
        sub = argparse.ArgumentParser().add_subparsers()
        importlib.import_module(modname).register(sub, argparse.ArgumentParser(add_help=False))
        assert set(sub.choices) == set(cmds), modname
    assert [m for _, m, _ in cli.modules_for(["birotor", "simulate", "--json"])] == ["looplab.cli.birotor"]
    assert len(cli.modules_for(["--help"])) == len(cli.MODULES) + len(cli.plant_groups())
    # a plant folder's cli.py is its command group, found without importing anything
    assert ("bsm1", "looplab.plants.bsm1.cli", None) in cli.plant_groups()
    assert [m for _, m, _ in cli.modules_for(["bsm1", "steady-state"])] == ["looplab.plants.bsm1.cli"]


TWO = """
from looplab.core.kernel import kernel


@kernel
def double(x):
    return 2.0 * x


@kernel
def triple(x):
    return 3.0 * x


@kernel(inline="never", _nrt=False)
def inner(g, x, out):
    for i in range(x.shape[0]):
        out[i] = g(x[i])


@kernel
def outer(g, x, out):
    inner(g, x, out)
"""

RUN_TWO = """
import sys
import numpy as np
sys.path.insert(0, sys.argv[1])
import two_bindings as m
from looplab.core.kernel import bound
out = []
for name in sys.argv[2:]:
    y = np.zeros(3)
    bound(m.outer, "numba", g=getattr(m, name))(np.arange(3.0), y)
    out.append(y.tolist())
print(out)
"""


def test_two_bindings_compiled_in_two_processes_load_side_by_side(tmp_path):
    """numba names a compiled function by its qualified name and a per-process counter: two
    bindings of one kernel, each compiled first in a process of its own, got the same symbol,
    and a third process that loaded both from the cache ran one binding's code for the other
    (seen as the general engine's flagship run failing after a Wood-Berry run)."""
    (tmp_path / "two_bindings.py").write_text(TWO)
    env = {**os.environ, "LOOPLAB_CACHE_DIR": str(tmp_path / "cache")}

    def run(*names):
        p = subprocess.run(
            [sys.executable, "-c", RUN_TWO, str(tmp_path), *names], capture_output=True, text=True, env=env, check=True
        )
        return json.loads(p.stdout.strip().splitlines()[-1])

    assert run("double") == [[0.0, 2.0, 4.0]]
    assert run("triple") == [[0.0, 3.0, 6.0]]
    assert run("double", "triple") == [[0.0, 2.0, 4.0], [0.0, 3.0, 6.0]]
    assert run("triple", "double") == [[0.0, 3.0, 6.0], [0.0, 2.0, 4.0]]


def test_help_and_list_import_no_scipy_signal_pandas_or_matplotlib():
    """Start-up: `looplab --help` lists every group and study without importing the heavy
    modules (finding a study by its entry.py once imported chapter 6's package: 1.2 s)."""
    import subprocess
    import sys

    probe = (
        "import sys; from looplab.cli.main import main\n"
        "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
        "print(sorted(m for m in ('scipy.signal', 'pandas', 'matplotlib.pyplot', 'control') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout
    assert out.strip().splitlines()[-1] == "[]"
