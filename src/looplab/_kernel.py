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
import inspect
import os
import sys
import types

import numpy as np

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


# -- statically bound kernels: what a new process loads from numba's on-disk cache ----------

_BOUND: dict[tuple, object] = {}


def _names(code) -> set[str]:
    out = set(code.co_names)
    for c in code.co_consts:
        if isinstance(c, types.CodeType):
            out |= _names(c)
    return out


def _const_repr(v) -> str | None:
    """A stable text of a module constant a twin may freeze, or None for other globals."""
    if isinstance(v, (bool, int, float, str, tuple, np.generic)):
        return repr(v)
    if isinstance(v, np.ndarray) and v.size <= 1 << 16:
        return hashlib.sha256(v.tobytes()).hexdigest() + str(v.dtype) + str(v.shape)
    return None


def closure(fns) -> list:
    """Every kernel that compiling ``fns`` compiles: the kernels themselves and, recursively,
    the kernels their code names as module globals; sorted by file and name."""
    seen: dict[int, types.FunctionType] = {}
    todo = list(fns)
    while todo:
        f = todo.pop()
        if id(f) in seen:
            continue
        seen[id(f)] = f
        for name in _names(f.__code__):
            v = f.__globals__.get(name)
            if isinstance(v, types.FunctionType) and id(v) in _KERNELS:
                todo.append(v)
    return sorted(seen.values(), key=lambda f: (f.__code__.co_filename, f.__qualname__))


def closure_digest(fns, extra: str = "") -> str:
    """Hash of what compiling ``fns`` depends on: the bytecode of every kernel in their
    :func:`closure`, the module constants those kernels read, their numba options, and
    the numba and Python versions. Any change to any of them gives another digest."""
    import numba

    h = hashlib.sha256(f"{numba.__version__} {sys.version} {extra} inline={os.environ.get('LOOPLAB_INLINE', '1')}"
                       .encode())
    for k in closure(fns):
        h.update(_code_bytes(k.__code__))
        h.update(repr(sorted(_OPTIONS.get(id(k), {}).items())).encode())
        consts = sorted((n, _const_repr(k.__globals__[n])) for n in _names(k.__code__)
                        if n in k.__globals__ and _const_repr(k.__globals__[n]) is not None)
        h.update(repr(consts).encode())
    return h.hexdigest()[:20]


def cache_root() -> str:
    """Root of looplab's numba cache: ``LOOPLAB_CACHE_DIR``, else ``~/.cache/looplab/numba``."""
    return os.environ.get("LOOPLAB_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "looplab", "numba")


def bound(fn, backend: str, **kernels):
    """``fn`` with its kernel-valued arguments ``kernels`` fixed: a function of the others.

    Why: numba keys a cached function that takes a jitted function as an argument by that
    dispatcher object, so a new process never finds the entry; and a non-inlined call with
    function arguments makes the caller uncacheable ("dynamic globals"). The bound function
    instead names its kernels as module globals of a small generated wrapper, which numba
    caches on disk like any function. Each binding gets a cache folder of its own, keyed by
    :func:`closure_digest` of ``fn`` and the bound kernels, so a stale or foreign entry is
    never read (numba itself checks only the wrapper's source file stamp, not its callees).
    ``LOOPLAB_NUMBA_CACHE=0`` turns the disk cache off.

    ``backend`` ``"python"`` gives the same wrapper over the kernels as written; ``"numba"``
    the cached twin. One object per (fn, backend, kernels) in a process.
    """
    key = (id(fn), backend, tuple(sorted((n, id(k)) for n, k in kernels.items())))
    hit = _BOUND.get(key)
    if hit is not None:
        return hit
    for name, k in kernels.items():
        if id(k) not in _KERNELS:
            raise TypeError(f"{name}={getattr(k, '__qualname__', k)!r} is not a looplab kernel")
    params = list(inspect.signature(fn).parameters)
    unknown = set(kernels) - set(params)
    if unknown:
        raise TypeError(f"{fn.__qualname__} has no argument {sorted(unknown)[0]!r}")
    free = [p for p in params if p not in kernels]
    call = ", ".join(f"K_{p}" if p in kernels else p for p in params)
    wname = f"{fn.__name__}__bound"
    src = f"def {wname}({', '.join(free)}):\n    return FN({call})\n"
    if backend == "python":
        g = {"FN": fn, "__name__": fn.__module__, **{f"K_{n}": k for n, k in kernels.items()}}
        exec(compile(src, f"<bound {fn.__qualname__}>", "exec"), g)
        out = g[wname]
    elif backend == "numba":
        import numba

        g = {"FN": compiled(fn), "__name__": fn.__module__, **{f"K_{n}": compiled(k) for n, k in kernels.items()}}
        # a real file name: numba's cache locator needs one (the folder key makes it safe)
        exec(compile(src, inspect.getfile(fn), "exec"), g)
        wrapper = g[wname]
        wrapper.__qualname__ = wname
        use_cache = os.environ.get("LOOPLAB_NUMBA_CACHE", "1") != "0"
        saved = numba.config.CACHE_DIR
        try:
            if use_cache:
                numba.config.CACHE_DIR = os.path.join(
                    cache_root(), closure_digest([fn, *kernels.values()], repr(sorted(kernels))))
            out = numba.njit(cache=use_cache, error_model="numpy", **_OPTIONS.get(id(fn), {}))(wrapper)
        finally:
            numba.config.CACHE_DIR = saved
    else:
        raise ValueError(f"backend={backend!r}: allowed python, numba")
    _BOUND[key] = out
    return out
