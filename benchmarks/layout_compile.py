"""numba's compile time of reads of a packed vector through three kinds of global index:
hand-written ints (``p[P_E0]``), a namedtuple layout (``p[P.e0]``) and the module of ints that
``core.kernel`` hands a compiled twin in the layout's place. Why the twin sees a module
(core/kernel.py, ``_layout_module``): numba rebuilds a global namedtuple at every read.

    python benchmarks/layout_compile.py [N]      # N reads of an N-entry layout (default 300)

Each kind compiles in a fresh process (no numba cache), best of three.
"""

from __future__ import annotations

import subprocess
import sys

CHILD = r"""
import sys, time, types
from collections import namedtuple
import numpy as np, numba
kind, n = sys.argv[1], int(sys.argv[2])
names = [f"e{i}" for i in range(n)]
g = {}
if kind == "namedtuple":
    g["P"] = namedtuple("P", names)(*range(n))
elif kind == "module":
    g["P"] = types.ModuleType("P")
    for i, nm in enumerate(names):
        setattr(g["P"], nm, i)
else:
    g.update({f"P_E{i}": i for i in range(n)})
read = (lambda i: f"p[P.e{i}]") if kind != "ints" else (lambda i: f"p[P_E{i}]")
src = "def f(p):\n    acc = 0.0\n" + "".join(f"    acc += {read(i)} * {i + 1}.0\n" for i in range(n)) + "    return acc\n"
exec(src, g)
t = time.perf_counter()
r = numba.njit(g["f"])(np.arange(float(n)))
print(time.perf_counter() - t, r)
"""


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 300
    for kind in ("ints", "namedtuple", "module"):
        runs = [
            subprocess.run([sys.executable, "-c", CHILD, kind, str(n)], capture_output=True, text=True, check=True)
            for _ in range(3)
        ]
        times = [float(r.stdout.split()[0]) for r in runs]
        print(f"{kind:10s} {n} reads: compile {min(times):.2f} s (best of 3), result {runs[0].stdout.split()[1]}")


if __name__ == "__main__":
    main()
