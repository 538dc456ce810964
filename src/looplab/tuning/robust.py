"""Robust tuning of the double-rotor controllers: the gains that minimise Eq. 24 over noise
seeds and a parameter uncertainty set.

The controller keeps the nominal model (as in the paper's Fig. 16) while the simulated
plant takes each case of the uncertainty set; every candidate gain runs under the *same*
seeds and cases (common random numbers), so two candidates differ only by their gains and
the optimiser sees a smooth, deterministic objective.

* CTC: Lambda by ``scipy.optimize.minimize_scalar`` (bounded Brent).
* PID-FF: (K_P, K_I, K_D) by Nelder-Mead in log-gains (positive gains, scale-free steps),
  started from Table 3; ``T_D`` and the period stay fixed.

The objective is ``"mean"`` (the expected Eq. 24 over cases and seeds) or ``"worst"`` (the
largest per-case mean over seeds: the worst plant of the set, on average over the noise).
A diverged run has no Eq. 24; it scores ``DIVERGED_PENALTY * (2 - t_stop / T)`` (T the run
length, ``t_stop`` when it diverged): far above any stable run, and graded so that fewer
and later divergences score better. A flat penalty would leave the optimiser blind when
every nearby candidate diverges somewhere (the Table 3 PID-FF on the +-25 % corners).
"""

from __future__ import annotations

import contextlib
import itertools
import math

import numpy as np

from ..plants.birotor.monte_carlo import monte_carlo, summarize
from ..plants.birotor.pid_ff import TABLE3, PIDFFGains
from ..plants.birotor.setup import PAPER_LAMBDAS, BirotorScenario

UNCERTAIN = ("theta", "d", "tau", "static")
SETS = ("corners", "axes")
OBJECTIVES = ("mean", "worst")
CONTROLLERS = ("ctc", "pid-ff")
DIVERGED_PENALTY = 1e4  # deg s: far above any stable run's Eq. 24 (a few hundred at most)
LAMBDA_BOUNDS = (1.0, 4.0)


def uncertainty_set(uncertainty: float = 0.25, kind: str = "corners") -> list[tuple[str, dict]]:
    """Cases ``(name, factors for BirotorParams.scaled)`` of the +-``uncertainty`` box on
    Theta, d, tau and the static set (A and c0..c4 together).

    ``"corners"``: the nominal plant and the 16 corners of the box; ``"axes"``: the nominal
    plant and each parameter at +-uncertainty alone (8 cases, as Fig. 16).
    """
    if not (isinstance(uncertainty, (int, float)) and math.isfinite(uncertainty) and 0 <= uncertainty < 1):
        raise ValueError(f"uncertainty={uncertainty!r}: must be a number in [0, 1)")
    if kind not in SETS:
        raise ValueError(f"set={kind!r}: allowed {', '.join(SETS)}")
    u = float(uncertainty)
    cases = [("nominal", {})]
    if u == 0:
        return cases
    if kind == "axes":
        for par in UNCERTAIN:
            for sign in (1, -1):
                cases.append((f"{par} {'+' if sign > 0 else '-'}{100 * u:g}%", {par: 1 + sign * u}))
        return cases
    for signs in itertools.product((1, -1), repeat=len(UNCERTAIN)):
        name = " ".join(f"{par}{'+' if s > 0 else '-'}" for par, s in zip(UNCERTAIN, signs))
        cases.append((name, {par: 1 + s * u for par, s in zip(UNCERTAIN, signs)}))
    return cases


class _Evaluator:
    """Eq. 24 of every (case, seed) for one candidate; remembers each evaluation."""

    def __init__(self, base, controller, cases, seeds, backend, scheduler, progress):
        self.base, self.controller, self.cases, self.seeds = base, controller, cases, seeds
        self.backend, self.scheduler, self.progress = backend, scheduler, progress
        self.history = []

    def scenarios(self, gains):
        nominal = self.base.plant
        out = []
        for _, factors in self.cases:
            s = self.base.replace(plant=nominal.scaled(**factors), model=nominal, controller=self.controller)
            out.append(
                s.replace(lam=gains["lambda"])
                if self.controller == "ctc"
                else s.replace(
                    pid=PIDFFGains(
                        kp=gains["kp"], ki=gains["ki"], kd=gains["kd"], td=self.base.pid.td, Ts=self.base.pid.Ts
                    )
                )
            )
        return out

    def runs(self, gains):
        return monte_carlo(
            self.scenarios(gains), self.seeds, backend=self.backend, progress=self.progress, scheduler=self.scheduler
        )

    def score(self, gains, objective):
        res = self.runs(gains)
        diverged = sum(m["status"] != "ok" for row in res for m in row)
        T = self.base.total_time
        per_case = [float(np.mean([run_score(m, T) for m in row])) for row in res]
        value = float(np.mean(per_case)) if objective == "mean" else float(np.max(per_case))
        self.history.append({**gains, "objective": value, "n_diverged": diverged})
        return value


def run_score(m: dict, duration: float) -> float:
    """Eq. 24 of a run, or the graded penalty of a diverged one (module docstring)."""
    if m["status"] == "ok":
        return m["iae"]
    return DIVERGED_PENALTY * (2.0 - m["t_stop"] / duration)


def distribution(ev: _Evaluator, gains: dict) -> dict:
    """Eq. 24 over the whole set for ``gains``: overall and per case."""
    res = ev.runs(gains)
    all_runs = [m for row in res for m in row]
    overall = summarize(all_runs, "iae")
    per_case = []
    for (name, factors), row in zip(ev.cases, res):
        per_case.append({"case": name, "factors": dict(factors), **summarize(row, "iae")})
    ok = [c for c in per_case if c["mean"] is not None]
    overall["worst_case"] = max(ok, key=lambda c: c["mean"])["case"] if ok else None
    overall["worst_case_mean"] = max(c["mean"] for c in ok) if ok else None
    return {"overall": overall, "per_case": per_case}


@contextlib.contextmanager
def _one_client(scheduler):
    """Open a Dask client once for the whole optimisation (not one cluster per candidate)."""
    if scheduler is None or hasattr(scheduler, "gather"):
        yield scheduler
        return
    from ..engine.distributed import client_for

    with client_for(scheduler) as client:
        yield client


def tune(
    controller: str = "ctc",
    uncertainty: float = 0.25,
    seeds=10,
    objective: str = "mean",
    kind: str = "corners",
    base: BirotorScenario = BirotorScenario(),
    backend: str = "numba",
    scheduler=None,
    lambda_bounds=LAMBDA_BOUNDS,
    maxfev: int = 60,
    progress: bool = False,
) -> dict:
    """Choose the gains minimising the expected or worst-case Eq. 24 over the set.

    Parameters
    ----------
    controller : str
        ``"ctc"`` (tunes Lambda) or ``"pid-ff"`` (tunes K_P, K_I, K_D).
    uncertainty : float
        Half-width of the relative box on Theta, d, tau and the static set (0.25: +-25 %).
    seeds : int or sequence of int
        Noise seeds (a count n means 0 .. n-1); the same for every candidate.
    objective : str
        ``"mean"`` or ``"worst"`` (see the module docstring).
    kind : str
        ``"corners"`` or ``"axes"``, see :func:`uncertainty_set`.
    base : BirotorScenario
        Everything else (nominal plant, actuator reading, noise, reference, run length).
    backend, scheduler
        Passed to :func:`looplab.plants.birotor.monte_carlo.monte_carlo`.
    lambda_bounds : (float, float)
        Search interval of Lambda, 1/s.
    maxfev : int
        Most objective evaluations of the PID-FF search.

    Returns
    -------
    dict
        ``controller``, ``objective``, ``set`` (its name, the uncertainty and the cases),
        ``seeds``, ``gains`` (the chosen ones), ``value`` (their objective), ``reference``
        (the paper's gains, Lambda = 2.25 or Table 3, on the same set and seeds),
        ``distribution`` (overall and per-case Eq. 24 of the chosen gains),
        ``evaluations`` (every candidate tried) and ``optimizer`` (scipy's message).
    """
    if controller not in CONTROLLERS:
        raise ValueError(f"controller={controller!r}: allowed {', '.join(CONTROLLERS)}")
    if objective not in OBJECTIVES:
        raise ValueError(f"objective={objective!r}: allowed {', '.join(OBJECTIVES)}")
    if isinstance(seeds, (int, np.integer)):
        if seeds < 1:
            raise ValueError(f"seeds={seeds!r}: must be a whole number >= 1")
        seeds = list(range(int(seeds)))
    seeds = list(seeds)
    if not seeds:
        raise ValueError("seeds=[]: give at least one seed")
    lo, hi = (float(v) for v in lambda_bounds)
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise ValueError(f"lambda_bounds={lambda_bounds!r}: need 0 < low < high")
    if not (isinstance(maxfev, (int, np.integer)) and maxfev >= 4):
        raise ValueError(f"maxfev={maxfev!r}: must be a whole number >= 4")
    from scipy.optimize import minimize, minimize_scalar  # here: ~0.2 s of every CLI start otherwise

    cases = uncertainty_set(uncertainty, kind)
    with _one_client(scheduler) as sched:
        ev = _Evaluator(base, controller, cases, seeds, backend, sched, progress)
        if controller == "ctc":
            res = minimize_scalar(
                lambda lam: ev.score({"lambda": float(lam)}, objective),
                bounds=(lo, hi),
                method="bounded",
                options={"xatol": 1e-3, "maxiter": maxfev},
            )
            paper = {"lambda": 2.25}
            # Brent finds a local minimum: the paper's grid of Fig. 8 guards against a poor one,
            # and the best of every evaluation is the answer
            for lam in PAPER_LAMBDAS:
                if lo <= lam <= hi:
                    ev.score({"lambda": lam}, objective)
            best = min(ev.history, key=lambda h: h["objective"])
            gains = {"lambda": best["lambda"]}
            message = (
                f"minimize_scalar(bounded, xatol=1e-3) on [{lo:g}, {hi:g}]: {res.message} "
                f"({res.nfev} evaluations, x = {res.x:.4f}), then the Fig. 8 grid; best of all kept"
            )
        else:
            start = base.pid
            x0 = np.log([start.kp, start.ki, start.kd])

            def f(z):
                kp, ki, kd = np.exp(z)
                return ev.score({"kp": float(kp), "ki": float(ki), "kd": float(kd)}, objective)

            simplex = np.vstack([x0] + [x0 + 0.3 * np.eye(3)[i] for i in range(3)])
            res = minimize(
                f,
                x0,
                method="Nelder-Mead",
                options={"initial_simplex": simplex, "maxfev": int(maxfev), "xatol": 1e-3, "fatol": 1e-3},
            )
            best = min(ev.history, key=lambda h: h["objective"])
            gains = {k: best[k] for k in ("kp", "ki", "kd")}
            paper = {"kp": TABLE3.kp, "ki": TABLE3.ki, "kd": TABLE3.kd}
            message = f"Nelder-Mead in log-gains from Table 3: {res.message}; {res.nfev} evaluations"
        value = best["objective"]
        ref_value = ev.score(paper, objective)
        dist = distribution(ev, gains)
        ref_dist = distribution(ev, paper)
    evaluations = ev.history
    return {
        "controller": controller,
        "objective": objective,
        "set": {
            "kind": kind,
            "uncertainty": uncertainty,
            "parameters": list(UNCERTAIN),
            "cases": [{"case": n, "factors": f} for n, f in cases],
        },
        "seeds": len(seeds),
        "gains": gains,
        "value": value,
        "n_diverged": best["n_diverged"],
        "reference": {"gains": paper, "value": ref_value, "overall": ref_dist["overall"]},
        "distribution": dist,
        "evaluations": evaluations,
        "optimizer": message,
        "scenario": base.describe(),
    }
