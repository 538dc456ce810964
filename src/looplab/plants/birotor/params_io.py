"""Parameter files (TOML): what ``looplab identify`` writes and ``--params`` reads.

Layout::

    [birotor]          # any BirotorParams field; missing ones keep Table 2
    theta = 0.0294
    d = 5.3e-7
    ...
    [meta]             # free-form provenance (source data, fit quality, date)
"""

from __future__ import annotations

import tomllib
from dataclasses import fields
from pathlib import Path

import tomli_w

from .model import TABLE2, BirotorParams

_FIELDS = {f.name: f for f in fields(BirotorParams)}


def load_params(path, base: BirotorParams = TABLE2) -> BirotorParams:
    """Read a parameter file; unknown names are an error naming the name and the file."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"--params {path}: no such file")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"--params {path}: not valid TOML ({exc})") from None
    table = data.get("birotor")
    if not isinstance(table, dict):
        raise ValueError(f"--params {path}: needs a [birotor] table")
    changes = {}
    for name, value in table.items():
        if name not in _FIELDS or name == "source":
            allowed = ", ".join(n for n in _FIELDS if n != "source")
            raise ValueError(f"--params {path}: unknown parameter {name!r}; allowed: {allowed}")
        changes[name] = value
    changes.setdefault("source", f"{path.name}")
    return base.replace(**changes)


def save_params(path, params: BirotorParams, meta: dict | None = None) -> Path:
    """Write ``params`` (and free-form ``meta``) atomically."""
    path = Path(path)
    table = {f: getattr(params, f) for f in _FIELDS if f != "source"}
    doc = {"birotor": table, "meta": {"source": params.source, **(meta or {})}}
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(tomli_w.dumps(doc).encode())
    tmp.replace(path)
    return path
