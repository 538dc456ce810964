"""``looplab reproduce ch04``: Figs. 16-19 and the claims of the book's chapter 4 (Song & Liu)
under every reading of what the chapter leaves open; report.md, report.html, results.json."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from ...report.document import Document, to_html, to_markdown
from . import bldc as B
from . import srm as S


def _fmt(v, nd=2):
    if v is None:
        return "never"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{nd}f}"
    return str(v)


def _fig16(srm_res, names, path: Path):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for label, name in names:
        r, _ = srm_res["traces"][name]
        for ax in axes:
            ax.plot(r.time, r["omega"], lw=1.1, label=label)
    axes[0].axhline(S.REF, color="k", lw=0.6, ls=":")
    axes[0].set_xlim(0, 20)
    axes[1].set_xlim(S.T_LOAD - 0.5, S.T_LOAD + 5)
    lo = min(srm_res["traces"][n][0]["omega"][srm_res["traces"][n][0].time > S.T_LOAD].min() for _, n in names)
    axes[1].set_ylim(lo - 1, S.REF + 3)
    axes[0].set_title("Fig. 16: SRM speed, 100 rad/s step, 50 N m load at 10 s")
    axes[1].set_title("Fig. 16 (zoom): the load step")
    for ax in axes:
        ax.set_xlabel("time [s]")
        ax.set_ylabel("speed omega [rad/s]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig17(srm_res, names, k0, path: Path):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(9, 6.5), sharex=True)
    for label, name in names:
        r, g = srm_res["traces"][name]
        for ax, k in zip(axes, ("Kp", "Ki", "Kd")):
            ax.plot(r.time, g[k], lw=1.0, label=label)
    for ax, k, v in zip(axes, ("Kp", "Ki", "Kd"), k0):
        ax.axhline(v, color="k", lw=0.6, ls=":")
        ax.set_ylabel(f"{k} [{'V s/rad' if k == 'Kp' else ('V/rad' if k == 'Ki' else 'V s^2/rad')}]")
        ax.grid(alpha=0.3)
    axes[0].set_title("Fig. 17: FPID gains on the SRM (dotted: K0 = 5, 7, 2)")
    axes[-1].set_xlabel("time [s]")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig18(bldc_res, cases, path: Path):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.2))
    for label, key in cases:
        r, rc, _ = bldc_res["traces"][key]
        ax.plot(1e3 * r.time, r["omega"], lw=1.2, label=f"NN-PID, {label}")
        ax.plot(1e3 * rc.time, rc["omega"], lw=1.0, ls="--", label=f"C-PID at its first gains, {label}")
    ax.axhline(B.REF, color="k", lw=0.6, ls=":")
    ax.set_ylim(0, 1.3 * B.REF)
    ax.set_xlim(0, 80)
    ax.set_xlabel("time [ms] (1 ms samples)")
    ax.set_ylabel("speed omega [rad/s]")
    ax.set_title("Fig. 18: BLDC (ARX Eq. 25), 10 rad/s step; eta = 0.001, alpha = 0.05")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig19(bldc_res, cases, path: Path):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(8, 6), sharex=True)
    for label, key in cases:
        r, _, g = bldc_res["traces"][key]
        if g is None:
            continue
        for ax, k in zip(axes, ("Kp", "Ki", "Kd")):
            ax.plot(1e3 * r.time, g[k], lw=1.0, label=label)
    for ax, k in zip(axes, ("Kp", "Ki", "Kd")):
        ax.set_ylabel(f"{k} [1 per rad/s]")
        ax.grid(alpha=0.3)
    axes[0].set_title("Fig. 19: NN-PID gains on the BLDC (incremental form, per sample)")
    axes[-1].set_xlabel("time [ms]")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


#: the study's default reading, named before anything runs (the headline counts it alone, docs/claims.md):
#: the SRM's and the BLDC's, each with its reason (srm.DEFAULT, bldc.DEFAULT)
DEFAULT_READING = "default"
DEFAULT_READING_IS = {
    "srm": S.DEFAULT.name,
    "bldc": B.DEFAULT,
    "why": {"srm": S.DEFAULT_WHY, "bldc": B.DEFAULT_WHY},
}

#: the columns of both claims tables (the source's, looplab's additions)
CLAIM_COLUMNS = ["claim", "where", "source says", "ours", "tolerance / margin", "reading", "verdict", "why"]


def _claim_cells(r: dict) -> list:
    return [r["claim"], r["where"], r["source_value"], r["ours"], r["tolerance"], r["reading"], r["verdict"], r["why"]]


def _best_of(summary: dict, order: list[str]) -> tuple[str, dict]:
    """The reading with most claims reproduced (the grid's order among equals): a best-of-N
    figure, labelled as such, never the headline."""
    name = max(order, key=lambda n: (summary[n]["matched"], -order.index(n)))
    return name, summary[name]


def _marks(claims: dict, short: dict) -> str:
    """The claims a reading reproduces, by short name ('-' none; '?': not testable)."""
    got = [short[k] for k, v in claims.items() if v is True]
    nt = [short[k] + "?" for k, v in claims.items() if v is None]
    return ", ".join(got + nt) or "-"


def reproduce(out: Path, quick: bool, backend: str) -> tuple[dict, str]:
    import matplotlib

    from ...report.claims import readings_summary, score

    matplotlib.use("Agg")
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    srm_res = S.run(quick, backend)
    t_srm = time.perf_counter() - t0
    bldc_res = B.run(quick)
    t_all = time.perf_counter() - t0

    rows = srm_res["rows"]
    base = srm_res["baselines"]
    frows = [r for r in rows if r["fpid"]]
    default = next((r for r in frows if r["reading"] == S.DEFAULT.name), None)
    if default is None:
        raise RuntimeError(f"ch04: the default SRM reading {S.DEFAULT.name!r} is not in the grid")
    srm_claims = []
    for r in frows:
        label = DEFAULT_READING if r is default else r["reading"]
        srm_claims += S.claim_rows(r, base[(r["inverter"], r["kick"])], label)
    brows = bldc_res["rows"]
    if B.DEFAULT not in {r["reading"] for r in brows}:
        raise RuntimeError(f"ch04: the default BLDC reading {B.DEFAULT!r} was not run")
    bldc_claims = B.claim_rows(brows, B.DEFAULT, DEFAULT_READING)
    claims = srm_claims + bldc_claims
    headline = score(claims, DEFAULT_READING)

    # best of N readings, per plant (labelled, never the headline)
    s_order = [DEFAULT_READING if r is default else r["reading"] for r in frows]
    s_sum = readings_summary(srm_claims, DEFAULT_READING)
    s_best, s_best_score = _best_of(s_sum, s_order)
    b_order = [DEFAULT_READING if n == B.DEFAULT else n for n in dict.fromkeys(r["reading"] for r in brows)]
    b_sum = readings_summary(bldc_claims, DEFAULT_READING)
    b_best, b_best_score = _best_of(b_sum, b_order)
    best = default if s_best == DEFAULT_READING else next(r for r in frows if r["reading"] == s_best)
    best_of = {
        "srm": {
            "label": f"best of {len(s_order)} readings",
            "reading": best["reading"],
            "matched": s_best_score["matched"],
            "total": s_best_score["total"],
            "tied": sum(s_sum[n]["matched"] == s_best_score["matched"] for n in s_order),
        },
        "bldc": {
            "label": f"best of {len(b_order)} readings",
            "reading": B.DEFAULT if b_best == DEFAULT_READING else b_best,
            "matched": b_best_score["matched"],
            "total": b_best_score["total"],
            "tied": sum(b_sum[n]["matched"] == b_best_score["matched"] for n in b_order),
        },
    }
    s_default = s_sum[DEFAULT_READING]
    b_default = b_sum[DEFAULT_READING]

    cpid0 = base[("literal", False)]["reading"]
    cpid_best = base[(best["inverter"], best["kick"])]["reading"]
    figs = out / "figures"
    figs.mkdir(exist_ok=True)
    curves = [("C-PID (no kick)", cpid0), ("FPID, default reading", default["reading"])]
    if best is not default:
        if cpid_best != cpid0:
            curves.append(("C-PID (kick)", cpid_best))
        curves.append((f"FPID, {best_of['srm']['label']}", best["reading"]))
    _fig16(srm_res, curves, figs / "fig16_srm_speed.png")
    fnames = [(lab, n) for lab, n in curves if lab.startswith("FPID")]
    _fig17(srm_res, fnames, (5.0, 7.0, 2.0), figs / "fig17_fpid_gains.png")

    per = B.by_reading(brows)
    nseeds = next(d["seeds"] for d in per if d["reading"] == B.DEFAULT)
    cases = [(f"{B.DEFAULT}, seed {k}", (B.DEFAULT, k)) for k in range(min(3, nseeds))]
    _fig18(bldc_res, cases, figs / "fig18_bldc_speed.png")
    _fig19(bldc_res, cases, figs / "fig19_nnpid_gains.png")

    doc = Document("Book chapter 4 (Song & Liu): fuzzy self-tuning PID on an SRM, NN-PID on a BLDC")
    doc.p(
        "Source: *Application of Improved PID Controller in Motor Drive System*, chapter 4 of "
        "*PID Control, Implementation and Tuning* (InTech 2011). The chapter gives no numbers for its "
        "results, only curve shapes and words; every claim below is the chapter's sentence, our predicate "
        "under the one rule of docs/claims.md (a qualitative word gets the rule's margin), our measurement "
        "and a verdict. What the chapter leaves open (the Delta-Ki, Delta-Kd tables, the "
        "membership functions, the scaling factors, the inverter's gain, the derivative's start, the "
        "NN-PID's Jacobian, PID form, initial weights, bias and sample time, the BLDC's C-PID gains) "
        "is a named reading; docs/ch04.md describes each."
    )
    doc.p(
        f"Runs: {len(rows)} SRM loops ({backend} backend), {len(brows)} BLDC NN-PID loops "
        f"and as many C-PIDs (interpreted); {t_srm:.1f} s and {t_all:.1f} s in all"
        f"{' (--quick: a reduced grid)' if quick else ''}. Gains are replayed from the recorded "
        f"measurements by the same kernels (largest command mismatch of a replay: "
        f"{max(S.max_replay_mismatch(rows), max((r.get('replay_mismatch', 0.0) for r in brows), default=0.0)):.1e})."
    )
    doc.h(1, "Score")
    doc.p(
        f"**{headline['text']}** (the source's claims under the default reading; docs/claims.md). "
        f"SRM: {s_default['matched']}/{s_default['total']}; BLDC: {b_default['matched']}/{b_default['total']}."
    )
    doc.items(
        [
            f"Default reading, named in the code before anything runs. SRM: *{S.DEFAULT.name}*, because "
            f"it is {S.DEFAULT_WHY}. BLDC: *{B.DEFAULT}*, because it is {B.DEFAULT_WHY}.",
            f"Not the headline, {best_of['srm']['label']} (SRM): {best_of['srm']['matched']}/{best_of['srm']['total']} "
            f"under *{best_of['srm']['reading']}*"
            + (f" ({best_of['srm']['tied']} readings tie)" if best_of["srm"]["tied"] > 1 else ""),
            f"Not the headline, {best_of['bldc']['label']} (BLDC): {best_of['bldc']['matched']}/"
            f"{best_of['bldc']['total']} under *{best_of['bldc']['reading']}*"
            + (f" ({best_of['bldc']['tied']} readings tie)" if best_of["bldc"]["tied"] > 1 else ""),
        ]
    )
    doc.h(2, "The source's claims (default reading)")
    doc.p(
        "'Significantly' (Sect. 6.1: the FPID 'can improve the performance of the system significantly. "
        "It has advantages of ...') qualifies each advantage listed after it. 'C-PID overshoots' is the "
        "comparison's premise, not a claim: it has no row (the C-PID's figures are in the baselines table)."
    )
    src_rows = [r for r in claims if r["reading"] == DEFAULT_READING and r["origin"] == "source"]
    doc.table(["plant", *CLAIM_COLUMNS], [[r["plant"], *_claim_cells(r)] for r in src_rows])
    doc.h(2, "looplab's additions")
    add_rows = [r for r in claims if r["origin"] == "looplab"]
    if add_rows:
        doc.table(["plant", *CLAIM_COLUMNS], [[r["plant"], *_claim_cells(r)] for r in add_rows])
    else:
        doc.p(
            "None: every row above is the chapter's. The model checks (the SRM loop against python-control "
            "and an exact discretisation, the FLC against scikit-fuzzy, the NN-PID against a numpy "
            "implementation) are tests (tests/test_ch04_models.py), not claims."
        )

    doc.h(1, "SRM: C-PID against FPID (Figs. 16-17)")
    doc.p(
        "Plant: Eqs. 14-17 with Sect. 6.1's values (k_c = 45, T = 0.5 ms, k_u = 22.45, J = 1, B = 1, "
        "k_n = 1, T_w = 1.5 ms, k_w = 0.05); C-PID K_p = 5, K_i = 7, K_d = 2 on the error (Eq. 3), "
        "sampled at 1 ms (10 us under the k_c reading). FPID: Eq. 18 with Table 1 and the chapter's "
        "universes. Settling: 2 % band; recovery: back within +-1 % of 100 rad/s after the load."
    )
    doc.figure(
        "figures/fig16_srm_speed.png",
        "Fig. 16: SRM speed under C-PID and FPID (the default reading, and the best of the readings if it differs).",
    )
    doc.figure("figures/fig17_fpid_gains.png", "Fig. 17: the FPID's gains over the run.")
    poles = S.continuous_poles()
    doc.p(
        "The continuous C-PID loop (ideal derivative; python-control) has its poles at "
        + "; ".join(f"{k} reading: " + ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in v) for k, v in poles.items())
        + ". Under the k_c reading the fast pair is nearly undamped (damping "
        + f"{-poles['kc'][0].real / abs(poles['kc'][0]):.3f}), so the loop sampled at 10 us already diverges: only "
        "the literal (and the window) reading gives the described Fig. 16."
    )
    doc.h(2, "C-PID baselines (the premise: the C-PID overshoots)")
    doc.table(
        ["reading", "status", "overshoot %", "settling s", "dip rad/s", "recovery s"],
        [
            [
                r["reading"],
                r["status"],
                _fmt(r.get("overshoot_pct")),
                _fmt(r.get("settling_s"), 3),
                _fmt(r.get("dip")),
                _fmt(r.get("recovery_s"), 3),
            ]
            for r in rows
            if not r["fpid"]
        ],
    )
    cnt = S.summary_numbers(rows)
    doc.h(2, "How many readings reproduce each claim")
    doc.table(
        ["claim", "margin", "FPID readings reproducing it", "not testable"],
        [[S.CLAIMS[k][0], S.CLAIMS[k][3], f"{cnt[k]} of {cnt['readings']}", cnt["untestable"][k]] for k in S.CLAIMS],
    )
    doc.h(2, "Every FPID reading")
    doc.p(
        "Figures of each reading (its C-PID baseline: the table above, same inverter and kick); the last "
        "column names the claims it reproduces (*?*: not testable in that reading). Gains: each one's range "
        "over the run and its largest deviation from K0 (before the load, at the end), % of K0."
    )
    doc.table(
        [
            "#",
            "reading",
            "overshoot %",
            "settling s",
            "dip rad/s",
            "recovery s",
            "gain range % (Kp Ki Kd)",
            "gain deviation %",
            "claims reproduced",
        ],
        [
            [
                i + 1,
                ("**default** " if r is default else "") + r["reading"].removeprefix("FPID "),
                _fmt(r.get("overshoot_pct")),
                _fmt(r.get("settling_s"), 3),
                _fmt(r.get("dip")),
                _fmt(r.get("recovery_s"), 3),
                " ".join(f"{100 * v:.1f}" for v in r["gain_moved"].values()) if "gain_moved" in r else r["status"],
                " ".join(f"{100 * v:.1f}" for v in r["gain_dev"].values()) if "gain_dev" in r else "-",
                _marks(r["claims"], S.SHORT),
            ]
            for i, r in enumerate(frows)
        ],
    )
    doc.h(1, "BLDC: C-PID against NN-PID (Figs. 18-19)")
    doc.p(
        "Plant: the ARX model Eq. 25 at 1 ms samples (the chapter gives none), a 10 rad/s step, "
        "300 samples. NN-PID: 3-5-3 (4-5-3 with a bias input), eta = 0.001, alpha = 0.05; each "
        "reading over several initial-weight seeds (a reading reproduces a claim when more than half "
        "of its seeds do). The C-PID runs at the NN-PID's gains of its first period, in the same PID form."
    )
    doc.figure("figures/fig18_bldc_speed.png", f"Fig. 18: BLDC speed under NN-PID and C-PID ({B.DEFAULT}).")
    doc.figure("figures/fig19_nnpid_gains.png", f"Fig. 19: the NN-PID's gains ({B.DEFAULT}).")
    doc.h(2, "Claims per reading (seeds reproducing each)")
    doc.table(
        ["reading", "seeds", *[B.SHORT[k] for k in B.CLAIMS]],
        [
            [
                ("**default** " if d["reading"] == B.DEFAULT else "") + d["reading"],
                d["seeds"],
                *[f"{d[k]} of {d['seeds']}" for k in B.CLAIMS],
            ]
            for d in per
        ],
    )
    doc.p("Predicates: " + "; ".join(f"*{B.SHORT[k]}* ({B.CLAIMS[k][0]}): {B.CLAIMS[k][3]}" for k in B.CLAIMS) + ".")
    doc.h(2, "Every BLDC run")
    doc.table(
        [
            "reading",
            "seed",
            "NN-PID",
            "overshoot % (NN / C)",
            "settling s (NN / C)",
            "K0",
            "K end",
            "claims reproduced",
        ],
        [
            [
                r["reading"],
                r["seed"],
                r["status"],
                f"{_fmt(r['nn']['overshoot_pct'] if r['nn'] else None)} / {_fmt(r['cpid']['overshoot_pct'] if r['cpid'] else None)}",
                f"{_fmt(r['nn']['settling_s'] if r['nn'] else None, 3)} / {_fmt(r['cpid']['settling_s'] if r['cpid'] else None, 3)}",
                ", ".join(f"{v:.3g}" for v in r["k0"]),
                ", ".join(f"{v:.3g}" for v in r.get("k_end", [])) or "-",
                _marks(r["claims"], B.SHORT),
            ]
            for r in brows
        ],
    )
    (out / "report.md").write_text(to_markdown(doc), encoding="utf-8")
    (out / "report.html").write_text(to_html(doc, out), encoding="utf-8")
    payload = {
        "study": "ch04",
        "out": str(out),
        "quick": quick,
        "backend": backend,
        "seconds": round(t_all, 2),
        "claims": claims,
        "default_reading": DEFAULT_READING,
        "default_reading_is": DEFAULT_READING_IS,
        "claims_score": headline,
        "readings_summary": {
            "srm": {
                "best_of_n": best_of["srm"],
                "per_reading": {n: f"{v['matched']}/{v['total']}" for n, v in s_sum.items()},
            },
            "bldc": {
                "best_of_n": best_of["bldc"],
                "per_reading": {n: f"{v['matched']}/{v['total']}" for n, v in b_sum.items()},
            },
        },
        "srm": {
            "default_reading": S.DEFAULT.name,
            "default": {
                k: default.get(k)
                for k in ("overshoot_pct", "settling_s", "dip", "recovery_s", "gain_dev", "gain_moved", "claims")
            },
            "claims": {k: S.CLAIMS[k][0] for k in S.CLAIMS},
            "counts": cnt,
            "rows": [_plain(r) for r in rows],
        },
        "bldc": {"default_reading": B.DEFAULT, "per_reading": per, "rows": [_plain(r) for r in brows]},
        "files": ["report.md", "report.html", "results.json", *sorted(f"figures/{p.name}" for p in figs.glob("*.png"))],
    }
    (out / "results.json").write_text(json.dumps(payload, indent=1, default=float), encoding="utf-8")
    text = [
        f"looplab reproduce ch04: {out}/report.md, report.html ({t_all:.1f} s)",
        f"{headline['text']} (SRM {s_default['matched']}/{s_default['total']}, "
        f"BLDC {b_default['matched']}/{b_default['total']}; docs/claims.md)",
        *[f"  {r['plant']}: {r['claim']}: {r['verdict']} ({r['ours']})" for r in src_rows],
        f"not the headline: SRM {best_of['srm']['label']}: {best_of['srm']['matched']}/{best_of['srm']['total']} "
        f"under {best_of['srm']['reading']}; BLDC {best_of['bldc']['label']}: "
        f"{best_of['bldc']['matched']}/{best_of['bldc']['total']} under {best_of['bldc']['reading']}",
        f"SRM readings reproducing each claim (of {cnt['readings']}): "
        + ", ".join(f"{S.SHORT[k]} {cnt[k]}" for k in S.CLAIMS),
    ]
    return payload, "\n".join(text)


def _plain(d: dict) -> dict:
    return {k: (v.item() if isinstance(v, np.generic) else v) for k, v in d.items()}
