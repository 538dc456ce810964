"""looplab.core.numba_inline: numba's inliner without its redundant copies compiles the same code.

The reference is numba itself: the same kernels compiled in a process with numba's own inliner
(``LOOPLAB_NUMBA_INLINE_COPIES=1``) must give the same LLVM IR, the same machine code and the
same results as in a process with the copies shared. The kernels nest three levels of
``inline="always"`` (each called twice by the one above, with a branch and a loop), the shape
of the engine's loop (plant step in integrator in loop core).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import types

import pytest

from looplab.core import numba_inline

CHILD = textwrap.dedent(
    """
    import json, math, re, sys
    import numpy as np
    from looplab.core import numba_inline
    from looplab.core.kernel import compiled, kernel
    numba_inline.install()  # as core.kernel.bound does before a compile (a twin alone does not)

    @kernel
    def leaf(x: float, a: float) -> float:
        if x > a:
            return math.sin(x) * a - x * x
        return math.cos(x) + a * x

    @kernel
    def middle(x: float, a: float) -> float:
        s = 0.0
        for j in range(3):
            s += leaf(x + j, a) - 0.5 * leaf(x - j, -a)
        return s

    @kernel
    def top(xs, a: float, out) -> None:
        for i in range(xs.shape[0]):
            out[i] = middle(xs[i], a) + middle(-xs[i], 2.0 * a)

    f = compiled(top)
    xs = np.linspace(-3.0, 3.0, 101)
    out = np.empty_like(xs)
    f(xs, 0.7, out)
    sig = f.signatures[0]
    mask = lambda t: re.sub(r"0x[0-9a-f]{6,}", "0x", t)
    print(json.dumps({
        "installed": numba_inline.install(),
        "shared_sites": numba_inline.shared_sites(),
        "llvm": mask(f.inspect_llvm(sig)),
        "asm": mask(f.inspect_asm(sig)),
        "out": out.tolist(),
    }))
    """
)


def _child(copies: str, tmp_path) -> dict:
    # (the suite compiles without IR inlining, tests/conftest.py; users' kernels inline)
    env = {**os.environ, "LOOPLAB_NUMBA_INLINE_COPIES": copies, "LOOPLAB_NUMBA_CACHE": "0", "LOOPLAB_INLINE": "1"}
    env["LOOPLAB_CACHE_DIR"] = str(tmp_path / f"cache{copies}")
    out = subprocess.run([sys.executable, "-c", CHILD], env=env, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def test_the_same_code_with_and_without_numbas_copies(tmp_path):
    from numba.core import inline_closurecall

    if numba_inline.source_digest(inline_closurecall.InlineWorker) not in numba_inline.AUDITED:
        pytest.skip("this numba's inliner is not the one numba_inline was written against: numba's own runs")
    own = _child("1", tmp_path)
    shared = _child("0", tmp_path)
    assert own["installed"] is False and own["shared_sites"] == 0
    # every call site of the three levels went through the shared path: middle twice into top,
    # leaf twice into middle, per inlined copy of middle (numba inlines bottom-up, per site)
    assert shared["installed"] is True and shared["shared_sites"] >= 4
    assert shared["out"] == own["out"]  # bit for bit (json keeps every digit of a float)
    assert shared["llvm"] == own["llvm"]
    assert shared["asm"] == own["asm"]
    # and the kernels compiled at all: the IR holds the loop's body, inlined
    assert "sin" in shared["llvm"] and "cos" in shared["llvm"]


def test_an_inliner_whose_source_differs_is_left_alone():
    import copy

    class Worker:
        def inline_function(self, caller_ir, block, i, function, arg_typs=None):  # not numba's body
            return None

        def inline_ir(self, *args):
            return None

    original = Worker.inline_function
    stand_in = types.SimpleNamespace(InlineWorker=Worker, copy=copy)
    assert numba_inline.install(stand_in) is False
    assert Worker.inline_function is original and stand_in.copy is copy


def test_numbas_own_inliner_when_asked(tmp_path):
    env = {**os.environ, "LOOPLAB_NUMBA_INLINE_COPIES": "1"}
    code = (
        "import copy; from numba.core import inline_closurecall as icc; from looplab.core import numba_inline as m;"
        "f = icc.InlineWorker.inline_function; print(m.install(), icc.InlineWorker.inline_function is f, icc.copy is copy)"
    )
    out = subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True).stdout
    assert out.split() == ["False", "True", "True"]


def test_the_engine_compiles_through_it(tmp_path):
    """A bound kernel that numba will compile installs it first (where numba's source matches)."""
    code = (
        "from numba.core import inline_closurecall as icc; from looplab.core import numba_inline as m;"
        "audited = m.source_digest(icc.InlineWorker) in m.AUDITED;"
        "from looplab.core.kernel import bound; from looplab.engine.mimo_loop import ring_index;"
        "bound(ring_index, 'numba')(5, 4); after = m.source_digest(icc.InlineWorker) in m.AUDITED;"
        "print(audited, icc.InlineWorker.inline_function.__module__, after)"
    )
    env = {**os.environ, "LOOPLAB_NUMBA_CACHE": "0"}
    out = subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True).stdout
    audited, module, after = out.split()
    assert module == ("looplab.core.numba_inline" if audited == "True" else "numba.core.inline_closurecall")
    # installed, it still reads numba's own source (the suite's processes install it early)
    assert after == audited
