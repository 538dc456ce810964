"""Numba's inliner with and without its two redundant copies (``looplab.core.numba_inline``).

For each setting (``LOOPLAB_NUMBA_INLINE_COPIES=1``: numba's own inliner; ``0``: the default,
the copies shared) a fresh process with an empty numba cache of its own compiles the CTC and
PID-FF loops of the flagship, single run and batch (what ``inline_tradeoff.py`` compiles), and
records the CPU seconds of the compile, the process's peak RSS, and a sha256 of the LLVM IR
and of the machine code numba generated for every compiled loop and batch binding (numba's
``inspect_llvm`` and ``inspect_asm`` of each signature; the address in a parfor's name masked), and Eq. 24 of a 200-run batch.
The settings alternate, ``--rounds`` times each (default 2). The compiled code must be the
same: the script exits 1 when any digest or Eq. 24 differs.

Usage: ``python benchmarks/inline_copies.py [--rounds N]``; prints JSON and writes
``benchmarks/results/inline_copies.json``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import pathlib
import re
import subprocess
import sys
import tempfile


def child() -> None:
    from inline_tradeoff import compile_flagship  # (this script's folder is on sys.path)
    from looplab.core import kernel, numba_inline
    from looplab.plants.birotor.monte_carlo import monte_carlo

    s, sp, compile_s = compile_flagship()
    llvm = hashlib.sha256()
    asm = hashlib.sha256()
    names = []
    for d in kernel._BOUND.values():  # every binding this process compiled, in the order it made them
        for sig in getattr(d, "signatures", ()):
            names.append(d.py_func.__name__)
            # (a parfor's gufunc is named after an address of the process: not compared)
            llvm.update(re.sub(r"0x[0-9a-f]{6,}", "0x", d.inspect_llvm(sig)).encode())
            asm.update(re.sub(r"0x[0-9a-f]{6,}", "0x", d.inspect_asm(sig)).encode())
    res = monte_carlo([s, sp], range(100))
    eq24 = [float(m["iae"]) for m in res[0] + res[1]]  # (monte_carlo's "iae" is Eq. 24)
    with open("/proc/self/status") as f:
        hwm = next(int(line.split()[1]) for line in f if line.startswith("VmHWM"))
    print(
        json.dumps(
            {
                "shared_copies": numba_inline.install(),
                "compile_cpu_s": compile_s,
                "peak_rss_mb": hwm / 1024,
                "bindings": names,
                "llvm_sha256": llvm.hexdigest(),
                "asm_sha256": asm.hexdigest(),
                "eq24_sha256": hashlib.sha256(repr(eq24).encode()).hexdigest(),
            }
        )
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=2)
    a = ap.parse_args()
    runs = []
    for _ in range(a.rounds):
        for copies in ("1", "0"):
            with tempfile.TemporaryDirectory() as cache:
                env = {**os.environ, "LOOPLAB_CACHE_DIR": cache, "LOOPLAB_NUMBA_INLINE_COPIES": copies}
                out = subprocess.run(
                    [sys.executable, __file__, "--child"], env=env, check=True, capture_output=True, text=True
                ).stdout
            r = json.loads(out.strip().splitlines()[-1])
            r["load"] = os.getloadavg()[0]
            r["numba_copies"] = copies == "1"
            runs.append(r)
            print(json.dumps(r), file=sys.stderr)
    same = len({(r["llvm_sha256"], r["asm_sha256"], r["eq24_sha256"]) for r in runs}) == 1
    summary = {
        "runs": runs,
        "same_code_and_results": same,
        "compile_cpu_s_numba_copies": sorted(r["compile_cpu_s"] for r in runs if r["numba_copies"]),
        "compile_cpu_s_shared": sorted(r["compile_cpu_s"] for r in runs if not r["numba_copies"]),
    }
    text = json.dumps(summary, indent=1)
    print(text)
    pathlib.Path(__file__).with_name("results").joinpath("inline_copies.json").write_text(text + "\n")
    return 0 if same else 1


if __name__ == "__main__":
    if sys.argv[1:] == ["--child"]:
        child()
    else:
        sys.exit(main())
