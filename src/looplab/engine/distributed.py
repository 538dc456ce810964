"""Hand chunks of a batch to a Dask cluster (``distributed``): no home-made scheduler.

Each chunk of jobs is one Dask task that runs :func:`looplab.engine.mimo.run_system_metrics`
on a worker. A job is the general engine's ``(plant, ctrl, ref, run, sensors, dist, seed)``,
or ``(maker, seed)`` with ``maker()`` giving the six records: the worker then builds them
itself (once per maker and chunk), so that a plant whose kernels are made at import (a
plugin's ``from_function``) never has to travel as code. The kernels travel by reference
(their module and name), so a worker compiles each loop once per process, or loads it from
its numba disk cache. Runs are independent and their noise is drawn from each job's own
seed, so the numbers equal a local run's bit for bit, however the chunks are spread.
"""

from __future__ import annotations

import contextlib
import logging
import pickle
from collections.abc import Callable, Sequence
from urllib.parse import urlsplit

import numpy as np

from .mimo import LANES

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
def _quiet(name: str, level: int = logging.ERROR):
    """The logger ``name`` (and its children that inherit its level) at ``level`` meanwhile."""
    log = logging.getLogger(name)
    old = log.level
    log.setLevel(level)
    try:
        yield
    finally:
        log.setLevel(old)


@contextlib.contextmanager
def client_for(scheduler: str, n_workers: int = 2):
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
            LocalCluster(
                n_workers=n_workers,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
                silence_logs=logging.ERROR,
            ) as cluster,
            Client(cluster) as client,
        ):
            yield client
        return
    try:
        client = Client(scheduler, timeout="10s")
    except OSError as exc:
        raise ValueError(f"scheduler={scheduler!r}: cannot connect ({str(exc).splitlines()[0]})") from exc
    with client:
        yield client


@contextlib.contextmanager
def _client(scheduler):
    """The client itself (one given), or one opened for the block."""
    if hasattr(scheduler, "map") and hasattr(scheduler, "gather"):
        yield scheduler
        return
    with client_for(scheduler) as client:
        yield client


#: the client of the innermost :func:`use_scheduler` block (None outside any)
_CURRENT: list = []


@contextlib.contextmanager
def use_scheduler(scheduler):
    """Within the block, the Monte Carlo entry points given no scheduler
    (:meth:`looplab.registry.PlantModel.batch`, the flagship's ``monte_carlo``) hand their runs
    to this one: one client (one ``LocalCluster`` for ``"local"``) for the whole block, so that a
    study of many batches starts its workers once. None: a no-op (the runs stay here)."""
    if scheduler is None:
        yield None
        return
    with _client(scheduler) as client:
        _CURRENT.append(client)
        try:
            yield client
        finally:
            _CURRENT.pop()


def current_scheduler():
    """The client of the innermost :func:`use_scheduler` block, or None."""
    return _CURRENT[-1] if _CURRENT else None


def _check_chunk(chunk) -> int:
    if not (isinstance(chunk, (int, np.integer)) and not isinstance(chunk, bool) and chunk >= 1):
        raise ValueError(f"chunk={chunk!r}: must be a whole number >= 1")
    return int(chunk)


def _payload(part: list) -> bytes:
    """A chunk pickled here, by the standard pickler: kernels go by reference (their module
    and name), and what cannot (a function made in this process) fails here, in one line,
    not on a worker."""
    try:
        return pickle.dumps(part, protocol=pickle.HIGHEST_PROTOCOL)
    except (pickle.PicklingError, AttributeError, TypeError) as exc:
        raise ValueError(
            f"scheduler: a job cannot be sent to a worker ({str(exc).splitlines()[0]}); a worker imports a "
            "plant's kernels by module and name: register the plant in a module (or a --plugin file) and "
            "sweep it by name, or run it without --scheduler"
        ) from exc


def _records(part: list) -> list:
    """Each job of a chunk as records: a ``(maker, seed)`` job's maker called once per chunk
    (the jobs of one point share their maker, so they share their records, as the local batch
    does)."""
    made: dict[int, tuple] = {}
    out = []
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


def _run_system_chunk(payload: bytes, backend: str, lanes: int, setup: Callable | None) -> list:
    """One Dask task: ``setup()`` (e.g. import the plugins the jobs' kernels live in), then the
    chunk's metrics on this worker's cores."""
    from .mimo import run_system_metrics

    if setup is not None:
        setup()
    jobs = _records(pickle.loads(payload))
    return run_system_metrics(jobs, backend=backend, lanes=lanes, progress=False)


def run_system_metrics_distributed(
    jobs: Sequence[tuple],
    scheduler,
    backend: str = "numba",
    chunk: int = DEFAULT_CHUNK,
    lanes: int = LANES,
    progress: bool | None = None,
    setup: Callable | None = None,
) -> list[dict]:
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
        mets = client.gather(futures)
    return [m for met in mets for m in met]


def _watch(futures, sizes, progress) -> None:
    """Move a bar over the runs as the chunks finish (none where bars are off)."""
    from ..core import progress as P

    bar = P.bar(sum(sizes), progress)
    if bar is None:
        return
    from distributed import as_completed

    index = {f.key: n for f, n in zip(futures, sizes)}
    try:
        for fut in as_completed(futures):
            bar.update(index[fut.key])
    finally:
        bar.close()


#: the name the flagship's Monte Carlo (looplab.plants.birotor.monte_carlo) calls
run_metrics_distributed = run_system_metrics_distributed
