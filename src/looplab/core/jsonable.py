"""Turning results into JSON: one converter for the CLI, the reports and the runs store."""

from __future__ import annotations

import math
from collections.abc import Container
from typing import TypeAlias

#: what :func:`to_jsonable` returns: the types ``json.dumps`` writes
JSON: TypeAlias = bool | int | float | str | list["JSON"] | dict[str, "JSON"] | None


def to_jsonable(obj: object, drop_keys: Container[object] = ()) -> JSON:
    """``obj`` as plain JSON types: numpy arrays and scalars to lists and numbers, records
    with ``as_dict()`` to dicts, non-finite floats to ``null`` / ``"inf"`` / ``"-inf"``
    (JSON has no NaN), anything else to its ``str``. Dict keys in ``drop_keys`` are left out."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v, drop_keys) for k, v in obj.items() if k not in drop_keys}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v, drop_keys) for v in obj]
    if hasattr(obj, "as_dict"):
        return to_jsonable(obj.as_dict(), drop_keys)
    if hasattr(obj, "tolist"):
        return to_jsonable(obj.tolist(), drop_keys)
    if isinstance(obj, float) and not math.isfinite(obj):
        return None if math.isnan(obj) else ("inf" if obj > 0 else "-inf")
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    return str(obj)
