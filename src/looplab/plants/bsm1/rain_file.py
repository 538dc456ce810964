"""bsm2-python's rain influent, read with its corruption undone.

``bsm2_python/data/raininfluent.csv`` (bsm2-python 0.0.16) is not the BSM1 rain file as
published: every value is rounded to two decimals (the time column too: ``3.11`` for
``299/96 = 3.1146`` d), the flow Q_in is written in thousands of m3/d (``21.477`` for the
dry file's 21477), and three flows carry a thousands separator (``30.044.50`` for
30044.50 m3/d, rows 998, 1000 and 1001), which makes numpy's reader (and so
a plain table reader) fail. This module reads it as the BSM1 file it came from:
96 rows a day (t = row / 96 d), Q times 1000 (a separator-written value as its digits).
The first seven days are the dry weather (the BSM1 definition); :func:`dry_mismatch`
measures that against the dry file (0.005 in every column: the rounding).
"""

from __future__ import annotations

import numpy as np

from .influent_files import data_file, read_influent_file

ROWS_PER_DAY = 96
Q_COL = 15  # bsm2_python's 22-column layout: t, 13 ASM1 components, TSS, Q, T, 5 dummies


def _path() -> str:
    return data_file("rain")


def _flow(cell: str) -> float:
    if cell.count(".") == 2:  # "30.044.50": thousands separator, then decimals
        a, b, c = cell.split(".")
        return float(f"{a}{b}.{c}")
    return 1000.0 * float(cell)


def read_rain_file(path: str | None = None) -> np.ndarray:
    """Rows (t [d], 13 ASM1 components [g/m3], Q [m3/d]) of the rain influent."""
    path = path or _path()
    rows = []
    with open(path) as fh:
        for k, line in enumerate(fh):
            cells = line.strip().split(",")
            if len(cells) != 22:
                raise ValueError(f"rain influent {path!r} row {k + 1}: {len(cells)} columns, need 22")
            rows.append([k / ROWS_PER_DAY] + [float(c) for c in cells[1:14]] + [_flow(cells[Q_COL])])
    return np.array(rows)


def rain_influent(path: str | None = None) -> tuple[np.ndarray, float]:
    """``(signal, dt)`` for the engine, as ``plants.bsm1.influent.influent`` returns."""
    data = read_rain_file(path)
    return np.ascontiguousarray(data[:, 1:]), 1.0 / ROWS_PER_DAY


def dry_mismatch() -> float:
    """Largest |rain - dry| over the first seven days, relative to each column's range."""
    dry = read_influent_file(data_file("dry"))[:, 1:]
    rain, _ = rain_influent()
    n = 7 * ROWS_PER_DAY
    span = np.maximum(np.ptp(dry[:n], axis=0), 1e-12)
    return float(np.max(np.abs(rain[:n] - dry[:n]) / span))
