"""A board's run log as a stored run (kind ``rig``).

The exported board program (``looplab export circuitpython|micropython``, ``docs/rig.md``)
streams one CSV line per period on its USB serial::

    t_ms,alpha_deg,r_deg,setpoint_deg,u_us,u1_us,u2_us,overruns,fault

``t_ms`` counts from the start of the control loop (the spin-up is its first 5 s), so
the paper's Eq. 24 window 5..85 s applies as in the simulation. Lines starting with
``#`` are comments. The angle is the *measured* one: Eq. 24 of a rig run is taken on it.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

COLUMNS = ("t_ms", "alpha_deg", "r_deg", "setpoint_deg", "u_us", "u1_us", "u2_us", "overruns", "fault")
NUMERIC = COLUMNS[:-1]


def read_board_log(path):
    """The log as a trace DataFrame (``time`` s, ``ref``, ``setpoint``, ``y_meas`` deg,
    ``y`` NaN (not known on hardware), ``u, u1, u2`` s, ``overruns``, ``fault``).

    Bad input raises ValueError naming the file, the line and the field.
    """
    import pandas as pd

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such file")
    rows = []
    header = None
    with open(path, newline="") as fh:
        for lineno, line in enumerate(fh, 1):
            text = line.strip()
            if not text or text.startswith("#"):
                continue
            parts = text.split(",", len(COLUMNS) - 1)
            if header is None:
                header = [p.strip() for p in parts]
                missing = [c for c in COLUMNS if c not in header]
                if missing:
                    raise ValueError(
                        f"{path}:{lineno}: header lacks column(s) {', '.join(missing)}; expected {','.join(COLUMNS)}"
                    )
                continue
            if len(parts) != len(header):
                raise ValueError(f"{path}:{lineno}: {len(parts)} fields, expected {len(header)}")
            rec = dict(zip(header, parts, strict=True))
            vals = {}
            for c in NUMERIC:
                try:
                    v = float(rec[c])
                except ValueError:
                    raise ValueError(f"{path}:{lineno}: {c}={rec[c]!r} is not a number") from None
                if not math.isfinite(v):
                    raise ValueError(f"{path}:{lineno}: {c}={rec[c]!r} is not finite")
                vals[c] = v
            vals["fault"] = rec["fault"].strip()
            if rows and vals["t_ms"] <= rows[-1]["t_ms"]:
                raise ValueError(
                    f"{path}:{lineno}: t_ms={vals['t_ms']:g} does not increase (previous {rows[-1]['t_ms']:g})"
                )
            rows.append(vals)
    if len(rows) < 2:
        raise ValueError(f"{path}: needs at least 2 data lines, found {len(rows)}")
    t = np.array([r["t_ms"] for r in rows]) / 1000.0
    col = lambda c: np.array([r[c] for r in rows])  # noqa: E731
    return pd.DataFrame(
        {
            "time": t,
            "ref": col("r_deg"),
            "setpoint": col("setpoint_deg"),
            "y": np.full(len(t), np.nan),
            "y_meas": col("alpha_deg"),
            "u": col("u_us") * 1e-6,
            "u1": col("u1_us") * 1e-6,
            "u2": col("u2_us") * 1e-6,
            "overruns": col("overruns").astype(np.int64),
            "fault": [r["fault"] for r in rows],
        }
    )


def iae_samples(t, e, t0, t1) -> float:
    """Eq. 24 on a possibly uneven grid: sum |e_i| (t_{i+1} - t_i) over the window (the
    engine's rectangle rule when the grid is even)."""
    t = np.asarray(t, float)
    e = np.asarray(e, float)
    dt = np.diff(t, append=t[-1] + (t[-1] - t[-2]))
    m = (t >= t0 - 1e-9) & (t < t1 - 1e-9)
    return float(np.sum(np.abs(e[m]) * dt[m]))


def log_run(path, window=(5.0, 85.0)):
    """``(frame, metrics)`` of a board log: Eq. 24 on the measured angle, the status."""
    df = read_board_log(path)
    t = df["time"].to_numpy()
    t0, t1 = window
    faults = sorted({f for f in df["fault"] if f})
    covers = t[0] <= t0 + 1e-9 and t[-1] >= t1 - 1.5 * np.median(np.diff(t))
    iae = iae_samples(t, df["ref"] - df["y_meas"], t0, t1) if covers and not faults else None
    partial = iae_samples(t, df["ref"] - df["y_meas"], t0, t1)
    metrics = {
        "iae": iae,
        "iae_partial": partial,
        "iae_on": "measured angle",
        "metric_window": [t0, t1],
        "status": ("fault: " + "; ".join(faults)) if faults else ("ok" if covers else "short"),
        "overruns": int(df["overruns"].max()),
        "t_stop": float(t[-1]),
        "max_abs_u": float(np.max(np.abs(df["u"]))),
    }
    return df, metrics
