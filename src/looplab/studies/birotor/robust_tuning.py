"""The birotor's case of robust tuning (:mod:`looplab.tuning.robust`): Lambda of the CTC or
(K_P, K_I, K_D) of the PID-FF minimising Eq. 24 over noise seeds and the +-u box on Theta,
d, tau and the static set (A and c0..c4 together), the controller keeping the nominal model
(as in the paper's Fig. 16).

* CTC: Lambda by bounded Brent on ``lambda_bounds``, then the paper's grid of Fig. 8.
* PID-FF: Nelder-Mead in log-gains, started from the scenario's PID (Table 3); ``T_D`` and
  the period stay fixed; compared with Table 3.

``looplab birotor tune`` and the studies call :func:`tune`; its numbers are those of the
generic search on this problem.
"""

from __future__ import annotations

from ...plants.birotor.monte_carlo import monte_carlo, summarize
from ...plants.birotor.pid_ff import TABLE3, PIDFFGains
from ...plants.birotor.setup import PAPER_LAMBDAS, BirotorScenario
from ...tuning import robust as R
from ...tuning.robust import DIVERGED_PENALTY, OBJECTIVES, SETS, run_score

UNCERTAIN = ("theta", "d", "tau", "static")
CONTROLLERS = ("ctc", "pid-ff")
LAMBDA_BOUNDS = (1.0, 4.0)

__all__ = [
    "CONTROLLERS",
    "DIVERGED_PENALTY",
    "LAMBDA_BOUNDS",
    "OBJECTIVES",
    "SETS",
    "UNCERTAIN",
    "BirotorProblem",
    "base_scenario",
    "run_score",
    "tune",
    "uncertainty_set",
]


def uncertainty_set(uncertainty: float = 0.25, kind: str = "corners") -> list[tuple[str, dict]]:
    """Cases ``(name, factors for BirotorParams.scaled)`` of the +-``uncertainty`` box on
    Theta, d, tau and the static set: the nominal plant and the 16 corners (``"corners"``)
    or each parameter at +-uncertainty alone (``"axes"``, 8 cases, as Fig. 16)."""
    return R.uncertainty_set(uncertainty, kind, UNCERTAIN)


class BirotorProblem:
    """The scenarios of every case for one candidate: the plant scaled, the model nominal."""

    def __init__(self, base, controller, cases, seeds, backend, scheduler, progress):
        self.base, self.controller, self.cases, self.seeds = base, controller, cases, seeds
        self.backend, self.scheduler, self.progress = backend, scheduler, progress
        self.duration = base.total_time

    def scenarios(self, gains):
        nominal = self.base.plant
        out = []
        for _, factors in self.cases:
            s = self.base.replace(plant=nominal.scaled(**factors), model=nominal, controller=self.controller)
            if "lambda" in gains:
                out.append(s.replace(lam=gains["lambda"]))
            else:
                pid = PIDFFGains(
                    kp=gains["kp"], ki=gains["ki"], kd=gains["kd"], td=self.base.pid.td, Ts=self.base.pid.Ts
                )
                out.append(s.replace(pid=pid))
        return out

    def runs(self, gains):
        return monte_carlo(
            self.scenarios(gains), self.seeds, backend=self.backend, progress=self.progress, scheduler=self.scheduler
        )


def base_scenario(nominal, inverse_gain: str, duration: float, metric_window: tuple) -> BirotorScenario:
    """The paper's run on the nominal plant and model ``nominal`` (``looplab birotor tune``)."""
    return BirotorScenario(
        plant=nominal, model=nominal, inverse_gain=inverse_gain, duration=duration, metric_window=metric_window
    )


def space(controller: str, base: BirotorScenario, lambda_bounds=LAMBDA_BOUNDS) -> R.Space:
    """The gains of ``controller``: Lambda on its interval and the Fig. 8 grid, or the PID-FF's
    three gains from the scenario's, compared with Table 3 (Lambda 2.25)."""
    if controller not in CONTROLLERS:
        raise ValueError(f"controller={controller!r}: allowed {', '.join(CONTROLLERS)}")
    if controller == CONTROLLERS[0]:
        lo, hi = (float(v) for v in lambda_bounds)
        if not (lo == lo and hi == hi and 0 < lo < hi < float("inf")):
            raise ValueError(f"lambda_bounds={lambda_bounds!r}: need 0 < low < high")
        return R.Space(
            ("lambda",),
            {"lambda": 2.25},
            (lo, hi),
            tuple(PAPER_LAMBDAS),
            {"lambda": 2.25},
            grid_label="the Fig. 8 grid",
        )
    g = base.pid
    start = {"kp": g.kp, "ki": g.ki, "kd": g.kd}
    return R.Space(("kp", "ki", "kd"), start, None, (), {"kp": TABLE3.kp, "ki": TABLE3.ki, "kd": TABLE3.kd}, "Table 3")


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
    objective, kind
        ``"mean"`` or ``"worst"``; ``"corners"`` or ``"axes"`` (:func:`uncertainty_set`).
    base : BirotorScenario
        Everything else (nominal plant, actuator reading, noise, reference, run length).
    backend, scheduler
        Passed to :func:`looplab.plants.birotor.monte_carlo.monte_carlo`.
    lambda_bounds : (float, float)
        Search interval of Lambda, 1/s.
    maxfev : int
        Most objective evaluations of the search.

    Returns
    -------
    dict
        ``controller``, ``objective``, ``set`` (its name, the uncertainty and the cases),
        ``seeds``, ``gains`` (the chosen ones), ``value`` (their objective), ``reference``
        (the paper's gains, Lambda = 2.25 or Table 3, on the same set and seeds),
        ``distribution`` (overall and per-case Eq. 24 of the chosen gains),
        ``evaluations`` (every candidate tried) and ``optimizer`` (scipy's message).
    """
    sp = space(controller, base, lambda_bounds)
    if objective not in OBJECTIVES:
        raise ValueError(f"objective={objective!r}: allowed {', '.join(OBJECTIVES)}")
    seeds = R.seed_list(seeds)
    if not (isinstance(maxfev, int) and maxfev >= 4):
        raise ValueError(f"maxfev={maxfev!r}: must be a whole number >= 4")
    cases = uncertainty_set(uncertainty, kind)
    with R.one_client(scheduler) as sched:
        ev = R.Evaluator(BirotorProblem(base, controller, cases, seeds, backend, sched, progress), summarize)
        out = R.search(ev, sp, objective, maxfev)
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
        "gains": out["gains"],
        "value": out["value"],
        "n_diverged": out["n_diverged"],
        "reference": out["reference"],
        "distribution": out["distribution"],
        "evaluations": ev.history,
        "optimizer": out["optimizer"],
        "scenario": base.describe(),
    }
