"""References: the paper's rough schedule, its four-lag smoother, the chirp and a knob stream.

The smoother is four first-order lags in series (time constant T each). Its states give
the reference and its first two derivatives exactly, which the CTC law needs:
``alpha_N = s4``, ``alpha_N' = (s3 - s4)/T``, ``alpha_N'' = (s2 - 2 s3 + s4)/T^2``.
It is discretised exactly for a zero-order-held input (matrix exponential).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ..core.arrays import Vec  # noqa: F401 - read by the type comments of the kernels a board program copies
from ..core.kernel import cache_root, kernel

#: the paper's main trajectory: (start time s, level deg)
PAPER_SCHEDULE = (
    (0.0, 0.0),
    (15.0, 40.0),
    (25.0, -40.0),
    (35.0, 20.0),
    (45.0, -20.0),
    (55.0, 30.0),
    (65.0, -30.0),
    (75.0, 0.0),
)
PAPER_DURATION = 85.0
SMOOTHER_T = 0.2
N_LAGS = 4


def schedule(times: np.ndarray, steps=PAPER_SCHEDULE) -> np.ndarray:
    """Piecewise-constant rough reference at ``times`` from ``(start, level)`` pairs."""
    times = np.asarray(times, dtype=float)
    starts = np.array([s for s, _ in steps])
    levels = np.array([v for _, v in steps])
    if np.any(np.diff(starts) <= 0):
        raise ValueError("schedule: start times must increase")
    idx = np.searchsorted(starts, times, side="right") - 1
    return np.where(idx < 0, levels[0], levels[np.clip(idx, 0, None)])


def knob_stream(times: np.ndarray, detents, step_deg: float = 2.0) -> np.ndarray:
    """A live setpoint from an incremental encoder knob: ``detents`` is a sequence of
    ``(time s, clicks)`` events, each click moving the setpoint by ``step_deg``."""
    times = np.asarray(times, dtype=float)
    r = np.zeros_like(times)
    for t_ev, clicks in detents:
        if int(clicks) != clicks:
            raise ValueError(f"knob clicks={clicks!r}: must be whole detents")
        r += np.where(times >= t_ev, clicks * step_deg, 0.0)
    return r


def smoother_matrices(Ts: float, T: float = SMOOTHER_T) -> tuple[np.ndarray, np.ndarray]:
    """Exact ZOH discretisation ``s+ = Phi s + Gam r`` of the four-lag chain."""
    if not (T > 0 and Ts > 0):
        raise ValueError(f"smoother: T={T!r} and Ts={Ts!r} must be > 0")
    phi, gam = _smoother_matrices(float(Ts), float(T))
    return phi.copy(), gam.copy()


@functools.lru_cache(maxsize=64)
def _smoother_matrices(Ts: float, T: float) -> tuple[np.ndarray, np.ndarray]:
    # memoised: every run of a batch asks for the same few matrices, and a multithreaded
    # BLAS makes expm of this 5x5 matrix cost ~15 ms on a busy 2-core machine (0.2 ms idle).
    # Kept on disk too: scipy.linalg's import is ~0.2-0.45 s of a CLI start that otherwise
    # needs no scipy at all. The closed form (e^-x x^k / k!) is no substitute: it differs
    # from expm's Pade result in the last bits, and every pinned number rests on expm's.
    path = _disk_path(Ts, T)
    if path is not None:
        try:
            m = np.load(path, allow_pickle=False)
        except (OSError, ValueError, EOFError):  # absent, or damaged: computed again
            m = None
        if m is not None and m.shape == (N_LAGS + 1, N_LAGS + 1) and m.dtype == np.float64:
            return m[:N_LAGS, :N_LAGS].copy(), m[:N_LAGS, N_LAGS].copy()
    m = _expm_chain(Ts, T)
    if path is not None:
        _save(path, m)
    return m[:N_LAGS, :N_LAGS].copy(), m[:N_LAGS, N_LAGS].copy()


def _expm_chain(Ts: float, T: float) -> np.ndarray:
    """``expm`` of the chain augmented with its held input: ``[[Phi, Gam], [0, 1]]``."""
    a = np.zeros((N_LAGS + 1, N_LAGS + 1))
    for i in range(N_LAGS):
        a[i, i] = -1.0 / T
        if i == 0:
            a[0, N_LAGS] = 1.0 / T  # input column
        else:
            a[i, i - 1] = 1.0 / T
    from scipy.linalg import expm  # here: scipy.linalg is ~0.2 s of every CLI start

    return np.asarray(expm(a * Ts), dtype=np.float64)


def _disk_path(Ts: float, T: float) -> str | None:
    """Where expm's result for ``(Ts, T)`` is kept, in looplab's numba cache folder; None
    where the disk cache is off (``LOOPLAB_NUMBA_CACHE=0``, as for the compiled loops).

    The name holds what the bits depend on: the inputs (exactly, as hex), scipy's and
    numpy's versions (a new expm or BLAS may round differently) and the CPU (OpenBLAS picks
    its kernels by it), so a stale file is never read, only left behind."""
    import hashlib
    import importlib.util
    import os
    import platform

    if os.environ.get("LOOPLAB_NUMBA_CACHE", "1") == "0":
        return None
    spec = importlib.util.find_spec("scipy")
    if spec is None or spec.origin is None:
        return None
    try:  # scipy's version file, read rather than imported (``import scipy`` is ~30 ms)
        with open(os.path.join(os.path.dirname(spec.origin), "version.py"), "rb") as f:
            scipy_version = f.read()
    except OSError:
        return None
    key = hashlib.sha256()
    for part in (scipy_version, np.__version__.encode(), _cpu().encode(), platform.machine().encode()):
        key.update(part + b"\0")
    name = f"expm-{float(Ts).hex()}-{float(T).hex()}-{key.hexdigest()[:16]}.npy"
    return os.path.join(cache_root(), "smoother", name)


def _cpu() -> str:
    """The CPU's model name (Linux), else what :mod:`platform` says."""
    import platform

    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.partition(":")[2].strip()
    except OSError:
        pass
    return platform.processor()


def _save(path: str, m: np.ndarray) -> None:
    """Write ``m`` to ``path`` whole or not at all: a temporary file, then a rename, so a
    process reading at the same time sees the old state or the new one, never half."""
    import os
    import tempfile

    try:
        folder = os.path.dirname(path)
        os.makedirs(folder, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as f:
                np.save(f, m, allow_pickle=False)
            os.replace(tmp, path)
        except BaseException:
            os.unlink(tmp)
            raise
    except OSError:  # a read-only cache is no error: the next process computes it again
        pass


@kernel
def smoother_read(s, o, T):
    # type: (Vec, int, float) -> tuple[float, float, float]
    """(alpha_N, alpha_N', alpha_N'') of the smoother whose four states are ``s[o : o + 4]``.

    Indexed from an offset rather than on a slice: a board program's lists copy a slice, so
    the controller frame's kernels never take one (see :mod:`looplab.engine.frame`)."""
    return s[o + 3], (s[o + 2] - s[o + 3]) / T, (s[o + 1] - 2.0 * s[o + 2] + s[o + 3]) / (T * T)


@kernel
def smoother_row(r, m, mo, i, x0, x1, x2, x3):
    """Row ``i`` of the step: ``Gam_i r + sum_j Phi_ij x_j``, summed in that order."""
    acc = m[mo + 16 + i] * r
    acc += m[mo + 4 * i] * x0
    acc += m[mo + 4 * i + 1] * x1
    acc += m[mo + 4 * i + 2] * x2
    acc += m[mo + 4 * i + 3] * x3
    return acc


@kernel
def smoother_step(s, o, r, m, mo):
    # type: (Vec, int, float, Vec, int) -> None
    """One exact ZOH step of the smoother ``s[o : o + 4]`` with the input ``r`` held over
    the period: Phi row by row at ``m[mo : mo + 16]``, Gam at ``m[mo + 16 : mo + 20]``.
    Flat, not a ``(4, 4)`` view: numba's reshape calls its C helper each time (153 machine
    instructions per call, each controller period). The old states are read into locals
    first: written back into the array they came from, they would otherwise have to be
    read again after each store (the compiler cannot rule out that the array aliases ``m``)."""
    x0 = s[o]
    x1 = s[o + 1]
    x2 = s[o + 2]
    x3 = s[o + 3]
    s[o] = smoother_row(r, m, mo, 0, x0, x1, x2, x3)
    s[o + 1] = smoother_row(r, m, mo, 1, x0, x1, x2, x3)
    s[o + 2] = smoother_row(r, m, mo, 2, x0, x1, x2, x3)
    s[o + 3] = smoother_row(r, m, mo, 3, x0, x1, x2, x3)


@kernel
def chirp(t, f0, f1, duration, amp, phase0):
    # type: (float, float, float, float, float, float) -> tuple[float, float, float]
    """Linear chirp ``amp sin(2 pi (f0 t + (f1 - f0) t^2 / (2 D)) + phase0)`` and its
    first two time derivatives; the frequency stays at ``f1`` after ``duration``."""
    if t > duration:
        ph_d = f0 * duration + 0.5 * (f1 - f0) * duration
        ph = 2.0 * math.pi * (ph_d + f1 * (t - duration)) + phase0
        w = 2.0 * math.pi * f1
        wd = 0.0
    else:
        k = (f1 - f0) / duration
        ph = 2.0 * math.pi * (f0 * t + 0.5 * k * t * t) + phase0
        w = 2.0 * math.pi * (f0 + k * t)
        wd = 2.0 * math.pi * k
    sn = math.sin(ph)
    cs = math.cos(ph)
    return amp * sn, amp * w * cs, amp * (wd * cs - w * w * sn)


@dataclass(frozen=True)
class Chirp:
    """Chirp reference of the paper's Fig. 10-11 (0.001 -> 0.57 Hz, +-30 deg).

    Attributes
    ----------
    f0, f1 : float
        Start and end frequency, Hz.
    duration : float
        Sweep duration after control starts, s.
    amplitude : float
        Peak amplitude, deg.
    """

    f0: float = 0.001
    f1: float = 0.57
    duration: float = 120.0
    amplitude: float = 30.0

    def __post_init__(self):
        if not (self.f0 >= 0 and self.f1 > 0 and self.duration > 0 and self.amplitude > 0):
            raise ValueError(f"chirp: need f0 >= 0, f1 > 0, duration > 0, amplitude > 0, got {self}")

    def frequency(self, t_since_start):
        t = np.asarray(t_since_start, dtype=float)
        return np.where(t > self.duration, self.f1, self.f0 + (self.f1 - self.f0) * t / self.duration)
