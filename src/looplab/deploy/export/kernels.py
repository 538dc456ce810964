"""The controller arithmetic of a board program, taken from looplab's kernels.

:func:`kernel_source` returns the source of the given kernels (``inspect.getsource``,
the ``@kernel`` decorator stripped) and of every kernel they call, preceded by the
module constants they read, emitted as assignments. So the board runs the very text the
simulator runs; nothing is retyped. The one rewrite: a kernel's read of a packed vector's
entry by name, ``p[P.kp]`` (a :mod:`looplab.core.layout`), becomes ``p[P_kp]`` with the
module constant ``P_kp`` emitted beside the others (an attribute lookup per read would cost
the board a dictionary search where a constant costs nothing).

It also checks portability to MicroPython/CircuitPython from the bytecode: a kernel may
read only numbers, other kernels, ``math`` and a few builtins, and call no attribute
except ``math.*`` (so no numpy, no ``.shape``). Lists stand in for arrays; a 2-D array
indexed ``a[i, j]`` (read, or written: the controller frame's rows) is served by the
board's small ``Mat`` class.
"""

from __future__ import annotations

import dis
import inspect
import io
import math
import textwrap
import tokenize
import types

from ...core.kernel import is_kernel
from ...core.layout import is_layout, misuse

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


def _entries_read(fn, name: str) -> set[str]:
    """The entries of the layout global ``name`` that ``fn`` reads (``name.entry``)."""
    out = set()
    for code in _codes(fn.__code__):
        prev = None
        for ins in dis.get_instructions(code):
            if prev is not None and prev.opname == "LOAD_GLOBAL" and prev.argval == name and ins.opname == "LOAD_ATTR":
                out.add(ins.argval)
            prev = ins
    return out


def _check_attributes(fn) -> None:
    """Every attribute access must be ``math.<allowed>`` or an entry of a layout global, and a
    layout is read only for an entry (``len(P)`` has no constant to stand for it)."""
    why = misuse(fn)
    if why:
        raise NotPortable(why)
    for code in _codes(fn.__code__):
        prev: dis.Instruction | None = None
        for ins in dis.get_instructions(code):
            base = prev.argval if prev is not None and prev.opname == "LOAD_GLOBAL" else None
            lay = fn.__globals__.get(base) if base is not None else None
            attribute = ins.opname in ("LOAD_ATTR", "LOAD_METHOD") and not is_layout(lay)
            if attribute and not (base == "math" and ins.argval in MATH):
                raise NotPortable(
                    f"kernel {fn.__name__}: attribute .{ins.argval} is not portable to MicroPython "
                    "(only math.* and a layout's entries are)"
                )
            prev = ins


def _layout_reads_as_constants(src: str, layouts: set[str]) -> str:
    """``src`` with every ``L.name`` of a layout global ``L`` written ``L_name`` (tokens, so
    comments, strings and the rest of the text stay as they are)."""
    toks = list(tokenize.generate_tokens(io.StringIO(src).readline))
    spans = []  # (start, end) of each "L . name" to replace
    for i in range(len(toks) - 2):
        a, dot, b = toks[i], toks[i + 1], toks[i + 2]
        preceded_by_dot = i > 0 and toks[i - 1].type == tokenize.OP and toks[i - 1].string == "."
        if (
            a.type == tokenize.NAME
            and a.string in layouts
            and not preceded_by_dot
            and dot.type == tokenize.OP
            and dot.string == "."
            and b.type == tokenize.NAME
        ):
            spans.append((a.start, b.end, f"{a.string}_{b.string}"))
    lines = src.splitlines(keepends=True)
    for (r0, c0), (r1, c1), text in reversed(spans):
        if r0 != r1:
            raise NotPortable(f"a layout read split over lines {r0}-{r1}: write {text} on one line")
        line = lines[r0 - 1]
        lines[r0 - 1] = line[:c0] + text + line[c1:]
    return "".join(lines)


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
            elif (isinstance(v, (int, float)) and not isinstance(v, bool)) or is_layout(v):
                if is_layout(v):  # the entries this kernel reads, each a constant "P_kp"
                    values = {f"{name}_{e}": getattr(v, e) for e in sorted(_entries_read(fn, name))}
                else:
                    values = {name: v}
                for cname, cv in values.items():
                    if cname in consts and consts[cname] != cv:
                        raise NotPortable(
                            f"constant {cname} is {consts[cname]!r} in {origin[cname]} and {cv!r} in "
                            f"{fn.__module__}: the board program would need both"
                        )
                    consts[cname] = cv
                    origin[cname] = fn.__module__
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
        layouts = {n for n in _globals_read(fn) if is_layout(fn.__globals__.get(n))}
        text = _strip_decorator(inspect.getsource(fn))
        if layouts:
            text = _layout_reads_as_constants(text, layouts)
        note = ", layout reads as constants" if layouts else ""
        out.append(f"# {mod}.{fn.__name__} (inspect.getsource, @kernel stripped{note})")
        out.append(text)
    return "\n".join(out)
