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

import types

_KERNELS: dict[int, types.FunctionType] = {}
_TWINS: dict[int, object] = {}
_GLOBALS: dict[int, dict] = {}


def kernel(fn):
    """Mark ``fn`` as a kernel: interpreted as written, compiled by :func:`compiled`."""
    _KERNELS[id(fn)] = fn
    return fn


def is_kernel(fn) -> bool:
    return id(fn) in _KERNELS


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
    opts = {"cache": False, "error_model": "numpy"}
    opts.update(jit_options)
    twin = numba.njit(**opts)(clone)
    _TWINS[id(fn)] = twin  # registered before recursing, so cycles end
    # numba reads globals at first compilation: rebinding callees now is in time.
    for name, value in list(g.items()):
        if isinstance(value, types.FunctionType) and id(value) in _KERNELS:
            g[name] = compiled(value)
    return twin
