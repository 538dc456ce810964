"""One comparison of the double-rotor controllers: Monte Carlo over noise seeds on the
nominal plant, every Fig. 16 case, the Fig. 12 disturbances and the chirp; a stability
boundary in the dead time per controller; the less aggressive PID-FF; the rig owner's pick.

Every controller keeps the nominal (Table 2) model while the simulated plant is altered,
as in the paper's Fig. 16. Each case runs every controller under the same seeds.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...analysis.metrics import recovery_time
from ...engine.distributed import map_batches
from ...engine.mimo import run_system_batch
from ...plants.birotor.monte_carlo import summarize
from ...plants.birotor.setup import BirotorScenario
from ...report.claims import margin, printed_tolerance
from ..birotor.fig11_chirp import sweep_chirp
from ..birotor.fig12_disturbance import DURATIONS_S, ONSET_S, THRESHOLD_DEG
from ..birotor.robustness import robustness_cases
from . import contenders as C

CHIRP_F1 = 0.8  # Hz: the paper describes bands to 0.8 Hz (its stated end, 0.57 Hz, is too low)
TAU_GRID = tuple(round(0.08 + 0.02 * i, 2) for i in range(17))  # 0.08 .. 0.40 s
#: the recommendation's cases: the nominal plant and the +-25 % ones of Fig. 16
ROBUST_CASES = ("nominal", "theta", "d ", "tau +", "tau -", "static")
#: "quality lost" on the dead-time grid (looplab's own boundary, not a claim of the paper):
#: mean Eq. 24 above this many times the controller's nominal
QUALITY_X = 3.0
#: S15's settling time as the paper prints it, "7-8 s"; judged within its printed digits
S15_PRINTED_S = ("7", "8")


def s15_range() -> tuple[float, float]:
    """The printed 7-8 s widened by half a unit of its last digit at each end (docs/claims.md)."""
    lo, hi = S15_PRINTED_S
    return float(lo) - printed_tolerance(lo), float(hi) + printed_tolerance(hi)


def cases(base: BirotorScenario) -> list[tuple[str, BirotorScenario]]:
    """``(name, scenario)``: Fig. 16's (nominal, +-25 % axes, tau x 2.5), Fig. 12's two
    disturbances (one third of the largest control torque at 40 s, along +alpha) and the
    chirp to 0.8 Hz. The scenarios' ``model`` is the nominal plant."""
    nominal = base.plant
    out = []
    for name, factors in robustness_cases(0.25, 2.5):
        out.append((name, base.replace(plant=nominal.scaled(**factors), model=nominal)))
    torque = nominal.max_torque / 3.0
    for dur in DURATIONS_S:
        d = ((ONSET_S, ONSET_S + dur, torque),)
        out.append((f"disturbance {dur:g} s", base.replace(plant=nominal, model=nominal, disturbance=d)))
    out.append(
        (
            f"chirp to {CHIRP_F1:g} Hz",
            base.replace(plant=nominal, model=nominal, reference="chirp", chirp=sweep_chirp(CHIRP_F1)),
        )
    )
    return out


def _stats(row: list[dict]) -> dict:
    ok = [m for m in row if m["status"] == "ok"]
    out = summarize(row, "iae")
    for key, name in (("max_abs_error", "max_abs_e"), ("total_variation_u", "tv_u"), ("saturated_fraction", "sat")):
        vals = [m[key] for m in ok]
        out[name] = float(np.mean(vals)) if vals else None
    return out


def _run_metrics(jobs, backend, per_task) -> list[dict]:
    """:func:`.contenders.run_metrics` here, or on the cluster of 'reproduce --scheduler'
    (``engine.distributed.use_scheduler``) in Dask tasks of ``per_task`` runs: the same
    numbers bit for bit."""
    from ...engine.distributed import run_system_metrics_scheduled
    from ...engine.result import siso_metrics

    return [siso_metrics(m) for m in run_system_metrics_scheduled(jobs, backend=backend, task_runs=per_task)]


def monte_carlo(conts, case_list, seeds, backend) -> dict:
    """Metrics of every contender on every case: ``{label: {case: stats}}``."""
    seeds = list(seeds)
    out = {}
    for c in conts:
        jobs = []
        for _, s in case_list:
            jobs.extend(c.jobs(s, seeds))
        met = _run_metrics(jobs, backend, max(1, len(seeds)))  # a task per case
        n = len(seeds)
        out[c.label] = {name: _stats(met[i * n : (i + 1) * n]) for i, (name, _) in enumerate(case_list)}
    return out


def recoveries(conts, base, seeds, backend, threshold=THRESHOLD_DEG) -> dict:
    """Fig. 12's recovery times per contender (median over ``seeds``): the disturbed run
    minus the undisturbed one with the same seed, from onset and from removal (s; ``inf``
    not recovered by the end; the conventions of :mod:`..birotor.fig12_disturbance`)."""
    seeds = list(seeds)
    torque = base.plant.max_torque / 3.0
    out = {}
    for c in conts:
        scen = [base]
        for dur in DURATIONS_S:
            scen.append(base.replace(disturbance=((ONSET_S, ONSET_S + dur, torque),)))
        jobs = [j for s in scen for j in c.jobs(s, seeds)]
        # one compiled batch here; under 'reproduce --scheduler' Dask tasks of its runs
        res = map_batches(_alpha_traces, jobs, (backend,), chunk=max(1, len(seeds)))
        n = len(seeds)
        rows = {}
        for k, dur in enumerate(DURATIONS_S, start=1):
            on, off, peak = [], [], []
            for i in range(n):
                a, b = res[i], res[k * n + i]
                if a["status"] != "ok" or b["status"] != "ok":
                    on.append(math.inf)
                    off.append(math.inf)
                    continue
                dev = b["alpha"] - a["alpha"]
                t_on, t_off = ONSET_S, ONSET_S + dur
                on.append(recovery_time(b["time"], dev, t_on, threshold, t_off if dur >= 5.0 else None))
                off.append(recovery_time(b["time"], dev, t_off, threshold))
                peak.append(float(np.max(np.abs(dev))))
            rows[f"disturbance {dur:g} s"] = {
                "recovery_onset_s": float(np.median(on)),
                "recovery_removal_s": float(np.median(off)),
                "peak_deviation_deg": float(np.median(peak)) if peak else None,
            }
        out[c.label] = rows
    return out


def _alpha_traces(jobs, backend) -> list[dict]:
    """Per job (run in one compiled batch): its status, time and alpha trace, the part of the
    result :func:`recoveries` reads (what a Dask task sends back)."""
    res = run_system_batch(jobs, backend=backend, record=True)
    return [{"status": r.status, "time": r.time, "alpha": r["alpha"]} for r in res]


def tau_boundary(conts, base, seeds, backend, grid=TAU_GRID) -> dict:
    """Per contender and dead time on ``grid``: diverged runs and mean Eq. 24; the first
    dead time at which half the seeds diverge (``tau_diverge_s``) and the first at which
    the mean Eq. 24 exceeds QUALITY_X times the nominal or any run diverges (``tau_quality_s``)."""
    seeds = list(seeds)
    nominal = base.plant
    out = {}
    for c in conts:
        jobs = []
        for tau in grid:
            s = base.replace(plant=nominal.replace(tau=tau), model=nominal)
            jobs.extend(c.jobs(s, seeds))
        met = _run_metrics(jobs, backend, max(1, len(seeds)))  # a task per case
        n = len(seeds)
        rows = []
        for i, tau in enumerate(grid):
            st = summarize(met[i * n : (i + 1) * n], "iae")
            rows.append({"tau_s": tau, "n_diverged": st["n_diverged"], "n": n, "mean": st["mean"]})
        ref = rows[0]["mean"]
        div = next((r["tau_s"] for r in rows if r["n_diverged"] * 2 >= r["n"]), None)
        qual = next(
            (r["tau_s"] for r in rows if r["n_diverged"] or r["mean"] is None or (ref and r["mean"] > QUALITY_X * ref)),
            None,
        )
        out[c.label] = {"rows": rows, "tau_diverge_s": div, "tau_quality_s": qual}
    return out


#: simplest first: the order in which tied controllers are preferred (fewest own parameters)
SIMPLICITY = ("CTC (", "PID-FF", "SMC", "CTC + RFPT")
RULE = (
    "among the controllers that never diverged on the nominal plant and the +-25 % cases, the lowest "
    "worst-case mean Eq. 24 over those cases; controllers within two standard errors of it are tied, and the "
    "simplest of the tied (fewest own parameters: CTC, then PID-FF, SMC, CTC + RFPT) is the pick"
)


def recommend(mc: dict) -> dict:
    """The rig owner's pick by :data:`RULE`."""
    rows = []
    for label, cs in mc.items():
        sel = {k: v for k, v in cs.items() if k.startswith(ROBUST_CASES)}
        div = sum(v["n_diverged"] for v in sel.values())
        ok = not div and all(v["mean"] is not None for v in sel.values())
        worst_case = max(sel, key=lambda k: sel[k]["mean"]) if ok else None
        w = sel[worst_case] if ok else None
        se = None if w is None else w["std"] / math.sqrt(max(1, w["n"]))
        rows.append(
            {
                "controller": label,
                "diverged": div,
                "worst_mean": None if w is None else w["mean"],
                "worst_se": se,
                "worst_case": worst_case,
            }
        )
    rated = [r for r in rows if r["worst_mean"] is not None]
    best = min(rated, key=lambda r: r["worst_mean"]) if rated else None
    tied = []
    if best is not None:
        tied = [
            r
            for r in rated
            if r["worst_mean"] - best["worst_mean"] <= 2.0 * math.hypot(r["worst_se"], best["worst_se"])
        ]

    def rank(r):
        return next((i for i, p in enumerate(SIMPLICITY) if r["controller"].startswith(p)), len(SIMPLICITY))

    pick = min(tied, key=lambda r: (rank(r), r["worst_mean"])) if tied else None
    return {"rule": RULE, "rows": rows, "best": best, "tied": [r["controller"] for r in tied], "pick": pick}


def static_claim(mc: dict, label: str) -> dict:
    """ "Unaffected by the static set +-25 %" (the paper's Fig. 16 claim) for one controller,
    by the rule's margin ``report.claims.MARGINS["unaffected"]``: the mean Eq. 24 of each case
    within 5 % of the nominal's, no divergence."""
    rel_max = margin("unaffected").value
    cs = mc[label]
    nom = cs["nominal"]["mean"]
    parts, ok = [], True
    for k in ("static +25%", "static -25%"):
        v = cs[k]
        if v["n_diverged"] or v["mean"] is None or nom is None:
            ok = False
            parts.append(f"{k}: {v['n_diverged']}/{v['n']} diverged")
            continue
        rel = v["mean"] / nom - 1.0
        ok &= abs(rel) <= rel_max
        parts.append(f"{k}: {v['mean']:.1f} deg s ({100 * rel:+.0f} %)")
    return {"controller": label, "nominal": nom, "measured": "; ".join(parts), "matched": ok}


def s15_claim(gentle: dict, base: BirotorScenario, which: str = "chosen") -> dict:
    """S15: "a less aggressive tuning removes the peaks, but the settling time grows to
    7-8 s": the mean 2 % settling time of the chosen set over the trajectory's steps, noise
    free, within the printed 7-8 s (:func:`s15_range`). ``which``: ``"chosen_less"`` (no gain
    above Table 3's) or ``"chosen"`` (any set)."""
    from ...signals.reference import PAPER_SCHEDULE

    reading = "gains <= Table 3" if which == "chosen_less" else "any gains of the grid"
    ch = gentle[which]
    if ch is None:
        return {
            "controller": f"PID-FF, {reading}",
            "matched": False,
            "measured": "no set of the grid without overshoot peaks (largest overshoot <= "
            f"{100 * gentle['overshoot_max']:g} %)",
        }
    r = ch["run"]
    st2 = C.settling_times(r.time, r["alpha"], PAPER_SCHEDULE, 0.02)
    st5 = C.settling_times(r.time, r["alpha"], PAPER_SCHEDULE, 0.05)
    mean2 = float(np.mean(st2)) if all(math.isfinite(x) for x in st2) else math.inf
    mean5 = float(np.mean(st5)) if all(math.isfinite(x) for x in st5) else math.inf
    lo, hi = s15_range()
    return {
        "controller": f"PID-FF, {reading}",
        "matched": lo <= mean2 <= hi,
        "settling_2pct_s": st2,
        "settling_5pct_s": st5,
        "mean_2pct_s": mean2,
        "mean_5pct_s": mean5,
        "measured": f"mean 2 % settling {mean2:.2f} s (5 % band: {mean5:.2f} s) over {len(st2)} steps; "
        f"K_P x {ch['kp_factor']:g}, K_I x {ch['ki_factor']:g}, largest overshoot {100 * ch['overshoot_max']:.1f} %, "
        f"noise-free Eq. 24 {ch['iae']:.1f} deg s",
    }


#: the RFPT block with a step that only a clean acceleration measurement allows
#: (-B_c A_c K_c = 0.5 of the response error per period, no filter)
CLEAN_RFPT: dict[str, Any] = dict(a_c=5e-6, t_acc=0.0)  # Any: CTCRFPT's keywords


def static_noise_free(base: BirotorScenario, backend: str = "numba") -> list[dict]:
    """C1 without sensor noise (a deterministic run each): the CTC and the CTC with the RFPT
    block at the step of :data:`CLEAN_RFPT` on the nominal plant and the static set +-25 %,
    in :func:`static_claim`'s terms. Shows what the block does when the realised
    acceleration is known well; the rig's tilt sensor does not give that."""
    from ...plants.birotor.beyond import CTCRFPT

    clean = base.replace(sigma=0.0)
    mc = {}
    for label, spec in (
        ("CTC (paper, Lambda 2.25), noise-free", None),
        ("CTC + RFPT (step 0.5), noise-free", CTCRFPT(**CLEAN_RFPT)),
    ):
        row = {}
        for name, factors in (("nominal", {}), ("static +25%", {"static": 1.25}), ("static -25%", {"static": 0.75})):
            s = clean.replace(plant=base.plant.scaled(**factors), model=base.plant)
            c = C.Contender(label, "", spec=spec)
            m = C.run_metrics(c.jobs(s, [None]), backend=backend)
            row[name] = summarize(m, "iae")
        mc[label] = row
    return [static_claim(mc, label) for label in mc]
