"""Parameters declared once: name, default, unit, bounds and meaning on the dataclass field.

::

    from dataclasses import dataclass

    from looplab.core.params import param, validate


    @dataclass(frozen=True)
    class MotorParams:
        J: float = param(0.01, "kg m^2", gt=0, doc="Rotor inertia")
        b: float = param(0.1, "N m s", ge=0, doc="Viscous friction")
        winding: str = param("copper", choices=("copper", "aluminium"))

        def __post_init__(self):
            validate(self)  # every declared bound; cross-field checks follow here

The classes stay plain frozen dataclasses (``param`` returns a :func:`dataclasses.field`
whose metadata carries a :class:`Spec`), so ``replace``, ``asdict`` and ``==`` work as
before and a default is the number written, bit for bit. The registry reads the same
metadata: ``--set plant.J=-1`` is refused before any work with the bound in the message,
``looplab list PLANT`` prints unit and bounds, and nested parameter records are reached by
dotted paths (:func:`leaves`, :func:`with_changes`: ``asm1.mu_H``).
"""

from __future__ import annotations

import dataclasses
import inspect
import math
from collections.abc import Callable, Mapping
from dataclasses import MISSING, dataclass, field, fields, is_dataclass, replace
from typing import Any

#: the key of a field's metadata that holds its :class:`Spec`
KEY = "looplab"


@dataclass(frozen=True)
class Spec:
    """What a parameter allows: ``gt``/``ge`` a lower bound (strict or not), ``lt``/``le`` an
    upper one, ``choices`` the words a text parameter takes; ``finite`` refuses NaN and inf
    (set False where inf means "no limit"); ``what`` names the quantity in the refusal ("a time
    constant must be > 0 min" rather than "must be a finite number > 0"). A tuple value is
    checked element by element (a tuple of rows: every entry of every row)."""

    unit: str = ""
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    choices: tuple[Any, ...] = ()
    finite: bool = True
    doc: str = ""
    what: str = ""

    def __post_init__(self) -> None:
        if self.gt is not None and self.ge is not None:
            raise ValueError("param: give gt or ge, not both")
        if self.lt is not None and self.le is not None:
            raise ValueError("param: give lt or le, not both")

    @property
    def has_bounds(self) -> bool:
        return any(b is not None for b in (self.gt, self.ge, self.lt, self.le)) or bool(self.choices)

    def bounds_text(self) -> str | None:
        """``"> 0"``, ``">= 0"``, ``"in (0, 1]"``, ``"delay, lag or taylor"``; None: unbounded."""
        if self.choices:
            return ", ".join(map(str, self.choices))
        lo = self.gt if self.gt is not None else self.ge
        hi = self.lt if self.lt is not None else self.le
        if lo is not None and hi is not None:
            return (
                f"in {'(' if self.gt is not None else '['}{_num(lo)}, {_num(hi)}{')' if self.lt is not None else ']'}"
            )
        if lo is not None:
            return f"{'>' if self.gt is not None else '>='} {_num(lo)}"
        if hi is not None:
            return f"{'<' if self.lt is not None else '<='} {_num(hi)}"
        return None

    def problem(self, value: Any, numeric: bool = False) -> str | None:
        """Why ``value`` is not allowed (the words after ``name=value: ``), or None.
        ``numeric``: the field holds numbers (its default does), so a word is refused too."""
        if self.choices:
            return None if value in self.choices else f"allowed {', '.join(map(str, self.choices))}"
        if not numeric and (value is None or isinstance(value, (bool, str))):
            return None  # a switch, a word, or "none given": only choices bound them
        if numeric and (value is None or isinstance(value, bool)):
            # a field whose default is a number holds a number: None or True is a slip
            bounds = self.bounds_text()
            return f"must be a finite number{' ' + bounds if bounds else ''}"
        many = isinstance(value, (tuple, list)) or type(value).__name__ == "ndarray"
        vals = _flat(value) if many else (value,)
        each = " (each value)" if many else ""
        bounds = self.bounds_text()
        finite = f"must be a finite number{' ' + bounds if bounds else ''}{each}"
        for v in vals:
            if not isinstance(v, (int, float)) and not _is_np_number(v):
                return finite
            if self.finite and not math.isfinite(v):
                return finite
            bad = (
                (self.gt is not None and not v > self.gt)
                or (self.ge is not None and not v >= self.ge)
                or (self.lt is not None and not v < self.lt)
                or (self.le is not None and not v <= self.le)
            )
            if bad:
                if self.what:  # "a time constant must be > 0 min"
                    return f"{self.what} must be {bounds}{' ' + self.unit if self.unit else ''}{each}"
                return finite
        return None


def _flat(value: Any) -> tuple[Any, ...]:
    """The values of a tuple, list or array, rows of a matrix (a tuple of tuples) in turn:
    each checked alone, so ``((1.0, 2.0), (3.0, nan))`` names the matrix, not a row."""
    if hasattr(value, "ravel"):
        return tuple(value.ravel())
    out: list[Any] = []
    for v in value:
        out.extend(_flat(v) if isinstance(v, (tuple, list)) or hasattr(v, "ravel") else (v,))
    return tuple(out)


def _is_np_number(v: Any) -> bool:
    # numpy scalars without importing numpy (core stays light)
    return type(v).__module__ == "numpy" and hasattr(v, "dtype") and v.dtype.kind in "fiu"


def _num(v: float) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def param(
    default: Any = MISSING,
    unit: str = "",
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    choices: tuple[Any, ...] = (),
    finite: bool = True,
    doc: str = "",
    what: str = "",
    default_factory: Callable[[], Any] | Any = MISSING,
) -> Any:
    """A dataclass field with its unit, bounds and meaning (see :class:`Spec`).

    ``param()`` with no default is a bare declaration, for :func:`function_params`."""
    spec = Spec(unit=unit, gt=gt, ge=ge, lt=lt, le=le, choices=tuple(choices), finite=finite, doc=doc, what=what)
    if default_factory is not MISSING:
        return field(default_factory=default_factory, metadata={KEY: spec})
    return field(default=default, metadata={KEY: spec})


def like(base: type, name: str, default: Any) -> Any:
    """The field ``name`` of the record class ``base`` with another default, its unit and
    bounds kept: a subclass that changes defaults (another source's values) declares
    nothing twice (``R: float = like(StateSpaceParams, "R", 2.0)``)."""
    for f in fields(base):
        if f.name == name:
            return field(default=default, metadata=f.metadata)
    raise ValueError(f"like: {base.__name__} has no parameter {name!r}")


def spec_of(f: dataclasses.Field[Any]) -> Spec | None:
    """The declared :class:`Spec` of a field, or None (a field not declared with :func:`param`)."""
    s = f.metadata.get(KEY) if f.metadata else None
    return s if isinstance(s, Spec) else None


def unit_of(f: dataclasses.Field[Any]) -> str | None:
    s = spec_of(f)
    return (s.unit or None) if s else None


def bounds_of(f: dataclasses.Field[Any]) -> str | None:
    s = spec_of(f)
    return s.bounds_text() if s else None


def doc_of(f: dataclasses.Field[Any]) -> str | None:
    s = spec_of(f)
    return (s.doc or None) if s else None


def _numeric(default: Any) -> bool:
    if isinstance(default, (tuple, list)):
        return bool(default) and all(_numeric(v) for v in default)
    return isinstance(default, (int, float)) and not isinstance(default, bool)


def check(name: str, value: Any, spec: Spec | None, default: Any = None) -> None:
    """Raise ``ValueError("name=value: must be ...")`` (one line) if ``spec`` refuses ``value``
    (``default``: the field's, whose type says whether the field holds numbers)."""
    if spec is None:
        return
    why = spec.problem(value, numeric=_numeric(default))
    if why:
        raise ValueError(f"{name}={value!r}: {why}")


def validate(obj: Any) -> None:
    """Check every declared bound of the dataclass instance ``obj`` (its own fields; a nested
    parameter record checks its own in its ``__post_init__``)."""
    for f in fields(obj):
        d = default_of(f)
        check(f.name, getattr(obj, f.name), spec_of(f), None if d is MISSING else d)


# -- nested records: dotted paths ------------------------------------------------------------


def default_of(f: dataclasses.Field[Any]) -> Any:
    """A field's default value (its factory called), or MISSING."""
    if f.default is not MISSING:
        return f.default
    if f.default_factory is not MISSING:
        return f.default_factory()
    return MISSING


def _record(value: Any) -> bool:
    return is_dataclass(value) and not isinstance(value, type)


def leaves(cls_or_obj: Any, prefix: str = "") -> dict[str, tuple[dataclasses.Field[Any], Any]]:
    """``{"asm1.mu_H": (field, default), ...}``: every field of a parameter record, a field
    whose value is itself a record (a nested dataclass) replaced by its own fields under
    ``name.``. The defaults are those of ``cls_or_obj`` (an instance: its values)."""
    out: dict[str, tuple[dataclasses.Field[Any], Any]] = {}
    inst = cls_or_obj if _record(cls_or_obj) else None
    for f in fields(cls_or_obj):
        v = getattr(inst, f.name) if inst is not None else default_of(f)
        path = prefix + f.name
        if _record(v):
            out.update(leaves(v, path + "."))
        else:
            out[path] = (f, v)
    return out


def nodes(cls_or_obj: Any, prefix: str = "") -> dict[str, tuple[dataclasses.Field[Any], Any]]:
    """As :func:`leaves`, with the nested records themselves too (``"asm1"``), for callers
    that set a whole record at once."""
    out: dict[str, tuple[dataclasses.Field[Any], Any]] = {}
    inst = cls_or_obj if _record(cls_or_obj) else None
    for f in fields(cls_or_obj):
        v = getattr(inst, f.name) if inst is not None else default_of(f)
        path = prefix + f.name
        out[path] = (f, v)
        if _record(v):
            out.update(nodes(v, path + "."))
    return out


def flatten(obj: Any) -> dict[str, Any]:
    """``{"asm1.mu_H": 4.0, ...}``: the leaf values of a record by dotted path."""
    return {p: v for p, (_, v) in leaves(obj).items()}


def _split(changes: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    top: dict[str, Any] = {}
    deep: dict[str, dict[str, Any]] = {}
    for path, v in changes.items():
        head, dot, rest = path.partition(".")
        if dot:
            deep.setdefault(head, {})[rest] = v
        else:
            top[head] = v
    return top, deep


def with_changes(base: Any, changes: Mapping[str, Any], where: str = "") -> Any:
    """``base`` (a record or a record class: its defaults) with the dotted ``changes``
    (``{"asm1.mu_H": 4.5}`` -> ``replace(base, asm1=replace(base.asm1, mu_H=4.5))``); each
    nested record is rebuilt once, so its own ``__post_init__`` checks run. A refusal is
    re-raised with the full path, ``asm1.mu_H=-1.0: must be a finite number >= 0`` (``where``
    in front)."""
    top, deep = _split(changes)
    cls = base if isinstance(base, type) else type(base)
    names = {f.name: f for f in fields(cls)}
    for head in deep:
        if head in top:
            raise ValueError(f"{where}{head}: set as a whole and by its fields; give one")
        if head not in names:
            raise ValueError(f"{where}{head}: no such parameter of {cls.__name__}")
    built = dict(top)
    for head, sub in deep.items():
        cur = getattr(base, head) if not isinstance(base, type) else default_of(names[head])
        if not _record(cur):
            raise ValueError(f"{where}{head}: not a nested parameter record")
        built[head] = with_changes(cur, sub, f"{where}{head}.")
    try:
        return cls(**built) if isinstance(base, type) else replace(base, **built)
    except ValueError as exc:
        if not where:
            raise
        msg = str(exc)
        first = msg.split("=", 1)[0].split(":", 1)[0].strip()
        # "mu_H=-1: ..." from the nested record's own check: name it by its path
        raise ValueError(f"{where}{msg}" if first in names else f"{where.rstrip('.')}: {msg}") from None


# -- a plant function's keyword defaults as the record ------------------------------------------


def function_params(
    fn: Callable[..., Any], skip: tuple[str, ...] = ("x", "u", "w"), name: str | None = None, **declared: Any
) -> type:
    """A frozen dataclass of ``fn``'s keyword parameters, their defaults the function's own:
    the parameters are written once, in the function, and ``declared`` adds unit, bounds and
    meaning by name (``J=param(unit="kg m^2", gt=0)``; a default given there is an error, the
    function's is the one). Its ``__post_init__`` checks every declared bound."""
    sig = inspect.signature(fn).parameters
    known = [n for n in sig if n not in skip]
    unknown = sorted(set(declared) - set(known))
    if unknown:
        raise ValueError(f"{fn.__name__}: no parameter {unknown[0]!r} (parameters: {', '.join(known) or 'none'})")
    specs = []
    for n in known:
        prm = sig[n]
        if prm.default is inspect.Parameter.empty:
            raise ValueError(f"{fn.__name__}: parameter {n!r} needs a default value (its nominal value)")
        d = declared.get(n)
        if d is not None:
            if not isinstance(d, dataclasses.Field) or spec_of(d) is None:
                raise TypeError(f"{fn.__name__}: {n}= must be param(unit=..., gt=..., ...), got {d!r}")
            if d.default is not MISSING:
                raise ValueError(f"{fn.__name__}: {n}: the default is the function's ({prm.default!r}); give none here")
            spec = spec_of(d)
        else:
            spec = Spec()
        specs.append((n, type(prm.default), field(default=prm.default, metadata={KEY: spec})))
    cls = dataclasses.make_dataclass(
        name or f"{fn.__name__.title().replace('_', '')}Params",
        specs,
        frozen=True,
        namespace={"__post_init__": validate, "__doc__": f"The parameters of {fn.__name__} (its keyword defaults)."},
    )
    cls.__module__ = fn.__module__
    return cls


__all__ = [
    "KEY",
    "Spec",
    "bounds_of",
    "check",
    "default_of",
    "doc_of",
    "flatten",
    "function_params",
    "leaves",
    "like",
    "nodes",
    "param",
    "spec_of",
    "unit_of",
    "validate",
    "with_changes",
]
