"""Which numba compiles a test-suite run pays, and in which test files (a pytest plugin).

    PYTHONPATH=benchmarks python -m pytest -p suite_compiles -n 2 --dist loadfile   # records
    python benchmarks/suite_compiles.py [FOLDER]                                    # the report

As a plugin it times every top-level compile in each pytest process (numba's
``Dispatcher._compile_for_args``, the outermost call only, CPU seconds, those over 0.05 s) and
appends one JSON line per compile, with the running test, to ``FOLDER/compiles-WORKER.jsonl``
(``SUITE_COMPILES_DIR``, default ``/tmp/suite-compiles``). Compiles in the tests' child
processes are not seen. Run as a script, it sums them per worker, per test file and per compiled
function (docs/performance.md, "One compiled batch for every loop": at 051e782, 21 batch
bindings and 230 CPU s).
"""

from __future__ import annotations

import collections
import glob
import json
import os
import sys
import time

import pytest

FOLDER = os.environ.get("SUITE_COMPILES_DIR", "/tmp/suite-compiles")
_state: dict = {"test": None, "out": None}


def _install() -> None:
    import numba.core.dispatcher as d

    orig = d.Dispatcher._compile_for_args
    depth = [0]

    def timed(self, *args, **kw):
        depth[0] += 1
        c = time.process_time()
        try:
            return orig(self, *args, **kw)
        finally:
            depth[0] -= 1
            cpu = time.process_time() - c
            if depth[0] == 0 and cpu > 0.05:
                rec = {"test": _state["test"], "fn": self.py_func.__name__, "cpu": cpu}
                _state["out"].write(json.dumps(rec) + "\n")
                _state["out"].flush()

    d.Dispatcher._compile_for_args = timed


def pytest_configure(config):
    os.makedirs(FOLDER, exist_ok=True)
    worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
    _state["out"] = open(os.path.join(FOLDER, f"compiles-{worker}.jsonl"), "a")  # noqa: SIM115 - open for the session
    _install()


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    _state["test"] = item.nodeid
    yield
    _state["test"] = None


def report(folder: str) -> None:
    recs = []
    for f in sorted(glob.glob(os.path.join(folder, "compiles-*.jsonl"))):
        worker = os.path.basename(f)[len("compiles-") : -len(".jsonl")]
        with open(f) as fh:
            recs += [{**json.loads(line), "worker": worker} for line in fh]
    per_worker = collections.Counter()
    per_file = collections.Counter()
    per_fn = collections.defaultdict(lambda: [0, 0.0])
    for r in recs:
        per_worker[r["worker"]] += r["cpu"]
        per_file[(r["test"] or "?").split("::")[0]] += r["cpu"]
        per_fn[r["fn"]][0] += 1
        per_fn[r["fn"]][1] += r["cpu"]
    print(f"{len(recs)} compiles; CPU s per worker: {dict((k, round(v, 1)) for k, v in per_worker.items())}")
    print("by function (compiles, CPU s):")
    for name, (n, cpu) in sorted(per_fn.items(), key=lambda kv: -kv[1][1])[:20]:
        print(f"  {name:40s} {n:4d} {cpu:8.1f}")
    print("by test file (CPU s):")
    for name, cpu in per_file.most_common(20):
        print(f"  {name:60s} {cpu:8.1f}")


if __name__ == "__main__":
    report(sys.argv[1] if len(sys.argv) > 1 else FOLDER)
