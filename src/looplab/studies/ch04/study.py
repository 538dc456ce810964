"""``looplab reproduce ch04``: Figs. 16-19 and the claims of the book's chapter 4 (Song & Liu)
under every reading of what the chapter leaves open; report.md, report.html, results.json."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from ...report.document import Document, to_html, to_markdown
from . import bldc as B
from . import srm as S
from . import srm_nl as N
from . import tuning as T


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
        for ax, k in zip(axes, ("Kp", "Ki", "Kd"), strict=True):
            ax.plot(r.time, g[k], lw=1.0, label=label)
    for ax, k, v in zip(axes, ("Kp", "Ki", "Kd"), k0, strict=True):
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
        for ax, k in zip(axes, ("Kp", "Ki", "Kd"), strict=True):
            ax.plot(1e3 * r.time, g[k], lw=1.0, label=label)
    for ax, k in zip(axes, ("Kp", "Ki", "Kd"), strict=True):
        ax.set_ylabel(f"{k} [1 per rad/s]")
        ax.grid(alpha=0.3)
    axes[0].set_title("Fig. 19: NN-PID gains on the BLDC (incremental form, per sample)")
    axes[-1].set_xlabel("time [ms]")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig_tuning(tune_res, path: Path):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for r in tune_res["rows"]:
        h = np.array(r["history"], dtype=float)
        h[h >= T.CAP] = np.nan  # generations with no stable gain vector (the penalty) are not drawn
        axes[0].semilogy(range(1, len(h) + 1), h, lw=1.1, label=r["reading"])
        axes[0].axhline(r["J_printed"], lw=0.6, ls=":", color=axes[0].lines[-1].get_color())
    axes[0].set_xlabel("generation")
    axes[0].set_ylabel("best criterion J = sum 1/2 e^2 [(rad/s)^2]")
    axes[0].set_title("differential evolution (the GA's stand-in); dotted: J at 5, 7, 2", fontsize=10)
    tt, _, w_k0 = tune_res["rows"][0]["trace"]
    axes[1].plot(tt, w_k0, lw=1.1, color="k", label="printed gains 5, 7, 2")
    for r in tune_res["rows"]:
        t, w, _ = r["trace"]
        axes[1].plot(t, w, lw=1.0, label=f"DE: {', '.join(f'{g:.3g}' for g in r['gains'])} ({r['reading']})")
    axes[1].axhline(T.FIG16["omega_ref"], color="k", lw=0.6, ls=":")
    axes[1].set_xlabel("time [s]")
    axes[1].set_ylabel("speed omega [rad/s]")
    axes[1].set_title("C-PID on the small-signal SRM (Fig. 16's run), exact ZOH")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig_bldc_plants(bldc_res, path: Path):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(B.PLANTS), figsize=(13, 4.0))
    for ax, (key, (label, *_)) in zip(axes, B.PLANTS.items(), strict=True):
        name = B.reading_name(B.DEFAULT, key)
        r, rc, _ = bldc_res["traces"][(name, 0)]
        ax.plot(r.time, r["omega"], lw=1.2, label="NN-PID (seed 0)")
        if rc is not None and rc.status == "ok":
            ax.plot(rc.time, rc["omega"], lw=1.0, ls="--", label="C-PID at its first gains")
        ax.axhline(B.REF, color="k", lw=0.6, ls=":")
        ax.set_ylim(0, 1.3 * B.REF)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("speed omega [rad/s]")
        ax.set_title(label, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"Fig. 18 per plant reading ({B.DEFAULT}), 10 rad/s step", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


#: the study's default reading, named before anything runs (the headline counts it alone, docs/claims.md):
#: the SRM's and the BLDC's, each with its reason (srm.DEFAULT, bldc.DEFAULT)
DEFAULT_READING = "default"
DEFAULT_READING_IS: dict[str, Any] = {
    "srm": S.DEFAULT.name,
    "srm_nonlinear": N.DEFAULT,
    "tuning": T.DEFAULT,
    "bldc": B.DEFAULT,
    "bldc_plant": B.DEFAULT_PLANT,
    "why": {
        "srm": S.DEFAULT_WHY,
        "srm_nonlinear": N.DEFAULT_WHY,
        "tuning": T.DEFAULT_WHY,
        "bldc": B.DEFAULT_WHY,
        "bldc_plant": "Eq. 25 is the model Sect. 6.2 prints as the one Figs. 18-19 come from",
    },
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
    nl_res = N.run(quick, backend)
    t_nl = time.perf_counter() - t0 - t_srm
    t1 = time.perf_counter()
    tune_res = T.run(quick)
    t_tune = time.perf_counter() - t1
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
    nl_claims = [N.kw_row(DEFAULT_READING), *N.claim_rows(nl_res, DEFAULT_READING)]
    tune_claims = T.claim_rows(tune_res, DEFAULT_READING)
    claims = srm_claims + nl_claims + tune_claims + bldc_claims
    headline = score(claims, DEFAULT_READING)
    t_sum = readings_summary(tune_claims, DEFAULT_READING)
    t_order = [DEFAULT_READING if t.name == T.DEFAULT else t.name for t in T.TUNINGS]
    t_best, t_best_score = _best_of(t_sum, t_order)
    t_default = t_sum[DEFAULT_READING]
    kw_default = score([nl_claims[0]], DEFAULT_READING)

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
        "tuning": {
            "label": f"best of {len(t_order)} readings",
            "reading": T.DEFAULT if t_best == DEFAULT_READING else t_best,
            "matched": t_best_score["matched"],
            "total": t_best_score["total"],
            "tied": sum(t_sum[n]["matched"] == t_best_score["matched"] for n in t_order),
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
    N.fig_characteristics(figs / "srm_nonlinear_characteristics.png")
    N.fig_speed(nl_res, {"C-PID, small-signal (Eq. 14)": srm_res["traces"][cpid0][0]}, figs / "fig16_srm_nonlinear.png")
    _fig_tuning(tune_res, figs / "tuning_de.png")
    _fig_bldc_plants(bldc_res, figs / "fig18_bldc_plants.png")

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
        f"Runs: {len(rows)} SRM loops ({backend} backend; {t_srm:.1f} s), {len(nl_res['rows'])} on the "
        f"nonlinear SRM ({t_nl:.1f} s), {len(tune_res['rows'])} offline tunings ({t_tune:.1f} s), "
        f"{len(brows)} BLDC NN-PID loops and as many C-PIDs (interpreted); {t_all:.1f} s in all"
        f"{' (--quick: a reduced grid)' if quick else ''}. Gains are replayed from the recorded "
        f"measurements by the same kernels (largest command mismatch of a replay: "
        f"{max(S.max_replay_mismatch(rows), S.max_replay_mismatch(nl_res['rows']), max((r.get('replay_mismatch', 0.0) for r in brows), default=0.0)):.1e})."
    )
    doc.h(1, "Score")
    doc.p(
        f"**{headline['text']}** (the source's claims under the default reading; docs/claims.md). "
        f"SRM (Figs. 16-17): {s_default['matched']}/{s_default['total']}; SRM k_w of Eq. 12: "
        f"{kw_default['matched']}/{kw_default['total']}; initial gains by offline tuning: "
        f"{t_default['matched']}/{t_default['total']}; BLDC: {b_default['matched']}/{b_default['total']}."
    )
    doc.items(
        [
            f"Default reading, named in the code before anything runs. SRM: *{S.DEFAULT.name}*, because "
            f"it is {S.DEFAULT_WHY}. Nonlinear SRM: calibration *{N.DEFAULT}*: {N.DEFAULT_WHY}. Offline "
            f"tuning: *{T.DEFAULT}*: {T.DEFAULT_WHY}. BLDC: *{B.DEFAULT}* on *{B.PLANTS[B.DEFAULT_PLANT][0]}*, "
            f"because it is {B.DEFAULT_WHY}; the plant because {DEFAULT_READING_IS['why']['bldc_plant']}.",
            f"Not the headline, {best_of['tuning']['label']} (offline tuning): {best_of['tuning']['matched']}/"
            f"{best_of['tuning']['total']} under *{best_of['tuning']['reading']}*"
            + (f" ({best_of['tuning']['tied']} readings tie)" if best_of["tuning"]["tied"] > 1 else ""),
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
    # -- the nonlinear SRM (Eqs. 12-13) --------------------------------------------------------
    nlp = {c: N.SRMNonlinearParams.calibrated(c) for c in N.CALIBRATIONS}
    doc.h(1, "SRM, nonlinear: Eq. 12's average torque under the C-PID and the FPID")
    doc.p(
        "The chapter derives its small-signal loop (Eq. 14) from Eq. 12, the average torque of the "
        "quasi-linear model with a flat-topped current, by Eq. 13, and runs Fig. 16 on the small-signal "
        "loop only. Here Eq. 12 replaces Eq. 14 in Fig. 8's loop (plant `srm-nl`, "
        "`plants/srm/nonlinear.py`): J dw/dt = T_av(U_s, w) - B w - T_L with the literal inverter and "
        "the speed filter of Sect. 6.1. The chapter prints none of Eq. 12's quantities; the assumed "
        "ones (three phases as in the cited Chen & Gu machine, 8 rotor teeth, 15 deg rise, turn-on 3 deg "
        "before th_1, turn-off at alignment, L_max = 8 L_min, the knee of the quasi-linear flux, current "
        "chopping below base speed at 1.5 times the no-load flat-top current, a PWM supply of twice the "
        "loaded voltage) are tagged in the parameters' docstrings. Eq. 12's scale is set by a calibration "
        "(a reading): under *ku* (the default) Eq. 13's dT/dU_s is the printed k_u = 22.45 N m/V at "
        "Fig. 16's no-load operating point. The chapter's comparison on this model is looplab's "
        "addition (the table above); the source row is k_w."
    )
    doc.figure(
        "figures/srm_nonlinear_characteristics.png",
        "The quasi-linear flux-linkage psi(theta, i) [mWb against A] and torque T(theta, i) [N m against "
        "mechanical deg] characteristics of one phase (calibration ku); Eq. 12 is m N_r / (2 pi) times the "
        "area of the loop between the unaligned line and the aligned curve up to the flat-top current.",
    )
    doc.table(
        [
            "calibration",
            "C = T w^2 / U_s^2",
            "L_min uH",
            "L_max uH",
            "i_sat A",
            "i_lim A",
            "U_dc V",
            "no-load 100 rad/s: U_s V, k_u, k_w",
            "loaded: U_s V, k_u, k_w",
        ],
        [
            [
                ("**default** " if c == N.DEFAULT else "") + c,
                f"{q.constant():.6g}",
                f"{1e6 * q.L_min:.4g}",  # type: ignore[operator]  # L_min, L_max: set by the calibration
                f"{1e6 * q.L_max:.4g}",  # type: ignore[operator]
                f"{q.i_sat:.0f}",
                f"{q.i_lim:.0f}",
                f"{q.U_dc:.3g}",
                "{U_s:.4g}, {ku:.4g}, {kw:.3g}".format(**q.steady_state(0.0)),
                "{U_s:.4g}, {ku:.4g}, {kw:.3g}".format(**q.steady_state(T.FIG16["load"])),
            ]
            for c, q in nlp.items()
        ],
    )
    doc.figure(
        "figures/fig16_srm_nonlinear.png",
        "Fig. 16's run on the nonlinear SRM: speed [rad/s] against time [s] under the C-PID (dashed) and the "
        "FPID (solid, the default FPID reading), both calibrations; grey: the small-signal C-PID.",
    )
    doc.table(
        [
            "calibration",
            "controller",
            "status",
            "overshoot %",
            "settling s",
            "dip rad/s",
            "recovery s",
            "largest U_s V",
            "u at a limit, last 5 s %",
            "gain range % (Kp Ki Kd)",
        ],
        [
            [
                r["reading"],
                r["controller"],
                r["status"],
                _fmt(r.get("overshoot_pct")),
                _fmt(r.get("settling_s"), 3),
                _fmt(r.get("dip")),
                _fmt(r.get("recovery_s"), 3),
                _fmt(r.get("U_s_max")),
                _fmt(r.get("u_at_limit_pct"), 1),
                " ".join(f"{100 * v:.1f}" for v in r["gain_moved"].values()) if "gain_moved" in r else "-",
            ]
            for r in nl_res["rows"]
        ],
    )
    c_ku = next(r for r in nl_res["rows"] if r["calibration"] == N.DEFAULT and not r["fpid"])
    doc.p(
        f"Under *{N.DEFAULT}* the C-PID overshoots {c_ku.get('overshoot_pct', float('nan')):.2f} %: the "
        "comparison's premise (the C-PID overshoots) does not hold on the nonlinear model, whose speed slope "
        "k_w = 2 (not 0.05) damps the loop and whose torque is capped by the chopping limit at the start. "
        + "Under *ku-kw* the slope dT/dU_s at Fig. 16's steady state is "
        + f"{nlp['ku-kw'].steady_state(0.0)['ku']:.4g} N m/V, "
        + f"{nlp['ku-kw'].steady_state(0.0)['ku'] / 22.45:.2g} times the printed k_u: the loop settles into a "
        + "limit cycle bounded by the PWM duty (the command at a limit "
        + ", ".join(
            f"{r['u_at_limit_pct']:.0f} % ({r['controller']})"
            for r in nl_res["rows"]
            if r["calibration"] == "ku-kw" and "u_at_limit_pct" in r
        )
        + " of the last 5 s)."
    )

    # -- the offline tuning (DE as the GA's stand-in) ------------------------------------------
    doc.h(1, "The initial gains: offline tuning (differential evolution as the GA's stand-in)")
    doc.p(
        "Sect. 2 and 5.1: K_p0, K_i0, K_d0 'are the initial PID parameters obtained by NCD or GA'; Sect. 6.1 "
        "prints 5, 7, 2. Neither the GA's settings nor NCD's constraint bounds are printed. The criterion is "
        "the chapter's one performance index, Eq. 23's J = e^2 / 2, summed over Fig. 16's run (100 rad/s step, "
        "50 N m at 10 s, 20 s at 1 ms) of the C-PID on the small-signal loop, computed exactly (zero-order "
        "hold, matrix powers by doubling; `studies/ch04/tuning.py`). The optimiser is "
        "`scipy.optimize.differential_evolution`, scipy's well-kept evolutionary optimiser, a stand-in for "
        "the chapter's GA (not the GA itself), seed 0"
        + ("" if quick else " (seeds 1 and 2 as a check: their spread is in the table)")
        + ". Each printed gain is a row: DE's gain against it within half a unit of its last digit."
    )
    doc.figure(
        "figures/tuning_de.png",
        "Left: the best criterion J [(rad/s)^2] per DE generation (dotted: J at the printed 5, 7, 2). Right: "
        "Fig. 16's run [rad/s against s] at the printed gains and at DE's.",
    )
    doc.table(
        [
            "reading",
            "Kp",
            "Ki",
            "Kd",
            "J at DE's gains",
            "J at 5, 7, 2",
            "generations / evaluations",
            "bound reached",
            "seed spread (Kp Ki Kd)",
        ],
        [
            [
                ("**default** " if r["reading"] == T.DEFAULT else "") + r["reading"],
                f"{r['gains'][0]:.4g}",
                f"{r['gains'][1]:.4g}",
                f"{r['gains'][2]:.4g}",
                f"{r['J']:.6g}",
                f"{r['J_printed']:.6g}",
                f"{r['nit']} / {r['nfev']}",
                "; ".join(r["at_bound"]) or "none",
                " ".join(f"{v:.2g}" for v in r["seed_spread"]) if len(r["seeds"]) > 1 else "one seed (--quick)",
            ]
            for r in tune_res["rows"]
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
    ch = B.ChapterMotorParams()
    doc.p(
        "The plant is a reading too. Eq. 25 (the default) is the model Sect. 6.2 says Figs. 18-19 come from. "
        "The chapter's own Sect. 4.1 model is Eq. 10; Eq. 25 is exactly Eq. 10 stepped by the semi-implicit "
        "Euler rule (current first, then speed), which fixes three combinations of its parameters; with "
        "T = 1 ms, k_v = k_t, B/J = 10 1/s and L = 1 mH assumed (`plants.bldc.model.chapter_motor`): "
        f"R = {ch.R:.4g} ohm, L = {1e3 * ch.L:.3g} mH, k_v = k_t = {ch.kv:.4g} V s/rad, J = {ch.J:.4g} kg m^2, "
        f"B = {ch.B:.4g} N m s/rad (plant `bldc-eq10`), run here in continuous time (RK4, 10 steps a period). "
        "The Control Tutorials motor (`bldc-ss`, a documented motor, not the chapter's) is kept as a reading, "
        "over its own time scale (10 ms periods, 5 s). Both run the default NN-PID and are judged as any "
        "reading (the table below)."
    )
    doc.figure(
        "figures/fig18_bldc_plants.png",
        "Fig. 18 on each plant reading: speed [rad/s] against time [s] under the NN-PID (seed 0) and the "
        "C-PID at its first gains.",
    )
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
            "tuning": {
                "best_of_n": best_of["tuning"],
                "per_reading": {n: f"{v['matched']}/{v['total']}" for n, v in t_sum.items()},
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
        "srm_nonlinear": {
            "default_calibration": N.DEFAULT,
            "calibrations": {
                c: {
                    "constant": q.constant(),
                    "L_min": q.L_min,
                    "L_max": q.L_max,
                    "i_sat": q.i_sat,
                    "i_lim": q.i_lim,
                    "U_dc": q.U_dc,
                    "steady_noload": q.steady_state(0.0),
                    "steady_loaded": q.steady_state(T.FIG16["load"]),
                }
                for c, q in nlp.items()
            },
            "rows": [_plain(r) for r in nl_res["rows"]],
        },
        "tuning": {
            "optimiser": "scipy.optimize.differential_evolution (a stand-in for the chapter's GA)",
            "criterion": "Eq. 23 summed over Fig. 16's run: sum_k (100 - omega_k)^2 / 2, k < 20000",
            "default_reading": T.DEFAULT,
            "printed": T.PRINTED,
            "rows": [{k: v for k, v in r.items() if k != "trace"} for r in tune_res["rows"]],
        },
        "bldc": {
            "default_reading": B.DEFAULT,
            "default_plant": B.DEFAULT_PLANT,
            "plants": {k: v[0] for k, v in B.PLANTS.items()},
            "chapter_motor": {k: getattr(ch, k) for k in ("R", "L", "kv", "kt", "J", "B")},
            "per_reading": per,
            "rows": [_plain(r) for r in brows],
        },
        "files": ["report.md", "report.html", "results.json", *sorted(f"figures/{p.name}" for p in figs.glob("*.png"))],
    }
    (out / "results.json").write_text(json.dumps(payload, indent=1, default=float), encoding="utf-8")
    text = [
        f"looplab reproduce ch04: {out}/report.md, report.html ({t_all:.1f} s)",
        f"{headline['text']} (SRM {s_default['matched']}/{s_default['total']}, "
        f"k_w {kw_default['matched']}/{kw_default['total']}, tuning {t_default['matched']}/{t_default['total']}, "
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
