"""Numba's IR inliner without its two redundant deep copies: a loop's first compile ~25 % shorter.

The engine's kernels are inlined into one another at numba's IR level (``inline="always"``,
:func:`looplab.core.kernel.compiled`). For each call site numba's ``InlineInlinables`` pass
calls ``InlineWorker.inline_function``, which builds the callee's IR afresh from its bytecode
(``run_untyped_passes``) and hands it to ``inline_ir``. ``inline_ir`` then deep-copies every
block of that IR before mutating it, and deep-copies the copy once more, to return an
"unmutated" IR that this caller discards. Neither copy protects anything here: the IR was built
for this one call and nobody else holds it. ``copy.deepcopy`` of numba IR is slow Python (a
million calls per loop): on the flagship's loops and batches they are about a quarter of the
compile and a tenth of its peak memory (``benchmarks/inline_copies.py``; docs/performance.md,
"Numba's inliner without its copies").

:func:`install` makes the copies inside ``inline_function`` share the fresh IR instead, and
leaves every other use of ``inline_ir`` as it is (numba's typed inlining of overloads hands it
the IR it keeps per overload, which must be copied). The compiled code is the same: the IR the inliner
works on is the same objects' contents, and ``tests/test_numba_inline.py`` compares the LLVM
IR of nested inlined kernels compiled with and without it. The same change is proposed
upstream for numba-cuda (NVIDIA/numba-cuda#688, #689); numba's own issue about the copies is
numba/numba#8989.

It is applied only to the code it was written against: the two methods' source must hash to
:data:`AUDITED`, else :func:`install` leaves numba alone (a numba whose inliner changed
compiles as numba does, only slower). ``LOOPLAB_NUMBA_INLINE_COPIES=1`` keeps numba's copies.
"""

from __future__ import annotations

import copy
import hashlib
import inspect
import os
from typing import Any

#: sha256 of ``inspect.getsource`` of ``InlineWorker.inline_function`` and of
#: ``InlineWorker.inline_ir``, joined by a NUL, for each numba whose inliner was read and found
#: to build the callee's IR per call and copy it only where the methods below say: numba 0.60 to
#: 0.68.1 (0.60.0, 0.61.2, 0.62.1, 0.63.1, 0.64.0, 0.65.1, 0.66.0, 0.67.0 and 0.68.1 read, one digest)
AUDITED = frozenset({"971a68891ddebf7df940d9ce9e129a1ec87cbc56de8c890cc4066df6040144a6"})

_STATE: dict[str, Any] = {"installed": None, "share": False, "shared": 0}


class _SharingCopy:
    """Stands in for the ``copy`` module in numba's ``inline_closurecall``: ``deepcopy`` hands
    back its argument while a patched ``inline_function`` runs, and copies otherwise."""

    def __getattr__(self, name: str) -> Any:
        return getattr(copy, name)

    @staticmethod
    def deepcopy(x: Any, memo: Any = None) -> Any:
        if _STATE["share"]:
            return x
        return copy.deepcopy(x, memo)


def source_digest(worker: Any) -> str | None:
    """The digest :data:`AUDITED` holds for ``worker``'s two methods (numba's own, installed or
    not); None without their source."""
    try:
        parts = [inspect.getsource(worker.inline_function), inspect.getsource(worker.inline_ir)]
    except (OSError, TypeError, AttributeError):
        return None
    return hashlib.sha256("\0".join(parts).encode()).hexdigest()


def install(module: Any = None) -> bool:
    """Apply the change once per process (idempotent); whether it is applied. ``module``: numba's
    ``numba.core.inline_closurecall`` (the default), or a stand-in (the tests' refusals)."""
    real = module is None
    if real and _STATE["installed"] is not None:
        return bool(_STATE["installed"])
    if real:
        _STATE["installed"] = False
        if os.environ.get("LOOPLAB_NUMBA_INLINE_COPIES", "0") == "1":
            return False
        from numba.core import inline_closurecall

        module = inline_closurecall
    worker = module.InlineWorker
    if source_digest(worker) not in AUDITED or module.copy is not copy:
        return False
    original = worker.inline_function

    def inline_function(self: Any, caller_ir: Any, block: Any, i: int, function: Any, arg_typs: Any = None) -> Any:
        # numba's own body, with the callee's fresh IR shared rather than copied in inline_ir
        callee_ir = self.run_untyped_passes(function)
        freevars = function.__code__.co_freevars
        _STATE["share"] = True  # numba compiles under its global compiler lock: one at a time
        _STATE["shared"] += 1
        try:
            return self.inline_ir(caller_ir, block, i, callee_ir, freevars, arg_typs=arg_typs)
        finally:
            _STATE["share"] = False

    inline_function.__doc__ = original.__doc__
    # inspect.getsource follows __wrapped__: source_digest still reads numba's own method
    inline_function.__wrapped__ = original  # type: ignore[attr-defined]
    module.copy = _SharingCopy()  # the module's only use: inline_ir's block copies
    worker.inline_function = inline_function
    if real:
        _STATE["installed"] = True
    return True


def shared_sites() -> int:
    """How many call sites this process inlined without the copies."""
    return int(_STATE["shared"])
