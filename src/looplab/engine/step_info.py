"""Step-response figures of any recorded response: rise time, settling time with its band,
overshoot, undershoot, peak and steady-state error, per step of the reference.

The definitions are python-control's :func:`control.step_info` (the tests compare them),
taken relative to the step: with ``y0`` the output when the step starts, ``t0`` its time
and ``yf`` the response's final value (the last sample of the segment)

* rise time: from the first sample with ``y - y0`` at 10 % of ``yf - y0`` to the first at 90 %;
* settling time: from ``t0`` to the first sample after which ``|y - yf| < band |yf - y0|``;
* overshoot: the largest excursion beyond ``yf``, % of ``|yf - y0|``;
* undershoot: the largest excursion against the step's direction, % of ``|yf - y0|``;
* steady-state error: the set point minus ``yf``.

Hand-written rather than calling ``control.step_info`` because the responses here start
from a non-zero output at a time other than 0, several steps share one record, and a
smoothed (not instantaneous) set-point change is one step; for a response from 0 at t = 0
the numbers are python-control's.

Here, in the engine, because a run's result reports them (``SystemResult.step_metrics``);
:mod:`looplab.analysis.step_metrics` re-exports them.
"""

from __future__ import annotations

import math
from typing import cast

import numpy as np
from numpy.typing import ArrayLike

#: settling band, fraction of the step (python-control's default SettlingTimeThreshold)
BAND = 0.02
#: rise-time limits, fractions of the step (python-control's default RiseTimeLimits)
RISE = (0.1, 0.9)


def step_info(
    t: ArrayLike, y: ArrayLike, setpoint: float, band: float = BAND, rise: tuple[float, float] = RISE
) -> dict[str, float | None]:
    """Step figures of one response segment ``y(t)`` that starts at the step.

    Parameters
    ----------
    t, y : array_like
        Sample times (the step at ``t[0]``) and the response, same length >= 2.
    setpoint : float
        The reference after the step (for the steady-state error).
    band : float
        Settling band, a fraction of the step ``|yf - y0|``.
    rise : (float, float)
        Rise-time limits, fractions of the step.

    Returns
    -------
    dict
        ``t_step``, ``from`` (y0), ``to`` (setpoint), ``final`` (yf), ``rise_time``,
        ``settling_time`` (both from the step, in the units of ``t``; None when the
        response never gets there), ``settling_band``, ``overshoot_pct``,
        ``undershoot_pct``, ``peak``, ``peak_time``, ``steady_state_error``.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.shape != y.shape or t.ndim != 1 or len(t) < 2:
        raise ValueError(f"step_info: t and y need the same length >= 2, got {t.shape} and {y.shape}")
    if not (0 < band < 1):
        raise ValueError(f"band={band!r}: must be a fraction in (0, 1)")
    if not (0 <= rise[0] < rise[1] <= 1):
        raise ValueError(f"rise={rise!r}: need 0 <= low < high <= 1")
    t0, y0, yf = float(t[0]), float(y[0]), float(y[-1])
    d = y - y0
    df = yf - y0
    out: dict[str, float | None] = {
        "t_step": t0,
        "from": y0,
        "to": float(setpoint),
        "final": yf,
        "rise_time": None,
        "settling_time": None,
        "settling_band": band,
        "overshoot_pct": None,
        "undershoot_pct": None,
        "peak": None,
        "peak_time": None,
        "steady_state_error": float(setpoint) - yf,
    }
    if not (math.isfinite(df) and df != 0.0):
        return out
    sgn = math.copysign(1.0, df)
    lo = np.nonzero(sgn * (d - rise[0] * df) >= 0)[0]
    hi = np.nonzero(sgn * (d - rise[1] * df) >= 0)[0]
    if len(lo) and len(hi):
        out["rise_time"] = float(t[hi[0]] - t[lo[0]])
    outside = np.nonzero(np.abs(d / df - 1.0) >= band)[0]
    settled = 0 if outside.size == 0 else int(outside[-1]) + 1
    if settled < len(t):
        out["settling_time"] = float(t[settled] - t0)
    over = float((sgn * d).max()) - abs(df)
    out["overshoot_pct"] = 100.0 * over / abs(df) if over > 0 else 0.0
    under = float((sgn * d).min())
    out["undershoot_pct"] = -100.0 * under / abs(df) if under < 0 else 0.0
    k = int(np.abs(d).argmax())
    out["peak"] = float(y[k])
    out["peak_time"] = float(t[k] - t0)
    return out


def step_segments(
    t: ArrayLike, r: ArrayLike, y: ArrayLike | None = None, rel_tol: float = 1e-9
) -> list[tuple[int, int]]:
    """Index ranges ``(start, stop)`` of the steps of a reference ``r(t)``: a run of samples
    where ``r`` changes (one step, even if smoothed) starts a segment, which lasts until the
    next change. The record's start is a step too when ``y`` is given and ``r[0] != y[0]``."""
    r = np.asarray(r, dtype=float)
    n = len(r)
    if n < 2:
        return []
    scale = max(1.0, float(np.max(np.abs(r))))
    moving = np.abs(np.diff(r)) > rel_tol * scale
    starts = []
    if y is not None and abs(float(r[0]) - float(np.asarray(y, dtype=float)[0])) > rel_tol * scale:
        starts.append(0)
    for k in range(len(moving)):
        if moving[k] and (k == 0 or not moving[k - 1]):
            starts.append(k)
    segs = []
    for i, s in enumerate(starts):
        stop = starts[i + 1] if i + 1 < len(starts) else n
        if stop - s >= 2:
            segs.append((s, stop))
    return segs


def response_steps(
    t: ArrayLike,
    y: ArrayLike,
    r: ArrayLike,
    band: float = BAND,
    rise: tuple[float, float] = RISE,
    start_is_step: bool = False,
) -> list[dict[str, float | None]]:
    """:func:`step_info` of every step of ``r`` in the record ``(t, y)``; the set point of a
    step is ``r`` at the end of its segment.

    Only the reference's own steps count: a change of ``r`` starts one. The record's start is a
    step only when the caller says the reference declares one there (``start_is_step``: a set
    point given from t = 0, where the output starts elsewhere); the start of control, or an
    output that a disturbance moves under a constant reference, is not a step."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    r = np.asarray(r, dtype=float)
    segs = step_segments(t, r, y if start_is_step else None)
    if not start_is_step:  # a reference that moves right at the start is starting up (from the measurement)
        segs = [(a, b) for a, b in segs if a > 0]
    return [step_info(t[a:b], y[a:b], float(r[b - 1]), band, rise) for a, b in segs]


def declares_start_step(reference: object, output: str, t_start: float) -> bool:
    """Whether a scenario's ``reference`` (output -> level, or ``[(t, level), ...]``)
    declares a step of ``output`` at the record's start ``t_start``: a level given from t = 0,
    or a schedule whose first entry is at or before ``t_start``."""
    if not isinstance(reference, dict) or output not in reference:
        return False
    v = reference[output]
    if isinstance(v, (int, float)):
        return True
    if isinstance(v, (list, tuple)) and v:
        first = v[0]
        return isinstance(first, (list, tuple)) and float(first[0]) <= t_start + 1e-9
    return False


def step_summary(steps: list[dict[str, float | None]]) -> dict[str, float | None]:
    """The worst of several steps: largest rise and settling time (None if any step never
    settles), largest overshoot and undershoot, largest |steady-state error|."""
    if not steps:
        return {"steps": 0}

    def worst(key: str, absval: bool = False) -> float | None:
        vals = [s[key] for s in steps]
        if any(v is None for v in vals):
            return None
        known = cast("list[float]", vals)  # no None among them (just checked)
        return max(known, key=abs) if absval else max(known)

    return {
        "steps": len(steps),
        "rise_time_max": worst("rise_time"),
        "settling_time_max": worst("settling_time"),
        "overshoot_pct_max": worst("overshoot_pct"),
        "undershoot_pct_max": worst("undershoot_pct"),
        "steady_state_error_max": worst("steady_state_error", absval=True),
        "settling_band": steps[0]["settling_band"],
    }
