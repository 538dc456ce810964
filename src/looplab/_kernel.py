"""One source, two runtimes.

Plant, actuator, sensor, controller and engine steps are written once, as plain Python
over floats and numpy arrays (the subset numba compiles and, for controllers, MicroPython
runs). They are marked with :func:`kernel`. The interpreted backend calls them as they
are; :func:`compiled` returns the numba twin of a kernel, built from the *same* code
object, with every kernel it calls rebound to its own twin. Nothing is written twice.

Why by hand: numba compiles a function against its module globals, so a plain-Python
callee cannot be called from a compiled caller; decorating everything with ``njit``
would in turn leave no interpreted runtime. Re-binding globals of copied function
objects is the smallest mechanism that keeps both.
"""
from __future__ import annotations

import hashlib
import os
import sys
import types

_KERNELS: dict[int, types.FunctionType] = {}
_TWINS: dict[int, object] = {}
_GLOBALS: dict[int, dict] = {}
_OPTIONS: dict[int, dict] = {}


def prange(*args):
    """``range`` when interpreted; ``numba.prange`` in a twin (iterations must be independent)."""
    return range(*args)


def kernel(fn=None, **jit_options):
    """Mark ``fn`` as a kernel: interpreted as written, compiled by :func:`compiled`.

    ``@kernel(parallel=True)`` records numba options for the twin (e.g. a batch kernel
    whose :func:`prange` loops run on all cores)."""
    if fn is None:
        return lambda f: kernel(f, **jit_options)
    _KERNELS[id(fn)] = fn
    if jit_options:
        _OPTIONS[id(fn)] = dict(jit_options)
    return fn


def is_kernel(fn) -> bool:
    return id(fn) in _KERNELS


_HASHES: dict[frozenset, str] = {}


def _code_bytes(code) -> bytes:
    """A process-independent serialisation of a code object (marshal's is not: it
    depends on reference counts)."""
    parts = [code.co_code, repr(code.co_names).encode(), repr(code.co_varnames).encode(),
             code.co_filename.encode(), code.co_qualname.encode()]
    for c in code.co_consts:
        parts.append(_code_bytes(c) if isinstance(c, types.CodeType) else repr(c).encode())
    return b"\0".join(parts)


def _cache_dir(fn) -> str | None:
    """On-disk cache folder for ``fn``'s twin, or None when caching is off.

    numba checks a cached function against its own source file's time stamp only, not
    the kernels it calls (a twin inlines its rebound callees) nor the module constants
    it freezes. So the folder is keyed by a hash of what this process would compile:
    the bytecode of every registered kernel, the number/str/tuple globals of their
    modules, and the numba and Python versions. Any change selects a fresh folder; a
    stale one is never read. ``LOOPLAB_CACHE_DIR`` moves the root (default
    ``~/.cache/looplab/numba``).

    Off unless ``LOOPLAB_NUMBA_CACHE=1``: numba 0.68 keys a cached function that takes
    another jitted function as an argument (``run_loop``, ``integrate``, the batch
    kernel: the expensive ones) by that dispatcher object, so a new process never finds
    its entry, recompiles and appends another file. Only the leaf kernels (plant,
    controllers, references) are reused, which saves little (docs/performance.md).
    """
    if os.environ.get("LOOPLAB_NUMBA_CACHE", "0") != "1":
        return None
    import numba

    key = frozenset(_KERNELS)
    digest = _HASHES.get(key)
    if digest is None:
        opts = sorted((_KERNELS[i].__qualname__, repr(sorted(o.items()))) for i, o in _OPTIONS.items())
        inline = os.environ.get("LOOPLAB_INLINE", "1")
        h = hashlib.sha256(f"{numba.__version__} {sys.version} {opts!r} inline={inline}".encode())
        seen_modules = {}
        for k in sorted(_KERNELS.values(), key=lambda f: (f.__code__.co_filename, f.__qualname__)):
            h.update(_code_bytes(k.__code__))
            seen_modules[k.__code__.co_filename] = k.__globals__
        for name in sorted(seen_modules):
            g = seen_modules[name]
            consts = sorted((n, repr(v)) for n, v in g.items()
                            if isinstance(v, (bool, int, float, str, tuple)) and not n.startswith("__"))
            h.update(repr((name, consts)).encode())
        digest = _HASHES[key] = h.hexdigest()[:20]
    root = os.environ.get("LOOPLAB_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "looplab", "numba")
    return os.path.join(root, digest)


def compiled(fn, **jit_options):
    """Numba twin of kernel ``fn`` (one twin per kernel, built on first request)."""
    if id(fn) not in _KERNELS:
        raise TypeError(f"{getattr(fn, '__qualname__', fn)!r} is not a looplab kernel")
    twin = _TWINS.get(id(fn))
    if twin is not None:
        return twin
    import numba

    # One globals copy per source module, shared by all of that module's twins.
    g = _GLOBALS.setdefault(id(fn.__globals__), dict(fn.__globals__))
    clone = types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, fn.__closure__)
    clone.__qualname__ = fn.__qualname__
    clone.__module__ = fn.__module__
    clone.__doc__ = fn.__doc__
    for name, value in list(g.items()):
        if value is prange:
            g[name] = numba.prange
    cache_dir = _cache_dir(fn)
    opts = {"cache": cache_dir is not None, "error_model": "numpy"}
    if os.environ.get("LOOPLAB_INLINE", "1") != "0":
        # Inline each twin into the twins that call it by name (numba IR inlining; the
        # arithmetic is unchanged, so results stay bit-identical). Measured on the
        # flagship loop: -30 % run time (array arguments no longer cross a call boundary
        # per inner step) for ~+5 s of compile per controller. Kernels passed as
        # arguments (plant, controller, the loop in a batch) are still called, not
        # inlined. LOOPLAB_INLINE=0 trades the speed back for compile time.
        opts["inline"] = "always"
    opts.update(_OPTIONS.get(id(fn), {}))
    opts.update(jit_options)
    saved = numba.config.CACHE_DIR
    try:
        if opts["cache"]:
            # numba picks the cache locator when the dispatcher is made: point it at our dir
            numba.config.CACHE_DIR = cache_dir
        twin = numba.njit(**opts)(clone)
    finally:
        numba.config.CACHE_DIR = saved
    _TWINS[id(fn)] = twin  # registered before recursing, so cycles end
    # numba reads globals at first compilation: rebinding callees now is in time.
    for name, value in list(g.items()):
        if isinstance(value, types.FunctionType) and id(value) in _KERNELS:
            g[name] = compiled(value)
    return twin
