"""Monte Carlo over noise seeds for lists of birotor scenarios."""

from __future__ import annotations

import numpy as np

from ..engine.batch import run_metrics
from ..engine.simulate import BACKENDS
from .birotor import BirotorScenario, build


def monte_carlo(
    scenarios: list[BirotorScenario],
    seeds,
    backend: str = "numba",
    progress: bool = False,
    scheduler: str | None = None,
):
    """Metrics of every scenario under every seed: a list (per scenario) of lists (per seed).

    ``backend``: ``"numba"`` runs the compiled batch (all cores), ``"python"`` the
    interpreted engine; both run the same kernels and give the same numbers.
    ``progress``: a tqdm bar over the runs. ``scheduler``: a Dask scheduler address
    (``tcp://host:port``) or ``"local"`` (a loopback ``LocalCluster``) to hand chunks of
    runs to a cluster; None runs here. Each run's noise comes from its seed alone, so
    every choice gives the same numbers."""
    if backend not in BACKENDS:
        raise ValueError(f"backend={backend!r}: allowed {', '.join(BACKENDS)}")
    seeds = list(seeds)
    jobs = []
    for s in scenarios:
        rec = build(s)
        jobs.extend((*rec, seed) for seed in seeds)
    if scheduler is not None:
        from ..engine.distributed import run_metrics_distributed

        flat = run_metrics_distributed(jobs, scheduler, backend=backend, progress=progress)
    else:
        flat = run_metrics(jobs, backend=backend, progress=progress)
    n = len(seeds)
    return [flat[i * n : (i + 1) * n] for i in range(len(scenarios))]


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
