"""Hand chunks of a batch, or a study's Monte Carlo, to a Dask cluster (``distributed``): no
home-made scheduler.

Each chunk of jobs is one Dask task that runs :func:`looplab.engine.mimo.run_system_metrics`
on a worker. A job is the general engine's ``(plant, ctrl, ref, run, sensors, dist, seed)``,
or ``(maker, seed)`` with ``maker()`` giving the six records: the worker then builds them
itself (once per maker and chunk), so that a plant whose kernels are made at import (a
plugin's ``from_function``) never has to travel as code. The kernels travel by reference
(their module and name), so a worker compiles each loop once per process, or loads it from
its numba disk cache. Runs are independent and their noise is drawn from each job's own
seed, so the numbers equal a local run's bit for bit, however the chunks are spread.

A study's Monte Carlo goes through one of three calls, which run here where there is no
scheduler (the loop as it ran before, at its speed) and on the client of an enclosing
:func:`use_scheduler` block (``looplab reproduce NAME --scheduler``) otherwise:
:func:`run_system_metrics_scheduled` (the engine's metrics of ``(plant, ..., seed)`` jobs),
:func:`map_batches` (a top-level function over a list of jobs: one compiled batch here, chunks
as tasks there) and :func:`map_runs` (a top-level function per job: each job a task).
"""

from __future__ import annotations

import contextlib
import io
import logging
import pickle
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import TYPE_CHECKING, Any, TypeAlias, TypeVar, cast
from urllib.parse import urlsplit

import numpy as np

from ..core.kernel import reduce_bound
from .mimo import LANES

if TYPE_CHECKING:
    from distributed import Client, Future

#: where runs go: an address (``tcp://host:8786``), ``"local"``, or a connected client
Scheduler: TypeAlias = "str | Client"
_T = TypeVar("_T")

#: runs per Dask task: large enough to amortise scheduling, small enough to balance
DEFAULT_CHUNK = 256
#: address schemes of ``distributed``'s comms
SCHEMES = ("tcp", "tls", "ws", "wss", "inproc", "ucx")
ALLOWED = "allowed 'local' or an address like tcp://host:8786"


def check_scheduler(scheduler: str) -> str:
    """``scheduler`` if it is ``"local"`` or a ``SCHEME://HOST:PORT`` address, else a
    one-line ValueError (before any work: a typo must not cost a sweep's set-up)."""
    if not isinstance(scheduler, str) or not scheduler:
        raise ValueError(f"scheduler={scheduler!r}: {ALLOWED}")
    if scheduler == "local":
        return scheduler
    try:
        parts = urlsplit(scheduler)
        port = parts.port
    except ValueError:  # a port that is not a number
        port = None
        parts = None
    if parts is None or parts.scheme not in SCHEMES or not parts.hostname or port is None:
        raise ValueError(f"scheduler={scheduler!r}: {ALLOWED} (schemes: {', '.join(SCHEMES)})")
    return scheduler


@contextlib.contextmanager
def _quiet(name: str, level: int = logging.ERROR) -> Iterator[None]:
    """The logger ``name`` (and its children that inherit its level) at ``level`` meanwhile."""
    log = logging.getLogger(name)
    old = log.level
    log.setLevel(level)
    try:
        yield
    finally:
        log.setLevel(old)


@contextlib.contextmanager
def client_for(scheduler: str, n_workers: int = 2) -> Iterator[Client]:
    """A ``distributed.Client``: connected to ``scheduler`` (an address such as
    ``tcp://host:8786``) or, for ``"local"``, to a ``LocalCluster`` of ``n_workers``
    single-threaded worker processes on loopback."""
    check_scheduler(scheduler)
    try:
        from distributed import Client, LocalCluster
    except ImportError as exc:  # pragma: no cover - dask[distributed] is a dependency
        raise ValueError(f"scheduler={scheduler!r}: the 'distributed' package is not installed") from exc
    if scheduler == "local":
        with (
            # the in-process scheduler and nannies log each start at INFO; under a handler on the
            # root logger (a host application's, a test runner's) that lands in --json output
            _quiet("distributed"),
            # ERROR: a worker that has run numba's parallel loop outlives the nanny's 4 s wait for
            # its exit at the close and is killed (measured: 4 s of every close), with a warning
            # each that says nothing to the user
            LocalCluster(  # type: ignore[no-untyped-call]  # (dask's distributed is unannotated here)
                n_workers=n_workers,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
                silence_logs=logging.ERROR,
            ) as cluster,
            Client(cluster) as client,  # type: ignore[no-untyped-call]  # (dask's distributed is unannotated here)
        ):
            yield client
        return
    try:
        client = Client(scheduler, timeout="10s")  # type: ignore[no-untyped-call]  # (dask's distributed is unannotated here)
    except OSError as exc:
        raise ValueError(f"scheduler={scheduler!r}: cannot connect ({str(exc).splitlines()[0]})") from exc
    with client:
        yield client


@contextlib.contextmanager
def _client(scheduler: Scheduler) -> Iterator[Client]:
    """The client itself (one given), or one opened for the block."""
    if hasattr(scheduler, "map") and hasattr(scheduler, "gather"):
        yield cast("Client", scheduler)  # (not a str: a str has neither)
        return
    with client_for(scheduler) as client:
        yield client


#: the client of the innermost :func:`use_scheduler` block (None outside any)
_CURRENT: list[Client] = []


@contextlib.contextmanager
def use_scheduler(scheduler: Scheduler | None) -> Iterator[Client | None]:
    """Within the block, the Monte Carlo entry points given no scheduler
    (:meth:`looplab.registry.PlantModel.batch`, the flagship's ``monte_carlo``, every study's
    Monte Carlo through :func:`map_runs`, :func:`map_batches` or
    :func:`run_system_metrics_scheduled`) hand their runs to this one: one client (one
    ``LocalCluster`` for ``"local"``) for the whole block, so that a study of many batches starts
    its workers once. None: a no-op (the runs stay here)."""
    if scheduler is None:
        yield None
        return
    with _client(scheduler) as client:
        _CURRENT.append(client)
        try:
            yield client
        finally:
            _CURRENT.pop()


def current_scheduler() -> Client | None:
    """The client of the innermost :func:`use_scheduler` block, or None."""
    return _CURRENT[-1] if _CURRENT else None


def _check_chunk(chunk: object) -> int:
    if not (isinstance(chunk, (int, np.integer)) and not isinstance(chunk, bool) and chunk >= 1):
        raise ValueError(f"chunk={chunk!r}: must be a whole number >= 1")
    return int(chunk)


#: what :func:`_payload` says when a batch's job cannot travel
_PLANT_HINT = (
    "a worker imports a plant's kernels by module and name: register the plant in a module (or a --plugin "
    "file) and sweep it by name, or run it without --scheduler"
)
#: and when a job of :func:`map_runs` cannot
_FUNCTION_HINT = "a worker imports the job's function by module and name: a module's top-level function"


class _Pickler(pickle.Pickler):
    """The standard pickler, and an interpreted binding of ``core.kernel.bound`` by its
    kernels (:func:`looplab.core.kernel.reduce_bound`)."""

    def reducer_override(self, obj: Any) -> Any:  # Any: pickle's own protocol
        return reduce_bound(obj) or NotImplemented


def _payload(part: object, hint: str = _PLANT_HINT) -> bytes:
    """A chunk pickled here, by the standard pickler: kernels go by reference (their module
    and name; a binding of kernels by its kernels), and what cannot (a function made in this
    process) fails here, in one line, not on a worker."""
    buf = io.BytesIO()
    try:
        _Pickler(buf, protocol=pickle.HIGHEST_PROTOCOL).dump(part)
        return buf.getvalue()
    except (pickle.PicklingError, AttributeError, TypeError) as exc:
        raise ValueError(f"scheduler: a job cannot be sent to a worker ({str(exc).splitlines()[0]}); {hint}") from exc


def _records(part: Iterable[Sequence[Any]]) -> list[tuple[Any, ...]]:
    """Each job of a chunk as records: a ``(maker, seed)`` job's maker called once per chunk
    (the jobs of one point share their maker, so they share their records, as the local batch
    does)."""
    made: dict[int, tuple[Callable[[], Iterable[Any]], tuple[Any, ...]]] = {}
    out: list[tuple[Any, ...]] = []
    for job in part:
        if len(job) == 2:
            maker, seed = job
            rec = made.get(id(maker))
            if rec is None:
                rec = made[id(maker)] = (maker, tuple(maker()))  # the maker kept: its id stays its own
            out.append((*rec[1], seed))
        else:
            out.append(tuple(job))
    return out


def _run_system_chunk(
    payload: bytes, backend: str, lanes: int, setup: Callable[[], object] | None
) -> list[dict[str, Any]]:
    """One Dask task: ``setup()`` (e.g. import the plugins the jobs' kernels live in), then the
    chunk's metrics on this worker's cores."""
    from .mimo import run_system_metrics

    if setup is not None:
        setup()
    jobs = _records(pickle.loads(payload))
    return run_system_metrics(jobs, backend=backend, lanes=lanes, progress=False)


def run_system_metrics_distributed(
    jobs: Sequence[tuple[Any, ...]],
    scheduler: Scheduler,
    backend: str = "numba",
    chunk: int = DEFAULT_CHUNK,
    lanes: int = LANES,
    progress: bool | None = None,
    setup: Callable[[], object] | None = None,
) -> list[dict[str, Any]]:
    """:func:`looplab.engine.mimo.run_system_metrics` on a Dask cluster: per job the metrics dict
    of :attr:`looplab.engine.mimo.SystemResult.metrics`, the local run's numbers bit for bit.

    Parameters
    ----------
    jobs : sequence
        ``(plant, ctrl, ref, run, sensors, dist, seed)``, or ``(maker, seed)`` with ``maker()``
        giving the six records on the worker (a picklable callable; the jobs of one point
        should share one maker object).
    scheduler : str or distributed.Client
        An address (``tcp://host:8786``), ``"local"`` (a ``LocalCluster`` of two single-threaded
        worker processes on 127.0.0.1, started and stopped here) or a connected client.
    chunk : int
        Runs per Dask task.
    progress : bool or None
        A bar over the runs as the chunks come back (None: where the command line shows bars).
    setup : callable or None
        Called on the worker before a chunk is unpickled (picklable by reference), e.g.
        ``functools.partial(looplab.registry.load_plugins, [paths])``.
    """
    size = _check_chunk(chunk)
    if isinstance(scheduler, str):
        check_scheduler(scheduler)
    jobs = list(jobs)
    for j in jobs:
        if len(j) not in (2, 7):
            raise ValueError(
                f"job: need (plant, ctrl, ref, run, sensors, dist, seed) or (maker, seed), got {len(j)} items"
            )
    parts = [jobs[i : i + size] for i in range(0, len(jobs), size)]
    payloads = [_payload(p) for p in parts]
    if not payloads:
        return []
    with _client(scheduler) as client:
        futures = client.map(_run_system_chunk, payloads, backend=backend, lanes=lanes, setup=setup, pure=False)
        _watch(futures, [len(p) for p in parts], progress)
        mets = client.gather(futures)  # type: ignore[no-untyped-call]  # (dask's distributed is unannotated here)
    return [m for met in mets for m in met]


def _watch(futures: list[Future[Any]], sizes: list[int], progress: bool | None) -> None:
    """Move a bar over the runs as the chunks finish (none where bars are off)."""
    from ..core import progress as P

    bar = P.bar(sum(sizes), progress)
    if bar is None:
        return
    from distributed import as_completed

    index = {f.key: n for f, n in zip(futures, sizes)}
    try:
        for fut in as_completed(futures):  # type: ignore[no-untyped-call]  # (dask's distributed is unannotated here)
            bar.update(index[fut.key])
    finally:
        bar.close()


#: the name the flagship's Monte Carlo (looplab.plants.birotor.monte_carlo) calls
run_metrics_distributed = run_system_metrics_distributed


# -- one path for a study's Monte Carlo: here without a scheduler, Dask tasks with one ---------
def _scheduler(scheduler: Scheduler | None) -> Scheduler | None:
    """``scheduler`` if given, else the client of an enclosing :func:`use_scheduler` block (None:
    the runs stay here)."""
    return scheduler if scheduler is not None else current_scheduler()


def _call(payload: bytes, setup: Callable[[], object] | None) -> Any:  # Any: what the job's function returns
    """One Dask task of :func:`map_runs`: ``fn(*args)`` on this worker."""
    if setup is not None:
        setup()
    fn, args = pickle.loads(payload)
    return fn(*args)


def map_runs(
    fn: Callable[..., _T],
    jobs: Sequence[Iterable[Any]],
    done: Callable[[int], None] | None = None,
    scheduler: Scheduler | None = None,
    setup: Callable[[], object] | None = None,
) -> list[_T]:
    """``[fn(*job) for job in jobs]``, in job order: here, one after the other, where there is no
    scheduler (none given and no enclosing :func:`use_scheduler` block: the loop a study ran
    before, at its speed), else one Dask task per job. A job draws its noise from its own
    arguments (a seed, drawn values), so both give the same numbers bit for bit.

    ``fn`` is a module's top-level function and the jobs' items picklable (they travel by the
    standard pickler: a function made in this process fails here, in one line). ``done(i)`` is
    called as job ``i`` finishes (here in order; on a cluster as the results come back), e.g. to
    move a bar. ``scheduler`` and ``setup``: as :func:`run_system_metrics_distributed`'s."""
    jobs = [tuple(j) for j in jobs]
    scheduler = _scheduler(scheduler)
    if scheduler is None:
        out = []
        for i, job in enumerate(jobs):
            out.append(fn(*job))
            if done is not None:
                done(i)
        return out
    if isinstance(scheduler, str):
        check_scheduler(scheduler)
    payloads = [_payload((fn, job), _FUNCTION_HINT) for job in jobs]
    if not payloads:
        return []
    with _client(scheduler) as client:
        futures = client.map(_call, payloads, setup=setup, pure=False)
        if done is not None:
            from distributed import as_completed

            index = {f.key: i for i, f in enumerate(futures)}
            for fut in as_completed(futures):  # type: ignore[no-untyped-call]  # (dask's distributed is unannotated here)
                done(index[fut.key])
        results: list[_T] = client.gather(futures)  # type: ignore[no-untyped-call]  # (dask's distributed is unannotated here)
        return results


def map_draws(
    fn: Callable[..., _T],
    jobs: Sequence[Iterable[Any]],
    per_draw: int,
    ran: Callable[[], None] = lambda: None,
    phase: Callable[[str], None] = lambda text: None,
) -> list[list[_T]]:
    """:func:`map_runs` over a study's Monte Carlo draws, ``per_draw`` jobs each (in draw
    order): one list of results per draw. ``ran()`` after each job; ``phase`` names the draw
    that starts ("Monte Carlo, draw 2 of 10")."""
    draws = len(jobs) // per_draw

    def done(k: int) -> None:
        ran()
        if (k + 1) % per_draw == 0 and k + 1 < len(jobs):
            phase(f"Monte Carlo, draw {(k + 1) // per_draw + 1} of {draws}")

    if jobs:
        phase(f"Monte Carlo, draw 1 of {draws}")
    flat = map_runs(fn, jobs, done)
    return [flat[i * per_draw : (i + 1) * per_draw] for i in range(draws)]


def map_batches(
    fn: Callable[..., Iterable[_T]],
    items: Iterable[Any],
    args: tuple[Any, ...] = (),
    chunk: int = DEFAULT_CHUNK,
    scheduler: Scheduler | None = None,
) -> list[_T]:
    """``fn(items, *args)`` (a list, one result per item): one call here where there is no
    scheduler (one compiled batch over every item, as before), else :func:`map_runs` over chunks
    of ``chunk`` items, the results joined in item order. ``fn``'s result for an item must not
    depend on the other items of its call (the engine's batch: each run from its own seed)."""
    size = _check_chunk(chunk)
    items = list(items)
    scheduler = _scheduler(scheduler)
    if scheduler is None:
        return list(fn(items, *args))
    parts = map_runs(fn, [(items[i : i + size], *args) for i in range(0, len(items), size)], scheduler=scheduler)
    return [r for part in parts for r in part]


def run_system_metrics_scheduled(
    jobs: Sequence[tuple[Any, ...]],
    backend: str = "numba",
    lanes: int = LANES,
    progress: bool | None = None,
    chunk: int | None = None,
    task_runs: int = DEFAULT_CHUNK,
    scheduler: Scheduler | None = None,
) -> list[dict[str, Any]]:
    """:func:`looplab.engine.mimo.run_system_metrics` (``chunk``: its runs per compiled call)
    here where there is no scheduler (none given and no enclosing :func:`use_scheduler` block),
    else :func:`run_system_metrics_distributed` on it, ``task_runs`` runs a Dask task: the same
    numbers bit for bit."""
    scheduler = _scheduler(scheduler)
    if scheduler is None:
        from .mimo import run_system_metrics

        return run_system_metrics(jobs, backend=backend, lanes=lanes, progress=progress, chunk=chunk)
    return run_system_metrics_distributed(
        jobs, scheduler, backend=backend, chunk=task_runs, lanes=lanes, progress=progress
    )
