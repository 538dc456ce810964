"""The controller arithmetic of a board program, taken from looplab's kernels.

:func:`kernel_source` returns the source of the given kernels (``inspect.getsource``,
the ``@kernel`` decorator stripped) and of every kernel they call, preceded by the
module constants they read, emitted as assignments. So the board runs the very text the
simulator runs; nothing is retyped.

It also checks portability to MicroPython/CircuitPython from the bytecode: a kernel may
read only numbers, other kernels, ``math`` and a few builtins, and call no attribute
except ``math.*`` (so no numpy, no ``.shape``). Lists stand in for arrays; a 2-D array
indexed ``a[i, j]`` (read, or written: the controller frame's rows) is served by the
board's small ``Mat`` class.
"""

from __future__ import annotations

import dis
import inspect
import math
import textwrap
import types

from ...core.kernel import is_kernel

#: builtins a portable kernel may use (all exist in MicroPython)
BUILTINS = frozenset({"min", "max", "abs", "range", "int", "float", "len", "round"})
#: attributes of ``math`` a portable kernel may use (all in MicroPython's math module)
MATH = frozenset(
    {
        "floor",
        "ceil",
        "sqrt",
        "exp",
        "log",
        "sin",
        "cos",
        "tan",
        "asin",
        "acos",
        "atan",
        "atan2",
        "pi",
        "e",
        "isfinite",
        "isnan",
        "isinf",
        "fabs",
        "copysign",
        "tanh",
    }
)


class NotPortable(ValueError):
    """A kernel uses something a microcontroller's Python lacks."""


def _codes(code):
    yield code
    for c in code.co_consts:
        if isinstance(c, types.CodeType):
            yield from _codes(c)


def _globals_read(fn) -> list[str]:
    names = []
    for code in _codes(fn.__code__):
        for ins in dis.get_instructions(code):
            if ins.opname in ("LOAD_GLOBAL", "LOAD_NAME"):
                names.append(ins.argval)
    return list(dict.fromkeys(names))


def _check_attributes(fn) -> None:
    """Every attribute access must be ``math.<allowed>``."""
    for code in _codes(fn.__code__):
        prev: dis.Instruction | None = None
        for ins in dis.get_instructions(code):
            if ins.opname in ("LOAD_ATTR", "LOAD_METHOD"):
                base = prev.argval if prev is not None and prev.opname == "LOAD_GLOBAL" else None
                if not (base == "math" and ins.argval in MATH):
                    raise NotPortable(
                        f"kernel {fn.__name__}: attribute .{ins.argval} is not portable to MicroPython (only math.* is)"
                    )
            prev = ins


def _strip_decorator(src: str) -> str:
    lines = textwrap.dedent(src).splitlines()
    while lines and lines[0].lstrip().startswith("@"):
        if not lines[0].lstrip().startswith("@kernel"):
            raise NotPortable(f"unexpected decorator {lines[0].strip()!r}")
        lines.pop(0)
    return "\n".join(lines) + "\n"


def collect(entries) -> tuple[list, dict]:
    """(kernels in definition order, constants) needed by the ``entries`` kernels."""
    order: list[types.FunctionType] = []
    consts: dict[str, int | float] = {}
    origin: dict[str, str] = {}  # the module that first gave each constant
    seen: set[int] = set()

    def visit(fn):
        if id(fn) in seen:
            return
        if not is_kernel(fn):
            raise NotPortable(f"{fn.__qualname__} is not a looplab kernel")
        seen.add(id(fn))
        _check_attributes(fn)
        for name in _globals_read(fn):
            if name in BUILTINS or name == "math":
                continue
            if name not in fn.__globals__:
                raise NotPortable(f"kernel {fn.__name__}: global {name!r} is not defined")
            v = fn.__globals__[name]
            if isinstance(v, types.FunctionType):
                visit(v)
            elif isinstance(v, (int, float)) and not isinstance(v, bool):
                if name in consts and consts[name] != v:
                    raise NotPortable(
                        f"constant {name} is {consts[name]!r} in {origin[name]} and {v!r} in "
                        f"{fn.__module__}: the board program would need both"
                    )
                consts[name] = v
                origin[name] = fn.__module__
            else:
                raise NotPortable(
                    f"kernel {fn.__name__}: global {name!r} ({type(v).__name__}) is not portable to MicroPython"
                )
        order.append(fn)

    for fn in entries:
        visit(fn)
    return order, consts


def kernel_source(entries) -> str:
    """Python source of the ``entries`` kernels, their callees and their constants."""
    order, consts = collect(entries)
    out = []
    for name in sorted(consts):
        v = consts[name]
        out.append(
            f"{name} = {v!r}" if not (isinstance(v, float) and not math.isfinite(v)) else f"{name} = float({str(v)!r})"
        )
    out.append("")
    for fn in order:
        mod = fn.__module__
        out.append(f"# {mod}.{fn.__name__} (inspect.getsource, @kernel stripped)")
        out.append(_strip_decorator(inspect.getsource(fn)))
    return "\n".join(out)
