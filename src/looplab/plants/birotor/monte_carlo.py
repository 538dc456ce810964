"""Monte Carlo over noise seeds for lists of birotor scenarios."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ...engine.mimo import BACKENDS
from .setup import BirotorScenario

if TYPE_CHECKING:
    from ...engine.distributed import Scheduler

#: runs interleaved per core on the general engine (16: the 100 seeds of one study point make
#: 7 groups of 16, 52 and 48 runs per core, but 4 of 32, 64 and 36)
GENERAL_LANES = 16


def monte_carlo(
    scenarios: list[BirotorScenario],
    seeds,
    backend: str = "numba",
    progress: bool = False,
    scheduler: Scheduler | None = None,
):
    """Metrics of every scenario under every seed: a list (per scenario) of lists (per seed),
    each the single-output dict of :func:`looplab.engine.result.siso_metrics` (``iae`` is
    Eq. 24 over the scenario's metric window).

    The runs are the general engine's (:func:`looplab.engine.mimo.run_system_metrics` on
    :func:`looplab.plants.birotor.system.general_engine_records`). ``backend``: ``"numba"``
    runs the compiled batch (all cores), ``"python"`` the interpreted engine; both run the same
    kernels and give the same numbers. ``progress``: a tqdm bar over the runs. ``scheduler``:
    a Dask scheduler address (``tcp://host:port``) or ``"local"`` (a loopback
    ``LocalCluster``) to hand chunks of runs to a cluster; None: the one of an enclosing
    ``engine.distributed.use_scheduler`` block, else here. Each run's noise
    comes from its seed alone, so every choice gives the same numbers."""
    from ...engine.result import siso_metrics
    from .system import general_engine_records

    if backend not in BACKENDS:
        raise ValueError(f"backend={backend!r}: allowed {', '.join(BACKENDS)}")
    seeds = list(seeds)
    n = len(seeds)
    records = [_metrics_only(general_engine_records(s)) for s in scenarios]
    jobs = [(*rec, seed) for rec in records for seed in seeds]
    if scheduler is None:
        from ...engine.distributed import current_scheduler

        scheduler = current_scheduler()  # 'looplab reproduce --scheduler' (engine.distributed.use_scheduler)
    if scheduler is not None:
        from ...engine.distributed import run_system_metrics_distributed

        flat = run_system_metrics_distributed(
            jobs, scheduler, backend=backend, lanes=GENERAL_LANES, progress=True if progress else None
        )
    else:
        from ...engine.mimo import run_system_metrics

        flat = run_system_metrics(jobs, backend=backend, lanes=GENERAL_LANES, progress=True if progress else None)
    flat = [siso_metrics(m) for m in flat]
    return [flat[i * n : (i + 1) * n] for i in range(len(scenarios))]


def _metrics_only(records):
    """``records`` with a run that keeps no trace (the general records are memoised: a copy)."""
    from dataclasses import replace

    plant, ctrl, ref, run, sensors, dist = records
    return plant, ctrl, ref, replace(run, record=False), sensors, dist


def summarize(metrics: list[dict], key: str = "iae") -> dict:
    """Mean, std, min, max of ``key`` over seeds; diverged runs are counted, not averaged."""
    vals = np.array([m[key] for m in metrics if m["status"] == "ok"], dtype=float)
    div = [m["t_stop"] for m in metrics if m["status"] != "ok"]
    out = {"n": len(metrics), "n_diverged": len(div), "first_divergence_s": min(div) if div else None}
    if len(vals):
        out.update(
            mean=float(vals.mean()),
            std=float(vals.std(ddof=1)) if len(vals) > 1 else 0.0,
            min=float(vals.min()),
            max=float(vals.max()),
        )
    else:
        out.update(mean=None, std=None, min=None, max=None)
    return out
