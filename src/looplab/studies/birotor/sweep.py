"""Fig. 8-9 of the paper: the CTC gain Lambda ranked by Eq. 24 over noise seeds.

One Lambda is one scenario; every scenario runs under every seed (a Monte Carlo over the
sensor noise), so each row gives the mean and spread of Eq. 24, not one lucky seed.
"""

from __future__ import annotations

import math

from ...plants.birotor.monte_carlo import monte_carlo, summarize
from ...plants.birotor.setup import BirotorScenario


def _check_lambdas(lambdas) -> list[float]:
    out = []
    for lam in lambdas:
        if not (isinstance(lam, (int, float)) and math.isfinite(lam) and lam > 0):
            raise ValueError(f"lambdas: {lam!r} is not allowed; each Lambda must be a finite number > 0")
        out.append(float(lam))
    if not out:
        raise ValueError("lambdas: empty; give at least one Lambda > 0")
    return out


def _check_seeds(seeds) -> list[int]:
    if isinstance(seeds, int):
        if seeds < 1:
            raise ValueError(f"seeds={seeds!r}: must be a whole number >= 1")
        return list(range(seeds))
    seeds = list(seeds)
    if not seeds:
        raise ValueError("seeds=[]: give at least one seed")
    return seeds


def lambda_sweep(
    lambdas, seeds, base: BirotorScenario = BirotorScenario(), backend="numba", progress=False, scheduler=None
) -> dict:
    """Eq. 24 statistics of the CTC for each Lambda over the noise seeds.

    Parameters
    ----------
    lambdas : sequence of float
        CTC gains, 1/s.
    seeds : int or sequence of int
        A count n (seeds 0 .. n-1) or the seeds themselves.
    base : BirotorScenario
        Everything but Lambda (plant, model, actuator reading, noise, ...); the controller
        is forced to ``"ctc"``.
    backend, progress, scheduler
        Passed to :func:`looplab.plants.birotor.monte_carlo.monte_carlo`.

    Returns
    -------
    dict
        ``lambdas``, ``seeds`` (count), ``rows`` (one per Lambda: ``lambda``, ``mean``,
        ``std``, ``min``, ``max`` of Eq. 24 in deg s over the runs that did not diverge,
        ``n``, ``n_diverged``, ``first_divergence_s``), ``best_lambda`` (the lowest mean
        among Lambdas with no diverged run; None if every Lambda diverged at least
        once) and ``scenario`` (``base.describe()``).
    """
    lams = _check_lambdas(lambdas)
    seed_list = _check_seeds(seeds)
    scenarios = [base.replace(controller="ctc", lam=lam) for lam in lams]
    results = monte_carlo(scenarios, seed_list, backend=backend, progress=progress, scheduler=scheduler)
    rows = []
    for lam, mets in zip(lams, results):
        rows.append({"lambda": lam, **summarize(mets, "iae")})
    clean = [r for r in rows if r["n_diverged"] == 0 and r["mean"] is not None]
    best = min(clean, key=lambda r: r["mean"])["lambda"] if clean else None
    return {"lambdas": lams, "seeds": len(seed_list), "rows": rows, "best_lambda": best, "scenario": base.describe()}
