"""Chapter 1's reproduction: the printed numbers checked, BSM1 against bsm2-python, the
benchmark row, and Case 2 (identifications at u1, u2, u3 and dry, RGA, Table 4's printed gains and
our M2/M3/M4, Table 6, Figs. 5, 7, 10) on looplab's BSM1; Figs. 2 and 12 from the Case 1 runs.

Every claims row follows the one rule (docs/claims.md): its tolerance (the printed digits,
or the margin of the text's word), its reading and its origin (the chapter's claim, or a
comparison looplab adds). The default reading, named before anything runs, is
:data:`.readings.DEFAULT_READING` with :data:`.readings.DEFAULT_CHOICES` (each choice and
its reason); the headline is ``report.claims.score`` over the chapter's rows of that
reading.

``quick``: the printed checks and the steady state (seconds); every row whose
criterion needs the full run says ``not run (--quick)``; Figs. 2, 5, 7 and 12 are drawn from
shortened runs (:mod:`.quick_figures`: 20-30 s on two cores), judged by no row. The full study runs the BSM1
dry-weather closed loops (minutes each on two cores).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ...core.jsonable import to_jsonable
from ...report.claims import NOT_REPRODUCED, NOT_RUN_QUICK, readings_summary, score, within_printed
from .case1_study import EQ_RGA_PRINTED, TABLE3_PRINTED
from .case2_study import (
    CONSTANT_READINGS,
    EQ_NO2,
    FIG5_STEP_T,
    FIG7_DAYS,
    TABLE2,
    TABLE4_PRINTED,
    TABLE6_PCT_PRINTED,
    TABLE6_PRINTED,
    TABLE6_READINGS,
    case2_more_rows,
)
from .case2_study import EQ_RGA2_PRINTED as EQ_RGA2_ALL
from .readings import (
    ALPHA_REREAD,
    BENCH_EQUILIBRIUM,
    DEFAULT_CHOICES,
    DEFAULT_READING,
    FIG11_CASE2,
    READINGS,
    both,
    carried,
    digit_insertions,
    half_unit,
    margin_text,
    printed_matrix,
    row,
)

# the chapter's printed Case-2 numbers (Table 4, Eqs. 13-16: case2_study)
EQ_RGA2_PRINTED = {"constant": ("0.682 0.318", "0.318 0.682"), "dry": ("1.558 -0.558", "-0.558 1.558")}
EQ_RGA2_NO = {"constant": 14, "dry": 16}
EQ_RGA1_PRINTED = EQ_RGA_PRINTED  # Eqs. 10-12 (case1_study)
EQ_RGA1_NO = {"constant": 10, "dry": 11, "rain": 12}
RGA14_U2 = "0.682"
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
    rows: list = []
    data: dict[str, Any] = {}  # mixed: the best-fitting alphas (floats) and re-read ones (text)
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
                ok, _tol = within_printed(ours, printed)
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


def case2(x_ol: np.ndarray, backend: str) -> tuple[dict, dict]:
    """Case 2 on our identifications: the model at u2 (Table 2 constant, Eq. 14), at u1 and
    u3 (Eqs. 13, 15) and under the dry influent (Table 2 dry, Eq. 16); Table 4's printed gains
    and M2-M4 tuned by Eq. 34 (from Table 4's dry scalars) on our u2 and dry models; Table 6's
    dry runs under each (case2_study.TABLE6_READINGS); Fig. 5's runs and Fig. 10's loop
    measures under the printed constant gains and our u2 tuning. Returns the data and the
    traces of the figures (not in ch01.json)."""
    from ...plants.bsm1.simulate import DefaultControl, closed_loop_steady_state
    from . import case2 as C
    from . import case2_study as S

    x_op, u_op = C.operating_point(x_ol)
    u, y = C.excite(x_op, u_op, S.EXCITE_DAYS, backend=backend)
    m, v = C.identify_case2(u, y)
    sys = m.continuous()
    results = S._model_data(m, sys, v)
    wb = S.bandwidth(sys)
    results["w_b"] = wb
    results["model"] = {"Ac": m.Ac.tolist(), "Bc": m.Bc.tolist(), "C": m.C.tolist()}
    results["points"] = S.identify_points(x_ol, backend=backend)
    dry, sys_dry, fig2c = S.identify_dry(x_ol, backend=backend)
    results["dry_model"] = dry
    tun_u2 = S.tune_on(sys, wb)
    tun_dry = S.tune_on(sys_dry, dry["w_b"])
    results["table4_tunings"] = {"constant": tun_u2, "dry": tun_dry}
    x_cl, kla5, q_intr = closed_loop_steady_state(x_ol, DefaultControl(), backend=backend)
    gains6 = {
        "printed": S.printed_gains("dry"),
        "own": {k: (e["kp"], e["ki"]) for k, e in tun_dry.items()},
        "constant-model": {k: (e["kp"], e["ki"]) for k, e in tun_u2.items()},
    }
    t6, t6_traces = {}, {}
    for key, g in gains6.items():
        t6[key], t6_traces[key] = S.dry_runs(g, x_cl, kla5, q_intr, backend=backend)
    results["table6_runs"] = t6
    gains_c = {"printed": S.printed_gains("constant"), "lyapunov": gains6["constant-model"]}
    u_cl = u_op.copy()
    u_cl[4], u_cl[5] = kla5, q_intr
    f5, f5_traces = {}, {}
    for key, g in gains_c.items():
        f5[key], f5_traces[key] = S.fig5_runs(g, x_op, u_op, x_cl, u_cl, backend=backend)
    results["fig5"] = f5
    designs = {key: {k: {"kp": kp, "ki": ki} for k, (kp, ki) in g.items()} for key, g in gains_c.items()}
    results["sensitivity"] = {key: low_frequency_sensitivity(sys, d) for key, d in designs.items()}
    results["fig11_db"] = {key: fig11_case2_levels(sys, d) for key, d in designs.items()}
    try:
        results["figures"] = case2_figures(sys, designs, _OUT[0])
    except (ValueError, np.linalg.LinAlgError) as exc:  # a figure must not sink the study
        results["figures_error"] = str(exc)
    traces = {"fig2c": fig2c, "table6": t6_traces, "fig5": f5_traces}
    return results, traces


def case2_rows(c2: dict | None, bench: dict | None) -> list:
    """Case 2's rows (Table 2, Eqs. 13-16, Table 4, Table 6 and its text, Figs. 5, 7 and 10,
    Fig. 11 read as Case 2); ``c2`` None: not run."""
    from .case1_study import VAF_FLOOR, fig11_rows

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
    rows += case2_more_rows(c2, bench)
    for key, (reading, how) in CONSTANT_READINGS.items():
        lf = None if c2 is None else c2["sensitivity"][key]
        res = None
        if lf is not None:
            top = max(lf, key=lambda k: lf[k]["low"])
            res = (
                ", ".join(f"{k} {v['low']:.3f}" for k, v in lf.items()) + f" (highest {top})",
                top == "M2",
                f"sigma_max S at 0.1 rad/d on our u2 model; {how}",
            )
        rows.append(
            row(
                "Fig. 10 (Case 2): M2 the worst disturbance rejection, the highest |S| at low frequency",
                where="Sect. 5.1, Fig. 10",
                source_value="M2 highest",
                tolerance="the order (no qualitative word)",
                result=res,
                reading=reading,
            )
        )
        res = None
        if lf is not None:
            top = max(lf, key=lambda k: lf[k]["peak"])
            res = (
                ", ".join(f"{k} {v['peak']:.4f}" for k, v in lf.items()) + f" (highest {top})",
                top == "M3",
                f"||S||_inf over 0.1-1e4 rad/d on our u2 model; {how}",
            )
        rows.append(
            row(
                "Fig. 10 (Case 2): M3 a lower stability margin than M4 and M2 (the highest ||S||_inf)",
                where="Sect. 5.1, Fig. 10",
                source_value="M3 lowest margin",
                tolerance="the order (no qualitative word)",
                result=res,
                reading=reading,
            )
        )
        rows += fig11_rows(
            None if c2 is None else c2["fig11_db"][key],
            both(reading, FIG11_CASE2),
            case=2,
            note=f"our u2 model, {how}; G in (g/m3) per (m3/d, 1/d): the largest singular value mixes the units",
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
    """DRGA (real part), singular values of G, and sigma_max of S and of S G per design
    (chapter Figs. 4, 8b, 10, 11b) for our u2 model; ``designs``: reading key -> method ->
    {kp, ki} (case2_study.CONSTANT_READINGS)."""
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
    ax[0].set_title("BSM1 Case 2 (S_NO2, DO5 by Q_intr, K_La5): DRGA", fontsize=9)
    sv = singular_values(sys, w)
    ax[1].loglog(w, sv[:, 0], label="sigma_max")
    ax[1].loglog(w, sv[:, -1], label="sigma_min")
    ax[1].set_xlabel("frequency [rad/d]")
    ax[1].set_ylabel("singular value of G [(mg/l) per (m3/d) or (1/d)]")
    ax[1].legend(fontsize=8)
    ax[1].set_title("singular values of the identified u2 model", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "case2_drga_sv.png", dpi=110)
    plt.close(fig)
    names.append(("case2_drga_sv.png", "Case 2 identified model at u2: dynamic RGA and singular values"))
    fig, ax = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    for row_, (key, (_reading, how)) in enumerate(CONSTANT_READINGS.items()):
        for meth, g in designs[key].items():
            ls = loop_sensitivities(sys, pi_controller(g["kp"], g["ki"]), w)
            ax[row_, 0].loglog(w, ls["sigma_max_S"], label=meth)
            ax[row_, 1].loglog(w, ls["sigma_max_SG"], label=meth)
        ax[row_, 0].set_ylabel("sigma_max S [1]")
        ax[row_, 1].set_ylabel("sigma_max (I + G K)^-1 G [(mg/l) per unit input]")
        ax[row_, 0].set_title(f"Case 2 sensitivity (Fig. 10): {how}", fontsize=8)
        ax[row_, 1].set_title(f"input disturbance (Fig. 11b): {how}", fontsize=8)
        for a in ax[row_]:
            a.legend(fontsize=8)
    for a in ax[1]:
        a.set_xlabel("frequency [rad/d]")
    fig.tight_layout()
    fig.savefig(out / "case2_sensitivity.png", dpi=110)
    plt.close(fig)
    names.append(
        (
            "case2_sensitivity.png",
            "Case 2: largest singular value of S and of S G per design (printed gains; our tuning)",
        )
    )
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


def _days(res, window) -> dict | None:
    """Every 4th sample of a run's Case-2 traces within ``window`` (d)."""
    if res is None:
        return None
    from .case2_study import TRACE_KEYS

    sel = np.nonzero((res.time >= window[0]) & (res.time <= window[1]))[0][::4]
    return {"t": res.time[sel], **{k: res.signals[k][sel] for k in TRACE_KEYS}}


def _chapter_figures(fig2_case1, c2_traces: dict, bench_trace, out: Path) -> list:
    """Figs. 2, 5 and 7 (Fig. 12 is among Case 1's figures), the default reading's gains."""
    from . import figures as F

    made = [
        F.fig2(fig2_case1, c2_traces.get("fig2c"), out),
        F.fig5(c2_traces.get("fig5", {}).get("printed"), out, "Table 4's printed constant gains", FIG5_STEP_T),
        F.fig7(c2_traces.get("table6", {}).get("printed"), out, "Table 4's printed dry gains", bench_trace),
    ]
    return [m for m in made if m]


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
    fig2_case1 = c1.pop("_fig2", None) if c1 else None
    bench_trace = None
    if not quick:
        bench = benchmark_row(backend)
        bench_res = bench.pop("result")
        fig = _figure(bench_res, out)
        bench_trace = _days(bench_res, FIG7_DAYS)
        bench.get("protocol_cost2002", {}).pop("result", None)
    rows += benchmark_rows(bench)
    c2_traces: dict = {}
    if quick:
        rows += case2_rows(None, None)
    else:
        try:
            c2, c2_traces = case2(x_ol, backend)
            rows += case2_rows(c2, bench)
        except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:
            rows += failed(case2_rows(None, None), "Case 2", exc)
    if quick:  # issue 31: the first look shows the new figures too, from shortened runs
        from .quick_figures import quick_figures

        new_figures = quick_figures(x_ol, out, backend)
    else:
        new_figures = _chapter_figures(fig2_case1, c2_traces, bench_trace, out)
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
        case2_report(doc, c2)
    if quick and new_figures:
        doc.h(1, "Figs. 2, 5, 7 and 12 (--quick: from shortened runs)")
        doc.p("No claims row reads these runs: each caption says how they were shortened from the full run's.")
    for name, cap in new_figures:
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


def _mat(m, fmt=".3f") -> str:
    return "; ".join(" ".join(format(v, fmt) for v in r) for r in np.asarray(m, dtype=float))


SHORT6 = {"printed": "Table 4's printed", "own": "ours on our dry model", "constant-model": "ours on our u2 model"}
SHORT5 = {"printed": "Table 4's printed", "lyapunov": "ours on our u2 model"}


def case2_report(doc, c2: dict) -> None:
    """Case 2's section of the report: the models (Table 2, Eqs. 13-16), Table 4 against ours,
    Table 6's dry figures beside the printed ones under each reading, Figs. 5 and 7's measures."""
    from .case2_study import METHODS2
    from .case2_study import TABLE4_PRINTED as T4

    doc.h(1, "Case 2 (S_NO,2 and DO5 by Q_intr and K_La5)")
    doc.p(
        "Identification: PRBS +-10 % of the operating point's (Q_intr, K_La5), clock 0.05 d, sampled at the chapter's "
        "0.01 d, nfoursid order 4 on the first 3/4, VAF (Eq. 7) on the last 1/4 simulated from x = 0. Constant "
        "influent: 8 days at each of u1, u2, u3 (the open-loop equilibrium there, K_La3,4 = 240 1/d). Dry: days 7-14 "
        "of the dry file around u2's commands from the open-loop state at day 7, Q_in, S_NH,in, S_S,in as measured "
        "inputs (u+d, Eq. 4; Case 1's path). G(0) in (mg/l) per (m3/d) (column 1) and per (1/d) (column 2); "
        "rows S_NO,2, DO5."
    )
    pts = c2.get("points", {})
    dry = c2.get("dry_model", {})
    mrows = [
        [
            "u2 (constant)",
            "92.23 / 97.03",
            f"{c2['vaf'][1]:.2f} / {c2['vaf'][0]:.2f}",
            "; ".join(EQ_RGA2_ALL["u2"]),
            _mat(c2["rga"]),
            _mat(c2["G0"], ".3g"),
        ],
    ]
    for k in ("u1", "u3"):
        if k in pts:
            d = pts[k]
            mrows.append(
                [
                    f"{k} (constant; S_NO,2 {d['y_op'][0]:.2f}, DO5 {d['y_op'][1]:.2f} mg/l)",
                    "-",
                    f"{d['vaf'][1]:.2f} / {d['vaf'][0]:.2f}",
                    "; ".join(EQ_RGA2_ALL[k]),
                    _mat(d["rga"]),
                    _mat(d["G0"], ".3g"),
                ]
            )
    if dry:
        for key in ("u+d", "u"):
            d = dry[key]
            mrows.append(
                [
                    f"dry ({key})",
                    " / ".join(TABLE2["dry"]),
                    f"{d['vaf'][1]:.2f} / {d['vaf'][0]:.2f}",
                    "; ".join(EQ_RGA2_ALL["dry"]),
                    _mat(d["rga"]),
                    _mat(d["G0"], ".3g"),
                ]
            )
    doc.table(
        ["model", "Table 2 VAF % (DO5 / SNO2)", "ours (DO5 / SNO2)", "printed RGA(0) (Eqs. 13-16)", "ours", "our G(0)"],
        mrows,
    )
    doc.p(
        f"Eq. numbers: u1 {EQ_NO2['u1']}, u2 {EQ_NO2['u2']}, u3 {EQ_NO2['u3']}, dry {EQ_NO2['dry']}. M3's design "
        f"frequency on our models (sigma_max G at 1/sqrt 2): u2 {c2['w_b']:.3g} rad/d"
        + (f", dry {dry['w_b']:.3g} rad/d" if dry else "")
        + " (Table 4 prints omega 0.027 and 0.002, no unit)."
    )
    tun = c2.get("table4_tunings", {})
    if tun:
        doc.h(2, "Table 4: the printed gains against ours")
        trows = []
        for kind, model in (("constant", {"G0": c2["G0"], "CB": c2["CB"]}), ("dry", dry.get("u+d"))):
            t = T4[kind]
            if model is not None:
                trows.append([kind, "K_i = G(0)^-1", "; ".join(t["K_i"]), _mat(np.linalg.inv(model["G0"]), ".4g")])
                trows.append([kind, "K_c = (C B)^-1", "; ".join(t["K_c"]), _mat(np.linalg.inv(model["CB"]), ".4g")])
            for meth in METHODS2:
                e = tun.get(kind, {}).get(meth)
                if e is None:
                    continue
                printed = ", ".join(f"{k} {v}" for k, v in t[meth].items())
                mat = {"M3": "K3", "M4": "K4"}.get(meth)
                ours = f"rho {e['rho']:.4g}, eps {e['eps']:.4g}" + ("" if e["stable_on_model"] else " (unstable)")
                trows.append(
                    [
                        kind,
                        meth,
                        printed + (f"; K {'; '.join(t[mat])}" if mat else ""),
                        ours + f"; K {_mat(e['K'], '.4g')}",
                    ]
                )
        doc.table(
            ["Table 4 column", "quantity", "printed", "ours (our model; Eq. 34 from Table 4's dry scalars)"], trows
        )
    t6 = c2.get("table6_runs", {})
    if t6:
        T6, P6 = TABLE6_PRINTED, TABLE6_PCT_PRINTED
        doc.h(2, "Table 6 (dry influent, days 7-14): ours beside the printed")
        doc.p(
            "Each design from the set-point equilibrium of the constant influent; percentages against our benchmark "
            "run from the same start (the table's benchmark row: above). Gains: Table 4's printed dry column (the "
            "default reading); ours: Eq. 34 from Table 4's dry scalars on our dry (u+d) model, or on our u2 model."
        )
        rows6 = []
        for meth in METHODS2:
            rows6.append([meth, "printed", *T6[meth], ", ".join(P6[meth]), "-", "-"])
            for key, (reading, how) in TABLE6_READINGS.items():
                e = t6.get(key, {}).get(meth, {})
                if e.get("status") != "ok":
                    rows6.append([meth, how, e.get("status", "-"), "-", "-", "-", "-", "-"])
                    continue
                f7 = e["fig7"]
                rows6.append(
                    [
                        meth,
                        f"{SHORT6[key]} [{reading}]",
                        f"{e['ae']:.2f}",
                        f"{e['nh4']:.3f}",
                        f"{e['no3']:.3f}",
                        ", ".join(f"{p:+.1f}" for p in e.get("pct", [])),
                        f"{e['q_intr_avg']:.0f}",
                        f"{f7['rms'][0]:.3f} / {f7['rms'][1]:.3f} ({f7['rel_rms']:.3f})",
                    ]
                )
        doc.table(
            [
                "method",
                "gains",
                "AE kWh/d",
                "avg NH4-N mg/l",
                "avg NO3-N mg/l",
                "% (AE, NH4, NO3)",
                "mean Q_intr m3/d",
                "Fig. 7 RMS r - y S_NO2 / DO5 mg/l (relative)",
            ],
            rows6,
        )
    f5 = c2.get("fig5", {})
    if f5:
        doc.h(2, "Fig. 5's runs (constant influent)")
        doc.p(
            "(a) from u2's equilibrium the set points step to S_NO,2 1 and DO5 2 mg/l at 0.01 d; (b) at the set points "
            "the influent flow +20 % at 0.01 d; 1 day each. RMS of r - y after the step, mg/l, and the relative RMS "
            "over both loops ((r - y) / r)."
        )
        frows = []
        for key, (reading, _how) in CONSTANT_READINGS.items():
            for test, runs in f5.get(key, {}).items():
                for meth, e in runs.items():
                    frows.append(
                        [f"{SHORT5[key]} [{reading}]", test, meth]
                        + (
                            [f"{e['rms'][0]:.4f}", f"{e['rms'][1]:.4f}", f"{e['rel_rms']:.4f}"]
                            if e.get("status") == "ok"
                            else [e.get("status", "-"), "-", "-"]
                        )
                    )
        doc.table(["gains", "test", "method", "RMS S_NO2", "RMS DO5", "relative RMS"], frows)
    for name, cap in c2.get("figures", []):
        doc.figure(name, cap)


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
