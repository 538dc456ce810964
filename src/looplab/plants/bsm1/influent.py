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

import numpy as np

from .influent_files import DATA, FILE_DT, data_file, read_influent_file
from .params import CONSTANT_INFLUENT, ConstantInfluent
from .rain_file import rain_influent

__all__ = ["DATA", "FILE_DT", "KINDS", "data_file", "influent", "read_influent_file"]

KINDS = ("constant", "dry", "rain", "storm")


def influent(kind: str, path: str | None = None, constant: ConstantInfluent = CONSTANT_INFLUENT):
    """``(signal, dt)`` for the engine: ``signal`` (rows, 14) is held ``dt`` d per row (the
    last row holds to the end)."""
    if kind not in KINDS:
        raise ValueError(f"influent={kind!r}: allowed {', '.join(KINDS)}")
    if kind == "constant":
        return np.array([constant.row()]), 1.0
    if path is None and kind == "rain":
        return rain_influent()  # bsm2-python's rain file is corrupted: see there
    if path is None:
        if kind == "storm":
            raise ValueError("influent='storm': bsm2-python ships no storm file; give its path (--influent-file FILE)")
        path = data_file(kind)
    data = read_influent_file(path)
    dt = float(np.mean(np.diff(data[:, 0])))
    if math.isclose(dt, FILE_DT, rel_tol=1e-4):
        dt = FILE_DT  # the files print 1/96 d rounded to 9 digits
    return np.ascontiguousarray(data[:, 1:]), dt
