"""Reproduction of book chapter 6 (Blachuta & Grygiel): Table 2, the curves over h and
noise type, the qualitative claims, and a Monte Carlo check in looplab's engine.

Entry point: :func:`reproduce` (``looplab reproduce ch06``).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from ...plants.ch06.model import build_system
from ...report.claims import REPRODUCED, score
from . import figures
from . import open_loop as OL
from .cases import TABLE2_H, TABLE2_PARAMS, evaluate, lqg_for, sampled, table2
from .claims import DEFAULT_READING, check_claims, open_loop_claims, table2_claims
from .report import write_report
from .robustness import loop_frequency_response, lqg_tf, modulus_margin, pid_tf, sampled_path
from .simulation import MCSettings, lqg_case, lqg_controller, monte_carlo_many, pid_case, pid_controller, realisation
from .sweeps import H_GRID, sweep

#: ``--quick``: the curves at two sampling periods (Table 2's h = 0.2, and h = 1 for the claims about
#: longer periods) instead of twelve, and the Monte Carlo check with 1 seed x 100 s, 10 inner steps per
#: period, instead of 4 seeds x 2000 s, 40 inner steps, on the interpreted backend (the same bits as
#: numba; compiling the batch kernels alone takes longer than the whole quick run). Table 2, the
#: definition check and the margins are not shortened.
QUICK_H_GRID = (0.2, 1.0)
QUICK_MC = MCSettings(duration=100.0, warmup=10.0, substeps=10, seeds=(1,), backend="python")
#: the open-loop Monte Carlo check of Sect. 4.1 (wide-band noise, std{n} = 1, each filter at these
#: periods): independent paths x samples per path; the quick mode runs fewer
OPEN_LOOP_MC_H = (0.2, 1.0)
OPEN_LOOP_MC = {"paths": 400, "samples": 200}
QUICK_OPEN_LOOP_MC = {"paths": 150, "samples": 100}
#: a Monte Carlo estimate agrees with the exact variance within this many standard errors (as the
#: closed-loop check)
OPEN_LOOP_MC_Z = 4.0


def mode_settings(quick: bool = False, seeds: int | None = None, backend: str = "numba") -> dict:
    """The sweep grid and Monte Carlo settings of the full or the quick mode.

    Parameters
    ----------
    quick : bool
        ``--quick``: :data:`QUICK_H_GRID` and :data:`QUICK_MC`; otherwise :data:`~.sweeps.H_GRID`
        and ``MCSettings()``.
    seeds : int or None
        ``--seeds``: the Monte Carlo runs seeds 1..seeds (None: the mode's own).
    backend : str

    Returns
    -------
    dict
        ``{"h_grid", "mc", "quick", "shortened"}``; ``shortened`` says what the quick mode
        shortens (None in the full mode).
    """
    if seeds is not None and not (isinstance(seeds, int) and seeds >= 1):
        raise ValueError(f"seeds={seeds!r}: must be a whole number >= 1")
    h_grid, mc = (QUICK_H_GRID, QUICK_MC) if quick else (H_GRID, MCSettings(backend=backend))
    if seeds:
        mc = replace(mc, seeds=tuple(range(1, seeds + 1)))
    shortened = None
    if quick:
        shortened = (
            f"quick mode (`--quick`): the curves over h at {len(h_grid)} sampling periods "
            f"({', '.join(f'{h:g}' for h in h_grid)} s) instead of {len(H_GRID)}, so the claims 'at every h' "
            f"are tested at these periods only; the Monte Carlo check with {len(mc.seeds)} seed(s) x "
            f"{mc.duration:g} s and {mc.substeps} inner steps per period instead of {len(MCSettings().seeds)} x "
            f"{MCSettings().duration:g} s and {MCSettings().substeps}, on the interpreted backend (the same bits as "
            "numba, without the compile wait), which also draws the realisation figures; the open-loop Monte Carlo check "
            f"with {QUICK_OPEN_LOOP_MC['paths']} paths x {QUICK_OPEN_LOOP_MC['samples']} samples instead of "
            f"{OPEN_LOOP_MC['paths']} x {OPEN_LOOP_MC['samples']}. Table 2, the open-loop curves of Sect. 4.1 (Figs. 4-5), "
            "the definition check and the modulus margins are exact computations and are not shortened."
        )
    return {"h_grid": h_grid, "mc": mc, "quick": bool(quick), "shortened": shortened}


def robustness(rows: list[dict]) -> tuple[dict, dict]:
    """Modulus margins and Nyquist curves of the Table-2 loops (h = 0.2, std{n} = 1)."""
    mm: dict[str, dict[str, float]] = {"rule": {}, "optimal": {}, "lqg": {}}
    curves = {}
    for r in rows:
        f = r["filter"]
        sys = build_system(TABLE2_PARAMS, f, TABLE2_H)
        sp = sampled(sys)
        G = sampled_path(sp.F, sp.g, sp.d, TABLE2_H)
        for half in ("rule", "optimal"):
            L = pid_tf(r[half], TABLE2_H) * G
            mm[half][f] = modulus_margin(L, TABLE2_H)
            if half == "optimal":
                curves[f"optimal PID, {f}"] = loop_frequency_response(L, TABLE2_H)[1]
        L = -lqg_tf(lqg_for(sys)) * G
        mm["lqg"][f] = modulus_margin(L, TABLE2_H)
        curves[f"MV LQG, {f}"] = loop_frequency_response(L, TABLE2_H)[1]
    return mm, curves


def monte_carlo_checks(rows: list[dict], mc: MCSettings) -> list[dict]:
    """The Table-2 loops (QDR, optimal PID, LQG for each filter) on the general engine,
    every seed of every loop in one compiled batch."""
    cases = []
    for r in rows:
        sys = build_system(TABLE2_PARAMS, r["filter"], TABLE2_H)
        for half in ("rule", "optimal"):
            cases.append(pid_case(sys, r[half], f"{half} PID, {r['filter']}"))
        cases.append(lqg_case(sys, lqg_for(sys), f"MV LQG, {r['filter']}"))
    return monte_carlo_many(cases, mc)


def open_loop_monte_carlo(ol, quick: bool = False) -> list[dict]:
    """Sect. 4.1's exact variances against a Monte Carlo run of the continuous system
    (:func:`.open_loop.monte_carlo`), wide-band noise at std{n} = 1, each filter at
    :data:`OPEN_LOOP_MC_H`: agreement within :data:`OPEN_LOOP_MC_Z` standard errors."""
    from ...engine.distributed import map_runs

    n = QUICK_OPEN_LOOP_MC if quick else OPEN_LOOP_MC
    p = replace(TABLE2_PARAMS, noise="wide", sigma_n=OL.HIGH_NOISE)
    out = []
    points = [(h, f) for h in OPEN_LOOP_MC_H for f in OL.ANALOG]
    # here one after the other, or a Dask task each under 'reproduce --scheduler'
    jobs = [(p, f, h, n["paths"], n["samples"], 10, int(round(100 * h))) for h, f in points]  # 10: its default substeps
    mcs = map_runs(OL.monte_carlo, jobs)
    for (h, f), mc in zip(points, mcs, strict=True):
        ex = OL.point(p, f, h)
        for q, key in (("std(Delta d*)", "raw"), ("std(Delta d), DT Kalman", "dtk")):
            if f"var_{key}" not in mc:
                continue
            exact = ex[f"std_{key}"] ** 2
            z = (mc[f"var_{key}"] - exact) / mc[f"se_{key}"]
            out.append(
                {
                    "h": h,
                    "filter": f,
                    "quantity": q,
                    "var_exact": exact,
                    "var_mc": mc[f"var_{key}"],
                    "std_error": mc[f"se_{key}"],
                    "z": z,
                    "ok": abs(z) <= OPEN_LOOP_MC_Z,
                    "paths": mc["paths"],
                    "samples": mc["samples"],
                    "substeps": mc["substeps"],
                }
            )
    return out


def definition_check() -> dict:
    """Which std{y} reproduces Table 2: the optimum of the sampled var{y_i} (Eq. 22) or
    of the period-averaged continuous var y(t), without a filter."""
    s = evaluate(TABLE2_PARAMS, "none", TABLE2_H, "sampled")["optimal"]
    c = evaluate(TABLE2_PARAMS, "none", TABLE2_H, "continuous")["optimal"]
    printed = dict(zip(("k_P", "T_I", "T_D"), (0.9383, 0.9647, 0.2199), strict=True))
    dev = lambda o: max(abs(o[k] - v) / v for k, v in printed.items())  # noqa: E731
    return {
        "printed": printed,
        "sampled": s,
        "continuous": c,
        "max_rel_dev_sampled": dev(s),
        "max_rel_dev_continuous": dev(c),
        "reproduces": "sampled" if dev(s) < dev(c) else "continuous",
    }


def reproduce(
    out_dir,
    h_grid=H_GRID,
    settings=None,
    mc: MCSettings | None = MCSettings(),
    workers: int = 2,
    figures_on: bool = True,
    mode: str | None = None,
) -> dict:
    """Run the whole chapter-6 reproduction and write ``report.md``, PNGs and CSVs to ``out_dir``.

    Parameters
    ----------
    out_dir : path
    h_grid : sequence of float
        Sampling periods of the curves, s (Table 2 is always at h = 0.2).
    settings : sequence of str or None
        Noise settings of the curves (default all of :data:`~.sweeps.SETTINGS`).
    mc : MCSettings or None
        Monte Carlo run lengths; None skips the check.
    workers : int
        Processes for the sweep.
    mode : str or None
        A sentence for the report saying what a shortened run shortens (``mode_settings(quick=True)``);
        None: the full study.

    Returns
    -------
    dict
        ``{"table2": [...], "claims": [...], "claims_score": {...}, "monte_carlo": [...], ...}``; the
        claims are the rows of :mod:`.claims` (Table 2's printed cells, Sect. 4.1's sentences on the
        open-loop Figs. 4-5 with looplab's comparisons on them, then Sect. 4.2's sentences),
        scored by :func:`looplab.report.claims.score` over :data:`.claims.DEFAULT_READING`.
    """
    t0 = time.time()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"workers={workers!r}: must be a whole number >= 1")
    h_grid = tuple(float(h) for h in h_grid)
    if not any(math.isclose(h, TABLE2_H) for h in h_grid):
        h_grid = tuple(sorted((*h_grid, TABLE2_H)))
    rows = table2()
    df = sweep(settings, h_grid, workers)
    mm, curves = robustness(rows)
    t2 = table2_claims(rows)
    # a shortened grid of periods (the quick mode) cannot show a claim 'at every h'
    complete = all(any(math.isclose(h, g) for g in h_grid) for h in H_GRID)
    s42 = check_claims(df, mm, TABLE2_H, complete=complete)
    # Sect. 4.1 (Figs. 4-5): exact open-loop variances on their own grid of periods (never shortened)
    ol = OL.sweep()
    s41 = open_loop_claims(ol, OL.SMALL_NOISE, OL.HIGH_NOISE)
    ol_mc = open_loop_monte_carlo(ol, quick=bool(mode))
    claims = t2 + s41 + s42
    dcheck = definition_check()
    mcs = monte_carlo_checks(rows, mc) if mc is not None else []
    files = []
    df.to_csv(out / "sweep.csv", index=False)
    files.append("sweep.csv")
    ol.to_csv(out / "open_loop.csv", index=False)
    files.append("open_loop.csv")
    if figures_on:
        for noise, (fig_no, what) in {"wide": ("4", "wide-band"), "narrow": ("5", "narrow-band")}.items():
            name = f"fig{fig_no}_open_loop_{noise}"
            figures.open_loop(
                ol,
                noise,
                f"Fig. {fig_no}: {what} noise filtering, open loop (exact sampled variances)",
                out / f"{name}.png",
            )
            ol[ol.noise == noise].to_csv(out / f"{name}.csv", index=False)
            files += [f"{name}.png", f"{name}.csv"]
        titles = {
            "wide": "wide-band noise, std{n} = 1 (Fig. 10)",
            "mixed": "mixed noise, std{n} = 1 (Fig. 11)",
            "narrow": "narrow-band noise, std{n} = 1 (Fig. 12)",
            "negligible": "std{n} = 0.01 (Fig. 9)",
            "noiseless": "no noise (Fig. 6)",
        }
        for s in sorted(set(df.setting)):
            name = f"fig_h_{s}.png"
            figures.vs_h(df, s, titles.get(s, s), out / name)
            df[df.setting == s].to_csv(out / f"fig_h_{s}.csv", index=False)
            files += [name, f"fig_h_{s}.csv"]
        if {"noiseless", "wide"} <= set(df.setting):
            figures.plane(df, TABLE2_H, out / "fig7_plane.png")
            df[np.isclose(df.h, TABLE2_H) & df.setting.isin(["noiseless", "wide"])].to_csv(
                out / "fig7_plane.csv", index=False
            )
            files += ["fig7_plane.png", "fig7_plane.csv"]
        figures.nyquist(curves, out / "fig8_nyquist.png")
        w, _ = loop_frequency_response(pid_tf(rows[0]["optimal"], TABLE2_H), TABLE2_H)
        nyq = pd.DataFrame(
            {
                "omega": w,
                **{f"{k} re": v.real for k, v in curves.items()},
                **{f"{k} im": v.imag for k, v in curves.items()},
            }
        )
        nyq.to_csv(out / "fig8_nyquist.csv", index=False)
        files += ["fig8_nyquist.png", "fig8_nyquist.csv"]
        backend = mc.backend if mc is not None else "numba"
        for noise in ("wide", "narrow"):
            p = replace(TABLE2_PARAMS, noise=noise)
            sys = build_system(p, "none", TABLE2_H)
            opt = evaluate(p, "none", TABLE2_H)["optimal"]
            tr = {
                "optimal PID, no filter": realisation(
                    sys, pid_controller(opt["k_P"], opt["T_I"], opt["T_D"], TABLE2_H), 60.0, backend=backend
                ),
                "MV LQG, no filter": realisation(sys, lqg_controller(lqg_for(sys)), 60.0, backend=backend),
            }
            name = f"fig13_{noise}_realisation"
            figures.realisations(tr, out / f"{name}.png")
            pd.DataFrame(
                {
                    "t": tr["MV LQG, no filter"][0],
                    **{f"{k} {s}": v[i] for k, v in tr.items() for i, s in ((1, "y"), (2, "u"))},
                }
            ).to_csv(out / f"{name}.csv", index=False)
            files += [f"{name}.png", f"{name}.csv"]
    result = {
        "study": "ch06",
        "source": "Blachuta & Grygiel, Sampled-Data PID Control and Anti-aliasing Filters (book ch. 6)",
        "table2": [
            {
                "filter": r["filter"],
                "rule": {k: r["rule"][k] for k in ("k_P", "T_I", "T_D", "std_y")},
                "optimal": {k: r["optimal"][k] for k in ("k_P", "T_I", "T_D", "std_y")},
                "printed": r["printed"],
                "std_u": {"rule": r["rule"]["std_u"], "optimal": r["optimal"]["std_u"]},
                "std_y_cont": {"rule": r["rule"]["std_y_cont"], "optimal": r["optimal"]["std_y_cont"]},
                "at_printed_settings": {k: v["std_y"] for k, v in r["at_printed_settings"].items()},
                "lqg": r["lqg"],
            }
            for r in rows
        ],
        "table2_ok": all(c["verdict"] == REPRODUCED for c in t2),
        "definition_check": dcheck,
        "default_reading": DEFAULT_READING,
        "claims": claims,
        "claims_score": score(claims, DEFAULT_READING),
        "table2_score": score(t2, DEFAULT_READING),
        "sect41_score": score(s41, DEFAULT_READING),
        "sect42_score": score(s42, DEFAULT_READING),
        "open_loop": {
            "h_grid": list(OL.H_OPEN),
            "sigmas": list(OL.SIGMAS),
            "noises": list(OL.FIGURE_NOISE),
            "curves": ol.to_dict("records"),
            "monte_carlo": ol_mc,
            "monte_carlo_ok": all(m["ok"] for m in ol_mc),
        },
        "robustness": mm,
        "monte_carlo": mcs,
        "monte_carlo_ok": all(m["ok"] for m in mcs) if mcs else None,
        "h_grid": list(h_grid),
        "settings": sorted(set(df.setting)),
        "files": files,
        "mode": "quick" if mode else "full",
        "mode_note": mode,
        "seconds": None,
    }
    result["seconds"] = round(time.time() - t0, 1)
    write_report(result, out)
    files.append("report.md")
    (out / "result.json").write_text(json.dumps(result, indent=2, default=float))
    files.append("result.json")
    return result


def cli_run(
    out_dir="results/ch06", backend: str = "numba", quick: bool = False, seeds: int | None = None
) -> tuple[dict, str]:
    """``looplab reproduce ch06 [--quick] [--seeds N]``: run :func:`reproduce`; returns ``(payload, text)``.

    ``quick`` shortens the sweep and the Monte Carlo check (:func:`mode_settings`); the full mode
    runs :func:`reproduce`'s defaults.
    """
    from ...engine.mimo import BACKENDS

    if backend not in BACKENDS:
        raise ValueError(f"backend={backend!r}: allowed {', '.join(BACKENDS)}")
    ms = mode_settings(quick, seeds, backend)
    try:
        Path(out_dir).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"out={str(out_dir)!r}: cannot create the folder ({exc.strerror})") from None
    res = reproduce(out_dir, h_grid=ms["h_grid"], mc=ms["mc"], mode=ms["shortened"])
    sc, t2, s41, s42 = res["claims_score"], res["table2_score"], res["sect41_score"], res["sect42_score"]
    failed = [c for c in res["claims"] if c["verdict"] != REPRODUCED]
    lines = [
        *(["QUICK MODE: " + ms["shortened"].split(": ", 1)[1]] if quick else []),
        f"report: {Path(out_dir) / 'report.md'} (figures and CSV beside it)",
        f"claims (docs/claims.md): {sc['text']}: Table 2's printed cells {t2['matched']}/{t2['total']}, "
        f"Sect. 4.1's sentences {s41['matched']}/{s41['total']}, Sect. 4.2's sentences {s42['matched']}/{s42['total']}"
        f"; looplab's additions {sc['additions']['matched']}/{sc['additions']['total']}",
        *(f"  not reproduced: {c['claim']} ({c['why']})" for c in failed),
        f"Monte Carlo in the engine: {'agrees' if res['monte_carlo_ok'] else 'DISAGREES'} with the exact variances "
        f"({len(res['monte_carlo'])} loops); open loop (Sect. 4.1): "
        f"{'agrees' if res['open_loop']['monte_carlo_ok'] else 'DISAGREES'} ({len(res['open_loop']['monte_carlo'])} variances)",
        f"wall time {res['seconds']} s",
    ]
    return res, "\n".join(lines)
