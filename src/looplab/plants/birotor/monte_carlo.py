"""Monte Carlo over noise seeds for lists of birotor scenarios."""

from __future__ import annotations

import numpy as np

from ...engine.batch import run_metrics
from ...engine.simulate import BACKENDS
from .setup import BirotorScenario, build

#: the records a Monte Carlo runs on the general engine: ``"tuned"`` the single-output records of
#: :func:`build` (:mod:`looplab.engine.batch`, the controller behind a bound adapter),
#: ``"general"`` the birotor's own general records
#: (:func:`looplab.plants.birotor.system.general_engine_records`), ``"auto"`` the general ones
#: where they cover every scenario (the same numbers every way)
ENGINES = ("tuned", "general", "auto")
#: runs interleaved per core on the general engine (the tuned batch's 16: its per-group work,
#: inner-step bookkeeping and period set-up, then serves twice the lanes)
GENERAL_LANES = 16


def monte_carlo(
    scenarios: list[BirotorScenario],
    seeds,
    backend: str = "numba",
    progress: bool = False,
    scheduler: str | None = None,
    engine: str = "auto",
):
    """Metrics of every scenario under every seed: a list (per scenario) of lists (per seed).

    ``backend``: ``"numba"`` runs the compiled batch (all cores), ``"python"`` the
    interpreted engine; both run the same kernels and give the same numbers.
    ``progress``: a tqdm bar over the runs. ``scheduler``: a Dask scheduler address
    (``tcp://host:port``) or ``"local"`` (a loopback ``LocalCluster``) to hand chunks of
    runs to a cluster; None runs here. ``engine``: one of :data:`ENGINES`; the general engine
    runs what :func:`looplab.plants.birotor.system.general_engine_records` covers (the CTC on a
    step schedule), here (not on a scheduler), and returns the single-output metrics dicts with
    the same numbers. Each run's noise comes from its seed alone, so every choice gives the
    same numbers."""
    if backend not in BACKENDS:
        raise ValueError(f"backend={backend!r}: allowed {', '.join(BACKENDS)}")
    if engine not in ENGINES:
        raise ValueError(f"engine={engine!r}: allowed {', '.join(ENGINES)}")
    if engine == "general" and scheduler is not None:
        raise ValueError(f"engine='general' with scheduler={scheduler!r}: the general engine runs here only")
    seeds = list(seeds)
    n = len(seeds)
    if engine != "tuned" and scheduler is None:
        records = _general_records(scenarios, strict=engine == "general")
        if records is not None:
            flat = _general_metrics(records, seeds, backend, progress)
            return [flat[i * n : (i + 1) * n] for i in range(len(scenarios))]
    jobs: list[tuple] = []
    for s in scenarios:
        rec = build(s)
        jobs.extend((*rec, seed) for seed in seeds)
    if scheduler is not None:
        from ...engine.distributed import run_metrics_distributed

        flat = run_metrics_distributed(jobs, scheduler, backend=backend, progress=progress)
    else:
        flat = run_metrics(jobs, backend=backend, progress=progress)
    return [flat[i * n : (i + 1) * n] for i in range(len(scenarios))]


def _general_records(scenarios, strict: bool):
    """The general engine's records of every scenario (metrics only), or None where one of them
    is not covered (``strict``: its ValueError)."""
    from dataclasses import replace

    from .system import general_engine_records

    out = []
    for s in scenarios:
        try:
            plant, ctrl, ref, run, sensors, dist = general_engine_records(s)
        except ValueError:
            if strict:
                raise
            return None
        out.append((plant, ctrl, ref, replace(run, record=False), sensors, dist))
    return out


def _general_metrics(records, seeds, backend: str, progress: bool) -> list:
    """Every record under every seed on the general engine, as the single-output metrics dicts
    (:func:`looplab.engine.result.metrics_dict`: the same keys in the same order; a command that
    is not finite counts as diverged there too)."""
    from ...engine.mimo import run_system_metrics
    from ...engine.result import siso_metrics

    jobs = [(*rec, seed) for rec in records for seed in seeds]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), desc="runs", unit="run")
    flat: list[dict] = []
    step = 1024  # runs per call, so that a progress bar moves
    for a in range(0, len(jobs), step if bar is not None else max(1, len(jobs))):
        part = jobs[a : a + step] if bar is not None else jobs
        flat.extend(siso_metrics(m) for m in run_system_metrics(part, backend=backend, lanes=GENERAL_LANES))
        if bar is not None:
            bar.update(len(part))
    if bar is not None:
        bar.close()
    return flat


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
