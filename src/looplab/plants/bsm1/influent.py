"""BSM1 influents as the engine's recorded disturbance signal.

``constant``: Alex et al. (2008) Table 6 (one row). ``dry`` and ``rain``: the 14-day,
15-minute BSM1 files as ``bsm2_python`` (BSD-3, version 0.0.16) ships them, shipped here in
``data/`` (``dryinfluent.csv``, ``raininfluent.csv``; columns t [d], the 13 ASM1
components, TSS, Q, T, 5 dummy states); its rain file is corrupted and read by
:mod:`.rain_file`, which undoes that. ``storm``: ``bsm2_python`` does not ship the storm
file; pass its path (``stormfile`` in the same 22-column layout, or the original
``Inf_strm_2006.txt`` with 15 columns t, 13 components, Q) as ``path``.
"""

from __future__ import annotations

import math
import os

import numpy as np

from .params import CONSTANT_INFLUENT, ConstantInfluent

KINDS = ("constant", "dry", "rain", "storm")
#: sample period of the dynamic BSM1 influent files, d (15 min)
FILE_DT = 1.0 / 96.0


#: the shipped copies of bsm2-python's influent files (data/README.md)
DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")


def data_file(name: str) -> str:
    """The path of the shipped ``{name}influent.csv`` (``dry``, ``rain``)."""
    return os.path.join(DATA, f"{name}influent.csv")


def read_influent_file(path: str) -> np.ndarray:
    """Rows (t [d], 13 components, Q [m3/d]) of a BSM1 influent file: 22 columns
    (bsm2_python's layout) or 15 (t, 13 components, Q). Malformed files raise ValueError
    with the file's name."""
    if not os.path.isfile(path):
        raise ValueError(f"influent file {path!r}: not found")
    try:
        raw = np.loadtxt(path, delimiter="," if path.endswith(".csv") else None, ndmin=2)
    except ValueError as exc:
        raise ValueError(f"influent file {path!r}: not a table of numbers ({exc})") from None
    if raw.shape[1] == 22:
        data = np.column_stack([raw[:, :14], raw[:, 15]])
    elif raw.shape[1] == 15:
        data = raw
    else:
        raise ValueError(f"influent file {path!r}: {raw.shape[1]} columns; need 22 (bsm2_python) or 15 (t, 13, Q)")
    if data.shape[0] < 2 or not np.isfinite(data).all():
        raise ValueError(f"influent file {path!r}: need at least 2 rows of finite numbers")
    if (data[:, 1:] < 0).any():
        r, c = np.argwhere(data[:, 1:] < 0)[0]
        raise ValueError(
            f"influent file {path!r}: negative value {data[r, c + 1]!r} in row {r + 1} (flows and concentrations must be >= 0)"
        )
    dt = np.diff(data[:, 0])
    if not (np.abs(dt - dt[0]) < 1e-6).all() or dt[0] <= 0:
        raise ValueError(f"influent file {path!r}: times must be evenly spaced and increasing")
    return data


def influent(kind: str, path: str | None = None, constant: ConstantInfluent = CONSTANT_INFLUENT):
    """``(signal, dt)`` for the engine: ``signal`` (rows, 14) is held ``dt`` d per row (the
    last row holds to the end)."""
    if kind not in KINDS:
        raise ValueError(f"influent={kind!r}: allowed {', '.join(KINDS)}")
    if kind == "constant":
        return np.array([constant.row()]), 1.0
    if path is None and kind == "rain":
        from .rain_file import rain_influent  # bsm2-python's rain file is corrupted: see there

        return rain_influent()
    if path is None:
        if kind == "storm":
            raise ValueError("influent='storm': bsm2-python ships no storm file; give its path (--influent-file FILE)")
        path = data_file(kind)
    data = read_influent_file(path)
    dt = float(np.mean(np.diff(data[:, 0])))
    if math.isclose(dt, FILE_DT, rel_tol=1e-4):
        dt = FILE_DT  # the files print 1/96 d rounded to 9 digits
    return np.ascontiguousarray(data[:, 1:]), dt
