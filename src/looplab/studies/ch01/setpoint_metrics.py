"""Table 5's set-point metrics, with the definitions the chapter leaves out made explicit.

For one output with the step from ``y0`` (its value when the set point moves at ``t0``) to
the set point ``r``:

* ``OS`` (%): the largest excursion beyond ``r`` in the step's direction after ``t0``,
  ``100 max(s (y - r)) / |r - y0|`` with ``s = sign(r - y0)``; 0 when ``y`` never passes ``r``.
* ``T_s`` (min): from ``t0`` to the last sample outside the band ``|y - r| <= band |r - y0|``
  (``band`` 0.02 or 0.05; ``inf`` when the run ends outside it). The chapter's T_s values
  are multiples of 1.44 min (0.001 d), so the signal is read on the chapter's 0.001-d grid.
* ``SSQ``: the residual sum of squares of ``r - y`` after ``t0``, in two readings:
  ``"integral"`` ``int (r - y)^2 dt`` in (mg/l)^2 d (the chapter's magnitudes, 1e-5 to
  1e-3, fit this one: a 1.5 mg/l step settling in minutes gives ~1e-3), and ``"sum"``
  ``sum (r - y_k)^2`` over the 0.001-d samples.

Time in days on input; T_s is returned in minutes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MIN_PER_DAY = 1440.0
BANDS = (0.02, 0.05)


@dataclass(frozen=True)
class StepMetrics:
    """One output's response to one set-point step (module docstring)."""

    overshoot_pct: float
    settling_min: float
    ssq_integral: float
    ssq_sum: float


def step_metrics(t, y, t0: float, r: float, band: float = 0.02, grid: float = 0.001) -> StepMetrics:
    """The metrics of ``y(t)`` (``t`` in d, increasing) for a step to ``r`` at ``t0``;
    ``y`` is first sampled (held) on the grid ``t0 + k grid``."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.shape != y.shape or t.ndim != 1 or t.size < 2:
        raise ValueError(f"step_metrics: t {t.shape} and y {y.shape} must be equal 1-D arrays of >= 2 samples")
    if not (0 < band < 1):
        raise ValueError(f"band={band!r}: a fraction of the step in (0, 1)")
    if not (t[0] <= t0 < t[-1]):
        raise ValueError(f"t0={t0!r}: must lie in the run [{t[0]}, {t[-1]})")
    tg = t0 + grid * np.arange(int(np.floor((t[-1] - t0) / grid + 1e-9)) + 1)
    idx = np.clip(np.searchsorted(t, tg + 1e-12, side="right") - 1, 0, t.size - 1)
    yg = y[idx]
    y0 = yg[0]
    step = r - y0
    if step == 0:
        raise ValueError("step_metrics: the set point equals the initial value (no step)")
    s = np.sign(step)
    os_pct = max(0.0, 100.0 * float(np.max(s * (yg - r))) / abs(step))
    outside = np.nonzero(np.abs(yg - r) > band * abs(step))[0]
    if outside.size == 0:
        ts = 0.0
    elif outside[-1] == yg.size - 1:
        ts = np.inf
    else:
        ts = float(tg[outside[-1] + 1] - t0) * MIN_PER_DAY
    e = r - yg
    ssq_sum = float(np.sum(e**2))
    ssq_int = float(np.sum(e[:-1] ** 2) * grid)  # the held signal's integral
    return StepMetrics(os_pct, ts, ssq_int, ssq_sum)
