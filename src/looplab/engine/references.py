"""Reference generators for the general engine, as kernels ``ref(s, p, t, active, frame)``.

Each writes the controller frame's rows (:mod:`looplab.engine.frame`) F_R, F_RD and F_RDD:
the reference of every output channel at ``t`` and its first and second derivatives (zero
for piecewise-constant signals); it may read row F_Y, this period's measurements. The
builders return a :class:`~looplab.engine.system.SystemReference` with the parameters
packed; a generator is chosen per run, not per channel, and each builder takes one
entry per output channel.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TypeAlias, TypeVar

import numpy as np
from numpy.typing import ArrayLike

from ..core.arrays import F64, Rows, Vec  # noqa: F401 - Rows, Vec: read by the exported kernels' type comments
from ..core.kernel import KernelFn, kernel
from ..signals.reference import chirp, smoother_matrices, smoother_read, smoother_step
from .frame import F_R, F_RD, F_RDD, F_Y
from .system import SystemReference

_T = TypeVar("_T")
#: a set-point channel as :func:`steps` takes it: a level (a step at t = 0) or ``[(t, level), ...]``
Schedule: TypeAlias = "float | Sequence[Sequence[float]]"


@kernel
def step_row(p: F64, o: int, t: float) -> int:
    """The row of the steps table at ``p[o:]`` (``[ny, n, t_1..t_n, ...]``) that holds at
    ``t``: the last with ``t_i <= t``; -1 before the first."""
    row = -1
    for k in range(int(p[o + 1])):
        if t >= p[o + 2 + k] - 1e-9:
            row = k
    return row


@kernel
def steps_ref(s: F64, p: F64, t: float, active: bool, fr: F64) -> None:
    """Piecewise-constant levels. ``p = [ny, n, t_1..t_n, levels (n rows of ny)]``: row
    ``i`` holds from ``t_i`` on; before ``t_1`` every channel is 0."""
    ny = int(p[0])
    n = int(p[1])
    for i in range(ny):
        fr[F_R, i] = 0.0
        fr[F_RD, i] = 0.0
        fr[F_RDD, i] = 0.0
    row = step_row(p, 0, t)
    if row >= 0:
        base = 2 + n + row * ny
        for i in range(ny):
            fr[F_R, i] = p[base + i]


@kernel
def sine_ref(s: F64, p: F64, t: float, active: bool, fr: F64) -> None:
    """``offset + amplitude sin(2 pi f t + phase)`` per channel, with exact derivatives.
    ``p = [ny, then per channel: offset, amplitude, f (Hz), phase (rad)]``."""
    ny = int(p[0])
    for i in range(ny):
        b = 1 + 4 * i
        w = 2.0 * math.pi * p[b + 2]
        a = p[b + 1]
        ph = w * t + p[b + 3]
        fr[F_R, i] = p[b] + a * math.sin(ph)
        fr[F_RD, i] = a * w * math.cos(ph)
        fr[F_RDD, i] = -a * w * w * math.sin(ph)


@kernel
def recorded_ref(s: F64, p: F64, t: float, active: bool, fr: F64) -> None:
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
        fr[F_R, i] = p[3 + k * ny + i]
        fr[F_RD, i] = 0.0
        fr[F_RDD, i] = 0.0


def _channels(outputs: Sequence[str], spec: Mapping[str, _T], what: str) -> list[_T | None]:
    unknown = sorted(set(spec) - set(outputs))
    if unknown:
        raise ValueError(f"reference: {unknown[0]!r} is not an output (outputs: {', '.join(outputs)})")
    return [spec.get(name) for name in outputs]


def steps(outputs: Sequence[str], spec: Mapping[str, Schedule]) -> SystemReference:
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
    span = tuple(_span([v for _, v in sc]) if c is not None else 0.0 for sc, c in zip(sched, chans))
    return SystemReference(steps_ref, p, name="steps", span=span)


def _span(levels: ArrayLike) -> float:
    """A reference's scale: its largest |level| or its range, whichever is larger."""
    a = np.asarray(levels, dtype=float)
    return float(max(np.max(np.abs(a)), np.ptp(a))) if a.size else 0.0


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
    span = tuple(abs(float((c or {}).get("offset", 0.0))) + abs(float((c or {}).get("amplitude", 0.0))) for c in chans)
    return SystemReference(sine_ref, np.array(p), name="sine", span=span)


def recorded(outputs: Sequence[str], samples: np.ndarray, dt: float) -> SystemReference:
    """A recorded reference: ``samples`` (n, ny) on a grid of ``dt``, held."""
    a = np.asarray(samples, dtype=float).reshape(len(samples), -1)
    if a.shape[1] != len(outputs):
        raise ValueError(f"reference samples: {a.shape[1]} columns for {len(outputs)} outputs")
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"reference dt={dt!r}: must be > 0")
    if not np.isfinite(a).all():
        raise ValueError("reference samples: NaN or infinite values are not allowed")
    span = tuple(_span(a[:, i]) for i in range(a.shape[1]))
    return SystemReference(
        recorded_ref, np.concatenate([[len(outputs), len(a), dt], a.ravel()]), name="recorded", span=span
    )


@kernel
def smoothed_channel(s, p, i, ny, first, r_in, fr):
    # type: (Vec, Vec, int, int, bool, float, Rows) -> None
    # (types as a comment: a board program copies this source, where these names do not exist)
    """Channel ``i`` of a smoothed reference: the four-lag smoother at ``s[4 i : 4 i + 4]``
    (started at the measurement when ``first``) gives the reference and its two
    derivatives, then takes one exact step with ``r_in`` held (Phi at ``p[2:18]``, Gam at
    ``p[18:22]``, the scratch at ``s[4 ny : 4 ny + 4]``)."""
    o = 4 * i
    if first:
        for j in range(4):
            s[o + j] = fr[F_Y, i]
    a, b, c = smoother_read(s, o, p[1])
    fr[F_R, i] = a
    fr[F_RD, i] = b
    fr[F_RDD, i] = c
    smoother_step(s, o, r_in, p, 2)


@kernel
def smoothed_ref(s: F64, p: F64, t: float, active: bool, fr: F64) -> None:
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
    n = int(p[23])
    row = int(s[4 * ny + 5]) - 1
    while row + 1 < n and t >= p[24 + row + 1] - 1e-9:
        row += 1
    s[4 * ny + 5] = row + 1.0
    base = 24 + n + row * ny  # the row's levels in the table p[22:] (see steps_ref)
    first = s[4 * ny + 4] == 0.0
    s[4 * ny + 4] = 1.0
    for i in range(ny):
        r_in = (p[base + i] if row >= 0 else 0.0) if active else fr[F_Y, i]
        smoothed_channel(s, p, i, ny, first, r_in, fr)


@kernel
def smoothed_setpoint_ref(s, p, t, active, fr):
    # type: (Vec, Vec, float, bool, Rows) -> None
    # (types as a comment: a board program copies this source, where these names do not exist)
    """Set points given from outside (a board's serial line or knob, a HIL host's
    schedule) through the four-lag smoother: :func:`smoothed_ref` with the rough set point
    of channel ``i`` read from ``s[setpoint_slot(ny, i)]``, which the caller writes before
    each frame. ``p = [ny, T, phi (16), gam (4)]``."""
    ny = int(p[0])
    first = s[4 * ny + 4] == 0.0
    s[4 * ny + 4] = 1.0
    for i in range(ny):
        r_in = s[4 * ny + 6 + i] if active else fr[F_Y, i]
        smoothed_channel(s, p, i, ny, first, r_in, fr)


def setpoint_slot(ny: int, i: int) -> int:
    """Where :func:`smoothed_setpoint_ref` reads channel ``i``'s rough set point in its state."""
    return 4 * ny + 6 + i


@kernel
def smoothed_start_table_ref(s: F64, p: F64, t: float, active: bool, fr: F64) -> None:
    """The flagship loop's "direct" reference: a table of r, r', r'' per controller period
    once control has started; before it the four-lag smoother follows the measurement (so
    :func:`smoothed_ref`'s start-up). ``p = [ny, T, phi (16), gam (4), Ts, n, table (n rows
    of 3 ny: r, r', r'' per channel)]``; ``s`` as :func:`smoothed_ref`'s. After the last
    row the table holds it."""
    ny = int(p[0])
    first = s[4 * ny + 4] == 0.0
    s[4 * ny + 4] = 1.0
    if active:
        k = int(math.floor(t / p[22] + 1e-9))
        n = int(p[23])
        if k > n - 1:
            k = n - 1
        for i in range(ny):
            b = 24 + 3 * (k * ny + i)
            fr[F_R, i] = p[b]
            fr[F_RD, i] = p[b + 1]
            fr[F_RDD, i] = p[b + 2]
    else:
        for i in range(ny):
            smoothed_channel(s, p, i, ny, first, fr[F_Y, i], fr)


@kernel
def smoothed_start_chirp_ref(s: F64, p: F64, t: float, active: bool, fr: F64) -> None:
    """The flagship's Fig. 11 reference: the four-lag smoother follows the measurement until
    control starts; from then a linear chirp of amplitude ``A`` whose phase continues the
    smoother's last output, ``asin(clip(s_4 / A))``, from ``t0`` = the start of control.
    One channel. ``p = [1, T, phi (16), gam (4), f0, f1 (Hz), duration, A]``; ``s`` holds
    :func:`smoothed_ref`'s ten values, then the phase, ``t0`` and a started flag."""
    first = s[8] == 0.0
    s[8] = 1.0
    if first:
        for j in range(4):
            s[j] = fr[F_Y, 0]
    if active:
        if s[12] == 0.0:
            s[12] = 1.0
            s[10] = math.asin(min(max(s[3] / p[25], -1.0), 1.0))
            s[11] = t
        a, d, dd = chirp(t - s[11], p[22], p[23], p[24], p[25], s[10])
        fr[F_R, 0] = a
        fr[F_RD, 0] = d
        fr[F_RDD, 0] = dd
    else:
        smoothed_channel(s, p, 0, 1, False, fr[F_Y, 0], fr)


@kernel
def either_ref(first: KernelFn, second: KernelFn, s: F64, p: F64, t: float, active: bool, fr: F64) -> None:
    """The reference ``first`` where ``p[0]`` is 0, else ``second``, each on ``p[1:]`` and
    ``s`` (:func:`one_of`): two references in one compiled loop, the choice a value."""
    if p[0] == 0.0:
        first(s, p[1:], t, active, fr)
    else:
        second(s, p[1:], t, active, fr)


@kernel
def chirp_ref(s: F64, p: F64, t: float, active: bool, fr: F64) -> None:
    """A linear chirp per channel from ``t0`` on (0 before): ``p = [ny, then per channel
    f0, f1 (Hz), duration, amplitude, phase (rad), t0]``; the frequency stays at ``f1``
    after ``duration``. Exact derivatives."""
    ny = int(p[0])
    for i in range(ny):
        b = 1 + 6 * i
        if t < p[b + 5]:
            fr[F_R, i] = 0.0
            fr[F_RD, i] = 0.0
            fr[F_RDD, i] = 0.0
        else:
            a, d, dd = chirp(t - p[b + 5], p[b], p[b + 1], p[b + 2], p[b + 3], p[b + 4])
            fr[F_R, i] = a
            fr[F_RD, i] = d
            fr[F_RDD, i] = dd


@kernel
def model_ref(s: F64, p: F64, t: float, active: bool, fr: F64) -> None:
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
        fr[F_R, i] = a
        fr[F_RD, i] = d
        fr[F_RDD, i] = dd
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


def smoothed_steps(outputs: Sequence[str], spec: Mapping[str, Schedule], Ts: float, T: float = 0.2) -> SystemReference:
    """Set-point steps through the four-lag smoother of time constant ``T`` (s) at the
    controller period ``Ts`` (:func:`smoothed_ref`)."""
    phi, gam = smoother_matrices(Ts, T)
    table = steps(outputs, spec)
    p = np.concatenate([[len(outputs), T], phi.ravel(), gam, table.params])
    return SystemReference(
        smoothed_ref, p, np.zeros(4 * len(outputs) + 6), name="smoothed steps", Ts=Ts, span=table.span
    )


def smoothed_start_table(
    outputs: Sequence[str], table: np.ndarray | Sequence[Sequence[float]], Ts: float, T: float = 0.2
) -> SystemReference:
    """A table of references and their two derivatives per controller period ``Ts``
    (``table`` (n, 3 ny): r, r', r'' of each channel in turn) from the start of control;
    before it the four-lag smoother of ``T`` (s) follows the measurement
    (:func:`smoothed_start_table_ref`)."""
    ny = len(outputs)
    a = np.ascontiguousarray(table, dtype=float).reshape(len(table), -1)
    if a.shape[1] != 3 * ny or len(a) < 1:
        raise ValueError(f"reference table: shape {a.shape}, need (periods >= 1, {3 * ny}): r, r', r'' per output")
    if not np.isfinite(a).all():
        raise ValueError("reference table: values must be finite")
    phi, gam = smoother_matrices(Ts, T)
    p = np.concatenate([[ny, T], phi.ravel(), gam, [Ts, len(a)], a.ravel()])
    return SystemReference(smoothed_start_table_ref, p, np.zeros(4 * ny + 6), name="table", Ts=Ts)


def smoothed_start_chirp(
    outputs: Sequence[str], f0: float, f1: float, duration: float, amplitude: float, Ts: float, T: float = 0.2
) -> SystemReference:
    """One output's chirp from the start of control, its phase continuing the start-up
    smoother (:func:`smoothed_start_chirp_ref`)."""
    if len(outputs) != 1:
        raise ValueError(f"chirp with a smoothed start: one output, not {len(outputs)}")
    for name, v in (("f0", f0), ("f1", f1), ("duration", duration), ("amplitude", amplitude)):
        if not math.isfinite(v):
            raise ValueError(f"chirp {name}={v!r}: must be finite")
    if not (duration > 0 and amplitude > 0):
        raise ValueError(f"chirp duration={duration!r}, amplitude={amplitude!r}: both must be > 0")
    phi, gam = smoother_matrices(Ts, T)
    p = np.concatenate([[1.0, T], phi.ravel(), gam, [f0, f1, duration, amplitude]])
    return SystemReference(smoothed_start_chirp_ref, p, np.zeros(13), name="chirp", Ts=Ts)


def one_of(ref: SystemReference, also: KernelFn) -> SystemReference:
    """``ref`` run by a kernel that can run the reference kernel ``also`` too
    (:func:`either_ref`), the choice a parameter: runs of either then share one compiled
    loop, where each reference kernel is otherwise a loop of its own (10-13 CPU s of
    compile; the flagship's steps and its Fig. 11 chirp, docs/performance.md). The same
    arithmetic and state as ``ref`` alone, so the same bits. The pair is ordered by name, so
    ``ref`` of either kernel, with the other as ``also``, runs in the same loop."""
    from ..core.kernel import bound

    if ref.kernel is also:
        raise ValueError(f"one_of: the reference already runs {getattr(also, '__qualname__', also)!r}")
    a, b = sorted((ref.kernel, also), key=lambda k: (getattr(k, "__module__", ""), getattr(k, "__qualname__", "")))
    return SystemReference(
        bound(either_ref, "python", first=a, second=b),
        np.concatenate([[0.0 if ref.kernel is a else 1.0], ref.params]),
        ref.state0,
        name=ref.name,
        Ts=ref.Ts,
        span=ref.span,
    )


def smoothed_setpoints(outputs: Sequence[str], Ts: float, T: float = 0.2) -> SystemReference:
    """Set points written from outside each period (:func:`smoothed_setpoint_ref`; the slot
    of each is :func:`setpoint_slot`) through the four-lag smoother of time constant ``T``
    (s) at the controller period ``Ts``."""
    phi, gam = smoother_matrices(Ts, T)
    p = np.concatenate([[len(outputs), T], phi.ravel(), gam])
    ny = len(outputs)
    return SystemReference(smoothed_setpoint_ref, p, np.zeros(5 * ny + 6), name="smoothed set points", Ts=Ts)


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
    span = tuple(abs(float((c or {}).get("amplitude", 0.0))) for c in chans)
    return SystemReference(chirp_ref, np.array(p), name="chirp", span=span)


def reference_model(
    outputs: Sequence[str],
    A: ArrayLike,
    B: ArrayLike,
    C: ArrayLike,
    commands: Mapping[str, Schedule] | Sequence[Schedule],
    Ts: float,
    x0: ArrayLike | None = None,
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
