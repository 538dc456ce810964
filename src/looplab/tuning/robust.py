"""Robust tuning of any plant's controller: the gains that minimise a tracking metric over
noise seeds and a parameter uncertainty set.

The plant's parameters are varied by name (each case multiplies named parameters by
factors) while the controller keeps the nominal settings besides its tuned gains; every
candidate gain runs under the *same* seeds and cases (common random numbers), so two
candidates differ only by their gains and the optimiser sees a smooth, deterministic
objective.

* One gain: ``scipy.optimize.minimize_scalar`` (bounded Brent) on its interval, then the
  points of ``grid`` (a local minimum is guarded by a coarse grid); the best of every
  evaluation is kept.
* Several gains: Nelder-Mead in log-gains (positive gains, scale-free steps) from the
  start, ``T_D``-like settings fixed.

The objective is ``"mean"`` (the expected metric over cases and seeds) or ``"worst"`` (the
largest per-case mean over seeds: the worst plant of the set, on average over the noise).
A diverged run has no metric; it scores ``DIVERGED_PENALTY * (2 - t_stop / T)`` (T the run
length, ``t_stop`` when it diverged): far above any stable run, and graded so that fewer
and later divergences score better. A flat penalty would leave the optimiser blind when
every nearby candidate diverges somewhere.

A problem is anything with ``cases``, ``duration`` and ``runs(gains)`` (a list per case of
a list per seed of metrics dicts with ``status``, ``iae`` and ``t_stop``): :class:`PlantProblem`
is a registered or user plant's (its records through ``PlantModel.batch``); the birotor's
Lambda tuning is one more (:mod:`looplab.studies.birotor.robust_tuning`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

SETS = ("corners", "axes")
OBJECTIVES = ("mean", "worst")
DIVERGED_PENALTY = 1e4  # metric units: far above any stable run's (a few hundred at most for Eq. 24)


def uncertainty_set(uncertainty: float = 0.25, kind: str = "corners", names: Sequence[str] = ()) -> list:
    """Cases ``(name, {parameter: factor})`` of the +-``uncertainty`` box on the parameters
    ``names``.

    ``"corners"``: the nominal plant and the 2**len(names) corners of the box; ``"axes"``: the
    nominal plant and each parameter at +-uncertainty alone.
    """
    if not (isinstance(uncertainty, (int, float)) and math.isfinite(uncertainty) and 0 <= uncertainty < 1):
        raise ValueError(f"uncertainty={uncertainty!r}: must be a number in [0, 1)")
    if kind not in SETS:
        raise ValueError(f"set={kind!r}: allowed {', '.join(SETS)}")
    names = tuple(names)
    u = float(uncertainty)
    cases: list[tuple[str, dict]] = [("nominal", {})]
    if u == 0 or not names:
        return cases
    if kind == "axes":
        for par in names:
            for sign in (1, -1):
                cases.append((f"{par} {'+' if sign > 0 else '-'}{100 * u:g}%", {par: 1 + sign * u}))
        return cases
    for signs in itertools.product((1, -1), repeat=len(names)):
        name = " ".join(f"{par}{'+' if s > 0 else '-'}" for par, s in zip(names, signs))
        cases.append((name, {par: 1 + s * u for par, s in zip(names, signs)}))
    return cases


def run_score(m: dict, duration: float) -> float:
    """The metric of a run, or the graded penalty of a diverged one (module docstring)."""
    if m["status"] == "ok":
        return m["iae"]
    return DIVERGED_PENALTY * (2.0 - m["t_stop"] / duration)


def summarize(metrics: list[dict], key: str = "iae") -> dict:
    """Mean, standard deviation, min and max of ``key`` over the runs that did not diverge."""
    ok = [m[key] for m in metrics if m["status"] == "ok" and m.get(key) is not None]
    n_div = sum(m["status"] != "ok" for m in metrics)
    if not ok:
        return {"n": len(metrics), "n_diverged": n_div, "mean": None, "std": None, "min": None, "max": None}
    a = np.array(ok, dtype=float)
    return {
        "n": len(metrics),
        "n_diverged": n_div,
        "mean": float(a.mean()),
        "std": float(a.std(ddof=1)) if len(a) > 1 else 0.0,
        "min": float(a.min()),
        "max": float(a.max()),
    }


class Evaluator:
    """The objective of every candidate of ``problem``; remembers each evaluation."""

    def __init__(self, problem, summarize=summarize) -> None:
        self.problem = problem
        self.cases = problem.cases
        self.summarize = summarize
        self.history: list[dict] = []

    def runs(self, gains):
        return self.problem.runs(gains)

    def score(self, gains, objective):
        res = self.runs(gains)
        diverged = sum(m["status"] != "ok" for row in res for m in row)
        T = self.problem.duration
        per_case = [float(np.mean([run_score(m, T) for m in row])) for row in res]
        value = float(np.mean(per_case)) if objective == "mean" else float(np.max(per_case))
        self.history.append({**gains, "objective": value, "n_diverged": diverged})
        return value


def distribution(ev: Evaluator, gains: dict) -> dict:
    """The metric over the whole set for ``gains``: overall and per case."""
    res = ev.runs(gains)
    all_runs = [m for row in res for m in row]
    overall = ev.summarize(all_runs, "iae")
    per_case = []
    for (name, factors), row in zip(ev.cases, res):
        per_case.append({"case": name, "factors": dict(factors), **ev.summarize(row, "iae")})
    ok = [c for c in per_case if c["mean"] is not None]
    overall["worst_case"] = max(ok, key=lambda c: c["mean"])["case"] if ok else None
    overall["worst_case_mean"] = max(c["mean"] for c in ok) if ok else None
    return {"overall": overall, "per_case": per_case}


@dataclass(frozen=True)
class Space:
    """What is tuned: the gains' ``names`` and their ``start``; ``bounds`` (low, high) of a
    single gain (searched by bounded Brent, then ``grid``); ``reference``: gains to compare
    with on the same set and seeds (default the start); ``start_label``: how the optimiser's
    message names the start."""

    names: tuple
    start: dict
    bounds: tuple | None = None
    grid: tuple = ()
    reference: dict | None = None
    start_label: str = "the start"
    grid_label: str = "the grid"

    def __post_init__(self):
        if not self.names:
            raise ValueError("tune: name at least one gain")
        missing = [n for n in self.names if n not in self.start]
        if missing:
            raise ValueError(f"tune: no start value for {missing[0]!r}")
        if len(self.names) == 1:
            if self.bounds is None:
                raise ValueError(f"tune {self.names[0]}: one gain needs its search interval (LOW,HIGH)")
            lo, hi = (float(v) for v in self.bounds)
            if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
                raise ValueError(f"bounds={self.bounds!r}: need 0 < low < high")
        else:
            for n in self.names:
                v = self.start[n]
                if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                    raise ValueError(f"tune {n}: start {v!r}; the search runs in log-gains: a number > 0")


def search(ev: Evaluator, space: Space, objective: str = "mean", maxfev: int = 60) -> dict:
    """Minimise the objective of ``ev`` over ``space``: ``gains``, ``value``, ``n_diverged``,
    ``reference`` (``gains``, ``value``, ``overall``), ``distribution``, ``optimizer``."""
    from scipy.optimize import minimize, minimize_scalar  # here: ~0.2 s of every CLI start otherwise

    if objective not in OBJECTIVES:
        raise ValueError(f"objective={objective!r}: allowed {', '.join(OBJECTIVES)}")
    if not (isinstance(maxfev, (int, np.integer)) and maxfev >= 4):
        raise ValueError(f"maxfev={maxfev!r}: must be a whole number >= 4")
    names = tuple(space.names)
    if len(names) == 1:
        (name,) = names
        assert space.bounds is not None  # Space checks it
        lo, hi = (float(v) for v in space.bounds)
        res = minimize_scalar(
            lambda x: ev.score({name: float(x)}, objective),
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": 1e-3, "maxiter": maxfev},
        )
        # the start is a candidate too (a tuner never answers worse than it began)
        start = float(space.start[name])
        points = tuple(space.grid) if start in space.grid or not lo <= start <= hi else (*space.grid, start)
        for x in points:
            if lo <= x <= hi:
                ev.score({name: x}, objective)
        best = min(ev.history, key=lambda h: h["objective"])
        gains = {name: best[name]}
        then = f", then {space.grid_label}" if space.grid else ", then the start"
        message = (
            f"minimize_scalar(bounded, xatol=1e-3) on [{lo:g}, {hi:g}]: {res.message} "
            f"({res.nfev} evaluations, x = {res.x:.4f}){then}; best of all kept"
        )
    else:
        x0 = np.log([space.start[n] for n in names])

        def f(z):
            return ev.score({n: float(v) for n, v in zip(names, np.exp(z))}, objective)

        k = len(names)
        simplex = np.vstack([x0] + [x0 + 0.3 * np.eye(k)[i] for i in range(k)])
        res = minimize(
            f,
            x0,
            method="Nelder-Mead",
            options={"initial_simplex": simplex, "maxfev": int(maxfev), "xatol": 1e-3, "fatol": 1e-3},
        )
        best = min(ev.history, key=lambda h: h["objective"])
        gains = {n: best[n] for n in names}
        message = f"Nelder-Mead in log-gains from {space.start_label}: {res.message}; {res.nfev} evaluations"
    ref = dict(space.reference if space.reference is not None else space.start)
    value = best["objective"]
    ref_value = ev.score(ref, objective)
    dist = distribution(ev, gains)
    ref_dist = distribution(ev, ref)
    return {
        "gains": gains,
        "value": value,
        "n_diverged": best["n_diverged"],
        "reference": {"gains": ref, "value": ref_value, "overall": ref_dist["overall"]},
        "distribution": dist,
        "optimizer": message,
    }


def seed_list(seeds) -> list:
    """``seeds``: a count n (0 .. n-1) or the seeds themselves."""
    if isinstance(seeds, (int, np.integer)):
        if seeds < 1:
            raise ValueError(f"seeds={seeds!r}: must be a whole number >= 1")
        return list(range(int(seeds)))
    seeds = list(seeds)
    if not seeds:
        raise ValueError("seeds=[]: give at least one seed")
    return seeds


@contextlib.contextmanager
def one_client(scheduler):
    """Open a Dask client once for the whole optimisation (not one cluster per candidate)."""
    if scheduler is None or hasattr(scheduler, "gather"):
        yield scheduler
        return
    from ..engine.distributed import client_for

    with client_for(scheduler) as client:
        yield client


def _scaled(params, factors: dict):
    """``params`` with each named parameter multiplied by its factor."""
    ch = {}
    for name, k in factors.items():
        v = getattr(params, name)
        if isinstance(v, (tuple, list)):
            ch[name] = type(v)(float(x) * k for x in v)
        else:
            ch[name] = float(v) * k
    return dataclasses.replace(params, **ch)


def _with_gains(cparams, gains: dict):
    """The controller record with the tuned gains set (a one-entry tuple stays a tuple)."""
    ch = {}
    for name, v in gains.items():
        old = getattr(cparams, name)
        ch[name] = (float(v),) if isinstance(old, (tuple, list)) else float(v)
    return dataclasses.replace(cparams, **ch)


class PlantProblem:
    """Robust tuning of a registered or user plant's controller: the plant ``params`` varied
    by the ``cases`` (factors on its named parameters), the controller record ``cparams``
    with the tuned gains set, the ``scenario`` run under every seed on ``PlantModel.batch``."""

    def __init__(self, model, controller, params, cparams, scenario, cases, seeds, backend="numba", scheduler=None):
        self.pm, self.cm = model, controller
        self.params, self.cparams, self.scenario = params, cparams, scenario
        self.cases, self.seeds = cases, list(seeds)
        self.backend, self.scheduler = backend, scheduler
        self.duration = float(scenario.duration)
        self.plants = [_scaled(params, f) for _, f in cases]  # validated once, before any run

    def runs(self, gains):
        c = _with_gains(self.cparams, gains)
        points = [(p, self.cm, c, self.scenario) for p in self.plants]
        if self.scheduler is not None:
            return self.pm.batch(points, self.seeds, backend=self.backend, scheduler=self.scheduler)
        return self.pm.batch(points, self.seeds, backend=self.backend)


def _gain_value(cparams, name):
    v = getattr(cparams, name)
    if isinstance(v, (tuple, list)):
        if len(v) != 1:
            raise ValueError(f"tune {name}: {len(v)} values (one per loop); robust tuning takes one-loop gains")
        v = v[0]
    return float(v)


def tune_plant(
    plant,
    controller: str | None = None,
    gains: Sequence[str] = ("kp", "ki"),
    vary: Sequence[str] = (),
    uncertainty: float = 0.2,
    seeds=5,
    objective: str = "mean",
    kind: str = "corners",
    settings: dict | None = None,
    bounds: tuple | None = None,
    backend: str = "numba",
    maxfev: int = 60,
    scheduler=None,
) -> dict:
    """Robust gains of ``controller`` on ``plant`` (a registered name, a ``PlantModel`` or a
    plant object): the ``gains`` (names of the controller's settings) minimising the mean or
    worst IAE over ``seeds`` and the +-``uncertainty`` box (``kind``) on the plant parameters
    ``vary``; ``settings`` (``name=value``) fix the rest, and their gains are the start.
    Returns the :func:`search` result with ``plant``, ``controller``, ``set``, ``seeds`` and
    ``evaluations``."""
    from .. import registry as R

    pm = R.as_model(plant)
    cm = R.controller(controller or pm.default_controller, pm)
    p, c, s = R.split_settings(dict(settings or {}), pm, cm, pm.scenario())
    known = {f.name for f in dataclasses.fields(p)}
    for n in vary:
        if n not in known:
            raise ValueError(f"vary {n!r}: not a parameter of {pm.name} (allowed: {', '.join(sorted(known))})")
    cknown = {f.name for f in dataclasses.fields(c)}
    for n in gains:
        if n not in cknown:
            raise ValueError(f"tune {n!r}: not a setting of {cm.name} (allowed: {', '.join(sorted(cknown))})")
    cases = uncertainty_set(uncertainty, kind, vary)
    seeds = seed_list(seeds)
    start = {n: _gain_value(c, n) for n in gains}
    space = Space(tuple(gains), start, bounds=bounds, start_label=f"{cm.name}'s settings")
    with one_client(scheduler) as sched:
        ev = Evaluator(PlantProblem(pm, cm, p, c, s, cases, seeds, backend, sched))
        out = search(ev, space, objective, maxfev)
    return {
        "plant": pm.name,
        "controller": cm.name,
        "objective": objective,
        "set": {
            "kind": kind,
            "uncertainty": uncertainty,
            "parameters": list(vary),
            "cases": [{"case": n, "factors": f} for n, f in cases],
        },
        "seeds": len(seeds),
        **out,
        "evaluations": ev.history,
    }
