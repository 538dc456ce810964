"""Many closed loops of one structure: metrics-only batches over parameters and seeds.

This first version runs the single-run kernel in a Python loop on the chosen backend.
(Issue 3 replaces the loop with a parallel compiled batch kernel behind the same API.)
"""
from __future__ import annotations

import numpy as np

from .result import metrics_dict
from .simulate import simulate
from dataclasses import replace


def run_metrics(jobs, backend: str = "numba", progress: bool = False):
    """Run ``jobs`` (tuples ``(plant, ctrl, ref, loop, sensor, dist, seed)``) without traces;
    returns a list of metrics dicts in order."""
    out = []
    it = jobs
    if progress:
        from tqdm import tqdm

        it = tqdm(jobs, desc="runs", unit="run")
    for plant, ctrl, ref, loop, sensor, dist, seed in it:
        r = simulate(plant, ctrl, ref, replace(loop, record=False), sensor, dist, seed=seed, backend=backend)
        out.append(r.metrics)
    return out
