"""Figures and the report (Markdown and HTML, one document) of the chapter-9 reproduction."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...report.document import Document, to_html, to_markdown

LABELS = {
    "missile": ("Example 1: missile (Case A)", "Fig. 2"),
    "unstable": ("Example 2: unstable plant (Case B)", "Fig. 3"),
}


def _figure(name: str, run: dict, cont: dict, path: Path) -> None:
    import matplotlib.pyplot as plt

    tr = run["trace"]
    t = tr["t"]
    title, fig_no = LABELS[name]
    fig, ax = plt.subplots(4, 2, figsize=(11, 11), sharex=True)
    for i in range(2):
        ax[0, i].plot(t, tr["y_M"][i], "k--", lw=1.0, label="y_M (reference model)")
        ax[0, i].plot(t, tr["y"][i], lw=1.0, label="y (sampled loop)")
        ax[0, i].set_ylabel(f"y{i + 1} [1]")
        ax[0, i].legend(fontsize=7, loc="upper right")
        e = tr["y_M"][i] - tr["y"][i]
        ax[1, i].semilogy(t, np.abs(e) + 1e-12, lw=0.8, label="sampled loop (engine)")
        ec = np.abs(cont["trace"]["y_M"][i] - cont["trace"]["y"][i]) + 1e-12
        ax[1, i].semilogy(cont["trace"]["t"], ec, lw=0.8, alpha=0.7, label="continuous loop (solve_ivp)")
        lim = 0.01 * run["y_M_range"][i]
        ax[1, i].axhline(lim, color="r", lw=0.6, ls=":", label=f"{lim:.2g} (1 % of y_M's range: zero_error margin)")
        ax[1, i].set_ylabel(f"|e_y{i + 1}| [1]")
        ax[1, i].legend(fontsize=7, loc="upper right")
    for k, key in enumerate(("K_P1", "K_D1", "K_P2", "K_D2")):
        a = ax[2 + k // 2, k % 2]
        g = tr["gains"][key]
        for i in range(2):
            for j in range(2):
                a.plot(t, g[:, i, j], lw=0.9, label=f"{key}[{i + 1},{j + 1}]")
        a.set_ylabel(f"{key} [1]" if key[-2] == "P" else f"{key} [s]")
        a.legend(fontsize=7, ncol=2, loc="best")
    for a in ax[-1]:
        a.set_xlabel("time [s]")
    for a in ax.ravel():
        a.grid(alpha=0.3)
    fig.suptitle(
        f"{fig_no} reproduced: {title}, adaptive PID (Eqs. 5, 18-19), chapter settings, "
        f"Ts = {run['Ts'] * 1e3:g} ms: y vs y_M, |e_y|, adaptive gains",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fmt(v, d=3):
    """A number, list or dict with ``d`` significant digits (never a raw repr)."""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.{d}g}"
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_fmt(x, d) for x in v) + "]"
    if isinstance(v, dict):
        return "; ".join(f"{k} {_fmt(x, d)}" for k, x in v.items())
    if v is None:
        return "-"
    return str(v)


def _held(ok: dict) -> str:
    """``{"1": True, ...}`` as "1-4 hold" / "1, 2 hold; 3, 4 fail"."""
    good = [k for k, v in ok.items() if v]
    bad = [k for k, v in ok.items() if not v]
    if not bad:
        return f"{good[0]}-{good[-1]} hold" if len(good) > 1 else f"{good[0]} holds"
    return (", ".join(good) + " hold; " if good else "") + ", ".join(bad) + " fail"


def _reading(rd: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in rd.items())


CLAIM_HEADER = ["claim", "where", "reading", "source says", "ours", "tolerance / margin", "verdict", "why"]


def _claim_cells(c: dict) -> list:
    return [c["claim"], c["where"], c["reading"], c["source_value"], c["ours"], c["tolerance"], c["verdict"], c["why"]]


def _zeros(zs):
    return ", ".join(f"{a:.3g}{b:+.3g}j" if abs(b) > 1e-9 else f"{a:.4g}" for a, b in zs)


def write_report(res: dict, out: Path, command: str) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    out.mkdir(parents=True, exist_ok=True)
    doc = Document("Chapter 9: adaptive PID for asymptotic tracking of MIMO systems (Tamura & Ohmori)")
    doc.p(f"Source: {res['source']}. Produced by `{command}` in {res['wall_s']:.0f} s.")
    doc.p(
        "The sampled loop is the general engine (plant by `from_lti`, the reference model of Eqs. 3-4 as "
        "its reference generator, the adaptive PID kernel `looplab.controllers.adaptive_pid` at Ts = "
        + ", ".join(f"{k} {v * 1e3:g} ms (RK4, {res['substeps'][k]} step(s) per period)" for k, v in res["Ts"].items())
        + "); the gains are the controller's leading state, recorded by the engine as named traces "
        "(`SystemController.traced`, after each period's step). The continuous loop is the chapter's "
        "own setting, integrated by `solve_ivp` (LSODA, rtol 1e-7) with Case B's algebraic loop solved "
        f"exactly. Run length {res['duration']:g} s (the chapter gives none)."
        + (" **Quick mode: short runs, not the 100 s criterion.**" if res["quick"] else "")
    )
    doc.h(1, "Claims")
    from ...report.claims import readings_summary, score

    default = res["default_reading"]
    sc = score(res["claims"], default)
    doc.p(
        f"**{sc['text']}** (the rule of docs/claims.md: the source's claims of the default reading; "
        f"looplab's additions {sc['additions']['matched']}/{sc['additions']['total']}"
        + (f", {sc['additions']['untested']} not judged" if sc["additions"]["untested"] else "")
        + f"). Default reading `{default}`, named before the run: {res['default_reading_why']}"
        + (
            " **Quick mode: rows whose criterion needs the 100 s runs are `not run (--quick)`, not judged.**"
            if res["quick"]
            else ""
        )
    )
    src = [c for c in res["claims"] if c["origin"] == "source"]
    src.sort(key=lambda c: c["reading"] != default)  # the default reading first, then every other one
    doc.h(2, "The chapter's claims")
    doc.table(CLAIM_HEADER, [_claim_cells(c) for c in src])
    doc.h(2, "looplab's additions (not in the chapter; scored apart)")
    doc.table(CLAIM_HEADER, [_claim_cells(c) for c in res["claims"] if c["origin"] == "looplab"])
    per = readings_summary(res["claims"], default)
    judged = {k: v for k, v in per.items() if v["total"]}
    best = max(judged, key=lambda k: (judged[k]["matched"] / judged[k]["total"], judged[k]["total"]), default=None)
    doc.p(
        "Every reading's own score (docs/claims.md, 4; not the headline): "
        + "; ".join(
            f"`{k}`{' (default)' if v['default'] else ''} {v['matched']}/{v['total']}"
            + (f", {v['untested']} not judged" if v["untested"] else "")
            for k, v in per.items()
        )
        + (
            f". Best of {len(judged)} readings (each over its own rows): `{best}`, "
            f"{judged[best]['matched']}/{judged[best]['total']}."
            if best
            else "."
        )
    )
    for name, v in res["examples"].items():
        title, fig_no = LABELS[name]
        a, e, c = v["assumptions"], v["engine"], v["continuous"]
        doc.h(1, title)
        doc.table(
            ["quantity", "value"],
            [
                ["Assumptions 1-4", _held(a["ok"]) + (f" (case {a['case']})" if a["case"] else "")],
                ["failures", "; ".join(a["failures"]) or "none"],
                ["CB", _fmt(a["CB"], 4)],
                ["CAB", _fmt(a["CAB"], 4)],
                ["invariant zeros", _zeros(a["zeros"])],
                ["open-loop poles", _zeros(a["open_loop_poles"])],
                ["min |lambda(M11) lambda(A_M) - 1|", _fmt(a["min_abs_product_minus_1"])],
                ["x*(0), u*(0) (Eqs. 9-10)", f"{_fmt(a.get('x_star_0'))}, {_fmt(a.get('u_star_0'))}"],
                ["Eq. 7 / Eq. 8 residual at t = 0", f"{a.get('eq7_residual', 0):.1e} / {a.get('eq8_residual', 0):.1e}"],
                ["S1, S2 (Appendix B)", f"{_fmt(a.get('S1'))}, {_fmt(a.get('S2'))}"],
                ["status (sampled)", f"{e['status']} (wall {e['wall_s']:.1f} s)"],
                [f"|e_y({e['duration']:g} s)| sampled", _fmt(e["abs_e_y_final"])],
                [f"|e_y({e['duration']:g} s)| continuous", _fmt(c["abs_e_y_final"])],
                ["max |u| sampled / continuous", f"{e['max_abs_u']:.3g} / {c['max_abs_u']:.3g}"],
                ["final gains (sampled)", _fmt(e.get("gains_final"))],
                ["final gains (continuous)", _fmt(c["gains_final"])],
            ],
        )
        doc.p(
            "max |e_y| per window (the decay): "
            + "; ".join(f"from {w[0]:g} s: {w[1]:.2e}, {w[2]:.2e}" for w in e["windows"])
        )
        if "trace" in e:
            png = f"fig_{name}.png"
            _figure(name, e, c, out / png)
            doc.figure(png, f"{fig_no} reproduced: {title}; y against y_M, |e_y| (log), the adaptive gains")
    doc.h(1, "The missile's controller period")
    doc.p(
        "The sampled derivative loop of Example 1 has the per-period gain CAB K_D1 Ts (CAB = 2073 I): "
        f"runs of {res['side_duration']:g} s at each period, the default d_i reading and the other one."
    )
    doc.table(
        ["Ts [ms]", "reading", "status", "t_stop [s]", "|e_y(T)|", "max |u|"],
        [
            [
                f"{r['Ts'] * 1e3:g}",
                _reading(r["readings"]),
                r["status"],
                f"{r['t_stop']:g}",
                _fmt(r["abs_e_y_final"]),
                f"{r['max_abs_u']:.3g}",
            ]
            for r in res["ts_sweep"]
        ],
    )
    li = res["loop_ignored"]
    doc.h(1, "Case B's algebraic loop")
    doc.p(
        "With CB != 0 the command appears in e_y'. Solved each period (the default, with the plant's CB), "
        f"Example 2 tracks as above. Ignored (e_y' from the backward difference, i.e. the previous command): "
        f"status {li['status']} at t = {li['t_stop']:g} s, max |u| {li['max_abs_u']:.3g}. "
        "The ignored loop is u_k + K_D1 CB u_{k-1} + ..., a sampled pole at -eig(K_D1 CB) that leaves the unit "
        "circle as K_D1 adapts."
    )
    doc.h(1, "OCR readings")
    doc.p(
        "Each reconstruction is an option of `looplab.plants.ch09.model` (`MissileParams`, `UnstableParams`). "
        "Default readings are marked; a run is shown for the others (the chapter's controller; "
        "a shorter run where the assumptions fail)."
    )
    rows = []
    for r in res["readings"]:
        run = r.get("run")
        rows.append(
            [
                r["example"] + (" (default)" if r["default"] else ""),
                _reading(r["readings"]),
                _held(r["assumptions"]),
                "; ".join(r["failures"]) or "-",
                _fmt(r["CAB"], 4) if r["example"] == "missile" else _fmt(r["CB"], 4),
                "(see above)"
                if r["default"]
                else (
                    f"{run['status']} (t={run['t_stop']:g}), |e_y({run['duration']:g})| {_fmt(run['abs_e_y_final'])}"
                    if run
                    else "not run (rank-deficient)"
                ),
            ]
        )
    doc.table(["example", "reading", "assumptions", "why not", "CAB (ex. 1) / CB (ex. 2)", "run"], rows)
    doc.h(1, "Beyond the chapter")
    doc.h(2, "Fixed gains")
    rows = []
    for name, d in res["fixed"].items():
        for label, r in d.items():
            rows.append(
                [name, label, r["status"], f"{r['t_stop']:g}", _fmt(r["abs_e_y_final"]), f"{r['max_abs_u']:.3g}"]
            )
    doc.table(["example", "controller", "status", "t_stop [s]", "|e_y(T)|", "max |u|"], rows)
    if "tuned_pi" in res:
        doc.p(
            "A multi-loop PI (loop i: y_i -> u_i) tuned by looplab (`looplab.studies.ch09.fixed.tune_pi`: "
            "Nelder-Mead on the worst IAE of e_y over the second half of 10 s runs across the nominal plant and "
            "4 plants with A entries scaled by 1 + 0.2 U(-1, 1); gains in [1e-3, 100]; commands saturated at "
            "the given limit), then run on the nominal plant. A fixed PI has no model of the sinusoidal "
            "reference: its error cannot vanish."
        )
        doc.table(
            ["example", "kp", "ki", "|u| limit", "worst IAE (box)", "|e_y(T)|", "max |e_y| last 10 s", "max |u|"],
            [
                [
                    name,
                    _fmt(v["tuning"]["kp"]),
                    _fmt(v["tuning"]["ki"]),
                    v["tuning"]["box"]["u_limit"],
                    f"{v['tuning']['worst_iae_second_half']:.3g}",
                    _fmt(v["nominal"]["abs_e_y_final"]),
                    _fmt(v["nominal"]["max_abs_e_y_last_10s"]),
                    f"{v['nominal']['max_abs_u']:.3g}",
                ]
                for name, v in res["tuned_pi"].items()
            ],
        )
    doc.h(2, "Plant perturbations (A entries scaled by 1 + rel U(-1, 1), same controller)")
    doc.table(
        ["example", "rel", "seed", "assumptions", "status", "|e_y(T)|", "max |u|", "max |K|"],
        [
            [
                r["example"],
                r["rel"],
                r["seed"],
                _held(r["assumptions"]),
                r["status"],
                _fmt(r["abs_e_y_final"]),
                f"{r['max_abs_u']:.3g}",
                _fmt(r.get("max_abs_gain", "-")),
            ]
            for r in res["perturbations"]
        ],
    )
    doc.h(2, "Measurement noise (white, per sample; Tf: lag on the output rate)")
    doc.table(
        ["example", "sigma", "Tf [s]", "status", "t_stop [s]", "RMS e_y, last 10 s", "max |u|", "max |K|"],
        [
            [
                r["example"],
                r["sigma"],
                r["Tf"],
                r["status"],
                f"{r['t_stop']:g}",
                _fmt(r.get("rms_e_y_last_10s", "-")),
                f"{r['max_abs_u']:.3g}",
                _fmt(r.get("max_abs_gain", "-")),
            ]
            for r in res["noise"]
        ],
    )
    doc.h(2, "Remark 1: h_ij scaled")
    doc.table(
        [
            "example",
            "h scale",
            "status",
            "max |u - u*| first 1 s",
            "max |u| first 1 s",
            "max |u|",
            "|e_y(T)|",
            "max |K|",
        ],
        [
            [
                r["example"],
                r["h_scale"],
                r["status"],
                f"{r.get('max_abs_u_minus_u_star_first_1s', float('nan')):.3g}",
                f"{r.get('max_abs_u_first_1s', float('nan')):.3g}",
                f"{r['max_abs_u']:.3g}",
                _fmt(r["abs_e_y_final"]),
                _fmt(r.get("max_abs_gain", "-")),
            ]
            for r in res["remark1"]
        ],
    )
    doc.h(2, "Case B: is the implicit command well defined?")
    doc.p(
        "Eq. 5 with CB != 0 defines u implicitly; it exists only while I + K_D1 CB is nonsingular, and the "
        "law (19b) does not keep it so. The chapter's continuous loop of Example 2 with H1 scaled (Radau, 1 s):"
    )
    doc.table(
        ["H1 scale", "integration", "ends at [s]", "min det(I + K_D1 CB)", "max |u|"],
        [
            [
                r["h_scale"],
                "ok" if r["success"] else "fails",
                f"{r['t_end']:.4g}",
                f"{r['min_det']:.3g}",
                f"{r['max_abs_u']:.3g}",
            ]
            for r in res["well_posed"]
        ],
    )
    md = out / "report.md"
    md.write_text(to_markdown(doc))
    html = out / "report.html"
    html.write_text(to_html(doc, out))
    return {"report_md": md, "report_html": html, "out": out}
