"""Chapter 7's Section 5 reproduced: data, the PI (Eq. 54) and PID + lowpass (Eq. 55)
designs noise-free and over noise seeds, their sensitivity to the unstated choices, the
exact-delay singular values (Figs. 10, 13), the step responses (Figs. 11-12, 14-15), and
the comparison with BLT, Ziegler-Nichols and SIMC on the original column."""

from __future__ import annotations

import math
import time
from dataclasses import replace
from typing import Any

import numpy as np

from ...plants.wood_berry import BLT_PI, CH07_EQ53, WoodBerryParams
from ...report.claims import (
    NOT_RUN_QUICK,
    NOT_TESTABLE,
    claim_row,
    margin,
    margin_text,
    printed_tolerance,
    readings_summary,
    score,
    verdict,
    within_printed,
)
from ...tuning import multiloop as M
from ...tuning.ddls import near_optimal
from . import hover, wavelet
from .closed_loop import step_metrics, step_run
from .experiment import EQ54, EQ55, DesignOptions, design_from_engine, experiments

GAMMA1 = 1.5
#: the gamma2 values of the extension (not in the text's Section 5)
GAMMA2S = (1.2, 1.0, 0.9)
#: designs within this fraction of the optimal J (near-optimal gain ranges)
NEAR_REL = 0.01
FLIP = np.array([1.0, -1.0])  # Eq. 53's plant -> the original column: loop 2 changes sign


def printed(variant: str) -> M.MultiLoopGains:
    if variant == "pi":
        return M.MultiLoopGains(EQ54["k_p"], EQ54["k_i"], method="Eq. 54 (printed)")
    return M.MultiLoopGains(EQ55["k_p"], EQ55["k_i"], EQ55["k_d"], tf=EQ55["lowpass"], method="Eq. 55 (printed)")


def to_original(g: M.MultiLoopGains) -> M.MultiLoopGains:
    """Gains for Eq. 53's sign-changed plant -> gains for Wood and Berry's column."""
    return M.MultiLoopGains(
        tuple(FLIP * g.kp), tuple(FLIP * g.ki), tuple(FLIP * g.kd), tf=g.tf, method=g.method, info=g.info
    )


def _gains_dict(g: M.MultiLoopGains, variant: str) -> dict:
    d: dict[str, Any] = {"k_p": list(g.kp), "k_i": list(g.ki)}
    if variant == "pid":
        d["k_d"] = list(g.kd)
        d["lowpass"] = g.tf
    return d


def _names(variant):
    return ["k_p", "k_i"] + (["k_d"] if variant == "pid" else [])


def _noisy_design(opt: DesignOptions, backend: str) -> dict:
    """:func:`design_from_engine`'s gains and evaluation (what a Dask task sends back), or the
    error of an infeasible or unbounded LP from this noise draw."""
    try:
        out = design_from_engine(opt, backend=backend)
    except ValueError as exc:
        return {"error": str(exc)}
    return {"gains": out["gains"], "evaluation": out["evaluation"]}


def seed_study(variant: str, seeds: int, backend: str, base: DesignOptions) -> dict:
    """Designs from noisy data, one per seed: gains, stability, max sigma."""
    from ...engine.distributed import map_runs

    rows = []
    # one design per seed: here one after the other, or Dask tasks under 'reproduce --scheduler'
    outs = map_runs(_noisy_design, [(replace(base, variant=variant, seed=s), backend) for s in range(seeds)])
    for s, out in enumerate(outs):
        if "error" in out:  # an infeasible or unbounded LP from this noise draw
            rows.append({"seed": s, "error": out["error"]})
            continue
        g = out["gains"]
        ev = out["evaluation"]
        rows.append(
            {"seed": s, **_gains_dict(g, variant), "stable": ev["stable"], "max_sigma_S_I": ev["max_sigma_S_I"]}
        )
    ok = [r for r in rows if "error" not in r]
    stats = {}
    for k in _names(variant):
        a = np.array([r[k] for r in ok]) if ok else np.zeros((0, 2))
        stats[k] = {
            "mean": a.mean(axis=0).tolist() if len(a) else None,
            "std": a.std(axis=0, ddof=1).tolist() if len(a) > 1 else None,
            "min": a.min(axis=0).tolist() if len(a) else None,
            "max": a.max(axis=0).tolist() if len(a) else None,
        }
    return {
        "seeds": seeds,
        "rows": rows,
        "stats": stats,
        "n_stable": sum(1 for r in ok if r["stable"]),
        "n_failed": len(rows) - len(ok),
    }


def gamma2_study(base: DesignOptions, backend: str) -> list[dict]:
    """The PI design with (18) too (noise-free data): Theorem 3 (gamma2 > 1, linear),
    Theorem 2 (gamma2 = 1, linear; gamma2 < 1, the cone by cvxpy/Clarabel)."""
    G = M.wood_berry_matrix(CH07_EQ53)
    rows = []
    for g2 in GAMMA2S:
        o = replace(base, variant="pi", noise_var=0.0, gamma2=g2)
        try:
            out = design_from_engine(o, backend=backend)
        except ValueError as exc:
            rows.append({"gamma2": g2, "error": str(exc)})
            continue
        g = out["gains"]
        ev = M.evaluate(G, g)
        rows.append(
            {
                "gamma2": g2,
                **_gains_dict(g, "pi"),
                "J": out["lp"]["J"],
                "solver": out["lp"]["solver"],
                "max_sigma_S_I": ev["max_sigma_S_I"],
                "max_sigma_T_I": ev["max_sigma_T_I"],
                "stable": ev["stable"],
            }
        )
    return rows


def noise_rate_study(base: DesignOptions, backend: str, seeds: int = 5) -> list[dict]:
    """How the noisy designs move with the sample period of the data (and of the noise:
    one reading per sample, the variance as printed), ``seeds`` seeds each."""
    from ...engine.distributed import map_runs

    rows = []
    points = [(dt, variant) for dt in (0.025, 0.05, 0.1) for variant in ("pi", "pid")]
    # every design: here one after the other, or Dask tasks under 'reproduce --scheduler'
    jobs = [(replace(base, variant=v, dt=dt, seed=s), backend) for dt, v in points for s in range(seeds)]
    outs = map_runs(_noisy_design, jobs)
    for i, (dt, variant) in enumerate(points):
        # an infeasible or unbounded LP from a noise draw: left out
        gs = [_gains_dict(o["gains"], variant) for o in outs[i * seeds : (i + 1) * seeds] if "error" not in o]
        row: dict[str, Any] = {"dt": dt, "variant": variant, "n": len(gs)}
        for k in _names(variant):
            a = np.array([g[k] for g in gs])
            row[k] = {"mean": a.mean(axis=0).tolist(), "std": a.std(axis=0, ddof=1).tolist()} if len(a) > 1 else None
        rows.append(row)
    return rows


def sweeps(base: DesignOptions, backend: str, quick: bool) -> list[dict]:
    """Noise-free designs under each reading of the unstated choices."""
    cases: list[tuple[str, Any]] = [("alpha", a) for a in (0.3, 0.5, 1.0)]
    if not quick:
        cases += [("T", T) for T in (100.0, 200.0, 300.0)]
    cases += [("method", m) for m in ("foh", "zoh", "bilinear")]
    if not quick:
        cases += [("n_filters", n) for n in (20, 80)]
        cases += [("w_hi", w) for w in (3.0,)]
    out = []
    for variant in ("pi", "pid"):
        for name, val in cases:
            o = replace(base, variant=variant, noise_var=0.0, **{name: val})
            try:
                g = design_from_engine(o, backend=backend)["gains"]
                out.append({"variant": variant, "option": name, "value": val, **_gains_dict(g, variant)})
            except ValueError as exc:
                out.append({"variant": variant, "option": name, "value": val, "error": str(exc)})
        if variant == "pid":
            o = replace(base, variant="pid", noise_var=0.0, k_a="plain")
            g = design_from_engine(o, backend=backend)["gains"]
            out.append({"variant": "pid", "option": "k_a", "value": "plain", **_gains_dict(g, "pid")})
    return out


def comparison(designs: dict, T: float, backend: str) -> list[dict]:
    """Every controller on the original column: exact-delay figures and step metrics."""
    G = M.wood_berry_matrix(WoodBerryParams())
    rows = []
    for name, g in designs.items():
        ev = M.evaluate(G, g)
        row = {"controller": name, "k_p": list(g.kp), "k_i": list(g.ki), "k_d": list(g.kd), "lowpass": g.tf, **ev}
        for out in ("xD", "xB"):
            res = step_run(WoodBerryParams(), g, out, T=T, backend=backend)
            met = step_metrics(res, out)
            row[f"step_{out}"] = met
        rows.append(row)
    return rows


# -- claims (docs/claims.md) -----------------------------------------------------------------
#: the reading the headline counts, named before anything runs: "noisy", as the chapter's data
#: were (Section 5: "measurement noises with zero mean values and variances 0.0001 are given at
#: the output y_1 and y_2"); the verdict on a printed gain is then judged on designs from noisy
#: data, with the tolerance the noise justifies (docs/claims.md, section 1). "noise-free" (the
#: same experiments without the noise) is the second reading, judged on the printed digits alone.
DEFAULT_READING = "noisy"
READINGS = ("noisy", "noise-free")
#: the noise band: a printed gain is one draw of the chapter's noise, so it is reproduced when it
#: lies within this many standard deviations (over our seeds) of our mean, plus its printed half unit
NOISE_BAND_SD = 2.0
#: Eqs. 54 and 55 as printed (strings: the printed digits set the tolerance)
EQ54_TEXT = {"k_p": ("0.279", "0.0698"), "k_i": ("0.0368", "0.00834")}
EQ55_TEXT = {"k_p": ("0.383", "0.118"), "k_i": ("0.0798", "0.0246"), "k_d": ("0.477", "0.247")}
#: Luyben's BLT tuning of the original column as Luyben (1986) prints it (the chapter never mentions it)
BLT_TEXT = {"k_c": ("0.375", "-0.075"), "tau_i": ("8.29", "23.6")}
#: the words with no margin in docs/claims.md, judged in their direction only
LARGER = "'larger than' gamma1 (a plain comparative, not in docs/claims.md): strictly above 1.5"


def _every_seed(ok: bool, quick: bool) -> str:
    """A claim 'for every seed' in the quick mode's few seeds: a failure is a counterexample,
    a pass needs the full run's seeds (``not run (--quick)``)."""
    return NOT_RUN_QUICK if ok and quick else verdict(ok)


QUICK_WHY = " [quick mode: judged on the full run's seeds only]"


def _gain_rows(res: dict) -> list[dict]:
    rows = []
    for variant, text, num in (("pi", EQ54_TEXT, "54"), ("pid", EQ55_TEXT, "55")):
        st = res["seeds"][variant]["stats"]
        n_ok = res["seeds"][variant]["seeds"] - res["seeds"][variant]["n_failed"]
        near = res["near_optimal"][variant]
        for k in _names(variant):
            for i in range(2):
                printed_text = text[k][i]
                src = float(printed_text)
                lo, hi = near[k][i]
                inside = lo <= src <= hi
                near_text = (
                    f"; the printed {printed_text} lies {'inside' if inside else 'outside'} our near-optimal range "
                    f"[{lo:.4g}, {hi:.4g}] (noise-free designs within {NEAR_REL:.0%} of the optimal J)"
                )
                base = {
                    "claim": f"Eq. {num} {k}[{i + 1}]",
                    "where": f"Sect. 5, Eq. {num}",
                    "source_value": printed_text,
                }
                # the default reading: the mean over the noise seeds, within the noise band
                mean = st[k]["mean"][i] if st[k]["mean"] else None
                sd = st[k]["std"][i] if st[k]["std"] else None
                if mean is None or sd is None:  # (a spread implies a mean)
                    rows.append(
                        claim_row(
                            **base,
                            reading="noisy",
                            ours=mean,
                            tolerance="noise band: needs at least 2 seeds",
                            verdict=NOT_TESTABLE,
                            why=f"{n_ok} design(s) from noisy data: no spread to judge the printed value against",
                            rel_error=None,
                        )
                    )
                else:
                    ok, tol = within_printed(mean, printed_text, NOISE_BAND_SD * sd)
                    rel = (mean - src) / src
                    rows.append(
                        claim_row(
                            **base,
                            reading="noisy",
                            ours=mean,
                            tolerance=(
                                f"+-{tol:.3g} ({NOISE_BAND_SD:g} sd of {n_ok} noise seeds = {NOISE_BAND_SD * sd:.3g}, "
                                f"+ {printed_tolerance(printed_text):g} printed digits)"
                            ),
                            # the band's spread needs the full run's seeds, in either direction
                            verdict=NOT_RUN_QUICK if res["quick"] else verdict(ok),
                            why=(
                                f"mean {mean:.4g} +- {sd:.2g} (sd) over {n_ok} seeds, {rel:+.1%} from {printed_text}: "
                                + (
                                    f"{abs(mean - src) / sd:.1f} sd, within the band"
                                    if ok
                                    else f"{abs(mean - src) / sd:.1f} sd away, outside the band"
                                )
                                + near_text
                                + (QUICK_WHY if res["quick"] else "")
                            ),
                            rel_error=rel,
                            sd=sd,
                            n_seeds=n_ok,
                        )
                    )
                # the second reading: the noise-free design, on the printed digits alone
                v = res["designs"][variant][k][i]
                ok, tol = within_printed(v, printed_text)
                rel = (v - src) / src
                rows.append(
                    claim_row(
                        **base,
                        reading="noise-free",
                        ours=v,
                        tolerance=f"+-{tol:g} (printed digits)",
                        verdict=verdict(ok),
                        why=f"{v:.4g} is {rel:+.1%} from {printed_text}" + near_text,
                        rel_error=rel,
                    )
                )
    return rows


def _figure_rows(res: dict) -> list[dict]:
    rows = []
    for variant, label in (("pi", "Fig. 10"), ("pid", "Fig. 13")):
        evp = res["evaluation"][f"{variant}_printed"]
        base = {
            "claim": f"{label}: max sigma(S_I) tends to become larger than gamma1 = 1.5 ((17) only necessary)",
            "where": f"Sect. 5, {label}",
            "source_value": "> 1.5",
            "tolerance": LARGER,
        }
        printed_text = f"; the printed gains give {evp['max_sigma_S_I']:.3g}"
        seeds = [r for r in res["seeds"][variant]["rows"] if "error" not in r]
        vals = [r["max_sigma_S_I"] for r in seeds if r["stable"] and math.isfinite(r["max_sigma_S_I"])]
        if vals:
            ok = min(vals) > GAMMA1 and len(vals) == len(seeds)
            rows.append(
                claim_row(
                    **base,
                    reading="noisy",
                    ours=min(vals),
                    verdict=_every_seed(ok, res["quick"]),
                    why=f"{min(vals):.3g} to {max(vals):.3g} over the {len(vals)} stable designs of {len(seeds)} from "
                    "noisy data" + printed_text + (QUICK_WHY if ok and res["quick"] else ""),
                )
            )
        else:
            rows.append(
                claim_row(
                    **base, reading="noisy", ours=None, verdict=NOT_TESTABLE, why="no stable design from noisy data"
                )
            )
        ev = res["evaluation"][variant]
        rows.append(
            claim_row(
                **base,
                reading="noise-free",
                ours=ev["max_sigma_S_I"],
                verdict=verdict(ev["stable"] and ev["max_sigma_S_I"] > GAMMA1),
                why=f"{ev['max_sigma_S_I']:.3g} for the noise-free design" + printed_text,
            )
        )
    return rows


def _step_rows(res: dict) -> list[dict]:
    rows = []
    zero = margin("zero_error").value
    for variant, label in (("pi", "Figs. 11-12"), ("pid", "Figs. 14-15")):
        base = {
            "claim": f"{label}: the step responses settle (stable, zero steady-state error)",
            "where": f"Sect. 5, {label}",
            "source_value": "stable, e(inf) = 0",
            "tolerance": margin_text("stable") + "; " + margin_text("zero_error"),
        }
        for reading, steps, stable, what in (
            (
                "noisy",
                res["steps"][f"{variant}_noisy0"],
                all(r["stable"] for r in res["seeds"][variant]["rows"] if "error" not in r),
                "the design from seed 0's noisy data (Figs. 8-9's records); every seed's design stable by the "
                "generalised Nyquist criterion",
            ),
            ("noise-free", res["steps"][variant], res["evaluation"][variant]["stable"], "the noise-free design"),
        ):
            worst = max(abs(m[f"final_error_{o}"]) for m in steps.values() for o in ("xD", "xB"))
            runs_ok = all(m["status"] == "ok" for m in steps.values())
            ok = runs_ok and stable and worst <= zero
            quick = res["quick"] and reading == "noisy"
            rows.append(
                claim_row(
                    **base,
                    reading=reading,
                    ours=f"worst |error| at t = {res['T_step']:g}: {worst:.1e}",
                    verdict=_every_seed(ok, quick),
                    why=f"{what}: runs {'ok' if runs_ok else 'diverged'}, "
                    f"{'stable' if stable else 'NOT stable'}, worst final error {worst:.1e} of a unit step"
                    + (QUICK_WHY if ok and quick else ""),
                )
            )
    return rows


def _noise_rows(res: dict) -> list[dict]:
    """Sect. 7: 'our method seems considerably robust against noises of the plant input output
    signals obtained in the closed-loop operation', read as: every design from noisy data is
    a stable loop ('stable'), none of the LPs fails."""
    rows = []
    for variant, label in (("pi", "PI (Eq. 54)"), ("pid", "PID + lowpass (Eq. 55)")):
        sd = res["seeds"][variant]
        n = sd["seeds"]
        st = sd["stats"]
        spread = ", ".join(
            f"{k}[{i + 1}] {st[k]['min'][i]:.3g} to {st[k]['max'][i]:.3g}"
            for k in _names(variant)
            for i in range(2)
            if st[k]["min"] is not None
        )
        base = {
            "claim": f"Sect. 7: the method is considerably robust against the noise of the closed-loop data, {label}",
            "where": "Sect. 7 (conclusion)",
            "source_value": "robust against noise",
            "tolerance": margin_text("stable") + " (every design from noisy data; no failed design)",
        }
        ok = sd["n_failed"] == 0 and sd["n_stable"] == n and n > 0
        rows.append(
            claim_row(
                **base,
                reading="noisy",
                ours=f"{sd['n_stable']} of {n} stable, {sd['n_failed']} failed",
                verdict=_every_seed(ok, res["quick"]),
                why=f"{sd['n_stable']} of {n} noisy designs stable, {sd['n_failed']} LPs failed; the gains range over "
                f"{spread}" + (QUICK_WHY if ok and res["quick"] else ""),
            )
        )
        rows.append(
            claim_row(
                **base,
                reading="noise-free",
                ours=None,
                verdict=NOT_TESTABLE,
                why="the noise-free reading has no noise to be robust against",
            )
        )
    return rows


def _blt_rows(res: dict) -> list[dict]:
    """looplab's addition: Luyben's BLT on the original column (the chapter never mentions it),
    against Luyben's printed values; it does not depend on the chapter's data, so it is listed
    under the default reading only."""
    rows = []
    b = res["blt"]
    for k in ("k_c", "tau_i"):
        for i in range(2):
            printed_text = BLT_TEXT[k][i]
            ok, tol = within_printed(b[k][i], printed_text)
            rows.append(
                claim_row(
                    f"BLT (Luyben 1986) {k}[{i + 1}]",
                    where="Luyben (1986), not in the chapter",
                    origin="looplab",
                    reading=DEFAULT_READING,
                    source_value=printed_text,
                    ours=b[k][i],
                    tolerance=f"+-{tol:g} (printed digits)",
                    verdict=verdict(ok),
                    why=f"{b[k][i]:.5g} {'rounds' if ok else 'does not round'} to {printed_text} (the same in "
                    "either reading: BLT does not use the chapter's data)",
                    rel_error=(b[k][i] - float(printed_text)) / float(printed_text),
                )
            )
    return rows


def claims(res: dict) -> list[dict]:
    """The claims table (docs/claims.md): each of the chapter's claims under both readings
    (:data:`READINGS`; the headline counts :data:`DEFAULT_READING`), then looplab's BLT rows."""
    rows = _gain_rows(res) + _figure_rows(res) + _step_rows(res) + _noise_rows(res) + _blt_rows(res)
    # Sect. 4.2 (Figs. 4-5: the filters against db10) and Section 6 (the hovering experiment)
    if "wavelet" in res:
        rows += wavelet.claims_rows(res["wavelet"], READINGS, DEFAULT_READING)
    if "hover" in res:
        rows += hover.claims_rows(res["hover"], DEFAULT_READING)
    order = {r: i for i, r in enumerate(READINGS)}
    return sorted(rows, key=lambda r: (r["origin"] != "source", order.get(r["reading"], 9)))


def run_all(quick: bool = False, seeds: int = 20, backend: str = "python") -> dict:
    t0 = time.perf_counter()
    base = DesignOptions()
    res: dict = {"quick": quick, "backend": backend, "options": base.__dict__.copy()}
    noisy = experiments(base, backend)
    res["records"] = noisy
    designs = {}
    evaluation = {}
    G53 = M.wood_berry_matrix(CH07_EQ53)
    gains = {}
    near = {}
    for variant in ("pi", "pid"):
        out = design_from_engine(replace(base, variant=variant, noise_var=0.0), backend=backend)
        near[variant] = near_optimal(out["result"], NEAR_REL)
        gains[variant] = out["gains"]
        designs[variant] = _gains_dict(out["gains"], variant)
        designs[f"{variant}_lp"] = out["lp"]
        evaluation[variant] = out["evaluation"]
        evaluation[f"{variant}_printed"] = M.evaluate(G53, printed(variant))
        noisy0 = design_from_engine(replace(base, variant=variant, seed=0), backend=backend)
        gains[f"{variant}_noisy0"] = noisy0["gains"]
        designs[f"{variant}_noisy_seed0"] = _gains_dict(noisy0["gains"], variant)
        evaluation[f"{variant}_noisy_seed0"] = noisy0["evaluation"]
    res["designs"] = designs
    res["evaluation"] = evaluation
    res["near_optimal"] = near
    res["gamma2"] = gamma2_study(base, backend)
    res["noise_rate"] = [] if quick else noise_rate_study(base, backend)
    res["gains"] = gains
    res["seeds"] = {v: seed_study(v, seeds, backend, base) for v in ("pi", "pid")}
    res["sweeps"] = sweeps(base, backend, quick)
    T_step = 100.0 if quick else 200.0
    res["T_step"] = T_step
    Gwb = M.wood_berry_matrix(WoodBerryParams())
    blt = M.blt(Gwb)
    res["blt"] = {"k_c": list(blt.kc), "tau_i": list(blt.tau_i), "F": blt.info["F"], "Lcm_db": blt.info["Lcm_db"]}
    res["rga"] = M.rga(Gwb.dc()).tolist()
    ctrls = {
        "BLT (Luyben)": blt,
        "ZN per loop": M.zn_per_loop(Gwb),
        "SIMC per loop": M.simc_per_loop(Gwb),
        "DDLS PI (ours)": to_original(gains["pi"]),
        "DDLS PI (Eq. 54)": to_original(printed("pi")),
        "DDLS PID+LP (ours)": to_original(gains["pid"]),
        "DDLS PID+LP (Eq. 55)": to_original(printed("pid")),
    }
    res["comparison"] = comparison(ctrls, T_step, backend)
    res["steps"] = {
        v: {o: next(r for r in res["comparison"] if r["controller"] == name)[f"step_{o}"] for o in ("xD", "xB")}
        for v, name in (("pi", "DDLS PI (ours)"), ("pid", "DDLS PID+LP (ours)"))
    }
    # the noisy reading's step responses: the design from seed 0's noisy data (Figs. 8-9)
    for v in ("pi", "pid"):
        g = to_original(gains[f"{v}_noisy0"])
        res["steps"][f"{v}_noisy0"] = {
            o: step_metrics(step_run(WoodBerryParams(), g, o, T=T_step, backend=backend), o) for o in ("xD", "xB")
        }
    res["controllers"] = ctrls
    # Sect. 4.2's filters against db10 (PyWavelets), and Section 6 on the hovering stand-in
    res["wavelet"] = wavelet.alpha_scan()
    res["hover"] = hover.study(quick=quick, backend=backend)
    res["claims"] = claims(res)
    res["default_reading"] = DEFAULT_READING
    res["claims_score"] = score(res["claims"], DEFAULT_READING)
    res["readings"] = readings_summary(res["claims"], DEFAULT_READING)
    res["timing_s"] = time.perf_counter() - t0
    return res


def payload(res: dict) -> dict:
    """The ``--json`` output (keys as issue 12 asks)."""
    d = res["designs"]
    return {
        "pi": {"k_p": d["pi"]["k_p"], "k_i": d["pi"]["k_i"]},
        "pid": {"k_p": d["pid"]["k_p"], "k_i": d["pid"]["k_i"], "k_d": d["pid"]["k_d"], "lowpass": d["pid"]["lowpass"]},
        "blt": {"k_c": res["blt"]["k_c"], "tau_i": res["blt"]["tau_i"], "F": res["blt"]["F"]},
        "printed": {"pi": EQ54, "pid": EQ55, "blt": BLT_PI},
        "noisy": {
            v: {"seeds": res["seeds"][v]["seeds"], "n_stable": res["seeds"][v]["n_stable"], **res["seeds"][v]["stats"]}
            for v in ("pi", "pid")
        },
        "evaluation": res["evaluation"],
        "comparison": [{k: v for k, v in r.items()} for r in res["comparison"]],
        "sweeps": res["sweeps"],
        "near_optimal": res["near_optimal"],
        "gamma2": res["gamma2"],
        "noise_rate": res["noise_rate"],
        "default_reading": res["default_reading"],
        "claims": res["claims"],
        "claims_score": res["claims_score"],
        "readings": res["readings"],
        "options": res["options"],
        "wavelet": res["wavelet"],
        "hover": {k: v for k, v in res["hover"].items() if k != "steps"},
        "quick": res["quick"],
        "timing_s": res["timing_s"],
    }


def fmt(v, spec=".4g") -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return "-" if not math.isfinite(v) else format(v, spec)
    return str(v)
