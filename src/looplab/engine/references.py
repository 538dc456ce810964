"""Reference generators for the general engine, as kernels ``ref(s, p, t, active, ym, r)``.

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

from ..core.kernel import kernel
from ..signals.reference import chirp, smoother_advance_packed, smoother_matrices, smoother_outputs
from .system import SystemReference


@kernel
def step_row(p, o, t):
    """The row of the steps table at ``p[o:]`` (``[ny, n, t_1..t_n, ...]``) that holds at
    ``t``: the last with ``t_i <= t``; -1 before the first."""
    row = -1
    for k in range(int(p[o + 1])):
        if t >= p[o + 2 + k] - 1e-9:
            row = k
    return row


@kernel
def steps_ref(s, p, t, active, ym, r):
    """Piecewise-constant levels. ``p = [ny, n, t_1..t_n, levels (n rows of ny)]``: row
    ``i`` holds from ``t_i`` on; before ``t_1`` every channel is 0."""
    ny = int(p[0])
    n = int(p[1])
    for i in range(ny):
        r[0, i] = 0.0
        r[1, i] = 0.0
        r[2, i] = 0.0
    row = step_row(p, 0, t)
    if row >= 0:
        base = 2 + n + row * ny
        for i in range(ny):
            r[0, i] = p[base + i]


@kernel
def sine_ref(s, p, t, active, ym, r):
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
def recorded_ref(s, p, t, active, ym, r):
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
    p: list[float] = [float(len(outputs))]
    for c in chans:
        c = c or {}
        p += [
            float(c.get("offset", 0.0)),
            float(c.get("amplitude", 0.0)),
            float(c.get("frequency", 0.0)),
            float(c.get("phase", 0.0)),
        ]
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


@kernel
def smoothed_ref(s, p, t, active, ym, r):
    """Set-point steps through the four-lag smoother of time constant ``T`` (the CTC
    paper's trajectory generator), r and its two derivatives from the smoother's state.

    ``p = [ny, T, phi (16), gam (4), then a steps_ref table]``; ``s`` holds 4 states per
    channel, 4 scratch values, a started flag and the steps table's row + 1. The smoother
    starts at the first measurement, and until control starts it follows the measurement,
    so that control starts without a jump (the flagship loop's rule).

    The row of the table is found from the last one (times only grow from period to
    period, and the table's times are sorted): the same row as :func:`step_row`'s scan,
    without the scan each period."""
    ny = int(p[0])
    T = p[1]
    n = int(p[23])
    tmp = s[4 * ny : 4 * ny + 4]
    row = int(s[4 * ny + 5]) - 1
    while row + 1 < n and t >= p[24 + row + 1] - 1e-9:
        row += 1
    s[4 * ny + 5] = row + 1.0
    base = 24 + n + row * ny  # the row's levels in the table p[22:] (see steps_ref)
    first = s[4 * ny + 4] == 0.0
    s[4 * ny + 4] = 1.0
    for i in range(ny):
        si = s[4 * i : 4 * i + 4]
        if first:
            for j in range(4):
                si[j] = ym[i]
        r_in = (p[base + i] if row >= 0 else 0.0) if active else ym[i]
        a, b, c = smoother_outputs(si, T)
        r[0, i] = a
        r[1, i] = b
        r[2, i] = c
        smoother_advance_packed(si, r_in, p, 2, tmp)  # Phi at p[2:18], Gam at p[18:22]


@kernel
def chirp_ref(s, p, t, active, ym, r):
    """A linear chirp per channel from ``t0`` on (0 before): ``p = [ny, then per channel
    f0, f1 (Hz), duration, amplitude, phase (rad), t0]``; the frequency stays at ``f1``
    after ``duration``. Exact derivatives."""
    ny = int(p[0])
    for i in range(ny):
        b = 1 + 6 * i
        if t < p[b + 5]:
            r[0, i] = 0.0
            r[1, i] = 0.0
            r[2, i] = 0.0
        else:
            a, d, dd = chirp(t - p[b + 5], p[b], p[b + 1], p[b + 2], p[b + 3], p[b + 4])
            r[0, i] = a
            r[1, i] = d
            r[2, i] = dd


@kernel
def model_ref(s, p, t, active, ym, r):
    """A linear reference model driven by set-point steps (e.g. chapter 9's x_M):
    ``x_M' = A x_M + B c(t)``, reference ``r = C x_M``, ``r' = C x_M'``,
    ``r'' = C A x_M'`` (c piecewise constant), discretised exactly over each period.

    ``p = [ny, nm, nc, Ts, Ad, Bd, A, B, C, then a steps_ref table of the nc commands]``;
    ``s`` holds x_M, then nm + nc scratch values."""
    ny = int(p[0])
    nm = int(p[1])
    nc = int(p[2])
    o = 4
    iad = o
    ibd = iad + nm * nm
    ia = ibd + nm * nc
    ib = ia + nm * nm
    ic = ib + nm * nc
    itab = ic + ny * nm
    xm = s[:nm]
    xd = s[nm : 2 * nm]
    cmd = s[2 * nm : 2 * nm + nc]
    # the command at t: the steps table writes row 0 of r, whose width ny may differ from nc
    n = int(p[itab + 1])
    row = step_row(p, itab, t)
    for j in range(nc):
        cmd[j] = p[itab + 2 + n + row * nc + j] if row >= 0 else 0.0
    for i in range(nm):
        acc = 0.0
        for j in range(nm):
            acc += p[ia + i * nm + j] * xm[j]
        for j in range(nc):
            acc += p[ib + i * nc + j] * cmd[j]
        xd[i] = acc
    for i in range(ny):
        a = 0.0
        d = 0.0
        dd = 0.0
        for j in range(nm):
            a += p[ic + i * nm + j] * xm[j]
            d += p[ic + i * nm + j] * xd[j]
            acc = 0.0
            for q in range(nm):
                acc += p[ia + j * nm + q] * xd[q]
            dd += p[ic + i * nm + j] * acc
        r[0, i] = a
        r[1, i] = d
        r[2, i] = dd
    # advance x_M over the period with the command held (exact ZOH)
    for i in range(nm):
        acc = 0.0
        for j in range(nm):
            acc += p[iad + i * nm + j] * xm[j]
        for j in range(nc):
            acc += p[ibd + i * nc + j] * cmd[j]
        xd[i] = acc
    for i in range(nm):
        xm[i] = xd[i]


def smoothed_steps(outputs: Sequence[str], spec: Mapping[str, object], Ts: float, T: float = 0.2) -> SystemReference:
    """Set-point steps through the four-lag smoother of time constant ``T`` (s) at the
    controller period ``Ts`` (:func:`smoothed_ref`)."""
    phi, gam = smoother_matrices(Ts, T)
    tab = steps(outputs, spec).params
    p = np.concatenate([[len(outputs), T], phi.ravel(), gam, tab])
    return SystemReference(smoothed_ref, p, np.zeros(4 * len(outputs) + 6), name="smoothed steps", Ts=Ts)


def chirps(outputs: Sequence[str], spec: Mapping[str, Mapping[str, float]]) -> SystemReference:
    """Linear chirps: ``spec`` maps an output to ``{"f0", "f1" (Hz), "duration",
    "amplitude", "phase" (rad), "t0"}``; outputs not named stay at 0."""
    chans = _channels(outputs, spec, "chirp")
    p: list[float] = [float(len(outputs))]
    for c in chans:
        c = c or {}
        dur = float(c.get("duration", 1.0))
        if not dur > 0:
            raise ValueError(f"reference chirp: duration={dur!r}: must be > 0")
        p += [
            float(c.get("f0", 0.0)),
            float(c.get("f1", 0.0)),
            dur,
            float(c.get("amplitude", 0.0)),
            float(c.get("phase", 0.0)),
            float(c.get("t0", 0.0)),
        ]
    return SystemReference(chirp_ref, np.array(p), name="chirp")


def reference_model(
    outputs: Sequence[str], A, B, C, commands: Mapping[str, object] | Sequence, Ts: float, x0=None
) -> SystemReference:
    """A linear reference model ``x_M' = A x_M + B c``, ``r = C x_M`` (one row of C per
    output), driven by piecewise-constant commands ``c``: ``commands`` is a list with one
    entry per column of B, each a level or ``[(t, level), ...]`` (as :func:`steps`)."""
    from scipy.linalg import expm

    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    C = np.asarray(C, dtype=float).reshape(len(outputs), A.shape[0])
    nm, nc = B.shape
    if A.shape != (nm, nm):
        raise ValueError(f"reference model: A is {A.shape}, need ({nm}, {nm})")
    if not (np.isfinite(A).all() and np.isfinite(B).all() and np.isfinite(C).all()):
        raise ValueError("reference model: A, B and C must be finite")
    cmds = list(commands.values()) if isinstance(commands, Mapping) else list(commands)
    if len(cmds) != nc:
        raise ValueError(f"reference model: {len(cmds)} command(s) for the {nc} column(s) of B")
    names = tuple(f"c{j}" for j in range(nc))
    tab = steps(names, dict(zip(names, cmds))).params
    m = np.zeros((nm + nc, nm + nc))
    m[:nm, :nm] = A * Ts
    m[:nm, nm:] = B * Ts
    e = expm(m)
    p = np.concatenate(
        [[len(outputs), nm, nc, Ts], e[:nm, :nm].ravel(), e[:nm, nm:].ravel(), A.ravel(), B.ravel(), C.ravel(), tab]
    )
    s0 = np.zeros(2 * nm + nc)
    if x0 is not None:
        s0[:nm] = np.asarray(x0, dtype=float).reshape(nm)
    return SystemReference(model_ref, p, s0, name="reference model", Ts=Ts)
