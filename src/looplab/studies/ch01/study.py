"""Chapter 1's reproduction: the printed numbers checked, BSM1 against bsm2-python, the
benchmark row, and Case 2 (identification, RGA, M2/M3/M4, Table 6) on looplab's BSM1.

``quick``: the printed checks and the steady state only (seconds); the full study runs
the BSM1 dry-weather closed loops (minutes each on two cores).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ...core.jsonable import to_jsonable

# the chapter's printed numbers (Table 3 Case 1, Table 4 Case 2, Eqs. 11-12, 16, Table 6)
KI = {
    "dry": [[59.14, 26.06, -40.77], [-37.30, 124.33, -65.83], [-9.23, -23.39, 28.20]],
    "rain": [[75.294, 13.37, -41.365], [-18.162, 80.695, -39.243], [-20.946, -19.925, 38.292]],
}
KC = {
    "dry": [[0.201, -0.04, -0.02], [0.009, 0.127, -0.232], [-0.019, -0.014, 0.297]],
    "rain": [[0.159, -0.088, 0.185], [-0.063, 0.113, 0.002], [-0.041, -0.043, 0.131]],
}
K4 = {
    "dry": [[25.530, -2.595, -8.371], [0.097, 21.744, -17.936], [-5.620, -2.438, 12.232]],
    "rain": [[25.849, -4.399, 1.839], [-9.249, 21.571, -5.454], [-6.849, -5.581, 14.655]],
}
EQ_RGA = {
    "dry": [[1.508, -0.104, -0.401], [0.560, 2.076, -1.640], [-1.068, -0.974, 3.041]],
    "rain": [[1.588, -0.052, -0.540], [0.185, 1.492, -0.675], [-0.777, -0.439, 2.217]],
}
ALPHA = {"dry": (0.95, 0.995), "rain": (0.96, 0.996)}  # printed, read
KI2_CONST = [[3427.0, -5302.0], [3.5, 36.9]]
KC2_CONST = [[181.673, 29.368], [1.627, 0.511]]
K42_CONST = [[1694.5, -564.1], [11.3, 8.7]]
RGA16_DRY = 1.558
RGA14_U2 = 0.682
TABLE6 = {
    "Benchmark": (7241.27, 2.528, 12.439),
    "M2": (6532.14, 3.029, 12.489),
    "M3": (6387.12, 2.267, 14.53),
    "M4": (6376.11, 2.411, 12.045),
}
TABLE6_PCT = {"M2": (-9.8, 19.8, 0.4), "M3": (-11.7, -10.3, 16.8), "M4": (-11.9, -4.6, -3.2)}
# the chapter's Case-2 dry-model scalars (Table 4), the starting point of our tuning
TABLE4_DRY = {
    "M2": {"rho": 31.038, "eps": 117.231},
    "M3": {"rho": 4000.0, "eps": 1326700.0},
    "M4": {"rho": 25.0, "eps": 3183.0, "alpha": 0.985},
}


def _row(claim, printed, ours, ok, note=""):
    verdict = ok if isinstance(ok, str) else ("reproduced" if ok else "not reproduced")
    return {"claim": claim, "printed": printed, "ours": ours, "verdict": verdict, "note": note}


def printed_checks() -> tuple[list, dict]:
    from scipy.optimize import minimize_scalar

    from ...analysis.interaction import rga
    from ...tuning.mimo_pi import m4_matrix

    rows, data = [], {}
    for case in ("dry", "rain"):
        L = rga(np.linalg.inv(KI[case]))
        d = float(np.max(np.abs(L - np.array(EQ_RGA[case]))))
        rows.append(
            _row(
                f"Case 1 {case}: printed K_i = G(0)^-1 (its RGA is Eq. {11 if case == 'dry' else 12})",
                f"Eq. {11 if case == 'dry' else 12}",
                f"max |diff| {d:.4f}",
                d < 5e-3,
            )
        )

        def err(a, case=case):
            K = m4_matrix(np.linalg.inv(KI[case]), np.linalg.inv(KC[case]), a)
            return float(np.linalg.norm(K - np.array(K4[case])) / np.linalg.norm(K4[case]))

        pa, ra = ALPHA[case]
        best = minimize_scalar(err, bounds=(0.9, 1.0), method="bounded").x
        rows.append(
            _row(
                f"Case 1 {case}: printed M4 K = Eq. 25 [alpha G(0) + (1-alpha) CB]^-1",
                f"alpha {pa}",
                f"error {100 * err(pa):.0f} % at {pa}; {100 * err(ra):.2f} % at {ra}; best alpha {best:.4f}",
                err(ra) < 0.01 and err(pa) > 0.5,
                f"alpha read {ra} (a dropped digit)",
            )
        )
        data[f"m4_alpha_best_{case}"] = best

    def err2(a):
        K = m4_matrix(np.linalg.inv(KI2_CONST), np.linalg.inv(KC2_CONST), a)
        return float(np.linalg.norm(K - np.array(K42_CONST)) / np.linalg.norm(K42_CONST))

    best2 = minimize_scalar(err2, bounds=(0.95, 1.0), method="bounded").x
    rows.append(
        _row(
            "Case 2 constant: printed M4 K = Eq. 25",
            "alpha 0.988",
            f"error {100 * err2(0.988):.1f} % at 0.988; best alpha {best2:.4f} ({100 * err2(best2):.3f} %)",
            "differs (explained)",
            "the printed alpha is not the one that gives the printed K",
        )
    )
    ae0, nh0, no0 = TABLE6["Benchmark"]
    for m, pct in TABLE6_PCT.items():
        ae, nh, no = TABLE6[m]
        mine = (100 * (ae / ae0 - 1), 100 * (nh / nh0 - 1), 100 * (no / no0 - 1))
        ok = all(abs(a - b) <= 0.06 for a, b in zip(mine, pct))
        rows.append(
            _row(
                f"Table 6 {m} percentages (AE, NH4, NO3)",
                ", ".join(f"{v:+.1f}" for v in pct),
                ", ".join(f"{v:+.2f}" for v in mine),
                ok or "differs (explained)",
                "" if ok else "M3 AE: -11.80 % from the table's own values, printed -11.7 %",
            )
        )
    return rows, data


def steady_state_check() -> tuple[dict, np.ndarray]:
    from ...plants.bsm1.benchmark import REFERENCE, open_loop_steady_state
    from ...plants.bsm1.model import effluent

    ref = json.loads(Path(REFERENCE).read_text())
    x = open_loop_steady_state()
    eff = effluent(x)
    worst = max(abs(float(eff[k]) - v) / abs(v) for k, v in ref["effluent"].items() if v != 0)
    return _row(
        "BSM1 open-loop steady state = bsm2-python's 200-day state (every effluent component)",
        "within 1e-4",
        f"max rel. diff {worst:.1e}",
        worst < 1e-4,
    ), x


def benchmark_row(backend: str) -> tuple[list, dict]:
    from ...plants.bsm1.benchmark import benchmark_run

    out = benchmark_run("dry", "default", backend=backend)
    ev = out["evaluation"]
    a = ev["effluent_avg"]
    ae0, nh0, no0 = TABLE6["Benchmark"]
    rows = [
        _row(
            "Benchmark row AE (Eq. 35, K_La in 1/h), kWh/d", f"{ae0}", f"{ev['ae']:.2f}", abs(ev["ae"] / ae0 - 1) < 0.01
        ),
        _row(
            "Benchmark row avg NH4-N effluent, mg/l",
            f"{nh0}",
            f"{a['S_NH']:.3f} (flow-weighted; time avg {ev['effluent_time_avg']['S_NH']:.3f})",
            abs(a["S_NH"] / nh0 - 1) < 0.05,
        ),
        _row("Benchmark row avg NO3-N effluent, mg/l", f"{no0}", f"{a['S_NO']:.3f}", abs(a["S_NO"] / no0 - 1) < 0.02),
    ]
    # the other reading (plants/bsm1/readings.py): the protocol's start (a first 14-day dry
    # run) and Copp 2002's nitrate sensor; Table 6's percentages stay against the row above,
    # from the same start as the M2-M4 runs
    pro = benchmark_run("dry", "default", backend=backend, sensor="cost2002", start="dry-after-dry")
    ep = pro["evaluation"]
    note = "protocol start (after a first 14-day dry run) + COST 2002 nitrate sensor"
    for label, ours, printed in (
        ("AE, kWh/d", ep["ae"], ae0),
        ("avg NH4-N effluent, mg/l", ep["effluent_avg"]["S_NH"], nh0),
        ("avg NO3-N effluent, mg/l", ep["effluent_avg"]["S_NO"], no0),
    ):
        rows.append(
            _row(
                f"Benchmark row {label}, read with the {note}",
                f"{printed}",
                f"{ours:.3f} ({100 * (ours / printed - 1):+.2f} %)",
                abs(ours / printed - 1) < 0.005,
            )
        )
    out["protocol_cost2002"] = {k: v for k, v in pro.items() if k != "result"}
    return rows, out


def case2(x_ol: np.ndarray, bench: dict, backend: str) -> tuple[list, dict]:
    from ...analysis.interaction import rga_steady_state, singular_values
    from ...plants.bsm1.simulate import DefaultControl, closed_loop_steady_state
    from ...tuning.mimo_pi import dc_gain, optimise_scalars
    from . import case2 as C

    x_op, u_op = C.operating_point(x_ol)
    u, y = C.excite(x_op, u_op, 8.0, backend=backend)
    m, v = C.identify_case2(u, y)
    sys = m.continuous()
    L = rga_steady_state(sys)
    G0 = dc_gain(m.Ac, m.Bc, m.C)
    w = np.logspace(-1, 3, 200)
    sv = singular_values(sys, w)
    wb = float(w[np.argmax(sv[:, 0] < sv[0, 0] / np.sqrt(2))]) if (sv[:, 0] < sv[0, 0] / np.sqrt(2)).any() else 1.0
    rows = [
        _row(
            "Case 2 model VAF (Eq. 7) on the held-out quarter, % (S_NO2, DO5)",
            "97.03, 92.23 (constant)",
            f"{v[0]:.2f}, {v[1]:.2f}",
            bool((v > 85).all()),
            "our excitation: PRBS +-10 %, clock 0.05 d",
        ),
        _row(
            "Case 2 RGA lambda_11 at u2 (Eq. 14)",
            f"{RGA14_U2}",
            f"{L[0, 0]:.3f}",
            "not comparable exactly",
            "depends on the identified model (the chapter's matrices are not printed)",
        ),
    ]
    x_cl, kla5, q_intr = closed_loop_steady_state(x_ol, DefaultControl(), backend=backend)
    results = {"vaf": v.tolist(), "rga": L.tolist(), "G0": G0.tolist(), "CB": (m.C @ m.Bc).tolist(), "w_b": wb}
    t6 = {}
    for meth in ("M2", "M3", "M4"):
        start = dict(TABLE4_DRY[meth])
        if meth == "M3":
            start["w_b"] = wb
        g, cost = optimise_scalars(sys, meth, start, q=1e6, r=1e-3)
        gains = C.gains_on_bsm1(g.kp, g.ki, None)
        res, ev = C.dry_run(gains, x_cl, kla5, q_intr, backend=backend, name=meth)
        entry = {"rho": g.rho, "eps": g.eps, "kp": g.kp.tolist(), "ki": g.ki.tolist(), "cost": cost, **g.extra}
        if ev is None:
            entry["status"] = res.status
        else:
            entry.update(
                {
                    "ae": ev["ae"],
                    "nh4": ev["effluent_avg"]["S_NH"],
                    "no3": ev["effluent_avg"]["S_NO"],
                    "q_intr_avg": ev["q_intr_avg"],
                    "eq": ev["eq"],
                }
            )
        t6[meth] = entry
    results["table6"] = t6
    results["model"] = {"Ac": m.Ac.tolist(), "Bc": m.Bc.tolist(), "C": m.C.tolist()}
    try:
        results["figures"] = case2_figures(sys, {k: {"kp": v["kp"], "ki": v["ki"]} for k, v in t6.items()}, _OUT[0])
    except (ValueError, np.linalg.LinAlgError) as exc:  # a figure must not sink the study
        results["figures_error"] = str(exc)
    b = bench["evaluation"]
    base = (b["ae"], b["effluent_avg"]["S_NH"], b["effluent_avg"]["S_NO"])
    for meth, e in t6.items():
        if "ae" not in e:
            rows.append(_row(f"Table 6 {meth} (ours)", str(TABLE6[meth]), f"run {e['status']}", False))
            continue
        pct = [100 * (e["ae"] / base[0] - 1), 100 * (e["nh4"] / base[1] - 1), 100 * (e["no3"] / base[2] - 1)]
        e["pct"] = pct
        rows.append(
            _row(
                f"Table 6 {meth}: AE, NH4, NO3 (% vs our benchmark row)",
                ", ".join(f"{p:+.1f}" for p in TABLE6_PCT[meth]),
                ", ".join(f"{p:+.1f}" for p in pct),
                "ours (own identification)",
                f"AE {e['ae']:.0f} kWh/d, NH4 {e['nh4']:.3f}, NO3 {e['no3']:.3f} mg/l",
            )
        )
    lf = low_frequency_sensitivity(sys, {k: {"kp": v["kp"], "ki": v["ki"]} for k, v in t6.items()})
    results["sensitivity"] = lf
    lowest = min(lf, key=lambda k: lf[k]["low"])
    rows.append(
        _row(
            "M2 lowest |S| at low frequency (sigma_max S at 0.1 rad/d)",
            "M2 (Case 1)",
            ", ".join(f"{k} {v['low']:.3f} (peak {v['peak']:.2f})" for k, v in lf.items()),
            lowest == "M2",
            "read on Case 2; the chapter says it of Case 1 (the Fig. 9 rows)",
        )
    )
    done = [k for k in t6 if "ae" in t6[k]]
    if done:
        best = min(done, key=lambda k: t6[k]["ae"])
        rows.append(_row("Table 6: M4 lowest AE of the MPI designs", "M4", best, best == "M4"))
    if "M3" in done:
        low = t6["M3"]["q_intr_avg"] < 0.5 * bench["evaluation"]["q_intr_avg"]
        rows.append(
            _row(
                "Case 2: M3 'has no control on S_NO2' (low Q_intr)",
                "yes",
                f"mean Q_intr {t6['M3']['q_intr_avg']:.0f} vs benchmark {bench['evaluation']['q_intr_avg']:.0f} m3/d",
                low,
            )
        )
    return rows, results


def case2_figures(sys, designs: dict, out: Path) -> list:
    """DRGA (real part of lambda_11), singular values of G, and sigma_max of S and of S G
    per design (chapter Figs. 4, 5, 9-11) for the identified Case-2 model."""
    import matplotlib.pyplot as plt

    from ...analysis.interaction import dynamic_rga, loop_sensitivities, pi_controller, singular_values

    w = np.logspace(-1, 4, 300)  # rad/d
    names = []
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    D = dynamic_rga(sys, w)
    ax[0].semilogx(w, D[:, 0, 0].real, label="Re lambda_11")
    ax[0].semilogx(w, D[:, 0, 1].real, label="Re lambda_12")
    ax[0].set_xlabel("frequency [rad/d]")
    ax[0].set_ylabel("dynamic RGA [1]")
    ax[0].legend(fontsize=8)
    ax[0].set_title("BSM1 Case 2 (S_NO2, DO5 by Q_intr, K_La5): DRGA")
    sv = singular_values(sys, w)
    ax[1].loglog(w, sv[:, 0], label="sigma_max")
    ax[1].loglog(w, sv[:, -1], label="sigma_min")
    ax[1].set_xlabel("frequency [rad/d]")
    ax[1].set_ylabel("singular value of G [g/m3 per unit input]")
    ax[1].legend(fontsize=8)
    ax[1].set_title("singular values of the identified model")
    fig.tight_layout()
    fig.savefig(out / "case2_drga_sv.png", dpi=110)
    plt.close(fig)
    names.append(("case2_drga_sv.png", "Case 2 identified model: dynamic RGA and singular values"))
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for meth, g in designs.items():
        ls = loop_sensitivities(sys, pi_controller(g["kp"], g["ki"]), w)
        ax[0].loglog(w, ls["sigma_max_S"], label=meth)
        ax[1].loglog(w, ls["sigma_max_SG"], label=meth)
    ax[0].set_ylabel("sigma_max S [1]")
    ax[1].set_ylabel("sigma_max (I + G K)^-1 G")
    for a in ax:
        a.set_xlabel("frequency [rad/d]")
        a.legend(fontsize=8)
    ax[0].set_title("Case 2 sensitivity, M2/M3/M4 (Lyapunov-tuned)")
    ax[1].set_title("Case 2 input-disturbance response")
    fig.tight_layout()
    fig.savefig(out / "case2_sensitivity.png", dpi=110)
    plt.close(fig)
    names.append(("case2_sensitivity.png", "Case 2: largest singular value of S and of S G per design"))
    return names


def low_frequency_sensitivity(sys, designs: dict, w: float = 0.1) -> dict:
    """sigma_max S at ``w`` rad/d and its peak over 0.1 .. 1e4 rad/d, per design."""
    from ...analysis.interaction import loop_sensitivities, pi_controller

    grid = np.concatenate([[w], np.logspace(-1, 4, 300)])
    out = {}
    for meth, g in designs.items():
        ls = loop_sensitivities(sys, pi_controller(g["kp"], g["ki"]), grid)
        out[meth] = {"low": float(ls["sigma_max_S"][0]), "peak": float(ls["sigma_max_S"].max())}
    return out


def _figure(bench_res, out: Path) -> str | None:
    import matplotlib.pyplot as plt

    if bench_res is None:
        return None
    t = bench_res.time
    fig, ax = plt.subplots(3, 1, sharex=True, figsize=(8, 7))
    ax[0].plot(t, bench_res.signals["r5.S_O"], lw=0.7, label="S_O,5")
    ax[0].plot(t, bench_res.signals["r2.S_NO"], lw=0.7, label="S_NO,2")
    ax[0].set_ylabel("concentration [g/m3]")
    ax[0].legend(fontsize=8)
    ax[1].plot(t, bench_res.signals["KLa5"], lw=0.7)
    ax[1].set_ylabel("K_La5 [1/d]")
    ax[2].plot(t, bench_res.signals["Q_intr"], lw=0.7)
    ax[2].set_ylabel("Q_intr [m3/d]")
    ax[2].set_xlabel("time [d]")
    ax[0].set_title("BSM1, dry influent, default PI strategy (K 500/15000, Ti 0.001/0.05 d), 30 s period")
    fig.tight_layout()
    name = "bsm1_default_dry.png"
    fig.savefig(out / name, dpi=110)
    plt.close(fig)
    return name


_OUT: list = [Path(".")]


def run_study(out: Path, quick: bool = False, backend: str = "numba") -> dict:
    from ...report.document import Document, to_html, to_markdown

    out.mkdir(parents=True, exist_ok=True)
    _OUT[0] = out
    rows, data = printed_checks()
    ss_row, x_ol = steady_state_check()
    rows.append(ss_row)
    bench, c2, fig = None, None, None
    from ...plants.bsm1.simulate import open_loop_commands
    from .case1_study import run_case1

    try:
        c1_rows, c1 = run_case1(x_ol, open_loop_commands(), out, quick=quick, backend=backend)
    except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:
        c1_rows, c1 = [_row("Case 1 (DO3-5 by K_La3-5)", "-", f"failed: {exc}", "not reproduced")], {}
    rows += c1_rows
    if quick:
        rows.append(
            _row(
                "Benchmark row (AE 7241.27, NH4 2.528, NO3 12.439) and Case 2 / Table 6", "-", "-", "not run (--quick)"
            )
        )
    else:
        brows, bench = benchmark_row(backend)
        rows += brows
        fig = _figure(bench.pop("result"), out)
        try:
            crows, c2 = case2(x_ol, bench, backend)
            rows += crows
        except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:
            rows.append(_row("Case 2 identification, tuning and Table 6", "-", f"failed: {exc}", "not reproduced"))
    if c2 is not None and "model" in c2:
        rows += fig11_case2_rows(c2)
    rows += m4_summary_rows(rows)
    doc = Document("Book chapter 1: BSM1 under multivariable PI control (Wahab, Katebi, Balderud)")
    doc.p(
        "Plant: looplab's BSM1 (five ASM1 reactors, 10-layer Takacs settler; Alex et al. 2008 parameters), "
        "cross-checked against bsm2-python 0.0.16. AE is Eq. 35 read with K_La in 1/h (0.4032 = 0.0007 * 24^2, "
        "7.8408 = 0.3267 * 24), which is the COST evaluation's own formula; read literally with 1/d it gives millions of kWh/d."
    )
    doc.h(1, "Claims")
    doc.table(
        ["claim", "printed", "ours", "verdict", "note"],
        [[r["claim"], r["printed"], r["ours"], r["verdict"], r["note"]] for r in rows],
    )
    if bench is not None:
        ev = bench["evaluation"]
        doc.h(1, "Benchmark row (default strategy, dry influent, days 7-14)")
        doc.table(
            ["quantity", "chapter", "looplab"],
            [
                ["AE (Eq. 35), kWh/d", "7241.27", f"{ev['ae']:.2f}"],
                ["AE (BSM1 2008 formula), kWh/d", "-", f"{ev['ae_bsm1_2008']:.1f}"],
                ["PE (COST 2002 / BSM1 2008), kWh/d", "-", f"{ev['pe']:.1f} / {ev['pe_bsm1_2008']:.1f}"],
                ["EQ, kg PU/d", "-", f"{ev['eq']:.1f}"],
                ["avg NH4-N, mg/l", "2.528", f"{ev['effluent_avg']['S_NH']:.3f}"],
                ["avg NO3-N, mg/l", "12.439", f"{ev['effluent_avg']['S_NO']:.3f}"],
                ["S_NH > 4 mg/l, % of time", "-", f"{ev['violations']['S_NH']['percent']:.2f}"],
                ["N_tot > 18 mg/l, % of time", "-", f"{ev['violations']['N_tot']['percent']:.2f}"],
            ],
        )
    if fig:
        doc.figure(fig, "BSM1 dry influent under the default strategy: S_O,5 and S_NO,2 (top), K_La5, Q_intr")
    if c2 is not None:
        doc.h(1, "Case 2 on our identification")
        doc.p(
            f"VAF {c2['vaf']}, RGA(0) {np.round(c2['rga'], 3).tolist()}, G(0) {np.round(c2['G0'], 6).tolist()}, w_b {c2['w_b']:.3g} rad/d."
        )
        doc.table(
            ["method", "rho", "eps", "AE kWh/d", "NH4", "NO3", "% (AE, NH4, NO3)"],
            [
                [
                    k,
                    f"{e['rho']:.4g}",
                    f"{e['eps']:.4g}",
                    f"{e.get('ae', float('nan')):.1f}",
                    f"{e.get('nh4', float('nan')):.3f}",
                    f"{e.get('no3', float('nan')):.3f}",
                    ", ".join(f"{p:+.1f}" for p in e.get("pct", [])),
                ]
                for k, e in c2["table6"].items()
            ],
        )
        for name, cap in c2.get("figures", []):
            doc.figure(name, cap)
    case1_report(doc, c1, quick)
    doc.h(1, "Not reproduced here")
    doc.items(
        [
            "The storm influent: bsm2-python ships no storm file (give one with --influent-file).",
            "bsm2-python's raininfluent.csv is corrupted (values rounded to 2 decimals, Q in thousands, three "
            "flows with a thousands separator); plants/bsm1/rain_file.py reads it as the BSM1 file, undoing that.",
        ]
    )
    md = out / "report.md"
    md.write_text(to_markdown(doc))
    (out / "report.html").write_text(to_html(doc, out))
    payload = {
        "claims": rows,
        "printed": data,
        "quick": quick,
        "report_md": str(md),
        "report_html": str(out / "report.html"),
    }
    if bench is not None:
        payload["benchmark"] = bench
    if c2 is not None:
        payload["case2"] = c2
    if c1:
        payload["case1"] = c1
    (out / "ch01.json").write_text(json.dumps(to_jsonable(payload), indent=1))
    return payload


def fig11_case2_rows(c2: dict) -> list:
    """Fig. 11 read as Case 2: sigma_max (I+GK)^-1 G at 1e-2 rad/min of the Case-2 designs."""
    import control

    from ...analysis.interaction import loop_sensitivities, pi_controller

    m = c2["model"]
    sys = control.ss(np.array(m["Ac"]), np.array(m["Bc"]), np.array(m["C"]), 0)
    w = np.array([14.4])
    lv = {}
    for meth, e in c2["table6"].items():
        ls = loop_sensitivities(sys, pi_controller(e["kp"], e["ki"]), w)
        lv[meth] = float(20 * np.log10(ls["sigma_max_SG"][0]))
    from .case1_study import fig11_verdict

    order = sorted(lv, key=lambda k: -lv[k])
    return [
        _row(
            "Fig. 11 read as Case 2: sigma_max (I+GK)^-1 G at 1e-2 rad/min, dB (M2 > M4 > M3)",
            "M2 50-55, M4 40-45, M3 30-35",
            ", ".join(f"{k} {v:.1f}" for k, v in lv.items()) + f" (order {'>'.join(order)})",
            fig11_verdict(lv, order),
            "G in (g/m3) per (m3/d, 1/d): the largest singular value mixes the units; M1 is not applicable in Case 2",
        )
    ]


def case1_report(doc, c1: dict, quick: bool) -> None:
    """Case 1's section of the report (tables and figures)."""
    from .case1_study import LOOPS, METHODS, TABLE1, TABLE3, TABLE5

    doc.h(1, "Case 1 (DO3, DO4, DO5 by K_La3, K_La4, K_La5)")
    doc.p(
        "Operating point: the open-loop steady state (K_La 240/240/84 1/d; DO 1.72/2.43/0.49 mg/l). Our plant's "
        "linearisation there: G(0)^-1 = "
        + str(np.round(np.linalg.inv(c1["G0_lin_ol"]), 2).tolist())
        + " (Table 3 constant K_i: [[68.11, 0.238, -6.3], [-18.7, 64.95, -16.63], [-5.09, -11.7, 62.33]]); "
        "RGA " + str(np.round(c1["rga_lin_ol"], 3).tolist()) + "."
    )
    if quick or "vaf" not in c1:
        doc.p("--quick: the identification, tunings, set-point and rejection runs are skipped.")
        return
    doc.p(
        "Identification: independent PRBS on K_La3-5 (+-10 % of 240/240/84 1/d, clock 0.005 d), sampled at 0.001 d; "
        "constant influent days 0-3; dry and rain days 7-11 from the open-loop state at day 7; mean and trend removed; "
        "N4SID (nfoursid, 10 block rows) on the first 3/4, VAF on the last 1/4 simulated from x = 0. Dry and rain in "
        "two readings: K_La only (u), and with Q_in, S_NH,in, S_S,in as measured inputs (u+d, Eq. 4)."
    )
    vrows = []
    for kind in ("constant", "dry", "rain"):
        vrows.append([kind, "printed", ", ".join(f"{x:g}" for x in TABLE1[kind])])
        for key in [kind] if kind == "constant" else [kind, kind + "+d"]:
            vrows.append(
                [
                    kind,
                    "ours (" + ("u+d" if key.endswith("+d") else "u") + ")",
                    ", ".join(f"{x:.2f}" for x in c1["vaf"][key]),
                ]
            )
        for key in [kind, kind + "+d"] if kind + "+d" in c1.get("vaf_prbs30", {}) else []:
            vrows.append(
                [
                    kind,
                    "ours (" + ("u+d" if key.endswith("+d") else "u") + ", at the set points, PRBS +-30 %)",
                    ", ".join(f"{x:.2f}" for x in c1["vaf_prbs30"][key]),
                ]
            )
    doc.table(["model", "", "VAF % (DO3, DO4, DO5)"], vrows)
    doc.p(
        "Steady-state RGAs of our models (dry and rain: u+d; u only in ch01.json): "
        + "; ".join(f"{k} {np.round(v, 3).tolist()}" for k, v in c1["rga"].items())
        + ". The chapter states neither the operating point nor the amplitude of its dry and rain excitation; "
        "around the set-point state with PRBS +-30 % of its K_La (u+d): "
        + "; ".join(f"{k} {np.round(v, 3).tolist()}" for k, v in c1.get("rga_prbs30", {}).items())
    )
    trows = []
    for kind, t in c1["tunings"].items():
        for meth in METHODS:
            e = t[meth]
            p3 = TABLE3[kind][meth]
            trows.append(
                [
                    kind,
                    meth,
                    ", ".join(f"{k} {v:g}" for k, v in p3.items()),
                    f"rho {e['rho']:.4g}, eps {e['eps']:.4g}"
                    + (f", w_b {e['w_b']:g}" if "w_b" in e else "")
                    + (f", alpha {e['alpha']:g}" if "alpha" in e else ""),
                    str(np.round(e["K"], 3).tolist()),
                    f"{e['cost']:.4g}",
                    "yes" if e.get("stable_on_model") else "no",
                ]
            )
    doc.h(2, "Tunings (Table 3's analog; Lyapunov cost Eq. 33-34, Q = 1e6 on the integrators, R = 1e-3 I, 2-norm)")
    doc.table(
        [
            "model",
            "method",
            "Table 3 scalars (start)",
            "ours",
            "K (the matrix the scalars multiply)",
            "||P||",
            "stable on the model",
        ],
        trows,
    )
    doc.h(2, "Set-point tests (Table 5's analog)")
    doc.p(
        "Constant influent, from the open-loop steady state, the set points step to DO3 1.5, DO4 3, DO5 2 mg/l at "
        "t = 0.01 d together; 30-s PI with K_La limits 0-360 1/d. OS: largest excursion beyond the set point in % of "
        "the step; T_s: last exit from a band of 2 % (5 %) of the step, read on the 0.001-d grid; SSQ: integral of "
        "(r - y)^2 over 0.3 d, (mg/l)^2 d. Readings: our Lyapunov-tuned gains; Table 3's printed constant gains "
        "(rho K_c, eps K_i etc.) run on our plant. The chapter names no step, so a second reading ('one loop at "
        "a time'): from the set-point state, one set point stepped by +10 % in a run of its own, the others held; "
        "its coupling is the largest |y - r| of the held loops."
    )
    t5rows = []
    for reading, tab in c1["table5"].items():
        for meth in METHODS:
            e = tab.get(meth, {})
            for i, lp in enumerate(LOOPS):
                pr = TABLE5[meth][i]
                if e.get("status") != "ok":
                    t5rows.append([reading, meth, lp, f"{pr[0]} / {pr[1]} / {pr[2]:.3g}", e.get("status", "-")])
                    continue
                v = e[lp]
                t5rows.append(
                    [
                        reading,
                        meth,
                        lp,
                        f"{pr[0]} / {pr[1]} / {pr[2]:.3g}",
                        f"{v['os']:.1f} / {v['ts_2pct']:.1f} ({v['ts_5pct']:.1f}) / {v['ssq']:.3g}",
                        f"{v['coupling']:.3g}" if "coupling" in v else "-",
                    ]
                )
    doc.table(
        [
            "gains",
            "method",
            "loop",
            "printed OS % / T_s min / SSQ",
            "ours OS % / T_s 2 % (5 %) min / SSQ",
            "coupling, mg/l",
        ],
        t5rows,
    )
    if c1.get("noise"):
        doc.h(2, "Noise immunity in simulation (DO sensors with white noise, sd 0.25 mg/l)")
        doc.table(
            ["gains", "method", "RMS K_La3-5 about the mean, 1/d", "RMS DO3-5 about the set points, mg/l"],
            [
                [reading, meth]
                + (
                    [", ".join(f"{x:.3g}" for x in v["kla_rms"]), ", ".join(f"{x:.3g}" for x in v["do_rms"])]
                    if v.get("status") == "ok"
                    else [v["status"], "-"]
                )
                for reading, runs in c1["noise"].items()
                for meth, v in runs.items()
            ],
        )
    rrows = []
    for key, runs in c1.get("rejection", {}).items():
        for meth, v in runs.items():
            rrows.append(
                [
                    key,
                    meth,
                    ", ".join(f"{x:.4f}" for x in v["rms"]) if v.get("status") == "ok" else v["status"],
                    ", ".join(f"{x:.2f}" for x in v.get("saturated", [])),
                ]
            )
    doc.h(2, "Disturbance rejection (Fig. 6's runs), days 7.5-10")
    doc.table(
        ["influent / tuning", "method", "RMS r - y, mg/l (DO3, DO4, DO5)", "fraction of time K_La3-5 at a limit"], rrows
    )
    for name, cap in c1.get("figures", []):
        doc.figure(name, cap)


def m4_summary_rows(rows: list) -> list:
    """'M4 is best for tracking and rejection' from the Case-1 rows it rests on: tracking =
    lowest SSQ in every loop (Table 5's runs), rejection = lowest output error (Fig. 6's)."""
    track = {r["claim"]: r["verdict"] for r in rows if "lowest SSQ per loop" in r["claim"]}
    rej = {r["claim"]: r["verdict"] for r in rows if r["claim"].startswith("Fig. 6 ")}
    if not track or not rej:
        return []
    ok_t = [k for k, v in track.items() if v == "reproduced"]
    ok_r = [k for k, v in rej.items() if v == "reproduced"]
    return [
        _row(
            "Case 1: M4 best for set-point tracking and disturbance rejection",
            "M4 (Sect. 5, Table 5, Fig. 6)",
            f"tracking (lowest SSQ in every loop): {len(ok_t)} of {len(track)} readings; "
            f"rejection (lowest RMS error): {len(ok_r)} of {len(rej)} readings",
            "reproduced"
            if len(ok_t) == len(track) and len(ok_r) == len(rej)
            else ("partly" if ok_t and ok_r else "not reproduced"),
            "readings: " + "; ".join(f"{k}: {v}" for k, v in {**track, **rej}.items()),
        )
    ]
