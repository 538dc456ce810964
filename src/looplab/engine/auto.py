"""The backend ``"auto"`` of a single run: a first run in seconds, not in a compile's minute.

A run's compiled loop (one numba binding per plant x controller x reference x sizes,
:func:`looplab.engine.mimo._binding`) takes 10-40 s to compile the first time, a few
milliseconds to load from numba's disk cache after that. ``"auto"`` runs

- compiled (``"numba"``) where the disk cache holds the binding
  (:func:`looplab.core.kernel.is_cached`) and the run is not shorter interpreted than numba's
  start in a new process (:data:`NUMBA_START_S`: importing numba and loading the loop), or
  where this process has numba started and the binding cached, or compiled it already;
- else interpreted (``"python"``) when the run is small: a trial of the interpreted loop on a
  few periods (on copies: the run itself is untouched) extrapolates its CPU time, and a run
  estimated at most :data:`BUDGET_S` (less what ``"auto"`` already spent interpreted on that
  binding in this process, so that a loop of calls ends up compiling) runs interpreted;
- else compiled (a long run: BSM1's days, a million periods of chapter 9's missile).

The backends are the same arithmetic in the same order, so the numbers are the same bits on
one machine whichever runs (``tests/test_first_run.py``).

After an interpreted run (of :data:`NUMBA_START_S` or more: a shorter one stays interpreted),
the binding is compiled for the next one without making anyone wait: when the process exits (after the command has printed its output), a detached child
(:func:`os.fork`, its own session, stdin/stdout/stderr on ``/dev/null``, Ctrl-C ignored, at a
lower priority) compiles it into the disk cache and ends with ``os._exit``; it writes nothing
but the cache (no plot, trace, store or output). ``LOOPLAB_BACKGROUND_COMPILE=0`` turns that
off (the test suite does, ``tests/conftest.py``); so does ``LOOPLAB_NUMBA_CACHE=0`` (nothing
to fill). While a child compiles a binding, its folder holds :data:`LOCK` (the child's pid),
so that a second first run does not start a second compile of it.

Batches, sweeps and studies compile (``"auto"`` is ``"numba"`` there): interpreted, thousands
of runs would take minutes.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..core import kernel as KN
from . import mimo_loop as K

#: what a single run may ask for
CHOICES = ("auto", "python", "numba")
#: CPU seconds of interpreted loop that "auto" accepts per binding and process (a compile
#: takes 10-40 s on the project's 2-core machine)
BUDGET_S = 5.0
#: CPU seconds a new process pays to run a cached compiled loop: importing numba and loading
#: the binding (0.4-0.6 s measured on the project's 2-core machine, docs/performance.md "First
#: run"): a run interpreted in less is quicker so, cached or not, and is never compiled for
NUMBA_START_S = 0.5
#: a trial of the interpreted loop runs 1, 4, 16, ... periods until it took this long (CPU s)
TRIAL_S = 0.02
#: the file in a binding's cache folder while a background compile of it runs (its pid)
LOCK = "looplab-warming.pid"
#: a lock older than this is left over (its compile was killed): ignored
STALE_S = 900.0
#: the background compile ends itself after this long
CHILD_LIMIT_S = 900

_SPENT: dict[str, float] = {}  # binding folder -> CPU s "auto" ran interpreted in this process
_COMPILED: set = set()  # binding folders "auto" ran compiled in this process
_PENDING: dict[str, tuple] = {}  # binding folder -> (fn, kernels, compile thunk)
_LAST: list = [None]
_REGISTERED = [False]


def background_enabled() -> bool:
    """Whether an interpreted first run leaves a background compile behind it
    (``LOOPLAB_BACKGROUND_COMPILE``, default on; off without a disk cache)."""
    return (
        os.environ.get("LOOPLAB_BACKGROUND_COMPILE", "1") != "0"
        and os.environ.get("LOOPLAB_NUMBA_CACHE", "1") != "0"
        and hasattr(os, "fork")
    )


def last_backend() -> str | None:
    """The backend the last single run of this process ran on (``"auto"`` resolved)."""
    return _LAST[0]


def _trial_args(pk, k: int, control_at_once: bool = True) -> tuple:
    """Arguments of the single-run loop over the first ``k`` periods of ``pk``, every array
    a copy (the run's own noise streams and states untouched); ``control_at_once``: control
    from period 0 (the periods before the start of control skip the controller: a trial of
    them alone would be too cheap)."""
    cfg = pk.cfg.copy()
    cfg[K.C_NCTRL] = k
    if control_at_once:
        cfg[K.C_KSTART] = 0
    per = tuple(np.array(a, dtype=np.asarray(a).dtype, copy=True)[None] for a in pk.per_run)
    rows = min(pk.nrec, k) if pk.nrec else 0
    trace = np.zeros((1, rows, pk.ncol))
    met = np.zeros((1, pk.nmet))
    return (per[0], per[1], per[2], per[3], per[4], per[5], cfg, pk.shared, *per[6:], trace, met)


def estimate_python_s(plant, ctrl, ref, pk) -> float:
    """CPU seconds of the interpreted loop of ``pk``'s whole run, extrapolated from a trial on
    its first 1, 4, 16, ... periods, until one took :data:`TRIAL_S` (the trials together
    about 4/3 of that, or one period where a period takes longer)."""
    from . import mimo as M

    fn = M._loop("python", plant, ctrl, ref, pk.cfg[K.C_METHOD], False, M.sizes(pk))
    n = int(pk.cfg[K.C_NCTRL])
    ts = float(pk.cfg[K.C_TS])
    k, at_once = 1, True
    while True:
        k = min(k, n)
        args = _trial_args(pk, k, at_once)
        met = args[-1]
        c0 = time.process_time()
        M._call(fn, "python", args)
        dt = time.process_time() - c0
        if met[0, K.MH_STATUS] != K.STATUS_OK:
            if at_once:  # control from period 0 upset the loop: the run's own start of control
                at_once = False
                continue
            # the run itself stops early: its periods so far, as if it ran to the end (an upper bound)
            ran = max(1, min(k, int(round(float(met[0, K.MH_TSTOP]) / ts))))
            return dt / ran * n
        # judged on a trial of TRIAL_S at least: the first call's one-off costs (a lazy import,
        # a first allocation), times n, would make a small run look long
        if dt >= TRIAL_S or k >= n:
            return dt / k * n
        k *= 4


_FOLDERS: dict[tuple, tuple] = {}


def _binding(plant, ctrl, ref, pk) -> tuple[str, Any, dict]:
    """``(cache folder, fn, kernels)`` of the single-run loop of ``pk``
    (:func:`looplab.engine.mimo._binding`); the folder's digest (~2 ms) worked out once per
    set of kernels, sizes, cache root and ``LOOPLAB_INLINE`` in a process."""
    from . import mimo as M

    method, consts = pk.cfg[K.C_METHOD], M.sizes(pk)
    kernels = (plant.deriv, plant.output, ctrl.step, ref.kernel)
    key = (method, *(id(k) for k in kernels), *consts.values(), KN.cache_root(), os.environ.get("LOOPLAB_INLINE"))
    hit = _FOLDERS.get(key)
    if hit is not None and all(a is b for a, b in zip(hit[0], kernels)):
        return hit[1]
    fn, kw = M._binding(plant, ctrl, ref, method, False, consts)
    out = (KN.cache_dir(fn, kw), fn, kw)
    if len(_FOLDERS) > 256:
        _FOLDERS.clear()
    _FOLDERS[key] = (kernels, out)  # the kernels kept: their ids stay theirs
    return out


def choose(plant, ctrl, ref, pk) -> str:
    """``"numba"`` or ``"python"`` for a single run of ``pk`` under ``"auto"`` (module text)."""
    return _choose(plant, ctrl, ref, pk)[0]


def _choose(plant, ctrl, ref, pk) -> tuple[str, float]:
    """:func:`choose`, and the interpreted run's estimate (CPU s; nan where not tried)."""
    try:
        folder, fn, kw = _binding(plant, ctrl, ref, pk)
        if folder in _COMPILED:
            return "numba", np.nan
        cached = KN.is_cached(fn, kw)
    except Exception:  # noqa: BLE001 - a binding that cannot be keyed: what "numba" does with it
        return "numba", np.nan
    if cached and "numba" in sys.modules:  # numba's start paid already: the loop loads in ms
        return "numba", np.nan
    left = BUDGET_S - _SPENT.get(folder, 0.0)
    if left <= 0:
        return "numba", np.nan
    try:
        est = estimate_python_s(plant, ctrl, ref, pk)
    except Exception:  # noqa: BLE001 - a kernel that does not run interpreted: compile it
        return "numba", np.nan
    if cached:  # loading it costs numba's start: a shorter run is quicker interpreted
        return ("python" if est < NUMBA_START_S else "numba"), est
    return ("python" if est <= left else "numba"), est


def run_one(backend: str, plant, ctrl, ref, pk, args: tuple) -> str:
    """Run one packed run's loop (``args``: the single-run loop's arguments, advanced in place)
    on ``backend`` (``"auto"``: :func:`choose`); returns the backend that ran."""
    from . import mimo as M

    if backend not in CHOICES:
        raise ValueError(f"backend={backend!r}: allowed {', '.join(CHOICES)}")
    auto = backend == "auto"
    est = np.nan
    if auto:
        backend, est = _choose(plant, ctrl, ref, pk)
    method, consts = pk.cfg[K.C_METHOD], M.sizes(pk)
    fn = M._loop(backend, plant, ctrl, ref, method, False, consts)
    c0 = time.process_time()
    M._call(fn, backend, args)
    spent = time.process_time() - c0
    _LAST[0] = backend
    if auto:
        folder, bfn, kw = _binding(plant, ctrl, ref, pk)
        if backend == "numba":
            _COMPILED.add(folder)
        else:
            _SPENT[folder] = _SPENT.get(folder, 0.0) + spent
            if not est < NUMBA_START_S:  # a shorter run would stay interpreted: nothing to build
                _schedule(folder, bfn, kw, plant, ctrl, ref, pk)
    return backend


def _schedule(folder: str, fn, kw: dict, plant, ctrl, ref, pk) -> None:
    """Compile this binding in the background when the process exits (module text)."""
    if folder in _PENDING or not background_enabled() or os.path.exists(os.path.join(folder, NOCACHE)):
        return
    from . import mimo as M

    args = _trial_args(pk, 1)  # one period: the call compiles; what it computes is dropped
    method, consts = pk.cfg[K.C_METHOD], M.sizes(pk)

    def compile_it() -> None:
        M._call(M._loop("numba", plant, ctrl, ref, method, False, consts), "numba", args)

    _PENDING[folder] = (fn, kw, compile_it)
    if not _REGISTERED[0]:
        _REGISTERED[0] = True
        atexit.register(_at_exit)


#: left in a binding's folder by a background compile that could not fill the disk cache
#: (a binding numba compiles in its process only): no second try
NOCACHE = "looplab-nocache"


def _take_lock(folder: str) -> int | None:
    """The lock of a background compile of ``folder`` (an open fd), or None: one runs."""
    path = os.path.join(folder, LOCK)
    os.makedirs(folder, exist_ok=True)
    for _ in range(2):
        try:
            return os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                with open(path) as fh:
                    pid = int(fh.read().strip() or 0)
                alive = pid > 0 and _alive(pid)
                if alive and time.time() - os.path.getmtime(path) < STALE_S:
                    return None
                os.unlink(path)  # left over by a compile that was killed
            except (OSError, ValueError):
                return None
    return None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _at_exit() -> None:
    """Fork the background compile of the bindings still missing from the disk cache."""
    from ..core import interrupt

    if not _PENDING or not background_enabled() or interrupt.interrupted():
        return
    todo: list[tuple[str, int, Callable[[], Any], Any, dict]] = []
    for folder, (fn, kw, thunk) in list(_PENDING.items()):
        try:
            if KN.is_cached(fn, kw):
                continue
            fd = _take_lock(folder)
        except OSError:
            continue
        if fd is not None:
            todo.append((folder, fd, thunk, fn, kw))
    _PENDING.clear()
    if not todo:
        return
    try:
        pid = os.fork()
    except OSError:
        for folder, fd, *_ in todo:
            os.close(fd)
            os.unlink(os.path.join(folder, LOCK))
        return
    if pid:  # the parent: the locks name the child, and it leaves
        for _, fd, *_ in todo:
            os.write(fd, str(pid).encode())
            os.close(fd)
        return
    _child(todo)


def _child(todo) -> None:
    """The background compile: detached, silent, writes the disk cache only; never returns."""
    try:
        import signal

        os.setsid()  # no terminal: a Ctrl-C or a hang-up there does not reach it
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGALRM, signal.SIG_DFL)
        signal.alarm(CHILD_LIMIT_S)
        null = os.open(os.devnull, os.O_RDWR)
        for fd in (0, 1, 2):  # a reader of the parent's output sees its end now
            os.dup2(null, fd)
        for _, fd, *_ in todo:
            os.close(fd)
        with contextlib.suppress(OSError):
            os.nice(10)  # behind whatever the user runs next
        KN.COMPILE_NOTICE = None
        for folder, _, thunk, fn, kw in todo:
            try:
                thunk()
                if not KN.is_cached(fn, kw):
                    open(os.path.join(folder, NOCACHE), "w").close()
            except BaseException:  # noqa: BLE001 - nothing to report to: the next run compiles
                pass
            finally:
                with contextlib.suppress(OSError):
                    os.unlink(os.path.join(folder, LOCK))
    finally:
        os._exit(0)
