"""Hand chunks of a batch to a Dask cluster (``distributed``): no home-made scheduler.

Each chunk of jobs is one Dask task that runs :func:`looplab.engine.batch.run_batch` on a
worker; the worker compiles the kernels once per process and reuses them. Runs are
independent and their noise is drawn from each job's own seed, so the numbers equal a
local run's bit for bit, however the chunks are spread.
"""

from __future__ import annotations

import contextlib

import numpy as np

from .batch import run_batch
from .result import metrics_dict

#: runs per Dask task: large enough to amortise scheduling, small enough to balance
DEFAULT_CHUNK = 256


def _run_chunk(jobs, backend, chunk):
    met, _ = run_batch(jobs, backend=backend, record=False, chunk=chunk)
    return met


@contextlib.contextmanager
def client_for(scheduler: str, n_workers: int = 2):
    """A ``distributed.Client``: connected to ``scheduler`` (an address such as
    ``tcp://host:8786``) or, for ``"local"``, to a ``LocalCluster`` on loopback."""
    try:
        from distributed import Client, LocalCluster
    except ImportError as exc:  # pragma: no cover - dask[distributed] is a dependency
        raise ValueError(f"scheduler={scheduler!r}: the 'distributed' package is not installed") from exc
    if not isinstance(scheduler, str) or not scheduler:
        raise ValueError(f"scheduler={scheduler!r}: allowed 'local' or an address like tcp://host:8786")
    if scheduler == "local":
        with (
            LocalCluster(
                n_workers=n_workers, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
            ) as cluster,
            Client(cluster) as client,
        ):
            yield client
        return
    if "://" not in scheduler:
        raise ValueError(f"scheduler={scheduler!r}: allowed 'local' or an address like tcp://host:8786")
    try:
        client = Client(scheduler, timeout="10s")
    except OSError as exc:
        raise ValueError(f"scheduler={scheduler!r}: cannot connect ({exc})") from exc
    with client:
        yield client


def run_metrics_distributed(
    jobs, scheduler, backend: str = "numba", chunk: int = DEFAULT_CHUNK, progress: bool = False
):
    """Like :func:`looplab.engine.batch.run_metrics`, on a Dask cluster.

    ``scheduler``: an address (``tcp://host:port``), ``"local"`` (a ``LocalCluster`` of two
    single-threaded worker processes on 127.0.0.1) or a ``distributed.Client``.
    """
    if not (isinstance(chunk, (int, np.integer)) and chunk >= 1):
        raise ValueError(f"chunk={chunk!r}: must be a whole number >= 1")
    jobs = list(jobs)
    parts = [jobs[i : i + chunk] for i in range(0, len(jobs), chunk)]
    if hasattr(scheduler, "map") and hasattr(scheduler, "gather"):
        return _on_client(scheduler, parts, backend, progress)
    with client_for(scheduler) as client:
        return _on_client(client, parts, backend, progress)


def _on_client(client, parts, backend, progress):
    futures = client.map(_run_chunk, parts, backend=backend, chunk=None, pure=False)
    if progress:
        from distributed import as_completed
        from tqdm import tqdm

        with tqdm(total=sum(len(p) for p in parts), desc="runs", unit="run") as bar:
            index = {f.key: len(p) for f, p in zip(futures, parts)}
            for fut in as_completed(futures):
                bar.update(index[fut.key])
    mets = client.gather(futures)
    return [metrics_dict(row) for met in mets for row in met]
