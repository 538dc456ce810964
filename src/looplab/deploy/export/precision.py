"""Reduced-precision numbers for running a board program's Python on the host.

CircuitPython on the SAMD51 stores a float in a tagged 32-bit word: single precision
with the two lowest mantissa bits dropped (``((bits & ~3) | 2)`` in MicroPython's
object representation C), so 30 bits with 21 explicit mantissa bits. :class:`F30` is a
``float`` whose every arithmetic result is computed in single precision and then
truncated that way, as each boxed intermediate on the board is; :class:`F32` keeps
plain single precision. Both are emulations on the host (IEEE single rounding via
``struct``), not the board's code; the board's libm may differ in the last bit.

Why by hand: numpy's float32 scalars give single precision but no 30-bit boxing, and
the generated program runs on Python floats and lists, not arrays.
"""

from __future__ import annotations

import math
import struct

_pack_f = struct.Struct("<f").pack
_unpack_f = struct.Struct("<f").unpack
_pack_i = struct.Struct("<I").pack
_unpack_i = struct.Struct("<I").unpack


def _single_bits(x: float) -> bytes:
    try:
        return _pack_f(x)
    except OverflowError:  # beyond the single range: IEEE overflow gives +-inf
        return _pack_f(math.copysign(math.inf, x))


def to_f32(x: float) -> float:
    """Nearest single-precision value (round to nearest even)."""
    return _unpack_f(_single_bits(x))[0]


def to_f30(x: float) -> float:
    """Single precision, then the two lowest mantissa bits cleared (CircuitPython boxing)."""
    b = _unpack_i(_single_bits(x))[0] & 0xFFFFFFFC
    return _unpack_f(_pack_i(b))[0]


def _make(name: str, rnd):
    def wrap(v):
        return cls(rnd(v))

    def binop(op):
        def f(a, b):
            if not isinstance(b, (int, float)):
                return NotImplemented
            return wrap(op(float(rnd(float(a))), float(rnd(float(b)))))

        return f

    ns = {
        "__add__": binop(lambda a, b: a + b),
        "__radd__": binop(lambda a, b: b + a),
        "__sub__": binop(lambda a, b: a - b),
        "__rsub__": binop(lambda a, b: b - a),
        "__mul__": binop(lambda a, b: a * b),
        "__rmul__": binop(lambda a, b: b * a),
        "__truediv__": binop(lambda a, b: a / b),
        "__rtruediv__": binop(lambda a, b: b / a),
        "__neg__": lambda a: wrap(-float(a)),
        "__pos__": lambda a: a,
        "__abs__": lambda a: wrap(abs(float(a))),
        "__repr__": lambda a: f"{name}({float(a)!r})",
        "__slots__": (),
        # in the namespace, not assigned after type(): the same class, and mypy can check it
        "__new__": staticmethod(lambda c, v=0.0: float.__new__(c, rnd(float(v)))),
        "__doc__": f"A float whose arithmetic is rounded by {rnd.__name__} after every operation.",
    }
    cls = type(name, (float,), ns)
    return cls


F32 = _make("F32", to_f32)
F30 = _make("F30", to_f30)
NUMBER_TYPES = {"float64": float, "float32": F32, "float30": F30}


def convert(value, number):
    """``value`` (a float, or a list/tuple of them, nested) in the number type."""
    if isinstance(value, (bool, int)):
        return value
    if isinstance(value, float):
        return number(value)
    if isinstance(value, list):
        return [convert(v, number) for v in value]
    if isinstance(value, tuple):
        return tuple(convert(v, number) for v in value)
    return value
