"""The controllers of the comparison, each a named record that builds its runs, and the
tuning that gives each its own parameters by the same robust criterion.

Fairness: every controller's own parameters are chosen by the objective of
:mod:`looplab.tuning.robust` (mean Eq. 24 over the nominal plant and the +-25 % axes of
Fig. 16 on Theta, d, tau and the static set, common noise seeds, a diverged run scored by
``robust.run_score``). The CTC and the PID-FF are tuned by :func:`looplab.tuning.robust.tune`
itself; the sliding mode and the RFPT block, which that tuner does not know, by
:func:`tune_beyond` here, which uses the same cases, seeds and score with Nelder-Mead in
log-parameters (the PID-FF's search).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace

import numpy as np

from ...engine.mimo import run_system_metrics, simulate_system
from ...engine.result import siso_metrics
from ...plants.birotor.beyond import CTCRFPT, SMC, build_with
from ...plants.birotor.model import TABLE2
from ...plants.birotor.one_loop import shared_records
from ...plants.birotor.pid_ff import TABLE3, PIDFFGains
from ...plants.birotor.presets import PID_FF_GAINS, TUNED
from ...plants.birotor.setup import BirotorScenario
from ...report.claims import margin
from ..birotor import robust_tuning as robust


@dataclass(frozen=True)
class Contender:
    """One controller of the comparison.

    ``spec``: an :class:`~looplab.plants.birotor.beyond.SMC` or ``CTCRFPT`` record, or
    None for the set-up's own ``controller`` (``"ctc"`` with ``lam``, ``"pid-ff"`` with ``pid``).
    """

    label: str
    origin: str
    controller: str = "ctc"
    lam: float = 2.25
    pid: PIDFFGains = TABLE3
    spec: SMC | CTCRFPT | None = None

    def scenario(self, s: BirotorScenario) -> BirotorScenario:
        return s.replace(controller=self.controller, lam=self.lam, pid=self.pid)

    def records(self, s: BirotorScenario):
        # every contender on one compiled loop (plants.birotor.one_loop: same numbers, a
        # quarter of the cold compile)
        return shared_records(build_with(self.scenario(s), self.spec))

    def simulate(self, s: BirotorScenario, seed=0, backend: str = "numba"):
        """One run of ``s`` with its trace (``seed`` None: no noise drawn)."""
        plant, ctrl, ref, run, sensors, dist = self.records(s)
        meta = {"scenario": self.scenario(s).describe(), "seed": seed, "controller": ctrl.name}
        return simulate_system(
            plant, ctrl, ref, replace(run, record=True), sensors, dist, seed=seed, backend=backend, meta=meta
        )

    def jobs(self, s: BirotorScenario, seeds):
        rec = self.records(s)
        return [(*rec, seed) for seed in seeds]

    def params(self) -> dict:
        if self.spec is not None:
            return {k: v for k, v in self.spec.record(TABLE2, 0.016).info.items()}
        if self.controller == "ctc":
            return {"lambda": self.lam}
        return {"kp": self.pid.kp, "ki": self.pid.ki, "kd": self.pid.kd, "td": self.pid.td, "Ts": self.pid.Ts}


#: the presets of looplab's own full run (``looplab reproduce birotor-compare --seeds 40``:
#: 16 seeds per candidate, at most 80 evaluations, 2026-12-16); --quick uses them instead
#: of tuning again. The values live with the plant (:mod:`looplab.plants.birotor.presets`:
#: the PID-FF sets are chosen there by name on the CLI).
PRESETS = {
    **TUNED,
    **{
        f"pid-ff-{name}": {"kp": PID_FF_GAINS[name].kp, "ki": PID_FF_GAINS[name].ki, "kd": PID_FF_GAINS[name].kd}
        for name in ("tuned-nominal", "tuned-box")
    },
}


def run_metrics(jobs, backend: str = "numba") -> list[dict]:
    """The single-output metrics dicts (:func:`looplab.engine.result.siso_metrics`) of the
    general batch jobs ``jobs`` (without traces)."""
    return [siso_metrics(m) for m in run_system_metrics(jobs, backend=backend)]


def paper_contenders() -> list[Contender]:
    """At the paper's values (CTC, PID-FF) and at looplab's defaults (SMC, RFPT: the paper
    gives none)."""
    return [
        Contender("CTC (paper, Lambda 2.25)", "Varga et al. 2021, Fig. 9 optimum"),
        Contender("CTC + RFPT (defaults)", "RFPT of ref. 21; looplab defaults", spec=CTCRFPT()),
        Contender("SMC (defaults)", "Eq. 13; looplab defaults", spec=SMC()),
        Contender("PID-FF (Table 3)", "Varga et al. 2021, Table 3", controller="pid-ff"),
    ]


def tuned_contenders(tuned: dict) -> list[Contender]:
    """The robust-tuned controllers from ``tuned`` (keys of :data:`PRESETS`)."""
    t = tuned
    return [
        Contender("CTC (tuned)", "robust.tune, axes set", lam=t["ctc-tuned"]["lambda"]),
        Contender(
            "CTC + RFPT (tuned)",
            "tune_beyond, axes set",
            spec=CTCRFPT(a_c=t["ctc-rfpt-tuned"]["a_c"], t_acc=t["ctc-rfpt-tuned"]["t_acc"]),
        ),
        Contender("SMC (tuned)", "tune_beyond, axes set", spec=SMC(**t["smc-tuned"])),
        Contender("PID-FF (tuned, nominal)", "robust.tune, nominal plant", controller="pid-ff", pid=_pid(t, "nominal")),
        Contender("PID-FF (tuned, +-25 % box)", "robust.tune, 16 corners", controller="pid-ff", pid=_pid(t, "box")),
    ]


def _pid(t, which) -> PIDFFGains:
    g = t[f"pid-ff-tuned-{which}"]
    return replace(TABLE3, kp=g["kp"], ki=g["ki"], kd=g["kd"], source=f"looplab robust tuning ({which})")


# -- tuning -----------------------------------------------------------------------------
def _scores(base: BirotorScenario, make, cases, seeds, backend) -> float:
    jobs = []
    for _, factors in cases:
        s = base.replace(plant=base.plant.scaled(**factors), model=base.plant)
        c = make()
        jobs.extend(c.jobs(s, seeds))
    met = run_metrics(jobs, backend=backend)
    T = base.total_time
    n = len(seeds)
    per_case = [float(np.mean([robust.run_score(m, T) for m in met[i * n : (i + 1) * n]])) for i in range(len(cases))]
    return float(np.mean(per_case))


def tune_beyond(
    kind: str, base: BirotorScenario, seeds, backend: str = "numba", maxfev: int = 40, uncertainty: float = 0.25
) -> dict:
    """Robust tuning of ``"smc"`` (Lambda, K, w) or ``"ctc-rfpt"`` (A_c, t_acc) by the
    objective of :mod:`looplab.tuning.robust` on its axes set. Returns ``params``,
    ``value``, ``start_value`` and ``evaluations``."""
    from scipy.optimize import minimize

    cases = robust.uncertainty_set(uncertainty, "axes")
    seeds = list(seeds)
    names: tuple[str, ...]  # the tuned parameters, 3 for SMC and 2 for CTC-RFPT
    if kind == "smc":
        d = SMC()
        names, x0 = ("lam", "k", "w"), np.log([d.lam, d.k, d.w])

        def make_for(z):
            v = np.exp(z)
            return lambda: Contender("smc", "", spec=SMC(lam=float(v[0]), k=float(v[1]), w=float(v[2])))
    elif kind == "ctc-rfpt":
        d_rfpt = CTCRFPT()
        names, x0 = ("a_c", "t_acc"), np.log([d_rfpt.a_c, d_rfpt.t_acc])

        def make_for(z):
            v = np.exp(z)
            return lambda: Contender("rfpt", "", spec=CTCRFPT(a_c=float(v[0]), t_acc=float(v[1])))
    else:
        raise ValueError(f"kind={kind!r}: allowed smc, ctc-rfpt")
    history = []

    def f(z):
        val = _scores(base, make_for(z), cases, seeds, backend)
        history.append({**dict(zip(names, map(float, np.exp(z)))), "objective": val})
        return val

    simplex = np.vstack([x0] + [x0 + 0.5 * np.eye(len(x0))[i] for i in range(len(x0))])
    res = minimize(f, x0, method="Nelder-Mead", options={"initial_simplex": simplex, "maxfev": maxfev, "xatol": 1e-2})
    best = min(history, key=lambda h: h["objective"])
    return {
        "params": {k: best[k] for k in names},
        "value": best["objective"],
        "start_value": history[0]["objective"],
        "evaluations": len(history),
        "optimizer": f"Nelder-Mead in log-parameters: {res.message}",
        "seeds": len(seeds),
        "cases": [c for c, _ in cases],
    }


def tune_all(base: BirotorScenario, seeds, backend: str = "numba", maxfev: int = 40) -> dict:
    """Every tuned contender's parameters (keys of :data:`PRESETS`) and the tuners' reports."""
    n = len(list(seeds))
    out, reports = {}, {}
    r = robust.tune("ctc", 0.25, seeds=n, kind="axes", base=base, backend=backend, maxfev=maxfev)
    out["ctc-tuned"] = {"lambda": r["gains"]["lambda"]}
    reports["ctc"] = {"value": r["value"], "paper_value": r["reference"]["value"], "optimizer": r["optimizer"]}
    for which, unc, kind in (("nominal", 0.0, "axes"), ("box", 0.25, "corners")):
        r = robust.tune("pid-ff", unc, seeds=n, kind=kind, base=base, backend=backend, maxfev=maxfev)
        out[f"pid-ff-tuned-{which}"] = dict(r["gains"])
        reports[f"pid-ff-{which}"] = {
            "value": r["value"],
            "paper_value": r["reference"]["value"],
            "optimizer": r["optimizer"],
        }
    for kind in ("smc", "ctc-rfpt"):
        r = tune_beyond(kind, base, range(n), backend=backend, maxfev=maxfev)
        out[f"{kind}-tuned"] = r["params"]
        reports[kind] = r
    return {"tuned": out, "reports": reports}


#: the grid of the less aggressive PID-FF: factors on Table 3's K_P and K_I
GENTLE_KP = (0.5, 1.0, 2.0, 4.0, 8.0)
GENTLE_KI = (1.0, 0.5, 0.25, 0.1, 0.05, 0.02)


#: "these temporal peaks can be totally eliminated": the largest overshoot at the steps at
#: most this fraction of the step, the margin of "removes the error" in the rule
#: (``report.claims.MARGINS["zero_error"]``: 1 % of the step)
PEAKS_ELIMINATED = margin("zero_error").value


def gentle_pid(
    base: BirotorScenario, backend: str = "numba", overshoot_max: float = PEAKS_ELIMINATED, grid=None
) -> dict:
    """The "less aggressive" PID-FF of the paper (Section 4) by a stated criterion: over a
    grid of K_P and K_I scalings of Table 3 (K_D, T_D kept), the set with the lowest
    noise-free Eq. 24 among those whose largest overshoot at the trajectory's steps is at
    most ``overshoot_max`` of the step ("the peaks totally eliminated": :data:`PEAKS_ELIMINATED`).

    Two readings of "less aggressive", each a result: ``chosen_less``, no gain above Table
    3's (both factors <= 1); ``chosen``, any set of the grid without peaks."""
    from ..birotor.fig15_pid_ff import overshoots

    grid = grid or [(kp, ki) for kp in GENTLE_KP for ki in GENTLE_KI]
    s = base.replace(sigma=0.0)
    rows = []
    for fkp, fki in grid:
        pid = replace(TABLE3, kp=TABLE3.kp * fkp, ki=TABLE3.ki * fki, source="less aggressive")
        c = Contender("pid", "", controller="pid-ff", pid=pid)
        r = c.simulate(s, seed=None, backend=backend)
        row = {"kp_factor": fkp, "ki_factor": fki, "kp": pid.kp, "ki": pid.ki, "kd": pid.kd, "status": r.status}
        if r.status == "ok":
            ov = overshoots(r.time, r["alpha"])
            row.update(iae=r.metrics["iae"], overshoot_max=max(o["overshoot_rel"] for o in ov), run=r)
        rows.append(row)
    ok = [r for r in rows if r["status"] == "ok" and r["overshoot_max"] <= overshoot_max]
    best = min(ok, key=lambda r: r["iae"]) if ok else None
    less = [r for r in ok if r["kp_factor"] <= 1.0 and r["ki_factor"] <= 1.0]
    best_less = min(less, key=lambda r: r["iae"]) if less else None
    return {"grid": rows, "chosen": best, "chosen_less": best_less, "overshoot_max": overshoot_max}


def settling_times(t, y, steps, band: float = 0.02, section: float = 10.0) -> list[float]:
    """Per step of ``steps``: the time after the step until ``y`` stays within ``band`` of
    the step size around the new level (``math.inf``: not within the section)."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    out = []
    for (_, l0), (t1, l1) in itertools.pairwise(steps):
        size = abs(l1 - l0)
        if size == 0:
            continue
        m = (t >= t1 - 1e-9) & (t < t1 + section - 1e-9)
        tw, yw = t[m], y[m]
        outside = np.nonzero(np.abs(yw - l1) > band * size)[0]
        if len(outside) == 0:
            out.append(0.0)
        elif outside[-1] == len(tw) - 1:
            out.append(math.inf)
        else:
            out.append(float(tw[outside[-1] + 1] - t1))
    return out
