"""The report of ``looplab reproduce birotor``: figures (PNG), their data (CSV), the claims
table and ``report.md`` / ``report.html``, all from one :func:`reproduce` result."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd

from ...core.jsonable import to_jsonable
from ...report.document import Document, anchor, to_html, to_markdown
from ...report.figures import readings_figure, save_csv, save_png
from . import claims as claims_mod
from . import (
    fig08_lambdas,
    fig09_ranking,
    fig11_chirp,
    fig12_disturbance,
    fig15_pid_ff,
    fig16_robustness,
)
from .readings import INTEGRATIONS

INTEGRATION_HEADING = "Integration: RK4 (ours) against the paper's explicit Euler at 0.016 s"


def _f(x, nd=1):
    if x is None:
        return "n/a"
    if isinstance(x, float) and not math.isfinite(x):
        return "not recovered" if x > 0 else str(x)
    return f"{x:.{nd}f}"


def write_figures(m: dict, out: Path) -> dict:
    """PNG and CSV of every figure of one reading's measurements; returns name -> files."""
    files = {}

    def put(name, mod, extra=()):
        png = save_png(mod.plot(m[name]), out / f"{name}.png")
        csvs = [save_csv(mod.table(m[name]), out / f"{name}.csv")]
        for suffix, fn in extra:
            csvs.append(save_csv(fn(m[name]), out / f"{name}_{suffix}.csv"))
        files[name] = [png.name] + [c.name for c in csvs]

    put("fig08", fig08_lambdas)
    put("fig09", fig09_ranking)
    put("fig11", fig11_chirp, (("traces", fig11_chirp.traces),))
    put("fig12", fig12_disturbance, (("recovery", fig12_disturbance.summary),))
    put("fig15", fig15_pid_ff)
    put("fig16", fig16_robustness)
    return files


CLAIMS_CSV_COLUMNS = (
    "id",
    "kind",
    "origin",
    "claim",
    "where",
    "reading",
    "paper_reading",
    "variant",
    "source_value",
    "criterion",
    "ours",
    "tolerance",
    "verdict",
    "why",
)

#: the columns of both claims tables (docs/claims.md: tolerance and reading in each)
CLAIM_HEADER = ["id", "claim", "where", "paper", "criterion", "ours", "tolerance", "reading", "verdict", "why"]


def _claims_long(rows) -> pd.DataFrame:
    return pd.DataFrame([{k: r.get(k) for k in CLAIMS_CSV_COLUMNS} for r in rows])


def _claim_cells(r: dict) -> list:
    claim = r["claim"] + (" (EXPERIMENT claim)" if r["kind"] == "experiment" else "")
    if r.get("variant"):
        claim += f" [{r['variant']}]"
    return [
        r["id"],
        claim,
        r["where"],
        r["source_value"],
        r["criterion"],
        r["ours"],
        r["tolerance"],
        r["reading"],
        r["verdict"],
        r["why"],
    ]


_MARK = {"reproduced": "yes", "not reproduced": "no", "not testable": "n/t", "not run (--quick)": "q"}


def _line_key(r: dict) -> tuple:
    return (r["id"], r.get("variant"))


def _matrix(rows: list[dict], readings: list[str]) -> tuple[list, list]:
    """yes/no/n/t per claim (S11 and S12 once per variant) and reading of the paper."""
    cell = {(_line_key(r), r["paper_reading"]): r for r in rows}
    keys = list(dict.fromkeys(_line_key(r) for r in rows))
    kind = {_line_key(r): r["kind"] for r in rows}
    out = []
    for k in keys:
        label = k[0] + (f" ({k[1]})" if k[1] else "")
        out.append([label, kind[k]] + [_MARK[cell[(k, rd)]["verdict"]] if (k, rd) in cell else "-" for rd in readings])
    return ["id", "kind", *list(readings)], out


def _euler_table(res) -> tuple[list, list]:
    header = [
        "reading",
        "integration",
        "seeds",
        "CTC Eq. 24 at Lambda 2.25 [deg s]",
        "best Lambda",
        "PID-FF Eq. 24 [deg s]",
    ]
    rows = []
    for rd in res["readings"]:
        m = res["measurements"][rd]
        r225 = next(r for r in m["fig09"]["rows"] if abs(r["lambda"] - 2.25) < 1e-9)
        pid = next(c for c in m["fig16"]["cases"] if c["case"] == "nominal")["pid-ff"]
        rows.append(
            [rd, "RK4, 0.004 s inner step", m["fig09"]["seeds"], _stat(r225), m["fig09"]["best_lambda"], _stat(pid)]
        )
        e = res["euler"].get(rd)
        if e:
            rows.append(
                [
                    rd,
                    "Euler at 0.016 s (paper's script)",
                    e["seeds"],
                    _stat(e["ctc_2_25"]),
                    e["best_lambda"],
                    _stat(e["pid_ff"]),
                ]
            )
    return header, rows


def _stat(s):
    if s["n_diverged"]:
        base = f"{s['n_diverged']}/{s['n']} diverged (first at {s['first_divergence_s']:.1f} s)"
        return base if s["mean"] is None else f"{base}; others {s['mean']:.0f}"
    return f"{s['mean']:.1f} +- {s['std']:.1f}"


def build_document(res: dict, files: dict, command: str) -> Document:
    default = res["default_reading"]
    m = res["measurements"][default]
    rows = res["claims"]
    doc = Document("Reproduction of Varga, Eigner, Rudas and Tar (2021): the simulation studies")

    doc.h(1, "What was run")
    v = res["versions"]
    doc.items(
        [
            f"command: `{command}`",
            f"date: {res['date']}; wall time {res['timing_s']:.1f} s on backend `{res['backend']}`",
            f"noise seeds: {res['seeds']} for the Monte Carlo figures (Fig. 9, Fig. 16) under the default reading "
            f"`{default}`, {res['other_seeds']} under each other reading; the traces shown are seed "
            f"{m['fig08']['seed']}",
            "integration: RK4 with a 0.004 s inner step under the 0.016 s CTC period (0.008 s PID-FF); the paper's "
            "explicit Euler at 0.016 s is compared in [Integration](#" + anchor(INTEGRATION_HEADING) + ")",
            "versions: " + ", ".join(f"{k} {val}" for k, val in v.items()),
        ]
    )
    doc.p(
        "Every number below comes from this run. A claim's verdict is computed by a stated predicate on "
        "measured numbers (module `looplab.studies.birotor.claims`, judged by the rule of docs/claims.md); nothing "
        "is entered by hand."
    )

    sc = res["claims_score"]
    best = res["best_of_readings"]
    per = res["readings_scores"]
    doc.h(1, "Claims")
    doc.p(
        f"Headline: **{sc['text']}**. That is the paper's claims under the default reading `{default}`, named "
        "in the code before the run (`looplab.studies.birotor.readings.DEFAULT_READING`); the rule is "
        f"docs/claims.md, scored by `looplab.report.claims.score`. Why this reading: {res['default_reading_reason']}."
    )
    doc.p(
        "Each qualitative word is judged by its one margin in `looplab.report.claims.MARGINS` (the tolerance column), "
        "a printed number within half a unit of its last printed digit. Not judged: S15 (the paper gives no gains for "
        "its less aggressive set) and the experiment claims E1-E5 (measured on the rig, which we do not have; our "
        "simulation's value is beside them). S12's 'very low quality' is read against the CTC's nominal tracking "
        f"(`{claims_mod.S12_DEFAULT_CONTRAST}`, the default: the sentence contrasts the PID-FF with the CTC, and "
        "docs/claims.md measures 'very low quality' against the good tracking it is contrasted with) and, as a row of "
        "its own that the headline does not count, against the PID-FF's own nominal run (`vs-own-nominal`). S11's "
        f"'loses its stability' is read by the rule's margin of 'stable' (`{claims_mod.S11_DEFAULT_READING}`, the "
        "default: some run diverged) and, as a row the headline does not count, as a loop that no longer settles "
        "(`no-longer-settles`: still oscillating 30 s after the last step, bounded by the saturation)."
    )
    mine = [r for r in rows if r["paper_reading"] == default]
    doc.h(2, f"The paper's claims (default reading `{default}`)")
    doc.table(CLAIM_HEADER, [_claim_cells(r) for r in mine if r["origin"] == "source"])
    doc.h(2, "looplab's additions (scored apart)")
    adds = [r for r in mine if r["origin"] == "looplab"]
    doc.table(
        CLAIM_HEADER,
        [_claim_cells(r) for r in adds]
        or [
            ["-", "none: this study tests only the paper's claims (looplab reproduce birotor-compare adds others)"]
            + ["-"] * (len(CLAIM_HEADER) - 2)
        ],
    )
    doc.h(2, "Every reading of the paper")
    doc.p(
        "The same claims under each reading, each scored apart by the same rule; "
        + "; ".join(f"`{rd}`{' (default)' if v['default'] else ''} {v['text'].split(' (')[0]}" for rd, v in per.items())
        + f" ({best['text']}). yes = reproduced, no = not reproduced, n/t = not testable; the measured "
        "values behind each cell follow."
    )
    h, mrows = _matrix(rows, res["readings"])
    doc.table(h, mrows)
    doc.h(2, "Measured under every reading")
    for key in dict.fromkeys(_line_key(r) for r in rows):
        sel = [r for r in rows if _line_key(r) == key]
        first = next((r for r in sel if r["paper_reading"] == default), sel[0])
        label = first["id"] + (f" [{first['variant']}]" if first.get("variant") else "")
        if all(r["verdict"] == "not testable" for r in sel) and first["kind"] != "experiment":
            doc.p(f"**{label}** {first['claim']}: not testable ({first['why']}).")
            continue
        doc.p(
            f"**{label}** {first['claim']} ({first['where']}; the paper: '{first['source_value']}'). "
            f"Measured: {first['criterion']}. Tolerance: {first['tolerance']}."
        )
        doc.table(
            ["reading", "ours", "verdict", "why"],
            [[r["reading"], r["ours"], r["verdict"], r["why"]] for r in sel],
        )

    doc.h(1, f"Figures (default reading `{default}`)")
    f8 = m["fig08"]
    doc.figure(
        "fig08.png",
        "Fig. 8: CTC tracking (left) and command u (right) for the six Lambda values, seed "
        f"{f8['seed']}. Eq. 24 of the runs shown: "
        + ", ".join(f"{r['lambda']:g}: {_f(r['iae'], 0)}" for r in f8["rows"])
        + " deg s. Saturated fraction (mean of "
        f"{f8['seeds']} seeds): "
        + ", ".join(f"{100 * (r['sat_fraction'] or 0):.1f} %" for r in f8["rows"])
        + ". Data: fig08.csv.",
    )
    f9 = m["fig09"]
    doc.figure(
        "fig09.png",
        f"Fig. 9: Eq. 24 over {f9['seeds']} noise seeds per Lambda; best Lambda "
        f"{f9['best_lambda']} 1/s (paper: 2.25 in simulation, 2.75 in the experiment). Data: fig09.csv.",
    )
    doc.table(
        ["Lambda [1/s]", "mean [deg s]", "std", "sem", "min", "max", "diverged", "rank"],
        [
            [
                r["lambda"],
                _f(r["mean"]),
                _f(r["std"]),
                _f(r["sem"], 2),
                _f(r["min"]),
                _f(r["max"]),
                f"{r['n_diverged']}/{r['n']}",
                r["rank"],
            ]
            for r in f9["rows"]
        ],
    )
    f11 = m["fig11"]
    doc.figure(
        "fig11.png",
        f"Fig. 11 (an experiment in the paper, simulated here): chirp at Lambda "
        f"{f11['lambda']:g} 1/s, seed {f11['seed']}, swept to the stated 0.57 Hz and to 0.8 Hz at the same "
        "rate (duration not in the paper: 120 s to 0.57 Hz). Bin classes: almost perfect RMS <= 1.5 deg, "
        "acceptable <= 4.5 deg, stability loss |e| >= 30 deg or divergence. Data: fig11.csv (bins), "
        "fig11_traces.csv.",
    )
    doc.table(
        ["sweep to [Hz]", "band [Hz]", "paper", "measured class", "RMS [deg]", "max |e| [deg]"],
        [
            [
                sw["f1"],
                f"{b['band_hz'][0]:g}-{b['band_hz'][1]:.3g}",
                b["stated"],
                b["class"],
                _f(b["rms_error"]),
                _f(b["max_abs_error"]),
            ]
            for sw in f11["sweeps"]
            for b in sw["paper_bands"]
        ],
    )
    fr = m["free"]
    doc.p(
        f"Free oscillation of the model (u = 0, no noise, released at 0 deg): {_f(fr['measured_hz'], 3)} Hz "
        f"about the rest angle {_f(fr.get('rest_angle_deg'), 2)} deg; linearised {fr['linearised_hz']:.3f} Hz "
        "(paper: 'around 0.5 Hz')."
    )
    f12 = m["fig12"]
    doc.figure(
        "fig12.png",
        f"Fig. 12: CTC at Lambda {f12['lambda']:g} 1/s under a torque of {f12['torque_nm']:+.4f} "
        f"N m (one third of the largest control torque {f12['max_torque_nm']:.4f} N m) from "
        f"{f12['onset_s']:g} s (onset and sign are our choice; the paper gives neither). Recovery: the "
        f"deviation from the undisturbed run (same seed) stays below {f12['threshold_deg']:g} deg. "
        "Data: fig12.csv, fig12_recovery.csv.",
    )
    doc.table(
        [
            "duration [s]",
            "on-off [s]",
            "peak deviation [deg]",
            "recovery after onset [s]",
            "recovery after removal [s]",
        ],
        [
            [
                c["duration_s"],
                f"{c['t_on']:g}-{c['t_off']:g}",
                _f(c["peak_deviation_deg"]),
                _f(c["recovery_onset_s"], 2),
                _f(c["recovery_removal_s"], 2),
            ]
            for c in f12["cases"]
        ],
    )
    doc.p(
        "How the recovery times depend on the threshold (the claim uses "
        f"{f12['threshold_deg']:g} deg): "
        + "; ".join(
            f"{c['duration_s']:g} s disturbance: "
            + ", ".join(
                f"{x['threshold_deg']:g} deg -> {_f(x['recovery_onset_s'])} / {_f(x['recovery_removal_s'])} s"
                for x in c["sensitivity"]
            )
            for c in f12["cases"]
        )
        + " (after onset / after removal)."
    )
    f15 = m["fig15"]
    doc.figure(
        "fig15.png",
        f"Fig. 15: PID-FF (Table 3, 0.008 s) against CTC (Lambda {f15['lambda']:g}), seed "
        f"{f15['seed']}. Mean Eq. 24 over {f15['seeds']} seeds: CTC {_f(f15['ctc']['iae_mean'], 0)}, PID-FF "
        f"{_f(f15['pid-ff']['iae_mean'], 0)} deg s; mean overshoot at the steps: CTC "
        f"{100 * (f15['ctc']['overshoot_rel_mean'] or 0):.0f} %, PID-FF "
        f"{100 * (f15['pid-ff']['overshoot_rel_mean'] or 0):.0f} % of the step. Data: fig15.csv.",
    )
    f16 = m["fig16"]
    doc.figure(
        "fig16.png", f"Fig. 16: altered plant, controllers keep Table 2; {f16['seeds']} seeds per bar. Data: fig16.csv."
    )
    doc.table(
        ["case", "CTC Eq. 24 [deg s]", "CTC change", "PID-FF Eq. 24 [deg s]", "PID-FF change"],
        [
            [
                c["case"],
                _stat(c["ctc"]),
                _pct(c["ctc"]["rel_change"]),
                _stat(c["pid-ff"]),
                _pct(c["pid-ff"]["rel_change"]),
            ]
            for c in f16["cases"]
        ],
    )
    doc.p(
        "Settling check of the stability claims (run extended to 115 s, max |e| over 105-115 s, "
        f"{f16['settling'][0]['late_max_e_n']} seeds; stable if no run diverged and below "
        f"{f16['settled_max_deg']:g} deg): "
        + "; ".join(
            f"{s['case']} {s['controller']}: "
            + (
                f"{s['late_max_e_n_diverged']} diverged"
                if s["late_max_e_n_diverged"]
                else f"{_f(s['late_max_e_mean'])} deg"
            )
            + (" (stable)" if s["stable"] else " (NOT stable)")
            for s in f16["settling"]
        )
        + "."
    )

    doc.h(1, "Readings compared")
    doc.figure(
        "readings.png",
        "Mean Eq. 24 of the CTC against Lambda under each of the six readings "
        "(data: readings_fig09.csv). The claims under every reading are in claims.csv.",
    )
    doc.table(
        [
            "reading",
            "CTC Eq. 24 at 2.25 [deg s]",
            "best Lambda",
            "PID-FF [deg s]",
            "CTC tau x2.5",
            "recovery 10 s dist. (onset/removal) [s]",
            "chirp loss onset [Hz]",
        ],
        [_reading_row(rd, res["measurements"][rd]) for rd in res["readings"]],
    )

    doc.h(1, INTEGRATION_HEADING)
    h, rr = _euler_table(res)
    doc.table(h, rr)
    doc.p(
        "The paper's script integrates with explicit Euler at the 0.016 s control period; our default is RK4 "
        "with a 0.004 s inner step ("
        + ", ".join(f"`{k}`: {v['integrator']} at {v['inner_step']:g} s" for k, v in INTEGRATIONS.items())
        + "). The claims are evaluated under RK4. Best Lambda: the lowest mean among the Lambdas with no diverged "
        "run."
    )

    doc.h(1, "Ambiguities of the paper and what we chose")
    doc.items(NOTES)
    doc.h(1, "Files")
    doc.items(
        [f"{k}: " + ", ".join(v) for k, v in files.items()]
        + [
            "readings: readings.png, readings_fig09.csv",
            "claims: claims.csv (every claim under every reading), claims.json",
            "integration: euler_headline.csv",
        ]
    )
    return doc


def _pct(x):
    return "n/a" if x is None else f"{100 * x:+.0f} %"


def _reading_row(rd, m):
    r225 = next(r for r in m["fig09"]["rows"] if abs(r["lambda"] - 2.25) < 1e-9)
    nom = next(c for c in m["fig16"]["cases"] if c["case"] == "nominal")
    tau = next(s for s in m["fig16"]["settling"] if s["case"].startswith("tau x") and s["controller"] == "ctc")
    c10 = next(c for c in m["fig12"]["cases"] if abs(c["duration_s"] - 10) < 1e-9)
    sw = next(s for s in m["fig11"]["sweeps"] if abs(s["f1"] - 0.8) < 1e-9)
    return [
        rd,
        _stat(r225),
        m["fig09"]["best_lambda"],
        _stat(nom["pid-ff"]),
        "stable" if tau["stable"] else "NOT stable",
        f"{_f(c10['recovery_onset_s'])} / {_f(c10['recovery_removal_s'])}",
        _f(sw["loss_onset_hz"], 3) if sw["loss_onset_hz"] is not None else "none to 0.8",
    ]


NOTES = [
    "Eq. 1a prints e := e^N - q; we use e = q^N - q, and the second derivative of q^N in Eq. 1c.",
    "Actuator (Eq. 17): three readings, an option `BirotorParams.actuator`: `delay` (pure dead time tau), `lag` "
    "(dead time then 1/(1 + t_rise s)) and `taylor` (the literal u(t - tau) - t_rise u'(t - tau)).",
    "Inverse-model gain (Eq. 23): `consistent` 2/(A L), as Eq. 21 requires, or the `printed` 2L/A "
    "(`BirotorScenario.inverse_gain`); they differ by L^2 = 0.36.",
    "Torque sign: Eq. 19 (M_c has the sign of u) is taken over Eq. 18.",
    "u_min is printed once as +6e-4 s; we use -6e-4 s. u_highest = u_lowest + u_max (not given).",
    "PID-FF (Eqs. 25-26): u = F(alpha) + K_P (e + K_I e_int + K_D e'_f), Simulink's ideal form with a first-order "
    "derivative filter T_D = 0.0079 s; the printed A (L/2) F(alpha) mixes a torque with a pulse width.",
    "Units: alpha in degrees in F, d and the noise; Theta acts on rad/s^2 (the free natural frequency then "
    "comes out 0.435 Hz, the paper's 'around 0.5 Hz').",
    "The initial angle (0 deg, released at rest), the velocity estimate (difference of the noisy measurement) "
    "and the start of the integral (at the 5 s switch-on) are not stated.",
    "Chirp: the end frequency 0.57 Hz conflicts with bands described up to 0.8 Hz; both sweeps are run at one rate "
    "(the duration is not stated: 120 s to 0.57 Hz is our choice). The chirp is an experiment in the paper.",
    "Disturbance (Fig. 12): onset (40 s) and sign (+) are our choice; the paper gives only the magnitude (one third "
    "of the largest control torque) and the durations (10 s, 1 s).",
    "Criteria for words like 'unaffected', 'about 10 s', 'much less accurate' are the one margin per word of "
    "docs/claims.md (`looplab.report.claims.MARGINS`), the same in every chapter and for every reading, printed "
    "in each row's tolerance. 'Good' tracking (S1) has no margin there yet: it keeps looplab's 5 % of the 40 deg "
    "step. The settling check (max |e| over 105-115 s) is shown beside S11/S12; 'stable' is judged by the "
    "rule's margin, no run diverged.",
    "Experiment claims (E*) were measured on the rig, which we do not have: they are not testable (docs/claims.md, "
    "section 1), and our simulation's value stands beside each; the rig is not modelled beyond Table 2. The "
    "experiment-only statements (experiment slightly better than simulation, manual pushes neutralised) are not "
    "claims of the simulation and are not tabulated.",
]


def write_report(res: dict, out, command: str = "looplab reproduce birotor") -> dict:
    """Write every file of the report into ``out``; returns the paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    default = res["default_reading"]
    files = write_figures(res["measurements"][default], out)
    save_png(readings_figure(res["measurements"], default), out / "readings.png")
    f9 = []
    for rd in res["readings"]:
        df = fig09_ranking.table(res["measurements"][rd]["fig09"])
        df.insert(0, "reading", rd)
        f9.append(df)
    save_csv(pd.concat(f9, ignore_index=True), out / "readings_fig09.csv")
    save_csv(_claims_long(res["claims"]), out / "claims.csv")
    h, rr = _euler_table(res)
    save_csv(pd.DataFrame(rr, columns=h), out / "euler_headline.csv")
    doc = build_document(res, files, command)
    md = out / "report.md"
    md.write_text(to_markdown(doc))
    html = out / "report.html"
    html.write_text(to_html(doc, out))
    from .reproduce import claims_json

    payload = claims_json(res, md)
    (out / "claims.json").write_text(json.dumps(to_jsonable(payload, drop_keys=("run", "runs", "nominal")), indent=2))
    return {"report_md": md, "report_html": html, "out": out, "claims_json": out / "claims.json"}
