"""Chapter 7, Section 6 (Eqs. 56-60): the data-driven design on the two-rotor hovering system.

The chapter ran it on a rig and prints no model, no data and not the design's gamma_1, gamma_2,
data length or sample period; looplab runs the same procedure on its stand-in
(:mod:`looplab.plants.hover`, every parameter assumed) so that the design's gains sit beside the
printed Eq. 60. They cannot be judged against it (docs/claims.md, Hardware: the printed gains come
from a rig looplab does not have): those rows are ``not testable``, ours shown beside.

The procedure as the chapter gives it: two closed-loop experiments under the data controller of
Eq. 58 (a reference step on each output in turn, Figs. 19-22), the PID with the derivative
filtered as in Eqs. 58 and 60 (``y_D = s/(0.01 s + 1) y``), the stabilising PD of Eq. 59 as
``K_a``, 100 filters log-spaced between 1e-2 and 1e2 rad/s, (17) and (18), one solve.

Choices the text leaves open, with their defaults (:class:`HoverDesign`), named before anything
runs: ``gamma_1 = 1.5`` (the only value the chapter uses, Section 5); ``gamma_2 = 1.5`` (the same
bound on T_I: Section 6 names no value; gamma_2 >= 1 because the plant's integrators make
``T_I -> I`` at low frequency, so no loop meets ``sigma(T_I) < gamma_2 < 1``); ``alpha = 0.5``
(Section 4.2); the reference steps 0.2 rad, the data 30 s at 10 ms (the rig's rate is not
printed), the encoder and vibration noise 1e-3 rad (std, white, one reading per sample); the
derivative of Eq. 59's ``K_a`` filtered like the design's (``s/(0.01 s + 1)``, the text prints
``s``).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from functools import lru_cache
from typing import Any

import numpy as np

from ...plants.hover import EQ58, EQ59, EQ60, EQ60_TEXT, HoverParams, frequency_response, is_stabilising
from ...plants.hover.model import step_response
from ...tuning.ddls import DDLSOptions, FilterBank, Record, design
from ...tuning.multiloop import MultiLoopGains

#: the step responses' length, s (Figs. 23-26's is not printed)
STEP_T = 60.0
#: the printed controllers by equation (each mixes gain pairs and ``tf``, a float: hence ``Any``)
_PRINTED: dict[str, dict[str, Any]] = {"Eq. 58": EQ58, "Eq. 59": EQ59, "Eq. 60": EQ60}


@dataclass(frozen=True)
class HoverDesign:
    """The experiment and the design of Section 6 (defaults: see the module docstring)."""

    gamma1: float = 1.5
    gamma2: float | None = 1.5
    alpha: float = 0.5
    n_filters: int = 100
    w_lo: float = 1e-2
    w_hi: float = 1e2
    step: float = 0.2
    T: float = 30.0
    dt: float = 0.01
    substeps: int = 2
    noise_std: float = 1e-3
    seed: int = 0
    method: str = "foh"
    tf: float = _PRINTED["Eq. 58"]["tf"]

    def __post_init__(self):
        for name in ("step", "T", "dt", "tf", "gamma1"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name}={v!r}: must be > 0")
        if not (math.isfinite(self.noise_std) and self.noise_std >= 0):
            raise ValueError(f"noise_std={self.noise_std!r}: must be >= 0")

    def ddls(self) -> DDLSOptions:
        return DDLSOptions(
            gamma1=self.gamma1,
            gamma2=self.gamma2,
            bank=FilterBank(self.w_lo, self.w_hi, self.n_filters, self.alpha, self.method),
            form="PID",
            derivative=("filtered", self.tf),
        )

    def K_a(self) -> MultiLoopGains:
        return _gains(EQ59)


def _gains(d: dict) -> MultiLoopGains:
    return MultiLoopGains(d["k_p"], d["k_i"], d["k_d"])


@lru_cache(maxsize=32)
def _records(step, T, dt, substeps, noise_std, seed, backend):
    from ... import registry as R

    pm = R.plant("hover")
    c = R.controller("pid", pm)
    cp = c.Params(kp=EQ58["k_p"], ki=EQ58["k_i"], kd=EQ58["k_d"], Tf=(EQ58["tf"],) * 2)
    recs = []
    for j, out in enumerate(("y1", "y2")):
        sc = R.Scenario(Ts=dt, duration=T, reference={out: step}, substeps=substeps, sigma=noise_std)
        res = pm.simulate(pm.Params(), c, cp, sc, seed=seed + 1000 * j, backend=backend)
        if res.status != "ok":
            raise ValueError(f"hover data experiment {j + 1}: the loop under Eq. 58 is {res.status}")
        e = np.column_stack([res["e1_applied"], res["e2_applied"]])
        y = np.column_stack([res["y1_meas"], res["y2_meas"]])
        recs.append(Record(e, y, dt))
    return tuple(recs)


def experiments(opt: HoverDesign, backend: str = "python") -> list[Record]:
    """The two records of Figs. 19-22 on the stand-in: a step on ``y1``, then on ``y2``, under Eq. 58."""
    return list(_records(opt.step, opt.T, opt.dt, opt.substeps, opt.noise_std, opt.seed, backend))


def evaluate(gains: MultiLoopGains, tf: float, p: HoverParams = HoverParams()) -> dict:
    """Stability and the peak singular values of S_I and T_I of the loop on the stand-in."""
    stable, worst = is_stabilising(p, gains.kp, gains.ki, gains.kd, tf)
    w = np.logspace(-3, 3, 1500)
    P = frequency_response(p, w)
    s = 1j * w
    kp, ki, kd = (np.asarray(v, dtype=float) for v in (gains.kp, gains.ki, gains.kd))
    K = kp[None, :] + ki[None, :] / s[:, None] + kd[None, :] * (s[:, None] / (tf * s[:, None] + 1))
    KP = K[:, :, None] * P  # diag(K) P
    eye = np.eye(2)[None]
    S = np.linalg.inv(eye + KP)
    Tm = S @ KP
    sS = np.linalg.svd(S, compute_uv=False)[:, 0]
    sT = np.linalg.svd(Tm, compute_uv=False)[:, 0]
    return {
        "stable": bool(stable),
        "max_real_pole": worst,
        "max_sigma_S_I": float(sS.max()) if stable else math.inf,
        "max_sigma_T_I": float(sT.max()) if stable else math.inf,
    }


def run_design(opt: HoverDesign, backend: str = "python") -> dict:
    """Data, design and its evaluation on the stand-in."""
    recs = experiments(opt, backend)
    res = design(recs, opt.ddls(), opt.K_a())
    g = res.gains
    return {
        "gains": {"k_p": list(g.kp), "k_i": list(g.ki), "k_d": list(g.kd), "tf": opt.tf},
        "J": res.J,
        "solver": res.solver,
        "n_constraints": res.n_constraints,
        "K_a_inside": res.info["K_a_inside"],
        "evaluation": evaluate(g, opt.tf),
        "peak_command": float(max(np.abs(r.e).max() for r in recs)),
    }


def study(quick: bool = False, seeds: int | None = None, backend: str = "python") -> dict:
    """Section 6 on the stand-in: the printed controllers on it, the design from noise-free data,
    and the designs from noisy data over seeds."""
    base = HoverDesign()
    n = seeds if seeds is not None else (1 if quick else 10)
    printed = {
        name: {**{k: list(v) for k, v in eq.items() if k != "tf"}, "tf": eq["tf"], **evaluate(_gains(eq), eq["tf"])}
        for name, eq in _PRINTED.items()
    }
    out: dict[str, Any] = {"options": asdict(base), "printed": printed, "quick": quick, "backend": backend}
    out["noise_free"] = _safe(replace(base, noise_std=0.0), backend)
    rows = noisy_designs(base, n, backend)
    out["noisy"] = rows
    ok = [r for r in rows if "error" not in r]
    stats = {}
    for k in ("k_p", "k_i", "k_d"):
        a = np.array([r["gains"][k] for r in ok]) if ok else np.zeros((0, 2))
        stats[k] = {
            "mean": a.mean(axis=0).tolist() if len(a) else None,
            "std": a.std(axis=0, ddof=1).tolist() if len(a) > 1 else None,
            "min": a.min(axis=0).tolist() if len(a) else None,
            "max": a.max(axis=0).tolist() if len(a) else None,
        }
    out["stats"] = stats
    # where the noise breaks the design: the data sets that falsify K_a, at the default noise and below
    levels = (base.noise_std,) if quick else (1e-5, 1e-4, base.noise_std)
    out["falsified"] = [falsified(replace(base, noise_std=v), backend) for v in (0.0, *levels)]
    # Figs. 23-26 on the stand-in: the printed Eq. 60 and our noise-free design, a step on each output
    steps = {}
    designs: dict[str, dict[str, Any]] = {"Eq. 60 (printed)": EQ60}
    if "error" not in out["noise_free"]:
        designs["ours, noise-free data"] = {**out["noise_free"]["gains"]}
    for name, g in designs.items():
        for o in (0, 1):
            t, y, e = step_response(HoverParams(), g["k_p"], g["k_i"], g["k_d"], g["tf"], o, base.step, STEP_T)
            steps[f"{name}|{o}"] = {"t": t, "y": y, "e": e}
    out["steps"] = steps
    out["step_metrics"] = {
        k: {
            "peak": float(v["y"][:, int(k[-1])].max()),
            "overshoot": float(v["y"][:, int(k[-1])].max() / base.step - 1.0),
            "final_error": float(abs(v["y"][-len(v["t"]) // 10 :, int(k[-1])] - base.step).max() / base.step),
            "cross_peak": float(np.abs(v["y"][:, 1 - int(k[-1])]).max()),
            "peak_command": float(np.abs(v["e"]).max()),
        }
        for k, v in steps.items()
    }
    out["n_seeds"] = n
    out["n_failed"] = len(rows) - len(ok)
    out["n_stable"] = sum(1 for r in ok if r["evaluation"]["stable"])
    return out


def falsified(opt: HoverDesign, backend: str = "python") -> dict:
    """Where the data falsify Eq. 59's ``K_a``: the filtered data sets on which it fails (17)
    (Theorem 1's ``q0 >= 1``; then no design exists, since ``K_a`` must meet the constraints)."""
    from ...tuning.ddls import constraints as C
    from ...tuning.ddls.procedure import data_sets

    recs = experiments(opt, backend)
    sets = data_sets(recs, opt.ddls())
    k = opt.K_a()
    x_a = np.array([[k.kp[i], k.ki[i], k.kd[i]] for i in range(2)]).ravel()
    bad = [d.tag for d in sets if C.theorem1(d, opt.gamma1, x_a).q0 >= 1.0]
    return {
        "noise_std": opt.noise_std,
        "n_sets": len(sets),
        "n_falsified": len(bad),
        "lowest_w": min((t[2] for t in bad), default=None),
    }


def noisy_designs(base: HoverDesign, seeds: int, backend: str) -> list[dict]:
    """:func:`run_design` from the noisy data of each seed ``0 .. seeds - 1`` (a row each, its
    error where the problem has no solution): here one after the other, or Dask tasks under
    'reproduce --scheduler'."""
    from ...engine.distributed import map_runs

    outs = map_runs(_safe, [(replace(base, seed=s), backend) for s in range(seeds)])
    return [{"seed": s, **r} for s, r in enumerate(outs)]


def _safe(opt: HoverDesign, backend: str) -> dict:
    try:
        return run_design(opt, backend)
    except ValueError as exc:  # an infeasible or unbounded problem from this data
        return {"error": str(exc)}


__all__ = ["EQ60_TEXT", "HoverDesign", "evaluate", "experiments", "noisy_designs", "run_design", "study"]


# -- claims (docs/claims.md) -----------------------------------------------------------------
HARDWARE = (
    "not testable (docs/claims.md, Hardware): a value from the rig's data; the chapter prints no model and no data"
)


def claims_rows(hv: dict, default_reading: str = "noisy") -> list[dict]:
    """Section 6's rows: Eq. 60's printed gains and Eq. 59's stabilising PD (the rig's: ``not
    testable``, ours on the stand-in beside), under each data reading; then looplab's rows on the
    stand-in (origin ``looplab``): the design from noise-free data stabilises it, and the designs
    from noisy data exist and stabilise it (Sect. 7's 'robust against noises', on the stand-in)."""
    from ...report.claims import NOT_RUN_QUICK, NOT_TESTABLE, claim_row, margin_text, verdict

    rows = []
    nf = hv["noise_free"]
    st = hv["stats"]
    n_ok = hv["n_seeds"] - hv["n_failed"]
    for reading in ("noisy", "noise-free"):
        for k in ("k_p", "k_i", "k_d"):
            for i in range(2):
                printed_text = EQ60_TEXT[k][i]
                if reading == "noise-free":
                    ours = None if "error" in nf else nf["gains"][k][i]
                    how = (
                        f"ours {ours:.4g} from the stand-in's noise-free data"
                        if ours is not None
                        else f"no design from the noise-free data ({nf['error']})"
                    )
                else:
                    ours = st[k]["mean"][i] if st[k]["mean"] else None
                    how = (
                        f"ours {ours:.4g} (mean of {n_ok} seeds)"
                        if ours is not None
                        else f"no design from the stand-in's noisy data: {hv['n_failed']} of {hv['n_seeds']} seeds "
                        "infeasible (Eq. 59's K_a is falsified by the noise; see the report)"
                    )
                rows.append(
                    claim_row(
                        f"Eq. 60 {k}[{i + 1}]",
                        where="Sect. 6, Eq. 60 (the hovering rig)",
                        origin="source",
                        reading=reading,
                        source_value=printed_text,
                        ours=ours,
                        tolerance=HARDWARE,
                        verdict=NOT_TESTABLE,
                        why=how + "; the stand-in's parameters are assumed, so its gains say nothing about the rig's",
                    )
                )
        e59 = hv["printed"]["Eq. 59"]
        rows.append(
            claim_row(
                "Eq. 59: the PD K_a found by trial and error is stabilising",
                where="Sect. 6, Eq. 59 (the hovering rig)",
                origin="source",
                reading=reading,
                source_value="stabilising",
                ours=f"max Re(pole) {e59['max_real_pole']:.3g} on the stand-in",
                tolerance=HARDWARE,
                verdict=NOT_TESTABLE,
                why="a property of the rig; the stand-in was built to have it (as it has Eq. 58's and Eq. 60's)",
            )
        )
    # looplab's rows on the stand-in
    if "error" in nf:
        ok, ours, why = False, "no design", nf["error"]
    else:
        ev = nf["evaluation"]
        ok = ev["stable"]
        ours = f"max Re(pole) {ev['max_real_pole']:.3g}, max sigma(S_I) {ev['max_sigma_S_I']:.3g}"
        why = (
            f"the design from the stand-in's noise-free data (J = {nf['J']:.4g}, {nf['solver']}) "
            f"{'stabilises' if ok else 'does NOT stabilise'} it: {ours}"
        )
    rows.append(
        claim_row(
            "Sect. 6 on looplab's stand-in: the design from noise-free closed-loop data stabilises the plant",
            where="Sect. 6 (looplab's stand-in)",
            origin="looplab",
            reading="noise-free",
            source_value="a stabilising PID (Figs. 23-26)",
            ours=ours,
            tolerance=margin_text("stable"),
            verdict=verdict(ok),
            why=why,
        )
    )
    ok = hv["n_failed"] == 0 and hv["n_stable"] == hv["n_seeds"] and hv["n_seeds"] > 0
    fz = [f for f in hv["falsified"] if f["noise_std"] == hv["options"]["noise_std"]]
    note = ""
    if fz and fz[0]["n_falsified"]:
        note = (
            f"; at noise std {fz[0]['noise_std']:g} rad the noise falsifies K_a on {fz[0]['n_falsified']} of "
            f"{fz[0]['n_sets']} filtered data sets, from {fz[0]['lowest_w']:.3g} rad/s up"
        )
    rows.append(
        claim_row(
            "Sect. 7 on looplab's stand-in: the method is robust against the noise of the closed-loop data "
            "(every design from noisy data exists and stabilises the plant)",
            where="Sect. 7 (conclusion), on looplab's stand-in of Sect. 6",
            origin="looplab",
            reading=default_reading,
            source_value="robust against noise",
            ours=f"{hv['n_stable']} of {hv['n_seeds']} stable, {hv['n_failed']} infeasible",
            tolerance=margin_text("stable") + " (every design from noisy data; no failed design)",
            verdict=NOT_RUN_QUICK if ok and hv["quick"] else verdict(ok),
            why=f"{hv['n_stable']} of {hv['n_seeds']} noisy designs stable, {hv['n_failed']} problems infeasible"
            + note,
        )
    )
    return rows
