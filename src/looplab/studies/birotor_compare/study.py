"""``looplab reproduce birotor-compare``: run the comparison and write report.md,
report.html, table.csv and the figures."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

from ...core.jsonable import to_jsonable
from ...plants.birotor.setup import BirotorScenario
from ...report.claims import REPRODUCED, claim_row, margin_text, printed_tolerance, score, verdict
from ...report.document import Document, to_html, to_markdown
from . import compare as K
from . import contenders as C

QUICK_SEEDS, QUICK_TAU_SEEDS, QUICK_REC_SEEDS = 4, 2, 2
FULL_TAU_SEEDS, FULL_REC_SEEDS, TUNE_SEEDS, TUNE_MAXFEV = 10, 10, 16, 80

#: the reading the headline counts, stated before any run (docs/claims.md, section 4)
DEFAULT_READING = "default"
DEFAULT_READING_REASON = (
    "every run with the paper's sensor noise (sigma = 0.5053 deg), as its Fig. 16; S15's 'less aggressive' read "
    "literally, as no gain above Table 3's (the other reading, any set of the grid, is a row of its own)"
)
#: S15's second reading of "less aggressive"
S15_ANY_GAINS = "default; S15 any gains of the grid"
#: the paper's controller, whose row of C1 is the paper's claim; the rest are looplab's additions
PAPER_CTC = "CTC (paper, Lambda 2.25)"


def claim_rows(mc: dict, conts, gentle: dict, base: BirotorScenario, backend: str) -> list[dict]:
    """The claims table by the rule of docs/claims.md (``report.claims.claim_row``).

    C1, "the CTC is unaffected by the static set +-25 %" (Fig. 16): the paper's claim for
    the paper's CTC (origin ``source``); the same question for the tuned CTC, the RFPT block,
    the sliding mode and the noise-free runs is looplab's (origin ``looplab``: the paper gives
    no RFPT or sliding-mode results, it names them as future work and as the alternative).
    S15, "a less aggressive PID-FF removes the peaks but settles in 7-8 s": the paper's claim,
    on looplab's grid of Table 3's K_P and K_I (the paper gives no gains), under both readings
    of "less aggressive"."""
    unaffected = margin_text("unaffected") + "; no run diverged"
    rows = []
    c1 = [K.static_claim(mc, c.label) for c in conts if c.label.startswith(("CTC", "SMC"))]
    c1 += K.static_noise_free(base, backend)
    for r in c1:
        paper = r["controller"] == PAPER_CTC
        rows.append(
            claim_row(
                "CTC unaffected by the static set +-25 %"
                if paper
                else f"{r['controller']}: unaffected by the static set +-25 %",
                where="Varga et al. 2021, Sec. 4, Fig. 16" if paper else "looplab's addition",
                origin="source" if paper else "looplab",
                reading=DEFAULT_READING,
                source_value="unaffected by all types of investigated model alternations" if paper else "n/a",
                ours=r["measured"],
                tolerance=unaffected,
                verdict=verdict(r["matched"]),
                why="" if r["matched"] else "the change of mean Eq. 24 exceeds the margin",
                id="C1",
                controller=r["controller"],
            )
        )
    lo, hi = K.s15_range()
    tol = (
        f"+-{printed_tolerance(K.S15_PRINTED_S[0]):g} s (printed digits): {lo:g}-{hi:g} s; the peaks removed: largest "
        f"overshoot at most {100 * C.PEAKS_ELIMINATED:g} % of the step (the margin of 'removes the error', "
        "MARGINS['zero_error'])"
    )
    for which, reading in (("chosen_less", DEFAULT_READING), ("chosen", S15_ANY_GAINS)):
        r = K.s15_claim(gentle, base, which)
        ok = r["matched"]
        why = ""
        if not ok:
            why = (
                "no set of the grid removes the peaks"
                if gentle[which] is None
                else f"mean settling {r['mean_2pct_s']:.2f} s, outside {lo:g}-{hi:g} s"
            )
        rows.append(
            claim_row(
                "A less aggressive PID-FF removes the peaks, but settles in 7-8 s",
                where="Varga et al. 2021, Sec. 4 (Fig. 15 discussion)",
                origin="source",
                reading=reading,
                source_value="7-8 s",
                ours=r["measured"],
                tolerance=tol,
                verdict=verdict(ok),
                why=why,
                id="S15",
                controller=r["controller"],
            )
        )
    return rows


def run_study(out, seeds: int = 40, quick: bool = False, backend: str = "numba", say=None) -> dict:
    """Everything of the comparison; returns the JSON-able payload (and writes the files)."""
    t0 = time.perf_counter()
    say = say or (lambda msg: None)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    base = BirotorScenario()
    n = QUICK_SEEDS if quick else int(seeds)
    tuned: dict[str, Any]  # mixed values: the tuned parameters, the reports, a source line
    if quick:
        tuned = {"tuned": C.PRESETS, "reports": None, "source": "presets (C.PRESETS; --quick does not tune)"}
    else:
        say(f"tuning every controller's own parameters ({TUNE_SEEDS} seeds, at most {TUNE_MAXFEV} evaluations)")
        tuned = C.tune_all(base, range(TUNE_SEEDS), backend=backend, maxfev=TUNE_MAXFEV)
        tuned["source"] = f"tuned in this run ({TUNE_SEEDS} seeds)"
    say("the less aggressive PID-FF (grid, noise free)")
    gentle = C.gentle_pid(base, backend=backend)
    g = gentle["chosen_less"] or gentle["chosen"]
    g_label = "PID-FF (less aggressive)" if gentle["chosen_less"] else "PID-FF (no peaks, K_P raised)"
    conts = C.paper_contenders() + C.tuned_contenders(tuned["tuned"])
    if g is not None:
        from dataclasses import replace

        from ...plants.birotor.pid_ff import TABLE3

        pid = replace(TABLE3, kp=g["kp"], ki=g["ki"], source="less aggressive, no overshoot peaks")
        conts.append(C.Contender(g_label, "grid of K_P, K_I scalings, no overshoot peaks", "pid-ff", pid=pid))
    case_list = K.cases(base)
    say(f"Monte Carlo: {len(conts)} controllers x {len(case_list)} cases x {n} seeds")
    mc = K.monte_carlo(conts, case_list, range(n), backend)
    say("recovery after the Fig. 12 disturbances")
    rec = K.recoveries(conts, base, range(QUICK_REC_SEEDS if quick else FULL_REC_SEEDS), backend)
    say("stability boundary in tau")
    taus = K.tau_boundary(conts, base, range(QUICK_TAU_SEEDS if quick else FULL_TAU_SEEDS), backend)
    pick = K.recommend(mc)
    claims = claim_rows(mc, conts, gentle, base, backend)
    payload = {
        "study": "birotor-compare",
        "seeds": n,
        "quick": quick,
        "backend": backend,
        "contenders": [{"label": c.label, "origin": c.origin, "params": c.params()} for c in conts],
        "tuning": {"source": tuned["source"], "tuned": tuned["tuned"], "reports": tuned["reports"]},
        "gentle_pid": {
            "overshoot_max": gentle["overshoot_max"],
            "grid": [{k: v for k, v in r.items() if k != "run"} for r in gentle["grid"]],
        },
        "cases": [name for name, _ in case_list],
        "monte_carlo": mc,
        "recovery": rec,
        "tau_boundary": taus,
        "recommendation": pick,
        "claims": claims,
        "default_reading": DEFAULT_READING,
        "default_reading_reason": DEFAULT_READING_REASON,
        "claims_score": score(claims, DEFAULT_READING),
    }
    paths = write(payload, out)
    payload.update(paths)
    payload["wall_s"] = time.perf_counter() - t0
    (out / "results.json").write_text(json.dumps(to_jsonable(payload), indent=1))
    return payload


CLAIM_HEADER = ["id", "claim", "where", "paper", "ours", "tolerance", "reading", "verdict", "why"]


def _claim_cells(r: dict) -> list:
    v = r["verdict"]
    return [
        r["id"],
        r["claim"],
        r["where"],
        r["source_value"],
        r["ours"],
        r["tolerance"],
        r["reading"],
        f"**{v}**" if v == REPRODUCED else v,
        r["why"],
    ]


def _cell(st) -> str:
    if st["mean"] is None:
        return f"all {st['n']} diverged"
    txt = f"{st['mean']:.1f} ± {st['std']:.1f}"
    if st["n_diverged"]:
        txt += f" ({st['n_diverged']}/{st['n']} div.)"
    return txt


def _g(x, spec=".3g") -> str:
    if x is None:
        return "-"
    if isinstance(x, float) and math.isinf(x):
        return "not recovered"
    return format(x, spec)


def write(p: dict, out: Path) -> dict:
    """report.md, report.html, table.csv, figures."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    mc, conts, cases = p["monte_carlo"], p["contenders"], p["cases"]
    rows = []
    for c in conts:
        for case in cases:
            st = mc[c["label"]][case]
            rows.append({"controller": c["label"], "case": case, **{k: st[k] for k in st}})
    pd.DataFrame(rows).to_csv(out / "table.csv", index=False)

    # figure 1: Eq. 24 per case
    fig, ax = plt.subplots(figsize=(12, 5))
    w = 0.8 / len(conts)
    for j, c in enumerate(conts):
        ys = [mc[c["label"]][k]["mean"] or float("nan") for k in cases]
        ax.bar([i + j * w for i in range(len(cases))], ys, width=w, label=c["label"])
    ax.set_yscale("log")
    ax.set_xticks([i + 0.4 for i in range(len(cases))], cases, rotation=35, ha="right")
    ax.set_ylabel("Eq. 24 IAE, mean over seeds (deg s)")
    ax.set_title(
        f"Double-rotor testbed: every controller on every case ({p['seeds']} noise seeds; missing bar: all diverged)"
    )
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(out / "eq24_by_case.png", dpi=110)
    plt.close(fig)
    # figure 2: tau sweep
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for c in conts:
        tb = p["tau_boundary"][c["label"]]["rows"]
        ax.plot(
            [r["tau_s"] for r in tb],
            [r["mean"] if r["mean"] is not None else float("nan") for r in tb],
            "o-",
            ms=3,
            label=c["label"],
        )
    ax.set_yscale("log")
    ax.set_xlabel("plant dead time tau (s); the controllers keep tau = 0.08 s")
    ax.set_ylabel("Eq. 24 IAE, mean of the stable runs (deg s)")
    ax.set_title("Double-rotor testbed: tracking as the dead time grows")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "tau_boundary.png", dpi=110)
    plt.close(fig)

    d = Document("Double-rotor testbed: which controller to put on the board")
    d.p(
        "Source: Varga, Eigner, Rudas, Tar (2021), Electronics 10, 1745, Sections 2 and 5. The paper compares its "
        "one-parameter CTC with a PID with feedforward; it names the sliding mode of Eq. 13 as the robust alternative and "
        "proposes the Robust Fixed Point Transformation block (its ref. 21: Tar, Bitó, Nádai, Tenreiro Machado 2009) as "
        "future work. Here all of them run the same simulated rig: Table 2 plant, dead time, saturation, sensor noise "
        "sigma = 0.5053 deg, the main trajectory, Eq. 24 over 5-85 s; every controller keeps the nominal model while the "
        f"plant is altered. Monte Carlo over {p['seeds']} noise seeds per case"
        + (" (--quick: presets, few seeds; numbers are indicative only)." if p["quick"] else ".")
    )
    d.p(f"Command: `looplab reproduce birotor-compare --out {out}" + (" --quick" if p["quick"] else "") + "`.")
    pick = p["recommendation"]["pick"]
    d.h(1, "Recommendation")
    if pick:
        d.p(
            f"Rule: {p['recommendation']['rule']}. Lowest worst case: {p['recommendation']['best']['controller']} "
            f"({p['recommendation']['best']['worst_mean']:.1f} deg s); tied with it: "
            f"{', '.join(p['recommendation']['tied'])}. Pick: **{pick['controller']}**, worst-case mean Eq. 24 "
            f"{pick['worst_mean']:.1f} ± {pick['worst_se']:.1f} (s.e.) deg s ({pick['worst_case']})."
        )
    d.table(
        ["controller", "diverged runs (nominal, +-25 %)", "worst mean Eq. 24 (deg s)", "worst case"],
        [
            [r["controller"], r["diverged"], _g(r["worst_mean"], ".1f"), r["worst_case"] or "-"]
            for r in p["recommendation"]["rows"]
        ],
    )
    d.h(1, "Controllers")
    d.table(
        ["controller", "origin", "parameters"],
        [
            [
                c["label"],
                c["origin"],
                ", ".join(f"{k}={_g(v) if isinstance(v, float) else v}" for k, v in c["params"].items()),
            ]
            for c in conts
        ],
    )
    d.p(f"Tuned parameters: {p['tuning']['source']}.")
    if p["tuning"]["reports"]:
        d.table(
            ["tuned", "objective (deg s)", "at the paper's / default values", "optimizer"],
            [
                [
                    k,
                    _g(v.get("value"), ".1f"),
                    _g(v.get("paper_value", v.get("start_value")), ".1f"),
                    v.get("optimizer", ""),
                ]
                for k, v in p["tuning"]["reports"].items()
            ],
        )
    d.h(1, "Eq. 24 by case")
    d.p("Mean ± standard deviation over the seeds (deg s); diverged runs counted, not averaged.")
    for part in (cases[:6], cases[6:]):
        d.table(["controller", *part], [[c["label"]] + [_cell(mc[c["label"]][k]) for k in part] for c in conts])
    d.figure("eq24_by_case.png", "Eq. 24 per case and controller (log scale).")
    d.h(1, "Nominal plant: error, effort, saturation; recovery after the Fig. 12 disturbances")
    rec = p["recovery"]
    d.table(
        [
            "controller",
            "max |e| (deg)",
            "TV of u (s)",
            "saturated (%)",
            "10 s push: onset / removal recovery (s)",
            "1 s push: onset / removal recovery (s)",
        ],
        [
            [
                c["label"],
                _g(mc[c["label"]]["nominal"]["max_abs_e"]),
                _g(mc[c["label"]]["nominal"]["tv_u"]),
                _g(100 * (mc[c["label"]]["nominal"]["sat"] or 0), ".2g"),
                f"{_g(rec[c['label']]['disturbance 10 s']['recovery_onset_s'])} / {_g(rec[c['label']]['disturbance 10 s']['recovery_removal_s'])}",
                f"{_g(rec[c['label']]['disturbance 1 s']['recovery_onset_s'])} / {_g(rec[c['label']]['disturbance 1 s']['recovery_removal_s'])}",
            ]
            for c in conts
        ],
    )
    d.p(
        "Recovery: the disturbed run minus the undisturbed run of the same seed, until it stays within 1 deg "
        "(the convention of the birotor study's Fig. 12); median over the seeds."
    )
    d.h(1, "Stability boundary in the dead time")
    d.table(
        [
            "controller",
            "half the seeds diverge from tau (s)",
            f"quality lost (Eq. 24 > {K.QUALITY_X:g} x nominal or a divergence) from tau (s)",
        ],
        [
            [
                c["label"],
                _g(p["tau_boundary"][c["label"]]["tau_diverge_s"]),
                _g(p["tau_boundary"][c["label"]]["tau_quality_s"]),
            ]
            for c in conts
        ],
    )
    d.figure("tau_boundary.png", "Eq. 24 against the plant's dead time (grid 0.08-0.40 s).")
    d.h(1, "Claims")
    sc = p["claims_score"]
    add = sc["additions"]
    d.p(
        f"Headline (docs/claims.md): {sc['text']}, the paper's claims under the default reading "
        f"`{p['default_reading']}` ({p['default_reading_reason']}). looplab's additions, scored apart: "
        f"{add['matched']}/{add['total']} reproduced."
    )
    d.h(2, "The paper's claims")
    d.table(CLAIM_HEADER, [_claim_cells(r) for r in p["claims"] if r["origin"] == "source"])
    d.h(2, "looplab's additions (not claims of the paper; scored apart)")
    d.table(CLAIM_HEADER, [_claim_cells(r) for r in p["claims"] if r["origin"] == "looplab"])
    md = out / "report.md"
    md.write_text(to_markdown(d))
    html = out / "report.html"
    html.write_text(to_html(d, out))
    return {"report_md": str(md), "report_html": str(html), "table_csv": str(out / "table.csv")}
