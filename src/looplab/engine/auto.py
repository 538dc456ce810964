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

Batches and sweeps compile (``"auto"`` is ``"numba"`` there): interpreted, thousands of runs
would take minutes. A study's ``"auto"`` (``looplab reproduce NAME``) decides for the whole
study, from a manifest of the bindings its previous run made (:func:`begin_study`, the last
section of this module).
"""

from __future__ import annotations

import atexit
import contextlib
import os
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from typing import TYPE_CHECKING, Any, NoReturn, TypeAlias

import numpy as np

from ..core import kernel as KN
from ..core.kernel import Binding, KernelFn
from . import mimo_loop as K

if TYPE_CHECKING:
    import types

    from numba.core.types import Type

    from .mimo import Packed
    from .system import SystemController, SystemPlant, SystemReference

#: the single-run loop's arguments, as :func:`looplab.engine.mimo._call` hands them on: the
#: per-run record (:data:`looplab.engine.mimo_loop.Runs`), ``cfg`` and the shared record
LoopArgs: TypeAlias = tuple[Any, ...]
#: a background compile's job: (folder, lock fd, compile thunk, loop kernel, its kernels)
_Job: TypeAlias = tuple[str, int, Callable[[], None], KernelFn, dict[str, Binding]]
#: a study's binding to compile: (folder, lock fd, loop kernel, its kernels, argument types)
_StudyJob: TypeAlias = tuple[str, int, KernelFn, dict[str, Binding], tuple[Any, ...]]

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
_COMPILED: set[str] = set()  # binding folders "auto" ran compiled in this process
_PENDING: dict[str, tuple[KernelFn, dict[str, Binding], Callable[[], None]]] = {}  # folder -> (fn, kernels, thunk)
_LAST: list[str | None] = [None]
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


def _trial_args(pk: Packed, k: int, control_at_once: bool = True) -> LoopArgs:
    """Arguments of the single-run loop over the first ``k`` periods of ``pk``, every array
    a copy (the run's own noise streams and states untouched); ``control_at_once``: control
    from period 0 (the periods before the start of control skip the controller: a trial of
    them alone would be too cheap)."""
    from . import mimo as M

    cfg = pk.cfg.copy()
    cfg[K.C_NCTRL] = k
    if control_at_once:
        cfg[K.C_KSTART] = 0
    return (M.one_run_record(pk, k, range(len(pk.per_run))), cfg, pk.shared)


def estimate_python_s(plant: SystemPlant, ctrl: SystemController, ref: SystemReference, pk: Packed) -> float:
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
        met = args[0][K.R_MET]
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


_FOLDERS: dict[tuple[object, ...], tuple[tuple[KernelFn, ...], tuple[str, KernelFn, dict[str, Binding]]]] = {}


def _binding(
    plant: SystemPlant, ctrl: SystemController, ref: SystemReference, pk: Packed
) -> tuple[str, KernelFn, dict[str, Binding]]:
    """``(cache folder, fn, kernels)`` of the single-run loop of ``pk``
    (:func:`looplab.engine.mimo._binding`); the folder's digest (~2 ms) worked out once per
    set of kernels, sizes, cache root and ``LOOPLAB_INLINE`` in a process."""
    from . import mimo as M

    method, consts = pk.cfg[K.C_METHOD], M.sizes(pk)
    kernels = (plant.deriv, plant.output, ctrl.step, ref.kernel)
    key = (
        method,
        M._SHARED,
        *(id(k) for k in kernels),
        *consts.values(),
        KN.cache_root(),
        os.environ.get("LOOPLAB_INLINE"),
    )
    hit = _FOLDERS.get(key)
    if hit is not None and all(a is b for a, b in zip(hit[0], kernels)):
        return hit[1]
    fn, kw = M._binding(plant, ctrl, ref, method, consts)
    out = (KN.cache_dir(fn, kw), fn, kw)
    if len(_FOLDERS) > 256:
        _FOLDERS.clear()
    _FOLDERS[key] = (kernels, out)  # the kernels kept: their ids stay theirs
    return out


def choose(plant: SystemPlant, ctrl: SystemController, ref: SystemReference, pk: Packed) -> str:
    """``"numba"`` or ``"python"`` for a single run of ``pk`` under ``"auto"`` (module text)."""
    return _choose(plant, ctrl, ref, pk)[0]


def _choose(plant: SystemPlant, ctrl: SystemController, ref: SystemReference, pk: Packed) -> tuple[str, float]:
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


def run_one(
    backend: str, plant: SystemPlant, ctrl: SystemController, ref: SystemReference, pk: Packed, args: LoopArgs
) -> str:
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


def _schedule(
    folder: str,
    fn: KernelFn,
    kw: dict[str, Binding],
    plant: SystemPlant,
    ctrl: SystemController,
    ref: SystemReference,
    pk: Packed,
) -> None:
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


def _fork_holding(todo: list[Any]) -> bool:
    """Fork the background compile of ``todo`` (``(folder, lock fd, ...)`` rows): True in the
    child; in the parent (or where fork fails, the locks then dropped) False, each lock
    naming the child."""
    try:
        pid = os.fork()
    except OSError:
        for folder, fd, *_ in todo:
            os.close(fd)
            os.unlink(os.path.join(folder, LOCK))
        return False
    if pid:  # the parent: the locks name the child, and it leaves
        for _, fd, *_ in todo:
            os.write(fd, str(pid).encode())
            os.close(fd)
        return False
    return True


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
    todo: list[_Job] = []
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
    if not _fork_holding(todo):
        return
    _child(todo)


def _detach(fds: Iterable[int], limit_s: int) -> None:
    """In a background compile's child: its own session (no terminal: a Ctrl-C or a hang-up
    there does not reach it), Ctrl-C ignored, an alarm after ``limit_s``, stdin/stdout/stderr
    on ``/dev/null`` (a reader of the parent's output sees its end now), the parent's lock
    ``fds`` closed, a lower priority, no compile notice."""
    import signal

    os.setsid()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGALRM, signal.SIG_DFL)
    signal.alarm(limit_s)
    null = os.open(os.devnull, os.O_RDWR)
    for fd in (0, 1, 2):
        os.dup2(null, fd)
    for fd in fds:
        os.close(fd)
    with contextlib.suppress(OSError):
        os.nice(10)  # behind whatever the user runs next
    KN.COMPILE_NOTICE = None


def _child(todo: list[_Job]) -> NoReturn:
    """The background compile: detached, silent, writes the disk cache only; never returns."""
    try:
        _detach([fd for _, fd, *_ in todo], CHILD_LIMIT_S)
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


# -- a study's "auto": ``looplab reproduce NAME`` ------------------------------------------
#
# A study makes a few dozen bindings (ch03: the vehicle under three controllers, its solver
# checks...): compiled on a cold cache they cost minutes (ch03: 145 s), more than the study
# interpreted (ch03: ~35 s of CPU); loaded from the disk cache, the study takes seconds. So
# "auto" runs it compiled where a previous run of the same study and mode left a manifest of
# its bindings and every one of them is in the disk cache, else interpreted, recording the
# bindings the run makes (with the argument types of their first call: enough to compile
# them without running them); at exit one detached child compiles them all and writes the
# manifest last (docs/performance.md, "First run").

#: a study's background compile ends itself after this long (ch03's 145 s of compiles is
#: several minutes at the child's low priority beside other work)
STUDY_CHILD_LIMIT_S = 3600
#: a study's manifest in the cache root: ``looplab-study-NAME-MODE-DIGEST.json``
MANIFEST_PREFIX = "looplab-study-"


class _Record:
    """The bindings an interpreted run of a study made: folder -> (fn, kernels, argument types)."""

    def __init__(self, name: str, quick: bool, path: str) -> None:
        self.name, self.quick, self.path = name, quick, path
        self.bindings: dict[str, tuple[KernelFn, dict[str, Binding], tuple[Any, ...]]] = {}
        self.ok = True  # False: a binding that cannot be keyed or cached: no manifest


_RECORDING: list[_Record | None] = [None]  # the record of the study running interpreted now
_RECORDS: list[_Record] = []  # the studies that ran to their end interpreted: compiled at exit
_STUDY_REGISTERED = [False]
_SOURCES: dict[str, str] = {}


def _sources_digest(extra: str | None = None) -> str:
    """Hash of looplab's own Python files (and ``extra``, a study's file outside the package):
    the code that decides which bindings a study makes (which plants, controllers and sizes).
    Any edit gives another manifest: one interpreted run records the bindings again (~30 ms)."""
    key = extra or ""
    hit = _SOURCES.get(key)
    if hit is not None:
        return hit
    import hashlib

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    files = []
    for folder, dirs, names in os.walk(root):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__")
        files += [os.path.join(folder, n) for n in sorted(names) if n.endswith(".py")]
    if extra and not os.path.abspath(extra).startswith(root + os.sep):
        files.append(extra)
    h = hashlib.sha256()
    for f in files:
        h.update(os.path.relpath(f, root).encode() + b"\0")
        with contextlib.suppress(OSError), open(f, "rb") as fh:
            h.update(fh.read())
    _SOURCES[key] = out = h.hexdigest()[:20]
    return out


def manifest_path(name: str, quick: bool, study_file: str | None = None) -> str:
    """The manifest of study ``name`` in ``--quick`` (``quick``) or full mode: a file in the
    cache root, keyed by the loop's :func:`looplab.core.kernel.closure_digest` (numba and
    Python versions, ``LOOPLAB_INLINE``, the binding mechanism) and the package's sources."""
    import re

    digest = KN.closure_digest(
        [K.run_lanes, K.run_batch_over, K.run_lanes_shared],
        f"study={name} quick={quick} {_sources_digest(study_file)}",
    )
    safe = re.sub(r"[^a-z0-9_-]", "_", name.lower())
    return os.path.join(KN.cache_root(), f"{MANIFEST_PREFIX}{safe}-{'quick' if quick else 'full'}-{digest}.json")


def _folder_cached(folder: str) -> bool:
    """:func:`looplab.core.kernel.is_cached` of the binding whose cache folder is ``folder``."""
    return any(n.endswith(".nbi") for _, _, names in os.walk(folder) for n in names)


def study_choice(name: str, quick: bool, study_file: str | None = None) -> str:
    """``"numba"`` where the manifest of study ``name`` (mode ``quick``) lists one binding or
    more and every one is in the disk cache, else ``"python"`` (no manifest, a binding missing,
    a study that compiles nothing, or no disk cache: ``LOOPLAB_NUMBA_CACHE=0``)."""
    import json

    if os.environ.get("LOOPLAB_NUMBA_CACHE", "1") == "0":
        return "python"
    try:
        with open(manifest_path(name, quick, study_file)) as fh:
            folders = json.load(fh)["bindings"]
    except (OSError, ValueError, KeyError, TypeError):
        return "python"
    if not isinstance(folders, list) or not folders:
        return "python"  # nothing to compile: interpreted is the same run without numba's start
    root = KN.cache_root()
    for f in folders:
        if not isinstance(f, str) or os.sep in f or f.startswith(".") or not _folder_cached(os.path.join(root, f)):
            return "python"
    return "numba"


def begin_study(name: str, quick: bool, study_file: str | None = None) -> str:
    """The backend study ``name`` runs on under ``"auto"`` (:func:`study_choice`); on
    ``"python"`` the loops it binds from now on are recorded, until :func:`end_study`."""
    backend = study_choice(name, quick, study_file)
    _RECORDING[0] = None
    if backend == "python":
        from . import mimo as M

        _RECORDING[0] = _Record(name, quick, manifest_path(name, quick, study_file))
        M.PYTHON_LOOP_HOOK = _record_loop
        # the interpreted loops this process bound before (another study of `reproduce all`)
        # are bound again, through the hook (bound() keeps them: microseconds)
        for key in [k for k in M._LOOPS if k[1] == "python"]:
            del M._LOOPS[key]
    return backend


def end_study(ok: bool) -> None:
    """The study recorded by :func:`begin_study` has ended (``ok``: ran to its end, so its
    record names every binding the compiled run will make): compiled when the process exits."""
    rec, _RECORDING[0] = _RECORDING[0], None
    if rec is None or not ok:
        return
    _RECORDS.append(rec)
    if not _STUDY_REGISTERED[0]:
        _STUDY_REGISTERED[0] = True
        atexit.register(_study_at_exit)


@contextlib.contextmanager
def study_auto(name: str, quick: bool, study_file: str | None = None) -> Iterator[types.SimpleNamespace]:
    """``with study_auto(name, quick) as ran:`` run the study on ``ran.backend``
    (:func:`begin_study`, :func:`end_study`); after it, ``ran.bindings``: how many loops an
    interpreted run recorded (0 on ``"numba"``)."""
    import types

    ran = types.SimpleNamespace(backend=begin_study(name, quick, study_file), bindings=0)
    rec = _RECORDING[0]
    ok = False
    try:
        yield ran
        ok = True
    finally:
        ran.bindings = len(rec.bindings) if rec is not None else 0
        end_study(ok)


def _record_loop(fn: KernelFn, kw: dict[str, Binding], out: KernelFn) -> KernelFn:
    """``out`` (an interpreted loop, ``bound(fn, "python", **kw)``) that adds itself, with the
    argument types of its first call, to the study being recorded (mimo's PYTHON_LOOP_HOOK)."""
    kw = dict(kw)
    folder: list[str] = []

    def recorded(*args: Any) -> Any:  # the loop's own arguments and result
        rec = _RECORDING[0]
        if rec is not None:
            try:
                if not folder:
                    folder.append(KN.cache_dir(fn, kw))
                if folder[0] not in rec.bindings:
                    rec.bindings[folder[0]] = (fn, kw, tuple(_type_of(a) for a in args))
                    if os.path.exists(os.path.join(folder[0], NOCACHE)):
                        rec.ok = False  # numba compiles it in its process only: the study stays interpreted
            except Exception:  # noqa: BLE001 - a binding that cannot be keyed: no manifest, the run goes on
                rec.ok = False
        return out(*args)

    recorded._looplab_bound = getattr(out, "_looplab_bound", None)  # type: ignore[attr-defined]
    return recorded


def _type_of(a: object) -> tuple[Any, ...]:
    """What numba's type of argument ``a`` depends on, without numba (an interpreted run does
    not import it): an array's dtype, dimensions, layout (as numba reads the flags) and
    writability; a tuple's items; a number as it is."""
    if isinstance(a, np.ndarray):
        layout = "C" if a.flags.c_contiguous else "F" if a.flags.f_contiguous else "A"
        return ("array", a.dtype.str, a.ndim, layout, bool(a.flags.writeable))
    if isinstance(a, tuple):
        return ("tuple", tuple(_type_of(x) for x in a))
    return ("value", a)


def _stand_in(t: tuple[Any, ...]) -> object:  # t: nested as _type_of makes it
    """A small value with the numba type that :func:`_type_of` described."""
    kind, *rest = t
    if kind == "tuple":
        return tuple(_stand_in(x) for x in rest[0])
    if kind == "value":
        return rest[0]
    dtype, ndim, layout, writeable = rest
    if layout == "A":
        a = np.zeros((2,) * (ndim - 1) + (4,), dtype=dtype)[..., ::2]
    else:
        a = np.zeros((2,) * ndim, dtype=dtype, order="F" if layout == "F" else "C")
    a.flags.writeable = writeable
    return a


def _signature(types_: tuple[Any, ...]) -> tuple[Type, ...]:
    import numba

    return tuple(numba.typeof(_stand_in(t)) for t in types_)  # type: ignore[no-untyped-call]  # (numba's typeof is unannotated)


def _write_manifest(rec: _Record) -> bool:
    """The manifest of ``rec``, where it is complete and every binding is in the disk cache."""
    import json

    if not rec.ok or not all(_folder_cached(f) for f in rec.bindings):
        return False
    root = KN.cache_root()
    names = sorted(os.path.relpath(f, root) for f in rec.bindings)
    if any(os.sep in n or n.startswith(".") for n in names):
        return False  # a folder outside this root (LOOPLAB_CACHE_DIR changed in the run)
    os.makedirs(root, exist_ok=True)
    tmp = f"{rec.path}.{os.getpid()}.tmp"
    with open(tmp, "w") as fh:
        json.dump({"study": rec.name, "quick": rec.quick, "bindings": names}, fh, indent=1)
    os.replace(tmp, rec.path)  # whole or absent: a reader never sees half a manifest
    return True


def _study_todo(records: Iterable[_Record]) -> tuple[list[_StudyJob], list[str]]:
    """``(todo, waiting)``: the bindings of ``records`` to compile, each ``(folder, lock fd,
    fn, kernels, types)`` with its lock taken, and the folders another compile holds."""
    todo, waiting, seen = [], [], set()
    for rec in records:
        for folder, (fn, kw, types_) in rec.bindings.items():
            if folder in seen or _folder_cached(folder) or os.path.exists(os.path.join(folder, NOCACHE)):
                continue
            seen.add(folder)
            try:
                fd = _take_lock(folder)
            except OSError:
                continue
            if fd is None:
                waiting.append(folder)
            else:
                todo.append((folder, fd, fn, kw, types_))
    return todo, waiting


def _compile_studies(
    records: Iterable[_Record], todo: list[_StudyJob], waiting: list[str], deadline: float
) -> list[str]:
    """Compile ``todo`` into the disk cache (``.compile`` of each binding's dispatcher at its
    recorded signature: nothing runs), wait for ``waiting``, write each complete manifest;
    returns the manifests written."""
    for folder, _, fn, kw, types_ in todo:
        try:
            KN.bound(fn, "numba", **kw).compile(_signature(types_))
            if not _folder_cached(folder):
                open(os.path.join(folder, NOCACHE), "w").close()
        except BaseException:  # noqa: BLE001 - the next run compiles it (or stays interpreted)
            pass
        finally:
            with contextlib.suppress(OSError):
                os.unlink(os.path.join(folder, LOCK))
    for folder in waiting:  # another process compiles it: its end decides the manifest
        while os.path.exists(os.path.join(folder, LOCK)) and time.time() < deadline:
            time.sleep(1.0)
    written = []
    for rec in records:
        with contextlib.suppress(OSError):
            if _write_manifest(rec):
                written.append(rec.path)
    return written


def compile_studies() -> list[str]:
    """What the background child does, in this process: compile the bindings of the studies
    recorded so far and write their manifests (a test's synchronous child); returns the
    manifests written."""
    records = list(_RECORDS)
    _RECORDS.clear()
    todo, waiting = _study_todo(records)
    for _, fd, *_ in todo:  # the locks name this process
        os.write(fd, str(os.getpid()).encode())
        os.close(fd)
    return _compile_studies(records, todo, waiting, time.time() + STUDY_CHILD_LIMIT_S)


def _study_at_exit() -> None:
    """Fork ONE detached child that compiles the recorded studies' bindings and writes their
    manifests (or write them here, where every binding is cached already)."""
    from ..core import interrupt

    records = list(_RECORDS)
    _RECORDS.clear()
    if not records or not background_enabled() or interrupt.interrupted():
        return
    todo, waiting = _study_todo(records)
    if not todo:
        if not waiting:  # nothing to compile: the manifests now
            for rec in records:
                with contextlib.suppress(OSError):
                    _write_manifest(rec)
        return  # (bindings another compile holds: a later run records and writes it)
    if not _fork_holding(todo):
        return
    try:
        _detach([fd for _, fd, *_ in todo], STUDY_CHILD_LIMIT_S)
        _compile_studies(records, todo, waiting, time.time() + STUDY_CHILD_LIMIT_S)
    finally:
        os._exit(0)
