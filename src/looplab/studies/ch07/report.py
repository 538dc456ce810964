"""Figures and the report of the chapter-7 study (report.md and report.html)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from ...core.jsonable import to_jsonable
from ...plants.wood_berry import CH07_EQ53, WoodBerryParams
from ...report.document import Document, to_html, to_markdown
from ...tuning import multiloop as M
from .closed_loop import step_run
from .experiment import EQ54, EQ55
from .study import GAMMA1, NOISE_BAND_SD, fmt, printed

PLANT53 = "Wood-Berry variant of Eq. 53 (signs of P12, P22 changed)"


def _fig_records(res, out: Path) -> str:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
    for j, rec in enumerate(res["records"]):
        t = np.arange(rec.n) * rec.dt
        for k, name in enumerate(("y1 = xD", "y2 = xB")):
            axes[0, j].plot(t, rec.y[:, k], lw=0.8, label=name)
        for k, name in enumerate(("e1 = R", "e2 = S")):
            axes[1, j].plot(t, rec.e[:, k], lw=0.8, label=name)
        axes[0, j].set_title(f"Fig. {8 + j}: r{j + 1} = 1, K = 0.1 I, noise variance 1e-4 (seed 0)")
        axes[1, j].set_xlabel("time [min]")
    axes[0, 0].set_ylabel("measured outputs y [mol %]")
    axes[1, 0].set_ylabel("plant inputs e [lb/min]")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"Design data from the engine: {PLANT53}")
    fig.tight_layout()
    p = out / "fig08_09_data.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p.name


def _fig_sigma(res, variant: str, out: Path) -> str:
    import matplotlib.pyplot as plt

    G = M.wood_berry_matrix(CH07_EQ53)
    w = np.logspace(-3, 1.5, 1500)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for g, label, ls in ((res["gains"][variant], "ours (noise-free data)", "-"), (printed(variant), "printed", "--")):
        sc = M.sigma_curves(G, g, w)
        ax.semilogx(w, sc["S_I"], ls, color="C0", label=f"sigma_max(S_I), {label}")
        ax.semilogx(w, sc["T_I"], ls, color="C1", label=f"sigma_max(T_I), {label}")
    ax.axhline(GAMMA1, color="k", lw=0.8, ls=":", label="gamma1 = 1.5")
    ax.set_xlabel("frequency w [rad/min]")
    ax.set_ylabel("max singular value [-]")
    num = "10" if variant == "pi" else "13"
    what = "PI (Eq. 54)" if variant == "pi" else "PID + 1/(0.1 s + 1) (Eq. 55)"
    ax.set_title(f"Fig. {num}: {what}, plant of Eq. 53, exact dead times", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    p = out / f"fig{num}_sigma_{variant}.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p.name


def _fig_steps(res, variant: str, out: Path, backend: str) -> str:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    T = res["T_step"]
    for j, o in enumerate(("xD", "xB")):
        for g, label, ls in ((res["gains"][variant], "ours", "-"), (printed(variant), "printed", "--")):
            r = step_run(CH07_EQ53, g, o, T=T, backend=backend)
            axes[j].plot(r.time, r.signals["xD"], ls, color="C0", label=f"y1 (xD), {label}")
            axes[j].plot(r.time, r.signals["xB"], ls, color="C1", label=f"y2 (xB), {label}")
        num = {"pi": (11, 12), "pid": (14, 15)}[variant][j]
        axes[j].set_title(f"Fig. {num}: r{j + 1} = 1")
        axes[j].set_xlabel("time [min]")
        axes[j].grid(alpha=0.3)
        axes[j].legend(fontsize=8)
    axes[0].set_ylabel("outputs [mol %]")
    what = "PI" if variant == "pi" else "PID + lowpass"
    fig.suptitle(f"Step responses, {what} designs, plant of Eq. 53 (engine, Tustin at 0.05 min)")
    fig.tight_layout()
    p = out / f"fig{11 if variant == 'pi' else 14}_steps_{variant}.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p.name


def _fig_compare(res, out: Path, backend: str) -> str:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    T = res["T_step"]
    for name, g in res["controllers"].items():
        if "Eq." in name:
            continue
        for j, o in enumerate(("xD", "xB")):
            r = step_run(WoodBerryParams(), g, o, T=T, backend=backend)
            axes[0, j].plot(r.time, r.signals[o], lw=1, label=name)
            other = "xB" if o == "xD" else "xD"
            axes[1, j].plot(r.time, r.signals[other], lw=1, label=name)
    for j, o in enumerate(("xD", "xB")):
        other = "xB" if o == "xD" else "xD"
        axes[0, j].set_title(f"unit set-point step on {o}")
        axes[0, j].set_ylabel(f"{o} [mol %]")
        axes[1, j].set_ylabel(f"{other} (interaction) [mol %]")
        axes[1, j].set_xlabel("time [min]")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
        ax.set_ylim(-1.0, 2.0)  # an unstable tuning (ZN per loop) would hide the others
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Original Wood-Berry column: classical multi-loop PI against the data-driven designs (axes clipped)")
    fig.tight_layout()
    p = out / "fig_compare_steps.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p.name


def _fig_seeds(res, out: Path) -> str:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, variant, eq in ((axes[0], "pi", EQ54), (axes[1], "pid", EQ55)):
        rows = [r for r in res["seeds"][variant]["rows"] if "error" not in r]
        for i, c in enumerate(("C0", "C1")):
            ax.scatter(
                [r["k_p"][i] for r in rows], [r["k_i"][i] for r in rows], s=14, color=c, label=f"loop {i + 1}, seeds"
            )
            ax.scatter(
                [eq["k_p"][i]],
                [eq["k_i"][i]],
                marker="*",
                s=160,
                color=c,
                edgecolor="k",
                label=f"loop {i + 1}, printed",
            )
            d = res["designs"][variant]
            ax.scatter(
                [d["k_p"][i]], [d["k_i"][i]], marker="x", s=80, color="k", label="noise-free" if i == 0 else None
            )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("k_p [lb/min per mol %]")
        ax.set_ylabel("k_i [lb/min per mol % per min]")
        n = res["seeds"][variant]["seeds"]
        ax.set_title(f"{'PI (Eq. 54)' if variant == 'pi' else 'PID+LP (Eq. 55)'}: {n} noise seeds, variance 1e-4")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    fig.suptitle(f"Gains designed from noisy data, {PLANT53}")
    fig.tight_layout()
    p = out / "fig_seeds.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p.name


def _gain_text(row, variant) -> str:
    parts = [
        f"k_p = ({fmt(row['k_p'][0])}, {fmt(row['k_p'][1])})",
        f"k_i = ({fmt(row['k_i'][0])}, {fmt(row['k_i'][1])})",
    ]
    if variant == "pid":
        parts.append(f"k_d = ({fmt(row['k_d'][0])}, {fmt(row['k_d'][1])})")
    return ", ".join(parts)


def comparison_table(res) -> tuple[list, list]:
    header = [
        "controller",
        "k_p",
        "k_i",
        "k_d",
        "max σ(S_I)",
        "max σ(T_I)",
        "L_cm [dB]",
        "stable",
        "IAE xD (r1 step)",
        "IAE xB (r2 step)",
        "overshoot r1 / r2 [%]",
        "peak interaction r1 / r2",
    ]
    rows = []
    for r in res["comparison"]:
        a, b = r["step_xD"], r["step_xB"]
        rows.append(
            [
                r["controller"],
                ", ".join(fmt(v, ".3g") for v in r["k_p"]),
                ", ".join(fmt(v, ".3g") for v in r["k_i"]),
                ", ".join(fmt(v, ".3g") for v in r["k_d"]) + (f" (LP {r['lowpass']:g})" if r["lowpass"] else ""),
                fmt(r["max_sigma_S_I"], ".3g") if r["stable"] else "n/a (unstable)",
                fmt(r["max_sigma_T_I"], ".3g") if r["stable"] else "n/a",
                fmt(r["Lcm_db"], ".3g"),
                "yes" if r["stable"] else "NO",
                fmt(a["iae_xD"], ".3g") + ("" if r["stable"] else " (growing)"),
                fmt(b["iae_xB"], ".3g") + ("" if r["stable"] else " (growing)"),
                f"{a['overshoot_pct']:.1f} / {b['overshoot_pct']:.1f}",
                f"{a['interaction_peak']:.2f} / {b['interaction_peak']:.2f}",
            ]
        )
    return header, rows


def _fig_wavelet(res, out: Path) -> str:
    from . import wavelet

    p = out / "fig05_db10.png"
    wavelet.figure(res["wavelet"], p)
    tau, w = wavelet.fig5_curve()
    with open(out / "fig05_db10.csv", "w", newline="") as f:
        cw = csv.writer(f)
        cw.writerow(["tau", "minus_psi_db10_minus_tau"])
        cw.writerows(zip(tau[::8].tolist(), w[::8].tolist(), strict=True))
    return p.name


def _fig_hover_data(res, out: Path, backend: str) -> str:
    import matplotlib.pyplot as plt

    from . import hover

    recs = hover.experiments(hover.HoverDesign(), backend)
    fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
    for j, rec in enumerate(recs):
        t = np.arange(rec.n) * rec.dt
        for k, name in enumerate(("y1 (yaw)", "y2 (roll)")):
            axes[0, j].plot(t, rec.y[:, k], lw=0.8, label=name)
        for k in range(2):
            axes[1, j].plot(t, rec.e[:, k], lw=0.8, label=f"e{k + 1}")
        axes[0, j].set_title(f"r{j + 1} = {hover.HoverDesign().step:g} rad under Eq. 58 (seed 0)")
        axes[1, j].set_xlabel("time [s]")
    axes[0, 0].set_ylabel("measured outputs y [rad]")
    axes[1, 0].set_ylabel("commands e [V]")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Figs. 19-22 on looplab's hovering stand-in (parameters assumed): the design data")
    fig.tight_layout()
    p = out / "fig19_22_hover_data.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p.name


def _fig_hover_steps(res, out: Path) -> str:
    import matplotlib.pyplot as plt

    hv = res["hover"]
    fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
    styles = {"Eq. 60 (printed)": "--", "ours, noise-free data": "-"}
    rows = []
    for key, v in hv["steps"].items():
        name, o = key.split("|")
        o = int(o)
        for k in range(2):
            axes[k, o].plot(v["t"], v["y"][:, k], styles.get(name, "-"), lw=1.0, label=name)
        for t, y1, y2 in zip(v["t"][::50], v["y"][::50, 0], v["y"][::50, 1], strict=True):
            rows.append([name, o + 1, t, y1, y2])
    for o in range(2):
        axes[0, o].set_title(f"step r{o + 1} = {hv['options']['step']:g} rad")
        axes[1, o].set_xlabel("time [s]")
    axes[0, 0].set_ylabel("y1 (yaw) [rad]")
    axes[1, 0].set_ylabel("y2 (roll) [rad]")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Figs. 23-26 on looplab's hovering stand-in: set-point steps (linear loop, limits not reached)")
    fig.tight_layout()
    p = out / "fig23_26_hover_steps.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    with open(out / "fig23_26_hover_steps.csv", "w", newline="") as f:
        cw = csv.writer(f)
        cw.writerow(["controller", "step_on", "t_s", "y1_rad", "y2_rad"])
        cw.writerows(rows)
    return p.name


def _wavelet_section(doc, res, fig: str) -> None:
    wv = res["wavelet"]
    b, a, nr = wv["best"], wv["at_text_alpha"], wv["at_text_alpha_not_reversed"]
    doc.h(1, "Sect. 4.2: the filters against the db10 wavelet (Figs. 4-5)")
    doc.p(
        "Fig. 5 is PyWavelets' db10 mother wavelet (`pywt.Wavelet('db10').wavefun(level=10)`, support [0, 19]), "
        "drawn as the chapter draws it, -phi_db10(-tau), moved onto [0, 19]. The text says alpha = 0.5 is the value "
        "with which the filters' impulse response psi(t) (Fig. 4) can be close to it. Closeness is measured after the "
        "best dilation, shift and amplitude (a wavelet is a family of them): the normalised correlation rho and the "
        "relative L2 distance sqrt(1 - rho^2) (`looplab.studies.ch07.wavelet`)."
    )
    doc.table(
        ["alpha", "template", "rho", "relative L2 distance", "dilation", "shift [s]"],
        [
            [
                fmt(r["alpha"], ".3f"),
                name,
                fmt(r["rho"], ".4f"),
                fmt(r["distance"], ".3f"),
                fmt(r["dilation"], ".3f"),
                fmt(r["shift"], ".2f"),
            ]
            for r, name in (
                (a, "-phi_db10(-t) (reversed)"),
                (nr, "-phi_db10(t) (not reversed)"),
                (b, "reversed, best alpha"),
            )
        ],
    )
    doc.figure(
        fig,
        "Fig. 5 from PyWavelets (left); Fig. 4's psi(t) with the best-fitting reversed db10 (middle); rho against alpha (right).",
    )


def _hover_section(doc, res, figs: dict) -> None:
    hv = res["hover"]
    o = hv["options"]
    doc.h(1, "Section 6: the hovering experiment (Eqs. 56-60) on a stand-in")
    doc.p(
        "The chapter ran Section 6 on a rig and prints no model, no data and not gamma_1, gamma_2, T or the sample "
        "period; looplab runs the same procedure on a linear stand-in (`looplab.plants.hover`, registered as the "
        "plant `hover`). What the chapter gives: yaw y1 and roll y2 (rad) of the arm, the pitch held by the PD "
        "0.4 + 0.2 s/(1 + 0.01 s), voltages limited to +-5 V, a marginally stable 2x2 plant, the data controller "
        "Eq. 58, the stabilising PD Eq. 59, 100 filters in [1e-2, 1e2] rad/s, one solve, the result Eq. 60. "
        "Everything else is assumed (motor lag 50 ms, free yaw and roll with 0.5 s friction time constants, the "
        "couplings through the pitch and the rotors' reaction torques; `looplab.plants.hover.model`). The printed "
        "gains come from the rig's data, so their rows are `not testable`, ours beside (docs/claims.md, Hardware)."
    )
    doc.items(
        [
            f"Data: the engine, closed loop under Eq. 58 (derivative on the measurement), two experiments "
            f"r1 = {o['step']:g} rad and r2 = {o['step']:g} rad, {o['T']:g} s sampled every {o['dt']:g} s; "
            f"measurement noise std {o['noise_std']:g} rad (assumed: encoders and vibration), white, one reading per "
            "sample; experiment j uses seed + 1000 j.",
            f"Design: gamma1 = {o['gamma1']:g}, gamma2 = {fmt(o['gamma2'])} (neither printed), {o['n_filters']} filters "
            f"in [{o['w_lo']:g}, {o['w_hi']:g}] rad/s, alpha = {o['alpha']:g}, the PID's derivative s/(0.01 s + 1) as in "
            "Eqs. 58 and 60, K_a = Eq. 59 (its derivative filtered alike).",
        ]
    )
    rows = []
    for name, v in hv["printed"].items():
        rows.append(
            [
                name + " (printed)",
                ", ".join(fmt(x) for x in v["k_p"]),
                ", ".join(fmt(x) for x in v["k_i"]),
                ", ".join(fmt(x) for x in v["k_d"]),
                fmt(v["max_real_pole"], ".3g"),
                fmt(v["max_sigma_S_I"], ".3g"),
                fmt(v["max_sigma_T_I"], ".3g"),
                "yes" if v["stable"] else "NO",
            ]
        )
    nf = hv["noise_free"]
    if "error" not in nf:
        g, ev = nf["gains"], nf["evaluation"]
        rows.append(
            [
                "ours, noise-free data",
                ", ".join(fmt(x) for x in g["k_p"]),
                ", ".join(fmt(x) for x in g["k_i"]),
                ", ".join(fmt(x) for x in g["k_d"]),
                fmt(ev["max_real_pole"], ".3g"),
                fmt(ev["max_sigma_S_I"], ".3g"),
                fmt(ev["max_sigma_T_I"], ".3g"),
                "yes" if ev["stable"] else "NO",
            ]
        )
    else:
        rows.append(["ours, noise-free data", nf["error"], "", "", "", "", "", ""])
    st = hv["stats"]
    rows.append(
        [f"ours, noisy data ({hv['n_seeds']} seed{'s' if hv['n_seeds'] != 1 else ''})"]
        + (
            [", ".join(fmt(x) for x in st[k]["mean"]) for k in ("k_p", "k_i", "k_d")]
            + ["", "", "", f"{hv['n_stable']} stable"]
            if st["k_p"]["mean"]
            else [f"no design: {hv['n_failed']} of {hv['n_seeds']} seeds infeasible", "", "", "", "", "", ""]
        )
    )
    doc.p("The controllers on the stand-in (exact linear loop; max Re(pole) < 0: stable):")
    doc.table(
        ["controller", "k_p", "k_i", "k_d (s/(0.01 s + 1))", "max Re(pole)", "max σ(S_I)", "max σ(T_I)", "stable"], rows
    )
    doc.p(
        "Why the noisy data give no design: the procedure needs K_a to meet the constraints on every filtered data set "
        "(Theorem 1, q0 < 1). Where a filter's band holds more noise than plant response (the plant rolls off as "
        "1/w^3), the records say y and e are unrelated, and K_a (whose derivative gains equal Eq. 58's) is falsified; "
        "then no gain meets the constraints:"
    )
    doc.table(
        ["noise std [rad]", "filtered data sets", "falsifying K_a", "from w [rad/s]"],
        [[fmt(f["noise_std"]), f["n_sets"], f["n_falsified"], fmt(f["lowest_w"], ".3g")] for f in hv["falsified"]],
    )
    doc.figure(figs["hover_data"], "Figs. 19-22 on the stand-in: the design data (seed 0).")
    sm = hv["step_metrics"]
    doc.table(
        ["controller", "step on", "peak [rad]", "overshoot", "other output's peak [rad]", "peak command [V]"],
        [
            [
                k.split("|")[0],
                f"y{int(k[-1]) + 1}",
                fmt(v["peak"], ".4f"),
                f"{100 * v['overshoot']:.1f} %",
                fmt(v["cross_peak"], ".4f"),
                fmt(v["peak_command"], ".3f"),
            ]
            for k, v in sm.items()
        ],
    )
    doc.figure(figs["hover_steps"], "Figs. 23-26 on the stand-in: Eq. 60 (dashed) and our design (solid).")


def write(res: dict, out: Path, command: str, backend: str) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    figs = {
        "data": _fig_records(res, out),
        "sigma_pi": _fig_sigma(res, "pi", out),
        "sigma_pid": _fig_sigma(res, "pid", out),
        "steps_pi": _fig_steps(res, "pi", out, backend),
        "steps_pid": _fig_steps(res, "pid", out, backend),
        "compare": _fig_compare(res, out, backend),
        "seeds": _fig_seeds(res, out),
    }
    if "wavelet" in res:
        figs["db10"] = _fig_wavelet(res, out)
    if "hover" in res:
        figs["hover_data"] = _fig_hover_data(res, out, backend)
        figs["hover_steps"] = _fig_hover_steps(res, out)
    doc = Document("Book chapter 7 (Saeki and Kishi): multi-loop PID by data-driven loop shaping")
    sc = res["claims_score"]
    other = [f"{name}: {r['text']}" for name, r in res["readings"].items() if not r["default"]]
    doc.p(
        f"Reproduced with `{command}` ({'quick: fewer seeds and sweeps' if res['quick'] else 'full run'}; "
        f"{res['timing_s']:.0f} s). Claims (docs/claims.md): **{sc['text']}**, the source's claims of the default "
        f"reading `{res['default_reading']}` (named in `looplab.studies.ch07.study.DEFAULT_READING` before anything "
        f"runs: the chapter's data were noisy). Second reading, {'; '.join(other)}. looplab's additions (BLT, "
        "which the chapter never mentions; the time reversal of db10; the design on looplab's hovering stand-in): "
        f"{sc['additions']['matched']}/{sc['additions']['total']}, not in the headline."
    )
    doc.h(1, "What was run")
    o = res["options"]
    doc.items(
        [
            "Plant (Eq. 53): Wood-Berry with the signs of P12 and P22 changed; P21 read as 6.6 e^-7s/(10.9 s + 1) "
            "(the printed element is garbled). Time unit: the column's minutes (the text says seconds).",
            f"Data: the project's engine, closed loop K = 0.1 I, two experiments r1 = 1 and r2 = 1, T = {o['T']:g}, "
            f"sampled every {o['dt']:g}; measurement noise Gaussian, variance {o['noise_var']:g}, one reading per sample; "
            "experiment j uses seed + 1000 j.",
            f"Design: gamma1 = {o['gamma1']:g}, {o['n_filters']} filters (Eqs. 46-47) log-spaced in [{o['w_lo']:g}, "
            f"{o['w_hi']:g}], alpha = {o['alpha']:g} (not stated for Section 5), discretisation '{o['method']}' (lsim-like), "
            "y_I by the trapezoid rule, y_D by central differences, <.,.>_T by the rectangle rule; K_a = the data "
            "controller 0.1 I (for Eq. 55 in the coordinates of P/(0.1 s + 1): kp = 0.1, kd = 0.01); LP by "
            "scipy linprog (HiGHS).",
            "Evaluation: sigma_max of S_I and T_I from the exact frequency response (e^{-j w theta}); stability by the "
            "generalised Nyquist criterion on det(I + P K); step responses on the engine with every controller "
            "discretised by Tustin at 0.05 min.",
        ]
    )
    doc.h(1, "Claims")
    doc.p(
        "Rule (docs/claims.md): a printed gain is reproduced when ours rounds to it (half a unit of its last digit). "
        "The chapter's data were noisy, so in the default reading `noisy` the tolerance is the spread of our designs "
        f"over the same noise ({NOISE_BAND_SD:g} standard deviations over the seeds, plus the printed half unit) and "
        "ours is their mean; in the reading `noise-free` it is the printed digits alone. Each row states its "
        "tolerance or the margin of its word and its reading."
    )
    for origin, title in (("source", "The chapter's claims"), ("looplab", "looplab's additions")):
        doc.h(2, title)
        doc.table(
            ["claim", "where", "reading", "source", "ours", "tolerance / margin", "verdict", "why"],
            [
                [
                    c["claim"],
                    c["where"],
                    c["reading"] + (" (default)" if c["reading"] == res["default_reading"] else ""),
                    c["source_value"],
                    fmt(c["ours"]),
                    c["tolerance"],
                    c["verdict"],
                    c["why"],
                ]
                for c in res["claims"]
                if c["origin"] == origin
            ],
        )
    sp, sd = res["seeds"]["pi"], res["seeds"]["pid"]
    doc.p(
        f"Noise seeds: PI {sp['seeds']} seeds, {sp['n_stable']} stable closed loops ({sp['n_failed']} designs failed); "
        f"PID + lowpass {sd['seeds']} seeds, {sd['n_stable']} stable ({sd['n_failed']} failed)."
    )
    doc.h(1, "Design data")
    doc.figure(figs["data"], "Figs. 8-9: the engine's closed-loop records under K = 0.1 I (seed 0).")
    doc.h(1, "Frequency responses (exact dead times)")
    ev = res["evaluation"]
    doc.table(
        ["design", "max σ(S_I)", "at w", "max σ(T_I)", "at w", "stable"],
        [
            [
                k,
                fmt(v["max_sigma_S_I"], ".3g"),
                fmt(v["w_S_I"], ".3g"),
                fmt(v["max_sigma_T_I"], ".3g"),
                fmt(v["w_T_I"], ".3g"),
                "yes" if v["stable"] else "NO",
            ]
            for k, v in ev.items()
        ],
    )
    doc.figure(figs["sigma_pi"], "Fig. 10: singular values of S_I and T_I, PI designs.")
    doc.figure(figs["sigma_pid"], "Fig. 13: singular values of S_I and T_I, PID + lowpass designs.")
    doc.h(1, "Step responses")
    doc.figure(figs["steps_pi"], "Figs. 11-12: PI, ours (solid) and Eq. 54 (dashed).")
    doc.figure(figs["steps_pid"], "Figs. 14-15: PID + lowpass, ours (solid) and Eq. 55 (dashed).")
    doc.h(1, "Noise: designs over seeds")
    doc.figure(figs["seeds"], "Gains from noisy data, one point per seed; stars: printed; crosses: noise-free.")
    rows = []
    for v in ("pi", "pid"):
        st = res["seeds"][v]["stats"]
        for k in st:
            if st[k]["mean"] is None:
                continue
            rows.append(
                [v, k]
                + [
                    f"{st[k]['mean'][i]:.4g} ± {(st[k]['std'] or [0, 0])[i]:.2g} [{st[k]['min'][i]:.4g}, {st[k]['max'][i]:.4g}]"
                    for i in range(2)
                ]
            )
    doc.table(["design", "gain", "loop 1: mean ± sd [min, max]", "loop 2"], rows)
    doc.h(1, "Sensitivity to the unstated choices (noise-free)")
    doc.table(
        ["design", "option", "value", "gains"],
        [
            [r["variant"], r["option"], str(r["value"]), r.get("error") or _gain_text(r, r["variant"])]
            for r in res["sweeps"]
        ],
    )
    doc.h(1, "How firmly the data fix each gain")
    nr = res["near_optimal"]
    doc.p(
        "The LP's optimum is unique, but J = sum K_I is flat along K_P: the range of each gain over all designs that "
        "meet every constraint and reach at least 99 % of the optimal J (noise-free data):"
    )
    rows = []
    for v, eq in (("pi", EQ54), ("pid", EQ55)):
        for k, per in nr[v].items():
            for i, (lo, hi) in enumerate(per):
                rows.append(
                    [v, f"{k}[{i + 1}]", fmt(res["designs"][v][k][i]), f"[{fmt(lo)}, {fmt(hi)}]", fmt(eq[k][i])]
                )
    doc.table(["design", "gain", "optimum", "range within 1 % of J", "printed"], rows)
    doc.h(1, "Extension: with the T_I constraint (18)")
    doc.p(
        "Not in the text's Section 5 (which uses (17) alone): the PI design from the same noise-free data with "
        "gamma2 > 1 (Theorem 3, linear), = 1 (Theorem 2, linear) and < 1 (Theorem 2 as a second-order cone, "
        "the corrected LMI (39), cvxpy with Clarabel). J = sum K_I does not force each K_I > 0."
    )
    doc.table(
        ["gamma2", "k_p", "k_i", "J", "solver", "max σ(S_I)", "max σ(T_I)", "stable"],
        [
            [fmt(r["gamma2"])]
            + (
                [r["error"]] + [""] * 6
                if "error" in r
                else [
                    ", ".join(fmt(v) for v in r["k_p"]),
                    ", ".join(fmt(v) for v in r["k_i"]),
                    fmt(r["J"]),
                    r["solver"],
                    fmt(r["max_sigma_S_I"], ".3g"),
                    fmt(r["max_sigma_T_I"], ".3g"),
                    "yes" if r["stable"] else "NO",
                ]
            )
            for r in res["gamma2"]
        ],
    )
    if res["noise_rate"]:
        doc.h(1, "Noise: the sample period of the data and the noise")
        doc.p("One noise reading per sample at the printed variance; 5 seeds per row (mean ± sd).")
        rows = []
        for r in res["noise_rate"]:
            cells = []
            for k in ("k_p", "k_i", "k_d"):
                st = r.get(k)
                cells.append(
                    ""
                    if not st
                    else "; ".join(f"{m:.4g} ± {sd:.2g}" for m, sd in zip(st["mean"], st["std"], strict=True))
                )
            rows.append([fmt(r["dt"]), r["variant"], r["n"], *cells])
        doc.table(["dt", "design", "seeds", "k_p (loop 1; loop 2)", "k_i", "k_d"], rows)
    if "wavelet" in res:
        _wavelet_section(doc, res, figs["db10"])
    if "hover" in res:
        _hover_section(doc, res, figs)
    doc.h(1, "Against the classical multi-loop tunings (original column)")
    doc.p(
        f"RGA(0)[1,1] = {res['rga'][0][0]:.3f}: the diagonal pairing. BLT: F = {res['blt']['F']:.3f}, L_cm = "
        f"{res['blt']['Lcm_db']:.2f} dB. The data-driven gains are shown in the original signs (loop 2 negated). "
        f"IAE over {res['T_step']:g} min for a unit set-point step."
    )
    header, rows = comparison_table(res)
    doc.table(header, rows)
    doc.figure(figs["compare"], "Set-point steps on the original Wood-Berry column under each tuning.")
    doc.h(1, "What drives the differences")
    doc.items(
        [
            "K_P (loop 1 of Eq. 54 especially) is the least determined gain: J is flat along K_P (the near-optimal "
            "ranges above: a design 1 % short of the optimal J may have K_P 10-30 % away), so small differences in the "
            "data or in the unstated choices move K_P far while K_I stays within a few per cent. alpha moves it most "
            "(sweep table). The text states none of alpha, T, the filter discretisation or K_a.",
            "Noise: the high-frequency filters (up to 10 rad/min) see mostly noise; the PID's derivative regressor "
            "amplifies it, so the PID design scatters far more over seeds than the PI.",
            "P21 of Eq. 53 is garbled in the source; Wood and Berry's element is assumed.",
        ]
    )
    md = out / "report.md"
    md.write_text(to_markdown(doc))
    html = out / "report.html"
    html.write_text(to_html(doc, out))
    header, rows = comparison_table(res)
    with open(out / "comparison.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)
    return {"report_md": md, "report_html": html, "figures": figs, "out": out}


def dump_json(payload: dict, out: Path) -> Path:
    p = out / "ch07.json"
    p.write_text(json.dumps(to_jsonable(payload), indent=2))
    return p
