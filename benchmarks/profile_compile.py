"""Where a first compile's time goes: the flagship's CTC loop, then its first batch.

In a new process with an empty numba cache (a temporary ``LOOPLAB_CACHE_DIR``), compiles the
single-run loop (``simulate(..., backend="numba")``) and then the first batch
(``monte_carlo([scenario], [1, 2, 3])``), and prints the CPU seconds of each ("cold"); then a
second new process does the same on the cache the first filled ("warm": both loaded). With
``--profile``, each runs under ``cProfile`` instead, and the script prints the profiled seconds
and the share of them in ``copy.deepcopy`` (numba's IR inliner, ``looplab.core.numba_inline``)
and in LLVM (``llvmlite.binding.ffi``): the figures of docs/performance.md, "Numba's inliner
without its copies" and "One compiled batch for every loop" (run on a checkout before a change
with ``PYTHONPATH=OLD/src``). With ``--passes``, the cold process also records numba's own pass
timers (``PassManager.exec_times``, each pass's run seconds) of the loop core's pipeline
(``mimo_loop``'s binding, its callees' pipelines apart): the figures of docs/performance.md,
"The flagship's study in one loop per plant kernel".

Usage: ``python benchmarks/profile_compile.py [--profile] [--passes]``; prints one JSON line.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import subprocess
import sys
import tempfile
import time


def _shares(prof: cProfile.Profile) -> dict:
    st = pstats.Stats(prof)
    total = st.total_tt  # type: ignore[attr-defined]  # (pstats keeps it as an attribute)
    deep = llvm = 0.0
    for (file, _, name), (_, _, tt, ct, _) in st.stats.items():  # type: ignore[attr-defined]
        if file.endswith("copy.py") and name == "deepcopy":
            deep = max(deep, ct)  # the outermost call's cumulative time holds the nested ones
        if file.endswith(os.path.join("llvmlite", "binding", "ffi.py")) and name == "__call__":
            llvm += tt
    return {"profiled_s": total, "deepcopy_s": deep, "llvm_s": llvm}


def _record_passes(into: dict) -> None:
    """Fill ``into`` with the run seconds of each pass of the loop core's pipeline (those over
    0.05 s) and the pipeline's seconds less its callees' pipelines (``exclusive_s``)."""
    import numba.core.compiler_machinery as cm

    orig = cm.PassManager.run
    nested: list[float] = []

    def run(self, state):
        c = time.process_time()
        nested.append(0.0)
        try:
            return orig(self, state)
        finally:
            total = time.process_time() - c
            inner = nested.pop()
            if nested:
                nested[-1] += total
            if state.func_id.func_qualname.startswith("mimo_loop__bound"):
                into["exclusive_s"] = total - inner
                into["passes_s"] = {k: v.run for k, v in self.exec_times.items() if v.run > 0.05}

    cm.PassManager.run = run


def child(profile: bool, passes: bool = False) -> None:
    from looplab.plants.birotor.monte_carlo import monte_carlo
    from looplab.plants.birotor.setup import BirotorScenario, simulate

    s = BirotorScenario()
    out: dict = {}
    if passes:
        _record_passes(out.setdefault("loop_core_pipeline", {}))
    for name, go in (
        ("loop", lambda: simulate(s, backend="numba", record=False)),
        ("first_batch", lambda: monte_carlo([s], [1, 2, 3])),
    ):
        if profile:
            prof = cProfile.Profile()
            prof.runcall(go)
            out[name] = _shares(prof)
        else:
            c = time.process_time()
            go()
            out[name] = {"cpu_s": time.process_time() - c}
    out["load"] = os.getloadavg()[0]
    print(json.dumps(out))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--passes", action="store_true", help="numba's pass timers of the loop core (cold)")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        child(a.profile, a.passes)
        return 0
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        cmd = [sys.executable, os.path.abspath(__file__), "--child", *(["--profile"] if a.profile else [])]
        cmd += ["--passes"] if a.passes else []
        for name in ("cold", "warm"):  # an empty cache, then a second process on the cache it filled
            r = subprocess.run(cmd, env={**os.environ, "LOOPLAB_CACHE_DIR": cache}, capture_output=True, text=True)
            if r.returncode:
                sys.stderr.write(r.stderr[-2000:])
                return r.returncode
            out[name] = json.loads(r.stdout.strip().splitlines()[-1])
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
