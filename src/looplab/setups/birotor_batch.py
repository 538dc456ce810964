"""Monte Carlo over noise seeds for lists of birotor scenarios."""
from __future__ import annotations

import numpy as np

from ..engine.batch import run_metrics
from .birotor import BirotorScenario, build


def monte_carlo(scenarios: list[BirotorScenario], seeds, backend: str = "numba", progress: bool = False,
                scheduler: str | None = None):
    """Metrics of every scenario under every seed: a list (per scenario) of lists (per seed).

    ``scheduler``: a Dask scheduler address (``tcp://...``) or ``"local"`` to hand chunks
    to a cluster; None runs here."""
    if scheduler is not None:
        raise ValueError(f"scheduler={scheduler!r}: distributed runs are not available yet")
    seeds = list(seeds)
    jobs = []
    for s in scenarios:
        rec = build(s)
        jobs.extend((*rec, seed) for seed in seeds)
    flat = run_metrics(jobs, backend=backend, progress=progress)
    n = len(seeds)
    return [flat[i * n:(i + 1) * n] for i in range(len(scenarios))]


def summarize(metrics: list[dict], key: str = "iae") -> dict:
    """Mean, std, min, max of ``key`` over seeds; diverged runs are counted, not averaged."""
    vals = np.array([m[key] for m in metrics if m["status"] == "ok"], dtype=float)
    div = [m["t_stop"] for m in metrics if m["status"] != "ok"]
    out = {"n": len(metrics), "n_diverged": len(div), "first_divergence_s": min(div) if div else None}
    if len(vals):
        out.update(mean=float(vals.mean()), std=float(vals.std(ddof=1)) if len(vals) > 1 else 0.0,
                   min=float(vals.min()), max=float(vals.max()))
    else:
        out.update(mean=None, std=None, min=None, max=None)
    return out
