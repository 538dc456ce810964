"""Reference generators for the general engine, as kernels ``ref(s, p, t, r)``.

Each writes ``r`` (3, ny): row 0 the reference of every output channel at ``t``, rows 1
and 2 its first and second derivatives (zero for piecewise-constant signals). The
builders return a :class:`~looplab.engine.system.SystemReference` with the parameters
packed; a generator is chosen per run, not per channel, and each builder takes one
entry per output channel.
"""
from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np

from .._kernel import kernel
from .system import SystemReference


@kernel
def steps_ref(s, p, t, r):
    """Piecewise-constant levels. ``p = [ny, n, t_1..t_n, levels (n rows of ny)]``: row
    ``i`` holds from ``t_i`` on; before ``t_1`` every channel is 0."""
    ny = int(p[0])
    n = int(p[1])
    for i in range(ny):
        r[0, i] = 0.0
        r[1, i] = 0.0
        r[2, i] = 0.0
    row = -1
    for k in range(n):
        if t >= p[2 + k] - 1e-9:
            row = k
    if row >= 0:
        base = 2 + n + row * ny
        for i in range(ny):
            r[0, i] = p[base + i]


@kernel
def sine_ref(s, p, t, r):
    """``offset + amplitude sin(2 pi f t + phase)`` per channel, with exact derivatives.
    ``p = [ny, then per channel: offset, amplitude, f (Hz), phase (rad)]``."""
    ny = int(p[0])
    for i in range(ny):
        b = 1 + 4 * i
        w = 2.0 * math.pi * p[b + 2]
        a = p[b + 1]
        ph = w * t + p[b + 3]
        r[0, i] = p[b] + a * math.sin(ph)
        r[1, i] = a * w * math.cos(ph)
        r[2, i] = -a * w * w * math.sin(ph)


@kernel
def recorded_ref(s, p, t, r):
    """A recorded reference held between samples: ``p = [ny, n, dt, samples (n rows of
    ny)]``; after the last sample it holds the last one. Derivatives are 0."""
    ny = int(p[0])
    n = int(p[1])
    k = int(math.floor(t / p[2] + 1e-9))
    if k > n - 1:
        k = n - 1
    if k < 0:
        k = 0
    for i in range(ny):
        r[0, i] = p[3 + k * ny + i]
        r[1, i] = 0.0
        r[2, i] = 0.0


def _channels(outputs: Sequence[str], spec: Mapping[str, object], what: str) -> list:
    unknown = sorted(set(spec) - set(outputs))
    if unknown:
        raise ValueError(f"reference: {unknown[0]!r} is not an output (outputs: {', '.join(outputs)})")
    return [spec.get(name) for name in outputs]


def steps(outputs: Sequence[str], spec: Mapping[str, object]) -> SystemReference:
    """Set-point steps. ``spec`` maps an output name to a level (a step at t = 0) or to
    ``[(t, level), ...]``; outputs not named stay at 0.

    >>> steps(("xD", "xB"), {"xD": 1.0, "xB": [(0, 0.0), (50, 1.0)]})  # doctest: +ELLIPSIS
    SystemReference(...)
    """
    chans = _channels(outputs, spec, "steps")
    sched = []
    for c in chans:
        if c is None:
            sched.append([(0.0, 0.0)])
        elif isinstance(c, (int, float)):
            sched.append([(0.0, float(c))])
        else:
            pts = [(float(a), float(b)) for a, b in c]
            if any(not (math.isfinite(a) and math.isfinite(b)) for a, b in pts):
                raise ValueError(f"reference steps: {c!r}: times and levels must be finite")
            sched.append(sorted(pts))
    times = sorted({t for s in sched for t, _ in s})
    ny = len(outputs)
    levels = np.zeros((len(times), ny))
    for i, s in enumerate(sched):
        for k, t in enumerate(times):
            lv = 0.0
            for ts, v in s:
                if ts <= t:
                    lv = v
            levels[k, i] = lv
    p = np.concatenate([[ny, len(times)], times, levels.ravel()])
    return SystemReference(steps_ref, p, name="steps")


def sine(outputs: Sequence[str], spec: Mapping[str, Mapping[str, float]]) -> SystemReference:
    """Sinusoids: ``spec`` maps an output to ``{"amplitude", "frequency" (Hz), "phase"
    (rad), "offset"}`` (missing keys 0)."""
    chans = _channels(outputs, spec, "sine")
    p = [len(outputs)]
    for c in chans:
        c = c or {}
        p += [float(c.get("offset", 0.0)), float(c.get("amplitude", 0.0)), float(c.get("frequency", 0.0)),
              float(c.get("phase", 0.0))]
    return SystemReference(sine_ref, np.array(p), name="sine")


def recorded(outputs: Sequence[str], samples: np.ndarray, dt: float) -> SystemReference:
    """A recorded reference: ``samples`` (n, ny) on a grid of ``dt``, held."""
    a = np.asarray(samples, dtype=float).reshape(len(samples), -1)
    if a.shape[1] != len(outputs):
        raise ValueError(f"reference samples: {a.shape[1]} columns for {len(outputs)} outputs")
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"reference dt={dt!r}: must be > 0")
    if not np.isfinite(a).all():
        raise ValueError("reference samples: NaN or infinite values are not allowed")
    return SystemReference(recorded_ref, np.concatenate([[len(outputs), len(a), dt], a.ravel()]), name="recorded")
