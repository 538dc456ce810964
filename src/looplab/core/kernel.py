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
from collections.abc import Callable, Iterable, Mapping
from typing import TYPE_CHECKING, Any, Literal, Protocol, SupportsIndex, TypeAlias, TypeVar, cast, overload

import numpy as np

from . import numba_inline
from .layout import entries, is_layout, misuse

if TYPE_CHECKING:
    from numba.core.dispatcher import Dispatcher
    from typing_extensions import TypeIs

#: a kernel: a plain Python function (its arguments and result are the kernel's own)
KernelFn: TypeAlias = Callable[..., Any]
_F = TypeVar("_F", bound=KernelFn)


class Bound(Protocol):
    """What :func:`bound` returns: a function of the arguments left, marked with its binding
    (on ``"numba"`` a numba dispatcher, which the overloads of :func:`bound` say)."""

    _looplab_bound: tuple[KernelFn, dict[str, Binding]]

    def __call__(self, *args: Any, **kwargs: Any) -> Any: ...


#: a number :func:`bound` may fix as a compile-time constant (:func:`_is_const`)
Const: TypeAlias = "bool | int | float | np.bool_ | np.integer[Any] | np.floating[Any]"
#: what :func:`bound` may fix an argument to: a kernel, a bound function or a number
Binding: TypeAlias = "KernelFn | Bound | Const"

_KERNELS: dict[int, KernelFn] = {}
_TWINS: dict[int, Dispatcher[KernelFn]] = {}
_GLOBALS: dict[int, dict[str, Any]] = {}  # a copy of a module's globals: whatever a module holds
_OPTIONS: dict[int, dict[str, Any]] = {}  # numba options as njit takes them (numba checks the values)
_CHECKED: set[int] = set()  # kernels whose closure reads its layouts by entry only (compiled)


def prange(*args: SupportsIndex) -> range:
    """``range`` when interpreted; ``numba.prange`` in a twin (iterations must be independent)."""
    return range(*args)


@overload
def kernel(fn: _F, **jit_options: Any) -> _F: ...
@overload
def kernel(fn: None = None, **jit_options: Any) -> Callable[[_F], _F]: ...
def kernel(fn: _F | None = None, **jit_options: Any) -> _F | Callable[[_F], _F]:
    """Mark ``fn`` as a kernel: interpreted as written, compiled by :func:`compiled`.

    ``@kernel(parallel=True)`` records numba options for the twin (e.g. a batch kernel
    whose :func:`prange` loops run on all cores)."""
    if fn is None:
        return lambda f: kernel(f, **jit_options)
    _KERNELS[id(fn)] = fn
    if jit_options:
        _OPTIONS[id(fn)] = dict(jit_options)
    return fn


def _layout_module(lay: Any) -> types.ModuleType:
    """A layout as numba should see it: a module whose attributes are its entries' indices.

    numba freezes ``module.name`` into the code as the integer itself, as it does a global int;
    a global namedtuple it rebuilds as a constant aggregate at every read and then extracts the
    entry: the same machine code after LLVM, but ``python benchmarks/layout_compile.py``
    compiles 300 reads of a 300-entry layout in 13.4 s as a namedtuple, 1.6 s as a module and
    1.5 s as hand-written ints."""
    mod = types.ModuleType(f"looplab_layout_{type(lay).__name__}")
    for i, n in enumerate(entries(lay)):
        setattr(mod, n, i)
    return mod


def is_kernel(fn: object) -> bool:
    return id(fn) in _KERNELS


def _code_bytes(code: types.CodeType) -> bytes:
    """A process-independent serialisation of a code object (marshal's is not: it
    depends on reference counts)."""
    parts = [
        code.co_code,
        repr(code.co_names).encode(),
        repr(code.co_varnames).encode(),
        code.co_filename.encode(),
        code.co_qualname.encode(),
    ]
    for c in code.co_consts:
        parts.append(_code_bytes(c) if isinstance(c, types.CodeType) else repr(c).encode())
    return b"\0".join(parts)


def compiled(fn: _F, **jit_options: Any) -> Dispatcher[_F]:
    """Numba twin of kernel ``fn`` (one twin per kernel, built on first request)."""
    if id(fn) not in _KERNELS:
        raise TypeError(f"{getattr(fn, '__qualname__', fn)!r} is not a looplab kernel")
    if id(fn) not in _CHECKED:
        # what fn will compile, checked before numba, whose own error would be a typing trace
        # (the other kernels of fn's module get twins too, but only those fn calls compile)
        for k in closure([fn]):
            why = misuse(k)
            if why:
                raise TypeError(why)
        _CHECKED.add(id(fn))
    return _twin(fn, **jit_options)


def _twin(fn: _F, **jit_options: Any) -> Dispatcher[_F]:
    twin = _TWINS.get(id(fn))
    if twin is not None:
        return cast("Dispatcher[_F]", twin)  # the twin registered for fn is fn's own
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
        elif is_layout(value):
            g[name] = _layout_module(value)
    opts: dict[str, Any] = {"error_model": "numpy"}  # numba's options (numba checks the values)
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
    twin = numba.njit(**opts)(clone)
    _TWINS[id(fn)] = twin  # registered before recursing, so cycles end
    # numba reads globals at first compilation: rebinding callees now is in time.
    for name, value in list(g.items()):
        if isinstance(value, types.FunctionType) and id(value) in _KERNELS:
            g[name] = _twin(value)
    return cast("Dispatcher[_F]", twin)  # the twin of fn's code: fn's arguments and result


# -- statically bound kernels: what a new process loads from numba's on-disk cache ----------

#: a binding's key (:func:`_key`): kernel id, backend, and each argument's kernel id or constant
_Key: TypeAlias = tuple[int, str, tuple[tuple[str, "int | tuple[str, str, bool | int | float]"], ...]]
_BOUND: dict[_Key, Bound] = {}
with open(__file__, "rb") as _f:
    _MECHANISM = hashlib.sha256(_f.read()).digest()


def _names(code: types.CodeType) -> set[str]:
    out = set(code.co_names)
    for c in code.co_consts:
        if isinstance(c, types.CodeType):
            out |= _names(c)
    return out


def _const_repr(v: object) -> str | None:
    """A stable text of a module constant a twin may freeze, or None for other globals."""
    if isinstance(v, (bool, int, float, str, tuple, np.generic)):
        return repr(v)
    if isinstance(v, np.ndarray) and v.size <= 1 << 16:
        return hashlib.sha256(v.tobytes()).hexdigest() + str(v.dtype) + str(v.shape)
    return None


def closure(fns: Iterable[KernelFn]) -> list[KernelFn]:
    """Every kernel that compiling ``fns`` compiles: the kernels themselves and, recursively,
    the kernels their code names as module globals; sorted by file and name."""
    seen: dict[int, KernelFn] = {}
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


def _numba_version() -> str:
    """numba's version without importing it (~1 s: an interpreted first run asks whether the
    compiled loop is cached, :func:`is_cached`, and needs numba for nothing else)."""
    from importlib import metadata

    try:
        return metadata.version("numba")
    except metadata.PackageNotFoundError:  # numba without its metadata (vendored)
        import numba

        version: str = numba.__version__
        return version


def closure_digest(fns: Iterable[KernelFn], extra: str = "") -> str:
    """Hash of what compiling ``fns`` depends on: the bytecode of every kernel in their
    :func:`closure`, the module constants those kernels read, their numba options, and
    the numba and Python versions, and this module's own text (how a binding is compiled:
    an entry cached by another version of the mechanism is never read). Any change to any
    of them gives another digest."""
    h = hashlib.sha256(
        f"{_numba_version()} {sys.version} {extra} inline={os.environ.get('LOOPLAB_INLINE', '1')}".encode()
    )
    h.update(_MECHANISM)
    for k in closure(fns):
        h.update(_code_bytes(k.__code__))
        h.update(repr(sorted(_OPTIONS.get(id(k), {}).items())).encode())
        names = _names(k.__code__)
        consts = sorted(
            (n, _const_repr(k.__globals__[n]))
            for n in names
            if n in k.__globals__ and _const_repr(k.__globals__[n]) is not None
        )
        # constants read as attributes of a module (``L.E_TS``): any name of the code that the module has
        for m in sorted(n for n in names if isinstance(k.__globals__.get(n), types.ModuleType)):
            mod = k.__globals__[m]
            consts += sorted(
                (f"{m}.{n}", _const_repr(getattr(mod, n)))
                for n in names
                if _const_repr(getattr(mod, n, None)) is not None
            )
        h.update(repr(consts).encode())
    return h.hexdigest()[:20]


def cache_root() -> str:
    """Root of looplab's numba cache: ``LOOPLAB_CACHE_DIR``, else ``~/.cache/looplab/numba``."""
    return os.environ.get("LOOPLAB_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "looplab", "numba"
    )


def _is_bound(k: object) -> TypeIs[Bound]:
    return getattr(k, "_looplab_bound", None) is not None


def _is_const(v: object) -> TypeIs[Const]:
    """Whether ``v`` is a number that :func:`bound` may fix as a compile-time constant."""
    return isinstance(v, (bool, int, float, np.bool_, np.integer, np.floating))


def _const(v: Const) -> bool | int | float:
    """``v`` as the plain Python number numba freezes into the code."""
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    return float(v)


def _inlined(fn: KernelFn) -> bool:
    """Whether ``fn``'s twin is inlined into the twins that call it by name (see :func:`compiled`)."""
    inline = "always" if os.environ.get("LOOPLAB_INLINE", "1") != "0" else "never"
    option: object = _OPTIONS.get(id(fn), {}).get("inline", inline)
    return option == "always"


def _describe(kernels: Mapping[str, Binding]) -> str:
    """A process-independent text of a binding: argument names and the kernels, nested."""

    def one(k: Binding) -> str:
        if _is_const(k):
            return f"{type(_const(k)).__name__}:{_const(k)!r}"
        if _is_bound(k):
            f, ks = k._looplab_bound
            return f"{f.__module__}.{f.__qualname__}[{_describe(ks)}]"
        return f"{k.__module__}.{k.__qualname__}"

    return ", ".join(f"{n}={one(k)}" for n, k in sorted(kernels.items()))


def _roots(kernels: Mapping[str, Binding]) -> list[KernelFn]:
    out: list[KernelFn] = []
    for k in kernels.values():
        if _is_const(k):
            continue
        if _is_bound(k):
            f, ks = k._looplab_bound
            out += [f, *_roots(ks)]
        else:
            out.append(k)
    return out


def _key(fn: KernelFn, backend: str, kernels: Mapping[str, Binding]) -> _Key:
    def one(k: Binding) -> int | tuple[str, str, bool | int | float]:
        return ("const", type(_const(k)).__name__, _const(k)) if _is_const(k) else id(k)

    return (id(fn), backend, tuple(sorted((n, one(k)) for n, k in kernels.items())))


def _hand_offs(
    fn: KernelFn, names: set[str], consts: set[str] | frozenset[str] = frozenset()
) -> dict[str, dict[str, str]]:
    """Where ``fn`` hands its arguments ``names`` on: ``{callee: {callee argument: name}}``
    for every kernel that ``fn`` calls by name with some of them (read from its source).

    The binding is exact only when every call site hands on the same arguments in the same
    places, and no kernel in ``names`` is handed to a function that is not a kernel:
    otherwise TypeError. The constants ``consts`` (a subset of ``names``) may be handed to
    anything (``range(nx)``); to a kernel, they are bound into it as its kernels are."""
    import ast
    import textwrap

    tree = ast.parse(textwrap.dedent(inspect.getsource(fn)))
    out: dict[str, dict[str, str]] = {}
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)):
            continue
        handed = [
            a for a in [*node.args, *(kw.value for kw in node.keywords)] if isinstance(a, ast.Name) and a.id in names
        ]
        if not handed:
            continue
        callee: Any = fn.__globals__.get(node.func.id)  # a module global; a kernel past the check below
        is_kernel = isinstance(callee, types.FunctionType) and id(callee) in _KERNELS
        if not is_kernel and node.func.id not in names and all(a.id in consts for a in handed):
            continue  # a constant handed to a builtin or a numpy function
        if node.func.id in names or not is_kernel:
            raise TypeError(
                f"{fn.__qualname__} hands a bound kernel to {node.func.id}, which is not a kernel it "
                "calls by name: bind that one first"
            )
        params = list(inspect.signature(callee).parameters)
        m = {params[i]: a.id for i, a in enumerate(node.args) if isinstance(a, ast.Name) and a.id in names}
        m.update(
            {
                str(kw.arg): kw.value.id
                for kw in node.keywords
                if isinstance(kw.value, ast.Name) and kw.value.id in names
            }
        )
        if out.setdefault(node.func.id, m) != m:
            raise TypeError(f"{fn.__qualname__} calls {node.func.id} with different bound kernels at different places")
    return out


class _NoSource(Exception):
    """No source file that compiles to the running code of a kernel."""


def _specialised(fn: KernelFn, kernels: Mapping[str, Binding], values: Mapping[str, object]) -> types.FunctionType:
    """``fn`` recompiled from its source without the arguments ``kernels``: they become
    module globals (``values``, the twins), next to the twins of every other kernel of its
    module. A kernel that ``fn`` hands some of them on to is left as it is when it is
    inlined (the handed value then only names a callee); one that is not inlined
    (``inline="never"``, e.g. the loop core compiled without reference counting) is replaced
    by an inlined adapter that drops them and calls the callee's own bound form. So no
    jitted function is passed across a call boundary: that would make numba lower the
    dispatcher as a process address ("dynamic globals") and refuse to cache the caller.

    Recompiled rather than wrapped: a wrapper would have to inline ``fn``, and numba copies
    an inlined body (measured: the loop core's first compile 13 s instead of 7 s)."""
    import ast

    compiled(fn)  # builds the module's globals of twins
    g = dict(_GLOBALS[id(fn.__globals__)])
    consts = {n for n, k in kernels.items() if _is_const(k)}
    for name, handed in _hand_offs(fn, set(kernels), consts).items():
        callee = fn.__globals__[name]
        if not _inlined(callee):
            g[name] = _adapter(callee, {p: kernels[a] for p, a in handed.items()})
    g.update(values)
    g["__name__"] = fn.__module__
    # the whole module is recompiled, not just the function: CPython 3.11 compiles a method
    # call on an imported module differently, so only then is the bytecode the same
    filename = inspect.getfile(fn)
    try:
        with open(filename, encoding="utf-8") as f:
            text = f.read()
    except OSError as exc:
        raise _NoSource(str(exc)) from None

    def code_of(tree: ast.Module) -> types.CodeType:
        for c in compile(tree, filename, "exec").co_consts:
            if (
                isinstance(c, types.CodeType)
                and c.co_name == fn.__name__
                and c.co_firstlineno == fn.__code__.co_firstlineno
            ):
                return c
        raise _NoSource(f"{fn.__qualname__}: not a module-level function of {filename}")

    # the source on disk must be the code this process runs (the cache key is its bytecode)
    try:
        tree = ast.parse(text)
    except SyntaxError as exc:
        raise _NoSource(str(exc)) from None
    if _code_bytes(code_of(tree)) != _code_bytes(fn.__code__):
        raise _NoSource(f"{fn.__qualname__}: {filename} changed since it was imported")
    tree = ast.parse(text)
    node = next(
        n
        for n in tree.body
        if isinstance(n, ast.FunctionDef)
        and n.name == fn.__name__
        and (n.decorator_list[0] if n.decorator_list else n).lineno == fn.__code__.co_firstlineno
    )
    stored = {n.id for n in ast.walk(node) if isinstance(n, ast.Name) and isinstance(n.ctx, (ast.Store, ast.Del))}
    if stored & set(kernels):
        raise TypeError(f"{fn.__qualname__} assigns its bound argument {sorted(stored & set(kernels))[0]!r}")
    args = node.args
    if args.defaults or args.kw_defaults or args.kwonlyargs or args.vararg or args.kwarg or args.posonlyargs:
        raise TypeError(f"{fn.__qualname__}: only plain positional arguments can be bound")
    args.args = [x for x in args.args if x.arg not in kernels]
    out = types.FunctionType(code_of(tree), g, fn.__name__)
    # numba names a compiled function by module, qualified name and a per-process counter:
    # two bindings of one kernel compiled in two processes can get the same symbol, and a
    # process that loads both from the cache then links one binding's calls to the other's
    # code. The binding's own digest in the name keeps the symbols apart.
    out.__qualname__ = f"{fn.__qualname__}__bound_{closure_digest([fn, *_roots(kernels)], _describe(kernels))[:12]}"
    return out


def _adapter(fn: KernelFn, kernels: Mapping[str, Binding]) -> Dispatcher[KernelFn]:
    """An inlined stand-in for ``fn`` (same arguments) that drops ``kernels`` and calls
    ``bound(fn, "numba", **kernels)`` with the others."""
    import numba

    target = bound(fn, "numba", **kernels)
    params = list(inspect.signature(fn).parameters)
    src = (
        f"def {fn.__name__}({', '.join(params)}):\n"
        f"    return TARGET({', '.join(p for p in params if p not in kernels)})\n"
    )
    g: dict[str, Any] = {"TARGET": target, "__name__": fn.__module__}  # the exec'd module's namespace
    exec(compile(src, inspect.getfile(fn), "exec"), g)
    return numba.njit(inline="always", error_model="numpy")(g[fn.__name__])


@overload
def bound(fn: KernelFn, backend: Literal["numba"], **kernels: Binding) -> Dispatcher[KernelFn]: ...
@overload
def bound(fn: KernelFn, backend: Literal["python"], **kernels: Binding) -> Bound: ...
@overload
def bound(fn: KernelFn, backend: str, **kernels: Binding) -> KernelFn: ...
def bound(fn: KernelFn, backend: str, **kernels: Binding) -> Any:  # Any: the overloads say which
    """``fn`` with its kernel-valued arguments ``kernels`` fixed: a function of the others.

    Why: numba keys a cached function that takes a jitted function as an argument by that
    dispatcher object, so a new process never finds the entry; and a non-inlined call with
    function arguments makes the caller uncacheable ("dynamic globals"). The bound function
    instead is ``fn`` recompiled from its source with those arguments turned into module
    globals (:func:`_specialised`), which numba caches on disk like any function; a kernel
    that ``fn`` hands them on to without inlining it gets a bound form of its own, so that
    no function value crosses a call boundary. Each binding gets a cache folder of its own
    (:func:`cache_dir`), keyed by :func:`closure_digest` of ``fn`` and every bound kernel, so
    a stale or foreign entry is never read (numba itself checks only the source file's
    stamp, not the callees nor the module constants). ``LOOPLAB_NUMBA_CACHE=0`` turns the
    disk cache off; ``LOOPLAB_CACHE_DIR`` moves it (:func:`cache_root`).

    A bound kernel's value may itself be a bound function (of either backend). The bound
    function is compiled with ``fn``'s own numba options (e.g. ``parallel=True``).

    A value may also be a number (bool, int or float): a *constant*. Compiled, it becomes a
    module global, which numba freezes into the code, so that LLVM folds it: the sizes of a
    loop's signals (its trip counts), or a feature a run does not use (``driven=False``),
    cost nothing at run time. Constants are part of the binding's key and of its cache
    folder's digest; each set of values is a compilation of its own. Interpreted, they are
    passed as the arguments they are.

    ``backend`` ``"python"`` gives a wrapper that calls ``fn`` with the kernels as written;
    ``"numba"`` the cached specialised twin. One object per (fn, backend, kernels) in a process.
    """
    if backend not in ("python", "numba"):
        raise ValueError(f"backend={backend!r}: allowed python, numba")
    key = _key(fn, backend, kernels)
    hit = _BOUND.get(key)
    if hit is not None:
        return hit
    if id(fn) not in _KERNELS:
        raise TypeError(f"{getattr(fn, '__qualname__', fn)!r} is not a looplab kernel")
    for name, k in kernels.items():
        if (
            id(k) not in _KERNELS
            and not _is_bound(k)
            and not _is_const(k)
            and not (backend == "python" and callable(k))
        ):
            raise TypeError(f"{name}={getattr(k, '__qualname__', k)!r} is not a looplab kernel nor a number")
    params = list(inspect.signature(fn).parameters)
    unknown = set(kernels) - set(params)
    if unknown:
        raise TypeError(f"{fn.__qualname__} has no argument {sorted(unknown)[0]!r}")
    # values on this backend: kernels as written or twins; bound ones rebound to the backend
    values: dict[str, object] = {}
    for n, k in kernels.items():
        if _is_const(k):
            values[n] = _const(k)
        elif _is_bound(k):
            f, ks = k._looplab_bound
            values[n] = bound(f, backend, **ks) if backend == "python" else _callee_form(f, ks)
        else:
            values[n] = k if backend == "python" else compiled(k)
    free = [p for p in params if p not in kernels]
    call = ", ".join(f"K_{p}" if p in kernels else p for p in params)
    wname = f"{fn.__name__}__bound"
    src = f"def {wname}({', '.join(free)}):\n    return FN({call})\n"
    if backend == "python":
        g: dict[str, Any] = {"FN": fn, "__name__": fn.__module__, **{f"K_{n}": v for n, v in values.items()}}
        exec(compile(src, f"<bound {fn.__qualname__}>", "exec"), g)
        out = g[wname]  # (Any: the exec'd function here, a numba dispatcher below)
    else:
        folder: str | None = cache_dir(fn, kernels)
        try:
            spec = _specialised(fn, kernels, values)
        except _NoSource:
            # no source that matches the running code (edited since import, or generated):
            # a wrapper over the twin, compiled in this process only
            g = {"FN": compiled(fn), "__name__": fn.__module__, **{f"K_{n}": v for n, v in values.items()}}
            exec(compile(src, f"<bound {fn.__qualname__}>", "exec"), g)
            spec, folder = g[wname], None
        out = _njit_in(folder, spec, {"error_model": "numpy", **_OPTIONS.get(id(fn), {})})
    out._looplab_bound = (fn, dict(kernels))
    if all(id(k) in _KERNELS or _is_bound(k) or _is_const(k) for k in kernels.values()):
        _BOUND[key] = out  # (a plain callable on the interpreted backend is not kept: its id may be reused)
    return out


def rebound(fn: KernelFn, kernels: dict[str, Binding]) -> Bound:
    """``bound(fn, "python", **kernels)``: how a pickled interpreted binding is made again
    (:func:`reduce_bound`)."""
    return bound(fn, "python", **kernels)


def reduce_bound(obj: object) -> tuple[Callable[..., Bound], tuple[KernelFn, dict[str, Binding]]] | None:
    """``(rebound, (fn, kernels))`` for an interpreted binding of :func:`bound` (None for
    anything else): a pickler's ``reducer_override`` sends it by its kernels, each by module and
    name, where the standard pickler refuses the function that ``bound`` made in this process
    (``engine.references.one_of``'s reference, a cascade's step, inside a job sent to a Dask
    worker)."""
    if not _is_bound(obj) or hasattr(obj, "py_func"):  # (a numba binding stays a process's own)
        return None
    fn, kernels = obj._looplab_bound
    return rebound, (fn, dict(kernels))


_CALLEES: dict[int, Any] = {}


def _callee_form(fn: KernelFn, kernels: dict[str, Binding]) -> Any:  # Any: a numba dispatcher
    """The numba form of ``bound(fn, "numba", **kernels)`` handed to another binding: inlined
    into its caller as every kernel's twin is (:func:`compiled`), unless ``fn`` or
    ``LOOPLAB_INLINE=0`` says otherwise. The bound form itself compiles as a function of its
    own (for a top-level loop, cached on disk), so handed on as it is, it was called once per
    period, a call across which its arrays and the caller's optimisations do not pass (a
    reference of :func:`looplab.engine.references.one_of`, a :mod:`looplab.controllers.cascade`)."""
    out = bound(fn, "numba", **kernels)
    if not _inlined(fn) or not hasattr(out, "py_func"):  # (NUMBA_DISABLE_JIT: a plain function)
        return out
    hit = _CALLEES.get(id(out))
    if hit is None:
        import numba

        opts = {"error_model": "numpy", **_OPTIONS.get(id(fn), {}), "inline": "always"}
        hit = _CALLEES[id(out)] = numba.njit(**opts)(out.py_func)
    return hit


# -- one explicit signature: a kernel that takes a compiled function as a run-time value ------

_EXPLICIT: dict[tuple[int, str], Any] = {}


def compiled_for(fn: KernelFn, signature: Any) -> Any:  # Any: a numba dispatcher, and numba's signature type
    """Kernel ``fn``'s numba twin compiled for one explicit ``signature`` (a numba
    ``Signature``) and kept in the disk cache, in a folder of its own (keyed as a bound
    kernel's is, by the bytecode of everything it compiles). For a kernel with a parameter of
    numba's first-class function type (``numba.types.FunctionType``): numba gives a jitted
    function passed as an argument that type only under an explicit signature (otherwise it
    compiles a version per function), and caches the kernel then. One dispatcher per
    signature in a process."""
    key = (id(fn), str(signature))
    hit = _EXPLICIT.get(key)
    if hit is not None:
        return hit
    import numba

    twin = compiled(fn)  # fn's closure checked, prange numba's, its callees their twins
    config: Any = numba.config  # numba sets its configuration as module attributes at run time
    if config.DISABLE_JIT:
        return twin  # NUMBA_DISABLE_JIT (the mutation runs): numba compiles nothing, the twin is Python
    folder = os.path.join(cache_root(), closure_digest([fn], "explicit signature"))
    out = _njit_in(folder, twin.py_func, {"error_model": "numpy", **_OPTIONS.get(id(fn), {})}, signature)
    _EXPLICIT[key] = out
    return out


def _njit_in(folder: str | None, py: Callable[..., Any], opts: dict[str, Any], *signature: Any) -> Any:
    """``numba.njit(*signature, **opts)(py)`` with its disk cache in ``folder`` (None, or
    ``LOOPLAB_NUMBA_CACHE=0``: compiled in this process only). Where numba will compile rather
    than load, numba's inliner loses its copies first (:mod:`looplab.core.numba_inline`; a load
    needs neither the change nor its 30 ms import)."""
    import numba

    use_cache = folder is not None and os.environ.get("LOOPLAB_NUMBA_CACHE", "1") != "0"
    if not (use_cache and folder is not None and _has_index(folder)):
        numba_inline.install()
    config: Any = numba.config  # numba sets its configuration as module attributes at run time
    saved = config.CACHE_DIR
    try:
        if use_cache:
            # numba picks the cache locator when the dispatcher is made: point it at the folder
            config.CACHE_DIR = folder
        njit: Any = numba.njit  # (its stubs type a signature and no signature apart)
        return njit(*signature, cache=use_cache, **opts)(py)
    finally:
        config.CACHE_DIR = saved


#: ``notice(text)`` for a compile about to start (the command line prints it on a terminal);
#: None: silent (a library call, a test)
COMPILE_NOTICE: Callable[[str], None] | None = None


_NOTICED = [False]


def announce_compile(fn: KernelFn, kernels: Mapping[str, Binding], what: str) -> None:
    """Before the first call of ``bound(fn, "numba", **kernels)``: if it will compile rather
    than load from the disk cache, one line through :data:`COMPILE_NOTICE` (once per process:
    the compiles after it belong to the same wait)."""
    if COMPILE_NOTICE is None or _NOTICED[0] or os.environ.get("LOOPLAB_NUMBA_CACHE", "1") == "0":
        return
    if not is_cached(fn, kernels):
        _NOTICED[0] = True
        COMPILE_NOTICE(f"compiling {what} (first run only, usually 10-40 s on 2 cores; cached for the next runs)")


# -- a user's function, compiled alone before the loop that calls it --------------------------

#: kernel id -> (the user's function, its argument kinds: "a" a float64 array, "f" a float64)
_USER_FUNCTIONS: dict[int, tuple[Callable[..., Any], str]] = {}
_USER_CHECKED: set[int] = set()


class KernelCompileError(ValueError):
    """A user's function that numba cannot compile (one line: function, file, line, why)."""


def declare_user_function(k: KernelFn, fn: Callable[..., Any], argkinds: str) -> None:
    """Say that kernel ``k`` calls the user's ``fn`` with arguments of ``argkinds`` ("a": a
    float64 array, "f": a float64; e.g. ``"aaff"``), so that :func:`check_user_functions`
    can compile ``fn`` alone before a loop around it is compiled."""
    _USER_FUNCTIONS[id(k)] = (fn, argkinds)


def has_user_functions(kernels: Iterable[object]) -> bool:
    """Whether one of ``kernels`` calls a user's function (:func:`declare_user_function`)."""
    return any(id(k) in _USER_FUNCTIONS for k in kernels)


def _compile_failure(fn: Callable[..., Any], exc: Exception) -> str:
    import linecache
    import re

    text = str(exc)
    where = inspect.getsourcefile(fn) or ""
    line = None
    # numba names the failing line of each frame, innermost last: the user's file's own line
    for m in re.finditer(r'File "([^"]+)", line (\d+)|at (\S+) \((\d+)\)', text):
        path, num = (m.group(1), m.group(2)) if m.group(1) else (m.group(3), m.group(4))
        if where and os.path.abspath(path) == os.path.abspath(where):
            line = int(num)
    if line is None:
        line = fn.__code__.co_firstlineno
    src = linecache.getline(where, line).strip()
    said = [
        ln.strip()
        for ln in text.splitlines()
        if ln.strip() and not ln.strip().startswith(("Failed in", "During:", "File ", "raised from"))
    ]
    why = said[0] if said else type(exc).__name__
    if why.endswith(":") and len(said) > 1:  # "No implementation of ... found for signature:" + ">>> add(...)"
        why = f"{why} {said[1].lstrip('> ')}"
    return (
        f"{fn.__name__} ({os.path.basename(where)}:{line}: {src}): numba cannot compile it ({why}); "
        "write it in the subset numba compiles (float arithmetic, math, tuples), or run it with --backend python"
    )


def check_user_functions(kernels: Iterable[object]) -> None:
    """Compile alone each user's function that one of ``kernels`` calls (declared by
    :func:`declare_user_function`), before the loop around them is compiled: a function numba
    cannot compile then fails in about a second with one line naming it, its file, line and
    the construct, instead of a 60-line numba traceback after the loop's 20-30 s compile.
    Raises :class:`KernelCompileError` (a ``ValueError``)."""
    import numba
    from numba.core import errors

    numba_inline.install()  # (only called before a loop's compile: is_cached said so)

    config: Any = numba.config  # numba sets its configuration as module attributes at run time
    if config.DISABLE_JIT:
        return  # NUMBA_DISABLE_JIT: nothing is compiled (no twin has a py_func), so nothing to check
    kinds = {"a": numba.float64[:], "f": numba.float64}
    for k in kernels:
        entry = _USER_FUNCTIONS.get(id(k))
        if entry is None or id(entry[0]) in _USER_CHECKED:
            continue
        fn, argkinds = entry
        # as the engine's loop compiles it: without numba's runtime (no allocation, no strings)
        no_runtime: dict[str, Any] = {"_nrt": False, "error_model": "numpy"}  # (_nrt: not in numba's stubs)
        alone = numba.njit(**no_runtime)(compiled(fn).py_func)
        try:
            alone.compile(tuple(kinds[c] for c in argkinds))
        except (errors.TypingError, errors.UnsupportedError, errors.LoweringError, NotImplementedError) as exc:
            raise KernelCompileError(_compile_failure(fn, exc)) from None
        _USER_CHECKED.add(id(fn))


def is_cached(fn: KernelFn, kernels: Mapping[str, Binding]) -> bool:
    """Whether the disk cache holds a compiled ``bound(fn, "numba", **kernels)`` (numba's
    index file in its folder): then its first call loads rather than compiles."""
    return _has_index(cache_dir(fn, kernels))


def _has_index(folder: str) -> bool:
    # numba files its index under a folder of its own inside ``folder``
    return any(name.endswith(".nbi") for _, _, names in os.walk(folder) for name in names)


def cache_dir(fn: KernelFn, kernels: Mapping[str, Binding]) -> str:
    """The on-disk cache folder of ``bound(fn, "numba", **kernels)``."""
    return os.path.join(cache_root(), closure_digest([fn, *_roots(kernels)], _describe(kernels)))
