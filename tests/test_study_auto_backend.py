"""A study's backend "auto" (issues 25, 30; looplab.engine.auto, "a study's auto").

``looplab reproduce NAME`` under "auto" runs interpreted until a run has left a manifest of the
loops it binds and every one is in numba's disk cache, compiled from then on. The backends are
one arithmetic, so the interpreted first run and the compiled second one report the same bits:
checked on a one-run study of Wood-Berry under PI (its loop compiled for many tests in the
suite's cache), the background child's work done in this process.
"""

from __future__ import annotations

import json
import os

import pytest

from looplab import registry as R
from looplab.core import kernel as KN
from looplab.engine import auto
from looplab.engine import mimo as M

NAME = "test-study-auto"


class _WoodBerryStudy(R.Study):
    """Wood-Berry under PI, seed 1: its IAE and outputs' metrics, and a claim on them."""

    name = NAME
    summary = "a one-run study (tests)"
    default_out = "results/test-study-auto"
    default_backend = "auto"

    def run(self, args):
        _, _, backend = self.options(args)
        r = R.simulate("wood-berry", "pi", seed=1, backend=backend, duration=20.0)
        iae = r.metrics["iae"]
        claims = [{"claim": "the run settles", "verdict": "reproduced" if r.metrics["status"] == "ok" else "no"}]
        return {"iae": iae, "outputs": r.metrics["outputs"], "claims": claims, "ran_on": backend}, f"IAE {iae:.6g}"


@pytest.fixture
def study(monkeypatch):
    """The test study registered, the suite's cache as the cache (the loop compiled there once
    for many tests), and the study's manifests removed afterwards."""
    monkeypatch.setenv("LOOPLAB_NUMBA_CACHE", "1")
    R.load_studies()
    monkeypatch.setitem(R._STUDIES, NAME, _WoodBerryStudy())
    monkeypatch.setattr(M, "PYTHON_LOOP_HOOK", None)  # as it was, after the test
    R.simulate("wood-berry", "pi", seed=1, backend="python", duration=1.0)  # bound before: seen all the same
    monkeypatch.setattr(auto, "_RECORDS", [])
    paths = [auto.manifest_path(NAME, q, __file__) for q in (False, True)]
    for p in paths:
        if os.path.exists(p):
            os.unlink(p)
    yield paths
    for p in paths:
        if os.path.exists(p):
            os.unlink(p)


def test_first_run_interpreted_then_compiled_same_bits(study, cli_json):
    first = cli_json("reproduce", NAME)
    assert (first["backend"], first["backend_requested"], first["ran_on"]) == ("python", "auto", "python")
    # the run recorded its one loop with the argument types of its call; the child's work here
    (rec,) = auto._RECORDS
    assert rec.path == study[0] and rec.ok
    (folder,) = rec.bindings
    fn, kw, _ = rec.bindings[folder]
    assert fn is M.K.run_lanes and folder == KN.cache_dir(fn, kw)
    assert auto.compile_studies() == [study[0]]
    with open(study[0]) as fh:
        assert json.load(fh)["bindings"] == [os.path.basename(folder)]
    assert not os.path.exists(study[1])  # --quick is a manifest of its own

    second = cli_json("reproduce", NAME)
    assert (second["backend"], second["backend_requested"], second["ran_on"]) == ("numba", "auto", "numba")
    assert second["iae"].hex() == first["iae"].hex()
    assert second["outputs"] == first["outputs"] and second["claims"] == first["claims"]
    # the recorded signature is the call's: the compiled run added no second specialisation
    assert len(KN.bound(fn, "numba", **kw).signatures) == 1


def test_a_missing_binding_or_no_disk_cache_runs_interpreted(study, monkeypatch, tmp_path):
    path = study[1]
    monkeypatch.setenv("LOOPLAB_CACHE_DIR", str(tmp_path))
    path = auto.manifest_path(NAME, True, __file__)
    assert os.path.dirname(path) == str(tmp_path)
    assert auto.study_choice(NAME, True, __file__) == "python"  # no manifest
    (tmp_path / "abc" / "x").mkdir(parents=True)
    with open(path, "w") as fh:
        json.dump({"bindings": ["abc"]}, fh)
    assert auto.study_choice(NAME, True, __file__) == "python"  # listed, not compiled
    (tmp_path / "abc" / "x" / "run_lanes.nbi").touch()
    assert auto.study_choice(NAME, True, __file__) == "numba"
    assert auto.study_choice(NAME, False, __file__) == "python"  # the full study: its own manifest
    with open(path, "w") as fh:
        json.dump({"bindings": ["../abc"]}, fh)
    assert auto.study_choice(NAME, True, __file__) == "python"  # nothing outside the cache root
    with open(path, "w") as fh:
        json.dump({"bindings": []}, fh)
    assert auto.study_choice(NAME, True, __file__) == "python"  # compiles nothing: interpreted
    with open(path, "w") as fh:
        json.dump({"bindings": ["abc"]}, fh)
    monkeypatch.setenv("LOOPLAB_NUMBA_CACHE", "0")
    assert auto.study_choice(NAME, True, __file__) == "python"


def test_a_study_that_fails_records_nothing(study, monkeypatch):
    def boom(self, args):
        self.options(args)
        R.simulate("wood-berry", "pi", seed=1, backend="python", duration=10.0)
        raise RuntimeError("the study failed")

    monkeypatch.setattr(_WoodBerryStudy, "run", boom)
    with pytest.raises(RuntimeError), auto.study_auto(NAME, False, __file__) as ran:
        assert ran.backend == "python"
        R.study(NAME).run(type("A", (), {"backend": ran.backend})())
    assert ran.bindings == 1 and auto._RECORDS == []  # a partial run: no manifest from it


def test_the_studies_that_ran_interpreted_default_to_auto():
    R.load_studies()
    for name in ("ch02", "ch03", "ch05", "ch10", "ch11"):
        assert R.study(name).default_backend == "auto", name


def test_stand_ins_have_the_arrays_numba_types():
    """The argument types recorded without numba give numba's own types of the arrays."""
    import numba
    import numpy as np

    a = np.zeros((3, 4))
    ro = np.zeros(5)
    ro.flags.writeable = False
    args = (a, a[:, ::2], np.asfortranarray(a), a[1:2], np.zeros((2, 0, 3)), (ro, np.int64(3)), 7, 0.5, True)
    assert auto._signature(tuple(auto._type_of(x) for x in args)) == tuple(numba.typeof(x) for x in args)
