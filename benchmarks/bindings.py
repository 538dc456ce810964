"""Every numba loop binding a looplab command compiles or loads, one line each.

    python benchmarks/bindings.py reproduce birotor --json --out /tmp/o

wraps ``looplab.core.kernel.bound`` and prints, after the command, each numba binding's
function and its kernels and constants (``core.kernel._describe``) to stderr: the list behind
docs/performance.md, "Where a cold run's time goes". With an empty ``LOOPLAB_CACHE_DIR`` it
also prints numba's compile timer per binding (``compiler_lock``, of which ``llvm_lock``).
"""

from __future__ import annotations

import contextlib
import sys
import time

import looplab.core.kernel as KN
import looplab.engine.mimo as M

_orig = KN.bound
_made: dict[int, tuple] = {}


def _bound(fn, backend, **kernels):
    out = _orig(fn, backend, **kernels)
    if backend == "numba":
        _made.setdefault(id(out), (fn.__qualname__, KN._describe(kernels), out))
    return out


def main(argv: list[str]) -> None:
    KN.bound = _bound
    M.bound = _bound
    from looplab.cli.main import main as cli

    t0 = time.time()
    with contextlib.suppress(SystemExit):
        cli(argv)
    wall = time.time() - t0
    total = 0.0
    for name, desc, d in _made.values():
        comp = llvm = 0.0
        for sig in list(getattr(d, "overloads", {})):
            t = (d.get_metadata(sig) or {}).get("timers", {})  # none for a binding loaded from the cache
            comp += t.get("compiler_lock", 0.0)
            llvm += t.get("llvm_lock", 0.0)
        total += comp
        short = desc.replace("looplab.plants.", "").replace("looplab.engine.", "")
        print(f"{name:16s} compile {comp:6.1f} s (llvm {llvm:5.1f})  {short}", file=sys.stderr)
    print(
        f"{len(_made)} bindings, compile timers {total:.1f} s (nested ones count twice), wall {wall:.1f} s",
        file=sys.stderr,
    )


if __name__ == "__main__":
    main(sys.argv[1:])
