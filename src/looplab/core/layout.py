"""Packed vectors read by name: a kernel reads ``p[P.kp]``, the framework packs ``p``.

A kernel's parameters travel as one float vector (numba and MicroPython both want flat
arrays); which entry holds what is declared once, as a :func:`layout`, and every other use
is derived from it::

    P = layout_of(MotorParams, "inv_J")          # the record's numeric fields, then derived ones

    @kernel
    def deriv(x, u, p, dx):
        dx[0] = (u[0] - p[P.b] * x[0]) * p[P.inv_J]

    p = pack(P, MotorParams(), inv_J=1.0 / J)    # fields by name; an unknown or missing one: TypeError

A layout is an instance of a :func:`collections.namedtuple` whose values are the indices
``0, 1, ...``. The interpreted backend reads ``P.kp`` as the tuple's attribute; a compiled twin
sees the layout as a module of ints (``core.kernel``), which numba freezes into the code, so
``p[P.kp]`` is the constant offset a hand-written ``Q_KP = 0`` was (same machine code, same
bits); the board exporter writes ``P.kp`` as a module constant ``P_kp``.
``len(P)`` is the vector's size, outside kernels: inside one, a layout is read by entry only
(:func:`misuse`).

Why not numba's structured arrays or jitclasses: a record field cannot be indexed with a
lane offset (``p[b + P.kp]`` in a batch), MicroPython has neither, and the cache of a
jitclass is per process.
"""

from __future__ import annotations

import collections
import dis
import types
from collections.abc import Iterable, Iterator
from dataclasses import fields, is_dataclass
from typing import Any

import numpy as np

from .params import spec_of

#: the mark a layout's class carries (:func:`is_layout`)
_MARK = "_looplab_layout"


def layout(name: str, names: str | Iterable[str]) -> Any:
    """A layout called ``name`` with the entries ``names`` (a space-separated string or
    an iterable), at indices 0, 1, ... in that order."""
    entries = tuple(names.split()) if isinstance(names, str) else tuple(names)
    if not entries:
        raise ValueError(f"layout {name}: no entries")
    seen: set[str] = set()
    for n in entries:
        if not n.isidentifier() or n.startswith("_"):
            raise ValueError(f"layout {name}: entry {n!r} is not a plain identifier")
        if n in seen:
            raise ValueError(f"layout {name}: entry {n!r} twice")
        seen.add(n)
    cls = collections.namedtuple(name, entries)  # type: ignore[misc]  # the names are data
    setattr(cls, _MARK, True)
    return cls(*range(len(entries)))


def layout_of(record: type, *extra: str, skip: Iterable[str] = (), name: str | None = None) -> Any:
    """A layout of the numeric, boolean and word-choice fields of the dataclass ``record``
    in their declaration order (except ``skip``), then the derived entries ``extra``.

    A field whose default is a word without declared choices, or a tuple, is not a number:
    name it in ``skip`` (it is refused rather than left out silently)."""
    if not (is_dataclass(record) and isinstance(record, type)):
        raise TypeError(f"layout_of: {record!r} is not a dataclass")
    skipped = set(skip)
    names = {f.name for f in fields(record)}
    for n in skipped - names:
        raise ValueError(f"layout_of {record.__name__}: skip names {n!r}, which is not a field")
    entries = []
    for f in fields(record):
        if f.name in skipped:
            continue
        spec = spec_of(f)
        default = f.default
        if not (spec is not None and spec.choices) and not isinstance(default, (bool, int, float)):
            raise TypeError(
                f"layout_of {record.__name__}: field {f.name!r} (default {default!r}) is not a number; "
                "pack it as a derived entry or skip it"
            )
        entries.append(f.name)
    return layout(name or f"{record.__name__}Layout", [*entries, *extra])


def is_layout(obj: object) -> bool:
    """Whether ``obj`` is a layout made by :func:`layout` or :func:`layout_of`."""
    return isinstance(obj, tuple) and getattr(type(obj), _MARK, False) is True


def _codes(code: types.CodeType) -> Iterator[types.CodeType]:
    yield code
    for c in code.co_consts:
        if isinstance(c, types.CodeType):
            yield from _codes(c)


def misuse(fn: Any) -> str | None:
    """Why the kernel ``fn`` reads a layout global other than as ``L.entry``, or None.

    The compiled twin and the board program see a layout as its entries alone (a module of
    ints, module constants), so ``len(L)`` or ``L[i]`` inside a kernel has nothing to stand for
    it: keep a size as a module constant (``N = len(L)``) and read it."""
    for code in _codes(fn.__code__):
        prev: dis.Instruction | None = None
        for ins in dis.get_instructions(code):
            if prev is not None and prev.opname == "LOAD_GLOBAL":
                lay = fn.__globals__.get(prev.argval)
                if is_layout(lay) and not (ins.opname == "LOAD_ATTR" and ins.argval in entries(lay)):
                    name = prev.argval
                    return (
                        f"kernel {fn.__name__}: layout {name} is used other than as {name}.<entry> "
                        f"(a size: a module constant N = len({name}))"
                    )
            prev = ins
    return None


def entries(lay: Any) -> tuple[str, ...]:
    """The entry names of layout ``lay`` in index order."""
    if not is_layout(lay):
        raise TypeError(f"{lay!r} is not a layout")
    names: tuple[str, ...] = type(lay)._fields
    return names


def _choices(record: Any, name: str) -> tuple[Any, ...]:
    """The declared choices of ``record``'s field ``name`` (empty: not a word field)."""
    if is_dataclass(record):
        for f in fields(record):
            if f.name == name:
                spec = spec_of(f)
                return spec.choices if spec is not None else ()
    return ()


def _number(record: Any, name: str) -> float:
    value = getattr(record, name)
    choices = _choices(record, name)
    if choices:
        return float(choices.index(value))
    if isinstance(value, (bool, np.bool_)):
        return 1.0 if value else 0.0
    if isinstance(value, (int, float, np.integer, np.floating)):
        return float(value)
    raise TypeError(f"pack: {type(record).__name__}.{name}={value!r} is not a number")


def pack(lay: Any, record: Any = None, /, **values: Any) -> np.ndarray:
    """The float vector of layout ``lay``: each entry from ``values`` by name, else from the
    attribute of ``record`` with its name (a word of declared choices: its index; a switch:
    1.0 or 0.0). Every entry must get exactly one value; an unknown name is refused."""
    names = entries(lay)
    for n in values:
        if n not in names:
            raise TypeError(f"pack {type(lay).__name__}: no entry {n!r} (entries: {', '.join(names)})")
    out = np.empty(len(names))
    for i, n in enumerate(names):
        if n in values:
            v = values[n]
            out[i] = (1.0 if v else 0.0) if isinstance(v, (bool, np.bool_)) else v
        elif record is not None and hasattr(record, n):
            out[i] = _number(record, n)
        else:
            raise TypeError(f"pack {type(lay).__name__}: no value for entry {n!r}")
    return out


def unpack(lay: Any, vector: Any) -> dict[str, float]:
    """``{name: vector[index]}`` of layout ``lay`` (for reports and tests)."""
    names = entries(lay)
    if len(vector) != len(names):
        raise ValueError(f"unpack {type(lay).__name__}: {len(vector)} values for {len(names)} entries")
    return {n: float(vector[i]) for i, n in enumerate(names)}
