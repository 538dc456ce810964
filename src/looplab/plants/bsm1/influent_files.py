"""The shipped BSM1 influent files and their reader (rows t [d], 13 components, Q [m3/d]):
below :mod:`.influent` and :mod:`.rain_file`, which both read them."""

from __future__ import annotations

import os

import numpy as np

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
