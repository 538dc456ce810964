"""Rig measurements from CSV files, validated line by line.

A rig log is a CSV file with a header row and one row per controller period::

    time,u,alpha
    0.000,0.0,-4.21
    0.016,0.0,-4.18

* ``time``: seconds, strictly increasing;
* ``u``: the signed command in seconds of pulse width, *before* the Fig. 4 distribution
  (u > 0 drives rotor 1), as the board program logs it;
* ``alpha``: the measured tilt angle, deg.

A header may carry the unit as ``--save-trace`` writes it (``time [s],u [s],alpha [deg]``,
so a simulated trace is a rig log); a unit other than these is refused. Other columns are ignored; other names are mapped with ``columns={"alpha": "angle"}``
(CLI: ``--columns alpha=angle``). Lines starting with ``#`` and blank lines are skipped.
Every problem is reported as one line naming the file and the line number.

Why not ``pandas.read_csv``: its errors do not name the offending line of the file
(comments and blank lines shift its row numbers), and naming the line is the point here.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..engine.result import split_header

#: the columns a rig log must have
COLUMNS = ("time", "u", "alpha")
#: their units; a header that names a unit ("alpha [deg]", as ``--save-trace`` writes) must name these
UNITS = {"time": "s", "u": "s", "alpha": "deg"}


@dataclass(frozen=True)
class RigData:
    """A validated rig log.

    Attributes
    ----------
    time : ndarray
        Sample times, s (strictly increasing).
    u : ndarray
        Signed command, s of pulse width.
    alpha : ndarray
        Measured tilt angle, deg.
    path : str
        The file it came from.
    lines : ndarray
        The file line number of each sample (1-based), for messages.
    """

    time: np.ndarray
    u: np.ndarray
    alpha: np.ndarray
    path: str = "<memory>"
    lines: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.time)

    def period(self, rel_tol: float = 0.05) -> float:
        """The sampling period, checked uniform within ``rel_tol`` (the engine runs on a
        fixed period); a gap names its line."""
        dt = np.diff(self.time)
        ts = float(np.median(dt))
        bad = np.nonzero(np.abs(dt - ts) > rel_tol * ts)[0]
        if len(bad):
            i = int(bad[0]) + 1
            line = int(self.lines[i]) if self.lines is not None else i + 2
            raise ValueError(
                f"{self.path}: line {line}: time step {dt[i - 1]:.6g} s differs from the "
                f"period {ts:.6g} s by more than {rel_tol:.0%}; resample to a uniform period"
            )
        return ts


def parse_columns(text: str | None) -> dict:
    """``"time=t,alpha=angle"`` -> {"time": "t", "alpha": "angle"} (names from :data:`COLUMNS`)."""
    if not text:
        return {}
    out = {}
    for item in text.split(","):
        key, sep, name = (s.strip() for s in item.partition("="))
        if not sep or not key or not name:
            raise ValueError(f"--columns {text!r}: expected NAME=HEADER pairs, e.g. alpha=angle,u=cmd")
        if key not in COLUMNS:
            raise ValueError(f"--columns: unknown column {key!r}; allowed: {', '.join(COLUMNS)}")
        out[key] = name
    return out


def read_rig_csv(path, columns: dict | None = None, min_points: int = 10) -> RigData:
    """Read and validate a rig log (see the module docstring for the format).

    Raises
    ------
    ValueError
        One line naming the file, the line and what is wrong: a missing column, a
        field that is not a number, NaN or infinite, a time that repeats or goes back,
        or fewer than ``min_points`` samples.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such file")
    names = {c: c for c in COLUMNS}
    names.update(columns or {})
    with path.open(newline="") as fh:
        rows = [
            (n, row)
            for n, row in enumerate(csv.reader(fh), start=1)
            if row and any(f.strip() for f in row) and not row[0].lstrip().startswith("#")
        ]
    if not rows:
        raise ValueError(f"{path}: empty file; need a header with columns {', '.join(names.values())}")
    header_line, header = rows[0]
    header = [h.strip() for h in header]
    # a header may carry its unit, as `looplab ... --save-trace` writes it: "alpha [deg]"
    bare = [split_header(h) for h in header]
    idx = {}
    for key, name in names.items():
        if name in header:
            idx[key] = header.index(name)
        elif name in [b for b, _ in bare]:
            j = [b for b, _ in bare].index(name)
            unit = bare[j][1]
            if unit is not None and unit != UNITS[key]:
                raise ValueError(
                    f"{path}: line {header_line}: column {header[j]!r} ({key}) is in {unit!r}; "
                    f"a rig log needs {key} in {UNITS[key]!r}"
                )
            idx[key] = j
        else:
            raise ValueError(
                f"{path}: line {header_line}: missing column {name!r} ({key}); header has {', '.join(header)}"
            )
    t: list[float] = []
    u: list[float] = []
    a: list[float] = []
    lines: list[int] = []
    for n, row in rows[1:]:
        vals: dict[str, float] = {}
        for key, j in idx.items():
            if j >= len(row):
                raise ValueError(f"{path}: line {n}: {len(row)} fields, column {names[key]!r} missing")
            text = row[j].strip()
            try:
                v = float(text)
            except ValueError:
                raise ValueError(f"{path}: line {n}: {names[key]}={text!r} is not a number") from None
            if not math.isfinite(v):
                raise ValueError(f"{path}: line {n}: {names[key]}={text!r}: NaN or infinite values are not allowed")
            vals[key] = v
        if t:
            if vals["time"] == t[-1]:
                raise ValueError(f"{path}: line {n}: duplicate time {vals['time']!r} (same as line {lines[-1]})")
            if vals["time"] < t[-1]:
                raise ValueError(
                    f"{path}: line {n}: time {vals['time']!r} goes back from {t[-1]!r} "
                    f"(line {lines[-1]}); time must increase"
                )
        t.append(vals["time"])
        u.append(vals["u"])
        a.append(vals["alpha"])
        lines.append(n)
    if len(t) < min_points:
        raise ValueError(f"{path}: {len(t)} data rows; need at least {min_points}")
    return RigData(np.array(t), np.array(u), np.array(a), str(path), np.array(lines))


def write_rig_csv(path, time, u, alpha, header_comment: str | None = None) -> Path:
    """Write a rig log in the format :func:`read_rig_csv` reads (atomically)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("w", newline="") as fh:
        if header_comment:
            for line in header_comment.splitlines():
                fh.write(f"# {line}\n")
        w = csv.writer(fh)
        w.writerow(COLUMNS)
        for row in zip(time, u, alpha):
            w.writerow([repr(float(v)) for v in row])
    tmp.replace(path)
    return path
