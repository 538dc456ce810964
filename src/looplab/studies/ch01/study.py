"""Chapter 1's reproduction: the printed numbers checked, BSM1 against bsm2-python, the
benchmark row, and Case 2 (identification, RGA, M2/M3/M4, Table 6) on looplab's BSM1.

Every claims row follows the one rule (docs/claims.md): its tolerance (the printed digits,
or the margin of the text's word), its reading and its origin (the chapter's claim, or a
comparison looplab adds). The default reading, named before anything runs, is
:data:`.readings.DEFAULT_READING` with :data:`.readings.DEFAULT_CHOICES` (each choice and
its reason); the headline is ``report.claims.score`` over the chapter's rows of that
reading.

``quick``: the printed checks and the steady state only (seconds); every row whose
criterion needs the full run says ``not run (--quick)``. The full study runs the BSM1
dry-weather closed loops (minutes each on two cores).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ...core.jsonable import to_jsonable
from ...report.claims import NOT_REPRODUCED, NOT_RUN_QUICK, readings_summary, score, within_printed
from .case1_study import EQ_RGA_PRINTED, TABLE3_PRINTED
from .readings import (
    ALPHA_REREAD,
    BENCH_EQUILIBRIUM,
    DEFAULT_CHOICES,
    DEFAULT_READING,
    FIG11_CASE2,
    READINGS,
    carried,
    digit_insertions,
    half_unit,
    margin,
    margin_text,
    printed_matrix,
    row,
)

# the chapter's printed Case-2 numbers (Table 4, Eqs. 14 and 16)
TABLE4_PRINTED = {
    "constant": {
        "K_c": ("181.673 29.368", "1.627 0.511"),
        "K_i": ("3427 -5302", "3.5 36.9"),
        "K4": ("1694.5 -564.1", "11.3 8.7"),
        "alpha": "0.988",
    },
    "dry": {
        "K_c": ("283.386 -494.794", "0.058 0.635"),
        "K_i": ("5642.8 6996", "2.2 7.5"),
        "K4": ("4483.1 4624.4", "1.7 6.2"),
        "alpha": "0.985",
    },
}
EQ_RGA2_PRINTED = {"constant": ("0.682 0.318", "0.318 0.682"), "dry": ("1.558 -0.558", "-0.558 1.558")}
EQ_RGA2_NO = {"constant": 14, "dry": 16}
EQ_RGA1_PRINTED = EQ_RGA_PRINTED  # Eqs. 10-12 (case1_study)
EQ_RGA1_NO = {"constant": 10, "dry": 11, "rain": 12}
RGA14_U2 = "0.682"
# Table 6 as printed: AE (kWh/d), NH4-N and NO3-N (mg/l), and the percentages
TABLE6_PRINTED = {
    "Benchmark": ("7241.27", "2.528", "12.439"),
    "M2": ("6532.14", "3.029", "12.489"),
    "M3": ("6387.12", "2.267", "14.53"),
    "M4": ("6376.11", "2.411", "12.045"),
}
TABLE6_PCT_PRINTED = {
    "M2": ("-9.8", "+19.8", "+0.4"),
    "M3": ("-11.7", "-10.3", "+16.8"),
    "M4": ("-11.9", "-4.6", "-3.2"),
}
# the chapter's Case-2 dry-model scalars (Table 4), the starting point of our tuning
TABLE4_DRY = {
    "M2": {"rho": 31.038, "eps": 117.231},
    "M3": {"rho": 4000.0, "eps": 1326700.0},
    "M4": {"rho": 25.0, "eps": 3183.0, "alpha": 0.985},
}
QUANTITIES = ("AE", "NH4", "NO3")


def _rga_of_inverse(ki):
    from ...analysis.interaction import rga

    return rga(np.linalg.inv(ki))


def _m4(ki, kc, alpha):
    from ...tuning.mimo_pi import m4_matrix

    return m4_matrix(np.linalg.inv(ki), np.linalg.inv(kc), float(alpha))


def _entrywise(ours, printed, tol) -> tuple[bool, str]:
    diff = np.abs(np.asarray(ours) - printed)
    worst = np.unravel_index(np.argmax(diff / tol), diff.shape)
    ok = bool((diff <= tol * (1 + 1e-12)).all())
    i, j = (int(x) + 1 for x in worst)
    return ok, (
        f"max |diff| {diff.max():.4g}; worst entry ({i},{j}): {np.asarray(ours)[worst]:.4f} against "
        f"{printed[worst]:g} +- {tol[worst]:.2g} ({diff[worst] / tol[worst]:.2f} x the tolerance)"
    )


def _rga_check(label: str, eq_no: int, ki_rows, eq_rows, where: str) -> dict:
    """RGA(printed K_i^-1) against the printed RGA: the printed K_i is G(0)^-1 of the model
    whose RGA the chapter prints (Eqs. 9, 18)."""
    ki, hki = printed_matrix(ki_rows)
    eq, heq = printed_matrix(eq_rows)
    L = _rga_of_inverse(ki)
    tol = heq + carried(_rga_of_inverse, [(ki, hki)])
    ok, text = _entrywise(L, eq, tol)
    return row(
        f"{label}: the RGA of the printed K_i^-1 is Eq. {eq_no} (K_i = G(0)^-1)",
        where=where,
        source_value=f"Eq. {eq_no}: " + "; ".join(eq_rows),
        tolerance=f"+-0.0005 (Eq. {eq_no}'s printed digits) + K_i's printed half units carried through "
        f"RGA(K_i^-1) (first order, worst case; at most {float((tol - heq).max()):.2g})",
        result=(
            "RGA " + "; ".join(" ".join(f"{v:.4f}" for v in r) for r in L),
            ok,
            text,
        ),
    )


def _m4_checks(label: str, t: dict, where: str, data: dict, key: str) -> list:
    """Eq. 25 from the printed K_i (= G(0)^-1) and K_c (= (C B)^-1) against the printed M4 K,
    at the printed alpha (the default) and at the alpha one dropped digit away that fits."""
    ki, hki = printed_matrix(t["K_i"])
    kc, hkc = printed_matrix(t["K_c"])
    k4, hk4 = printed_matrix(t["K4"])
    pa = t["alpha"]

    def rel(a):
        return float(np.linalg.norm(_m4(ki, kc, a) - k4) / np.linalg.norm(k4))

    from scipy.optimize import minimize_scalar

    best = float(minimize_scalar(rel, bounds=(0.9, 1.0), method="bounded").x)
    data[f"m4_alpha_best_{key}"] = best
    reread = min(digit_insertions(pa), key=lambda a: rel(float(a)))
    data[f"m4_alpha_reread_{key}"] = reread
    rows = []
    for alpha, reading in ((pa, DEFAULT_READING), (reread, ALPHA_REREAD)):
        K = _m4(ki, kc, alpha)
        tol = hk4 + carried(_m4, [(ki, hki), (kc, hkc), (float(alpha), half_unit(alpha))])
        ok, text = _entrywise(K, k4, tol)
        why = text + f"; the alpha that fits best: {best:.4f} ({100 * rel(best):.2f} %)"
        if reading == ALPHA_REREAD:
            why += f"; {alpha}: of the numbers one digit longer than the printed {pa}, the one that fits best"
        rows.append(
            row(
                f"{label}: the printed M4 K is Eq. 25, [alpha G(0) + (1-alpha) C B]^-1 of the printed K_i and K_c",
                where=where,
                source_value=f"K: {'; '.join(t['K4'])} (alpha {pa})",
                tolerance="+-half a unit of each printed entry of K + the printed K_i, K_c and alpha's half units "
                "carried through Eq. 25 (first order, worst case)",
                result=(f"alpha {alpha}: rel. error {100 * rel(alpha):.2f} % (Frobenius)", ok, why),
                reading=reading,
                alpha=alpha,
            )
        )
    return rows


def _pct_check(meth: str) -> dict:
    """Table 6's printed percentages against its own printed values."""

    def pct(v, b):
        return 100.0 * (v / b - 1.0)

    vals, base = TABLE6_PRINTED[meth], TABLE6_PRINTED["Benchmark"]
    ours, oks, tols, parts = [], [], [], []
    for q, v, b, p in zip(QUANTITIES, vals, base, TABLE6_PCT_PRINTED[meth]):
        x = pct(float(v), float(b))
        extra = float(carried(pct, [(float(v), half_unit(v)), (float(b), half_unit(b))]))
        ok, tol = within_printed(x, p, extra)
        ours.append(x)
        oks.append(ok)
        tols.append(tol)
        if not ok:
            parts.append(f"{q}: {x:+.3f} % from the table's values, printed {p} % (+- {tol:.3f})")
    why = "; ".join(parts)
    if meth == "M3" and not oks[0]:
        why += (
            " (-11.7 would be the truncation of -11.80; the table rounds elsewhere: M2's AE -9.79 -> -9.8, "
            "M4's NO3 -3.17 -> -3.2)"
        )
    return row(
        f"Table 6 {meth}: the printed percentages (AE, NH4, NO3) follow from the table's values",
        where="Table 6",
        source_value=", ".join(TABLE6_PCT_PRINTED[meth]),
        tolerance="+-0.05 (printed digits) + the values' printed half units carried through (at most "
        f"{max(tols) - 0.05:.2g})",
        result=(", ".join(f"{x:+.3f}" for x in ours), all(oks), why),
    )


def printed_checks() -> tuple[list, dict]:
    """The printed numbers against each other (Tables 3, 4, 6; Eqs. 10-16, 25)."""
    rows, data = [], {}
    for kind in ("constant", "dry", "rain"):
        t = TABLE3_PRINTED[kind]
        where = f"Table 3 ({kind}); Eq. {EQ_RGA1_NO[kind]}"
        rows.append(_rga_check(f"Case 1 {kind}", EQ_RGA1_NO[kind], t["K_i"], EQ_RGA1_PRINTED[kind], where))
        rows += _m4_checks(
            f"Case 1 {kind}",
            {"K_i": t["K_i"], "K_c": t["K_c"], "K4": t["K4"], "alpha": t["M4"]["alpha"]},
            f"Table 3 ({kind}); Eq. 25",
            data,
            kind,
        )
    for kind in ("constant", "dry"):
        t = TABLE4_PRINTED[kind]
        label = f"Case 2 {kind}" + (" (u2)" if kind == "constant" else "")
        rows.append(
            _rga_check(
                label, EQ_RGA2_NO[kind], t["K_i"], EQ_RGA2_PRINTED[kind], f"Table 4 ({kind}); Eq. {EQ_RGA2_NO[kind]}"
            )
        )
        rows += _m4_checks(label, t, f"Table 4 ({kind}); Eq. 25", data, f"case2_{kind}")
    rows += [_pct_check(m) for m in TABLE6_PCT_PRINTED]
    return rows, data


def steady_state_check() -> tuple[dict, np.ndarray]:
    from ...plants.bsm1.benchmark import REFERENCE, open_loop_steady_state
    from ...plants.bsm1.model import effluent

    ref = json.loads(Path(REFERENCE).read_text())
    x = open_loop_steady_state()
    eff = effluent(x)
    worst = max(abs(float(eff[k]) - v) / abs(v) for k, v in ref["effluent"].items() if v != 0)
    return row(
        "BSM1 open-loop steady state = bsm2-python's 200-day state (every effluent component)",
        where="Copp (2002), the plant the chapter runs",
        origin="looplab",
        source_value="bsm2-python 0.0.16, 200 days of constant influent",
        tolerance="1e-4 relative, every effluent component (bsm2-python's state moves 6e-10 over its last day)",
        result=(f"max rel. diff {worst:.1e}", worst < 1e-4, ""),
    ), x


def benchmark_row(backend: str) -> dict:
    """The benchmark runs: the default strategy on the dry influent from the closed-loop
    equilibrium of the constant influent with ideal sensors, and by Copp (2002)'s protocol
    (after a first 14-day dry run) with its nitrate sensor."""
    from ...plants.bsm1.benchmark import benchmark_run

    out = benchmark_run("dry", "default", backend=backend)
    pro = benchmark_run("dry", "default", backend=backend, sensor="cost2002", start="dry-after-dry")
    out["protocol_cost2002"] = {k: v for k, v in pro.items() if k != "result"}
    return out


def benchmark_rows(bench: dict | None) -> list:
    """Table 6's benchmark row (printed digits) under the default reading (Copp 2002's
    protocol and sensor) and under the equilibrium start with ideal sensors."""
    rows = []
    for reading, pick, how in (
        (
            DEFAULT_READING,
            lambda b: b["protocol_cost2002"]["evaluation"],
            "Copp (2002)'s protocol start and nitrate sensor",
        ),
        (BENCH_EQUILIBRIUM, lambda b: b["evaluation"], "from the constant-influent equilibrium, ideal sensors"),
    ):
        ev = None if bench is None else pick(bench)
        for q, printed, unit in zip(QUANTITIES, TABLE6_PRINTED["Benchmark"], ("kWh/d", "mg/l", "mg/l")):
            res = None
            if ev is not None:
                ours = {"AE": ev["ae"], "NH4": ev["effluent_avg"]["S_NH"], "NO3": ev["effluent_avg"]["S_NO"]}[q]
                ok, tol = within_printed(ours, printed)
                why = f"{100 * (ours / float(printed) - 1):+.3f} % off; {how}"
                if q == "NH4" and "effluent_time_avg" in ev:
                    why += f"; flow-weighted (time average {ev['effluent_time_avg']['S_NH']:.3f})"
                res = (
                    f"{ours:.3f}",
                    ok,
                    why + "; the text states no accuracy for its row: the printed digits judge it",
                )
            rows.append(
                row(
                    f"Table 6 benchmark row: {q}" + (" (Eq. 35, K_La in 1/h)" if q == "AE" else " effluent average"),
                    where="Table 6 (Copp 2002's default strategy, dry influent, days 7-14)",
                    source_value=f"{printed} {unit}",
                    tolerance=f"+-{half_unit(printed):g} (printed digits)",
                    result=res,
                    reading=reading,
                )
            )
    return rows


def case2(x_ol: np.ndarray, backend: str) -> dict:
    """Case 2 on our identification at u2: the model, M2-M4 tuned by Eq. 34 from Table 4's
    dry scalars, and Table 6's dry runs."""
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
    designs = {k: {"kp": e["kp"], "ki": e["ki"]} for k, e in t6.items()}
    try:
        results["figures"] = case2_figures(sys, designs, _OUT[0])
    except (ValueError, np.linalg.LinAlgError) as exc:  # a figure must not sink the study
        results["figures_error"] = str(exc)
    results["sensitivity"] = low_frequency_sensitivity(sys, designs)
    results["fig11_db"] = fig11_case2_levels(sys, t6)
    return results


def case2_rows(c2: dict | None, bench: dict | None) -> list:
    """Case 2's rows (Table 2, Eq. 14, Table 6 and its text, Fig. 10, Fig. 11 read as Case 2)
    on our identification and tuning; ``c2`` None: not run."""
    from .case1_study import VAF_FLOOR, fig11_rows

    t6 = None if c2 is None else c2["table6"]
    done = [] if t6 is None else [k for k in t6 if "ae" in t6[k]]
    base = None
    if bench is not None:
        b = bench["evaluation"]
        base = (b["ae"], b["effluent_avg"]["S_NH"], b["effluent_avg"]["S_NO"])
    rows = []
    res = None
    if c2 is not None:
        v = np.asarray(c2["vaf"])
        res = (
            f"S_NO2 {v[0]:.2f}, DO5 {v[1]:.2f} (mean {v.mean():.2f})",
            float(v.mean()) >= VAF_FLOOR,
            "our excitation: PRBS +-10 % of u2, clock 0.05 d, 8 days; VAF on the held-out quarter",
        )
    rows.append(
        row(
            "Table 2 constant: a good Case-2 model, VAF (Eq. 7) on average around 85 % and above (order 4)",
            where="Table 2; Sect. 3",
            source_value="around 85 % and above (Table 2: DO5 92.23, SNO2 97.03)",
            tolerance=margin_text("about") + f"; here the model's mean VAF >= {VAF_FLOOR:g} % (85 % less 20 %)",
            result=res,
        )
    )
    res = None
    if c2 is not None:
        lam = float(c2["rga"][0][0])
        ok, _ = within_printed(lam, RGA14_U2)
        res = (f"{lam:.3f}", ok, "our identified model at u2 (the chapter's matrices are not printed)")
    rows.append(
        row(
            "Case 2 at u2: RGA lambda_11 of our identified model is Eq. 14's",
            where="Eq. 14",
            source_value=RGA14_U2,
            tolerance="+-0.0005 (printed digits)",
            result=res,
        )
    )
    for meth in ("M2", "M3", "M4"):
        res = None
        if t6 is not None and base is not None:
            e = t6[meth]
            if "ae" not in e:
                res = (f"run {e['status']}", False, "the dry run failed")
            else:
                pct = [100 * (e["ae"] / base[0] - 1), 100 * (e["nh4"] / base[1] - 1), 100 * (e["no3"] / base[2] - 1)]
                e["pct"] = pct
                oks = [within_printed(p, s)[0] for p, s in zip(pct, TABLE6_PCT_PRINTED[meth])]
                res = (
                    ", ".join(f"{p:+.2f}" for p in pct),
                    all(oks),
                    f"AE {e['ae']:.0f} kWh/d, NH4 {e['nh4']:.3f}, NO3 {e['no3']:.3f} mg/l against our benchmark run "
                    "from the same start (the constant-influent equilibrium); our identification and Eq.-34 tuning",
                )
        rows.append(
            row(
                f"Table 6 {meth}: AE, NH4, NO3 against the benchmark, %",
                where="Table 6",
                source_value=", ".join(TABLE6_PCT_PRINTED[meth]),
                tolerance="+-0.05 (printed digits), each",
                result=res,
            )
        )
    res = None
    if t6 is not None and base is not None:
        res = (
            ", ".join(f"{k} {t6[k]['ae']:.0f}" for k in done) + f" against {base[0]:.0f} kWh/d",
            len(done) == 3 and all(t6[k]["ae"] < base[0] for k in done),
            "",
        )
    rows.append(
        row(
            "Sect. 5.2: a lower aeration energy with MPID (M2, M3, M4 each below the benchmark)",
            where="Sect. 5.2, Table 6",
            source_value="M2, M3, M4 < benchmark",
            tolerance="the direction (no qualitative word)",
            result=res,
        )
    )
    res = None
    if t6 is not None and base is not None:
        e = t6["M4"]
        res = (
            "M4 NH4 "
            + (f"{e['nh4']:.3f}, NO3 {e['no3']:.3f}" if "nh4" in e else e.get("status", "-"))
            + f" against {base[1]:.3f}, {base[2]:.3f} mg/l",
            "nh4" in e and e["nh4"] < base[1] and e["no3"] < base[2],
            "",
        )
    rows.append(
        row(
            "Sect. 5.2: better nitrogen removal with M4, both NH4 and NO3 below the benchmark's",
            where="Sect. 5.2, Table 6",
            source_value="M4 NH4, NO3 < benchmark",
            tolerance="the direction (no qualitative word)",
            result=res,
        )
    )
    res = None
    if t6 is not None:
        best = min(done, key=lambda k: t6[k]["ae"]) if done else None
        res = (str(best), best == "M4", ", ".join(f"{k} {t6[k]['ae']:.1f}" for k in done) + " kWh/d")
    rows.append(
        row(
            "Table 6: M4 the lowest AE of the MPID designs",
            where="Table 6",
            source_value="M4",
            tolerance="the order (no qualitative word)",
            result=res,
        )
    )
    res = None
    if t6 is not None and bench is not None:
        qb = bench["evaluation"]["q_intr_avg"]
        if "M3" in done:
            q3 = t6["M3"]["q_intr_avg"]
            res = (
                f"mean Q_intr {q3:.0f} against the benchmark's {qb:.0f} m3/d (ratio {qb / q3:.2f})",
                qb / q3 >= margin("much").value,
                "",
            )
        else:
            res = ("M3's run failed", False, "")
    rows.append(
        row(
            "Sect. 5: M3 'has no control on S_NO2', evident from the low value of Q_intr",
            where="Sect. 5 (Fig. 7)",
            source_value="low Q_intr",
            tolerance=margin_text("much") + "; here the benchmark's mean Q_intr at least 2 x M3's",
            result=res,
        )
    )
    lf = None if c2 is None else c2["sensitivity"]
    res = None
    if lf is not None:
        top = max(lf, key=lambda k: lf[k]["low"])
        res = (
            ", ".join(f"{k} {v['low']:.3f}" for k, v in lf.items()) + f" (highest {top})",
            top == "M2",
            "sigma_max S at 0.1 rad/d",
        )
    rows.append(
        row(
            "Fig. 10 (Case 2): M2 the worst disturbance rejection, the highest |S| at low frequency",
            where="Sect. 5.1, Fig. 10",
            source_value="M2 highest",
            tolerance="the order (no qualitative word)",
            result=res,
        )
    )
    res = None
    if lf is not None:
        top = max(lf, key=lambda k: lf[k]["peak"])
        res = (
            ", ".join(f"{k} {v['peak']:.4f}" for k, v in lf.items()) + f" (highest {top})",
            top == "M3",
            "||S||_inf over 0.1-1e4 rad/d",
        )
    rows.append(
        row(
            "Fig. 10 (Case 2): M3 a lower stability margin than M4 and M2 (the highest ||S||_inf)",
            where="Sect. 5.1, Fig. 10",
            source_value="M3 lowest margin",
            tolerance="the order (no qualitative word)",
            result=res,
        )
    )
    rows += fig11_rows(
        None if c2 is None else c2["fig11_db"],
        FIG11_CASE2,
        case=2,
        note="our Case-2 tuning; G in (g/m3) per (m3/d, 1/d): the largest singular value mixes the units",
        units=(DEFAULT_READING,),
    )
    return rows


def failed(rows: list, what: str, exc: Exception) -> list:
    """Rows that could not be judged because their run failed: not reproduced, saying so."""
    for r in rows:
        if r["verdict"] == NOT_RUN_QUICK:
            r.update(verdict=NOT_REPRODUCED, ours=f"failed: {exc}", why=f"the {what} run failed")
    return rows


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


def fig11_case2_levels(sys, t6: dict) -> dict:
    """Fig. 11 read as Case 2: sigma_max (I+GK)^-1 G at 1e-2 rad/min (14.4 rad/d), dB, of the
    Case-2 designs."""
    from ...analysis.interaction import loop_sensitivities, pi_controller

    w = np.array([14.4])
    out = {}
    for meth, e in t6.items():
        ls = loop_sensitivities(sys, pi_controller(e["kp"], e["ki"]), w)
        out[meth] = float(20 * np.log10(ls["sigma_max_SG"][0]))
    return out


CLAIM_COLUMNS = ["claim", "where", "reading", "source", "ours", "tolerance", "verdict", "why"]


def _claims_table(doc, rows: list) -> None:
    ordered = sorted(rows, key=lambda r: r["reading"] != DEFAULT_READING)  # stable: default first
    doc.table(
        CLAIM_COLUMNS,
        [
            [
                r["claim"],
                r["where"],
                r["reading"],
                str(r["source_value"]),
                str(r["ours"]),
                r["tolerance"],
                r["verdict"],
                r["why"],
            ]
            for r in ordered
        ],
    )


def run_study(out: Path, quick: bool = False, backend: str = "numba") -> dict:
    from ...report.document import Document, to_html, to_markdown

    out.mkdir(parents=True, exist_ok=True)
    _OUT[0] = out
    rows, data = printed_checks()
    ss_row, x_ol = steady_state_check()
    rows.append(ss_row)
    bench, c2, fig = None, None, None
    from ...plants.bsm1.simulate import open_loop_commands
    from .case1_study import case1_rows, linear_checks, run_case1

    try:
        c1_rows, c1 = run_case1(x_ol, open_loop_commands(), out, quick=quick, backend=backend)
    except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:
        c1_rows, c1 = linear_checks(x_ol, open_loop_commands())[0] + failed(case1_rows(None), "Case 1", exc), {}
    rows += c1_rows
    if not quick:
        bench = benchmark_row(backend)
        fig = _figure(bench.pop("result"), out)
        bench.get("protocol_cost2002", {}).pop("result", None)
    rows += benchmark_rows(bench)
    if quick:
        rows += case2_rows(None, None)
    else:
        try:
            c2 = case2(x_ol, backend)
            rows += case2_rows(c2, bench)
        except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:
            rows += failed(case2_rows(None, None), "Case 2", exc)
    sc = score(rows, DEFAULT_READING)
    summary = readings_summary(rows, DEFAULT_READING)
    doc = Document("Book chapter 1: BSM1 under multivariable PI control (Wahab, Katebi, Balderud)")
    doc.p(
        f"**{sc['text']}** (the chapter's claims under the default reading, docs/claims.md; looplab's additions "
        f"{sc['additions']['matched']}/{sc['additions']['total']} apart)."
        + (" `--quick`: the rows that need the full run say so." if quick else "")
    )
    doc.p(
        "Plant: looplab's BSM1 (five ASM1 reactors, 10-layer Takacs settler; Alex et al. 2008 parameters), "
        "cross-checked against bsm2-python 0.0.16. AE is Eq. 35 read with K_La in 1/h (0.4032 = 0.0007 * 24^2, "
        "7.8408 = 0.3267 * 24), which is the COST evaluation's own formula; read literally with 1/d it gives millions of kWh/d."
    )
    doc.h(1, "Readings")
    doc.p(
        f"The default reading (`{DEFAULT_READING}`), named in `studies/ch01/readings.py` before anything runs: "
        "what it takes where the chapter leaves a choice open, and why."
    )
    doc.table(["open in the chapter", "the default takes", "why"], [[k, c, w] for k, (c, w) in DEFAULT_CHOICES.items()])
    doc.p(
        "The other readings, each changing one or two of these choices (their rows are in the tables beside the default's):"
    )
    doc.table(["reading", "what it changes"], [[k, v] for k, v in READINGS.items() if k != DEFAULT_READING])
    doc.p(
        "Rows judged under each reading (the chapter's claims only; an alternative reading holds only the rows it "
        "changes, so these are not scores of a whole reading, and none of them is the headline):"
    )
    doc.table(
        ["reading", "the chapter's claims", "looplab's additions"],
        [
            [
                k + (" (default: the headline)" if s["default"] else ""),
                s["text"],
                f"{s['additions']['matched']}/{s['additions']['total']}",
            ]
            for k, s in summary.items()
        ],
    )
    doc.h(1, "The chapter's claims")
    _claims_table(doc, [r for r in rows if r["origin"] == "source"])
    doc.h(1, "looplab's additions")
    doc.p("Comparisons the chapter does not make (our linearisation, bsm2-python, our tuning's stability, noise runs).")
    _claims_table(doc, [r for r in rows if r["origin"] == "looplab"])
    if bench is not None:
        ev = bench["evaluation"]
        ep = bench["protocol_cost2002"]["evaluation"]
        doc.h(1, "Benchmark row (default strategy, dry influent, days 7-14)")
        doc.table(
            ["quantity", "chapter", "Copp 2002 protocol + sensor (default)", "equilibrium start, ideal sensors"],
            [
                ["AE (Eq. 35), kWh/d", "7241.27", f"{ep['ae']:.2f}", f"{ev['ae']:.2f}"],
                ["AE (BSM1 2008 formula), kWh/d", "-", f"{ep['ae_bsm1_2008']:.1f}", f"{ev['ae_bsm1_2008']:.1f}"],
                [
                    "PE (COST 2002 / BSM1 2008), kWh/d",
                    "-",
                    f"{ep['pe']:.1f} / {ep['pe_bsm1_2008']:.1f}",
                    f"{ev['pe']:.1f} / {ev['pe_bsm1_2008']:.1f}",
                ],
                ["EQ, kg PU/d", "-", f"{ep['eq']:.1f}", f"{ev['eq']:.1f}"],
                ["avg NH4-N, mg/l", "2.528", f"{ep['effluent_avg']['S_NH']:.3f}", f"{ev['effluent_avg']['S_NH']:.3f}"],
                ["avg NO3-N, mg/l", "12.439", f"{ep['effluent_avg']['S_NO']:.3f}", f"{ev['effluent_avg']['S_NO']:.3f}"],
                [
                    "S_NH > 4 mg/l, % of time",
                    "-",
                    f"{ep['violations']['S_NH']['percent']:.2f}",
                    f"{ev['violations']['S_NH']['percent']:.2f}",
                ],
                [
                    "N_tot > 18 mg/l, % of time",
                    "-",
                    f"{ep['violations']['N_tot']['percent']:.2f}",
                    f"{ev['violations']['N_tot']['percent']:.2f}",
                ],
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
            "Table 4's printed Case-2 gains are not run (Case 2 runs the chapter's procedure on our identification).",
            "bsm2-python's raininfluent.csv is corrupted (values rounded to 2 decimals, Q in thousands, three "
            "flows with a thousands separator); plants/bsm1/rain_file.py reads it as the BSM1 file, undoing that.",
        ]
    )
    md = out / "report.md"
    md.write_text(to_markdown(doc))
    (out / "report.html").write_text(to_html(doc, out))
    payload = {
        "claims": rows,
        "default_reading": DEFAULT_READING,
        "claims_score": sc,
        "readings": READINGS,
        "default_choices": {k: {"choice": c, "why": w} for k, (c, w) in DEFAULT_CHOICES.items()},
        "readings_summary": summary,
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
