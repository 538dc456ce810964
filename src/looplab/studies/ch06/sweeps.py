"""The chapter's curves as functions of the sampling period and of the noise type
(Figs. 6, 9-12), and the std{u}-std{y} plane at h = 0.2 (Fig. 7)."""

from __future__ import annotations

import pandas as pd

from ...core.parallel import map_processes
from ...plants.ch06.model import FILTERS, Ch06Params
from .cases import evaluate

H_GRID = (0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
#: noise settings of the figures: name -> (parameters, filters)
SETTINGS = {
    "wide": (Ch06Params(sigma_n=1.0, noise="wide"), FILTERS),
    "mixed": (Ch06Params(sigma_n=1.0, noise="mixed"), FILTERS),
    "narrow": (Ch06Params(sigma_n=1.0, noise="narrow"), FILTERS),
    "negligible": (Ch06Params(sigma_n=0.01, noise="wide"), FILTERS),
    # no continuous Kalman filter without noise (its gain grows without bound as eta -> 0)
    "noiseless": (Ch06Params(sigma_n=0.0, noise="wide"), ("none", "butterworth")),
}
CONTROLLERS = ("rule", "optimal", "lqg")


def rows_of(point: dict, setting: str) -> list[dict]:
    out = []
    for ctrl in CONTROLLERS:
        v = point[ctrl]
        row = {
            "setting": setting,
            "noise": point["noise"],
            "sigma_n": point["sigma_n"],
            "h": point["h"],
            "filter": point["filter"],
            "controller": ctrl,
            "std_y": v["std_y"],
            "std_u": v["std_u"],
            "std_y_cont": v["std_y_cont"],
        }
        for k in ("k_P", "T_I", "T_D"):
            row[k] = v.get(k)
        out.append(row)
    return out


def _point(job):
    name, filt, h = job
    return rows_of(evaluate(SETTINGS[name][0], filt, h), name)


def sweep(settings=None, h_grid=H_GRID, workers: int = 1) -> pd.DataFrame:
    """One row per (setting, h, filter, controller); ``workers`` processes share the points
    (each point is independent, the result does not depend on ``workers``)."""
    jobs = []
    for name in settings or SETTINGS:
        if name not in SETTINGS:
            raise ValueError(f"setting={name!r}: allowed {', '.join(SETTINGS)}")
        for h in h_grid:
            if not (isinstance(h, (int, float)) and 0 < h <= 10):
                raise ValueError(f"h={h!r}: sampling periods must be in (0, 10] s")
            jobs += [(name, filt, float(h)) for filt in SETTINGS[name][1]]
    parts = map_processes(_point, [(j,) for j in jobs], workers)
    return pd.DataFrame([r for part in parts for r in part])
