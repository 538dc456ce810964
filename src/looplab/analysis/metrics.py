"""Error and effort metrics of a recorded run (uniformly sampled signals, rectangle rule,
the same rule the engine streams, so post-hoc and streamed figures agree)."""

from __future__ import annotations

from typing import Any

import numpy as np


def _window(t, e, t0=None, t1=None):
    t = np.asarray(t, dtype=float)
    e = np.asarray(e, dtype=float)
    if t.shape != e.shape or t.ndim != 1 or len(t) < 2:
        raise ValueError("metrics: need 1-D time and signal arrays of equal length >= 2")
    dt = float(t[1] - t[0])
    m = np.ones_like(t, dtype=bool)
    if t0 is not None:
        m &= t >= t0 - 1e-9
    if t1 is not None:
        m &= t < t1 - 1e-9
    return t[m], e[m], dt


def iae(t, e, t0=None, t1=None) -> float:
    """Integral of |e| over [t0, t1) (Eq. 24 of the paper with t0 = 5, t1 = 85)."""
    _, ew, dt = _window(t, e, t0, t1)
    return float(np.sum(np.abs(ew)) * dt)


def ise(t, e, t0=None, t1=None) -> float:
    _, ew, dt = _window(t, e, t0, t1)
    return float(np.sum(ew * ew) * dt)


def itae(t, e, t0=None, t1=None) -> float:
    """Integral of (t - t0) |e|; time counted from the window start."""
    tw, ew, dt = _window(t, e, t0, t1)
    start = tw[0] if t0 is None and len(tw) else (t0 or 0.0)
    return float(np.sum((tw - start) * np.abs(ew)) * dt)


def max_abs(t, e, t0=None, t1=None) -> float:
    _, ew, _ = _window(t, e, t0, t1)
    return float(np.max(np.abs(ew))) if len(ew) else 0.0


def saturated_fraction(u, u_min, u_max) -> float:
    u = np.asarray(u, dtype=float)
    return float(np.mean((u <= u_min) | (u >= u_max))) if len(u) else 0.0


def total_variation(u) -> float:
    return float(np.sum(np.abs(np.diff(np.asarray(u, dtype=float)))))


def recovery_time(t, e, t_event, threshold, t_end=None) -> float:
    """Time from ``t_event`` until |e| stays below ``threshold`` (until ``t_end``).

    0 if |e| never exceeds the threshold after the event; ``inf`` if it has not
    recovered by the end of the window.
    """
    t = np.asarray(t, dtype=float)
    e = np.abs(np.asarray(e, dtype=float))
    if threshold <= 0:
        raise ValueError(f"threshold={threshold!r}: must be > 0")
    m = t >= t_event - 1e-9
    if t_end is not None:
        m &= t < t_end - 1e-9
    tw, ew = t[m], e[m]
    above = np.nonzero(ew > threshold)[0]
    if len(above) == 0:
        return 0.0
    last = above[-1]
    if last == len(tw) - 1:
        return float("inf")
    return float(tw[last + 1] - t_event)


def band_errors(t, e, freq, bands) -> list[dict]:
    """Tracking error statistics per frequency band of a chirp: ``freq`` is the
    instantaneous reference frequency at each sample; ``bands`` (lo, hi) pairs in Hz."""
    t = np.asarray(t, dtype=float)
    e = np.asarray(e, dtype=float)
    freq = np.asarray(freq, dtype=float)
    out: list[dict[str, Any]] = []
    for lo, hi in bands:
        m = (freq >= lo) & (freq < hi)
        if not np.any(m):
            out.append({"band_hz": [lo, hi], "rms_error": None, "max_abs_error": None, "n": 0})
            continue
        out.append(
            {
                "band_hz": [lo, hi],
                "rms_error": float(np.sqrt(np.mean(e[m] ** 2))),
                "max_abs_error": float(np.max(np.abs(e[m]))),
                "n": int(np.sum(m)),
            }
        )
    return out
