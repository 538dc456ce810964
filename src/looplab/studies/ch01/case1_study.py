"""Chapter 1, Case 1 (DO3-5 by K_La3-5) end to end on looplab's BSM1, and the chapter's
claims about it as rows (printed, ours, verdict).

``quick``: the linearisation at the operating point only (seconds), against Table 3's
constant-influent K_i and K_c and Eq. 10. The full run adds the excitation runs (constant
3 d, dry and rain 4 d after a 7-day dry pre-run), the identified models (Table 1, Eqs.
10-12, DRGA), the Lyapunov-tuned M1-M4 (Table 3's analog), the set-point tests (Table 5),
the dry/rain rejection runs (Fig. 6) and the loop analysis (Figs. 9 and 11); about
four minutes on two cores.

Measures chosen where the chapter names none (each stated in the rows' notes):

* Table 5: the step is from the open-loop steady state (DO 1.72, 2.43, 0.49 mg/l) to the
  chapter's set points (1.5, 3, 2) at t = 0.01 d, all three at once, constant influent;
  metrics in :mod:`.setpoint_metrics` (band 2 % and 5 % of the step; SSQ the integral of
  the squared error over the 0.3-d test, (mg/l)^2 d; the sample sum is 1000 times it on
  the 0.001-d grid, so its ranking is the same). A second reading ("one loop at a time"):
  from the set-point state, each loop's set point stepped by +10 % in a run of its own, the
  others held at theirs; the largest deviation of the held loops is its coupling.
* |S| at low frequency: sigma_max S at 0.1 rad/d; its peak over 0.1-1e4 rad/d; the
  stability margin read as 1 / ||S||_inf (the distance of the loop's return difference
  from singularity).
* noise immunity: sigma_max T at 1000 rad/d (0.69 rad/min, past every closed-loop
  bandwidth: measurement noise to output), and ||K S||_inf (noise to the K_La); and in
  simulation: 0.5 d at the set points with BSM1's class-A DO sensors (white noise, sd 0.25
  mg/l, the same stream for every design), the RMS of the K_La3-5 commands about their
  mean and of the true DO3-5 about their set points;
  bandwidth: the lowest frequency where sigma_max S reaches 1/sqrt 2.
* Fig. 11: sigma_max (I + G K)^-1 G at 1e-2 rad/min = 14.4 rad/d in dB, G in (mg/l) per
  (1/d); with K_La in 1/h add 27.6 dB, in 1/min 63.2 dB (the chapter states no unit).
* rejection (Fig. 6): RMS of r - y per loop over days 7.5-10 of the dry and rain influent
  under each condition's own tuning, from the open-loop state at day 7.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

# the chapter's printed Case-1 numbers
TABLE1 = {"constant": (96.65, 96.05, 91.4), "dry": (87.81, 88.85, 84.84), "rain": (87.28, 89.41, 82.83)}
EQ_RGA = {
    "constant": [[1.042, -0.017, -0.024], [-0.009, 1.059, -0.049], [-0.032, -0.041, 1.073]],
    "dry": [[1.508, -0.104, -0.401], [0.560, 2.076, -1.640], [-1.068, -0.974, 3.041]],
    "rain": [[1.588, -0.052, -0.540], [0.185, 1.492, -0.675], [-0.777, -0.439, 2.217]],
}
EQ_NO = {"constant": 10, "dry": 11, "rain": 12}
KI_CONST = [[68.11, 0.238, -6.30], [-18.7, 64.95, -16.63], [-5.09, -11.7, 62.33]]
KC_CONST = [[0.164, 0.004, 0.01], [0.0, 0.183, 0.003], [0.003, 0.002, 0.144]]
K3_CONST = [[0.013, -0.0, -0.001], [0.001, 0.013, -0.0], [0.0, 0.001, 0.011]]
K4_CONST = [[37.029, 0.165, -0.860], [-6.271, 37.464, 0.004], [-1.665, -3.497, 32.878]]
# Table 3's scalars: the start of our Lyapunov tuning (w_b read as rad/d; alpha for dry and
# rain read 0.995/0.996, see study.printed_checks)
TABLE3 = {
    "constant": {
        "M1": {"eps": 126.0},
        "M2": {"rho": 283.0, "eps": 545.0},
        "M3": {"rho": 4800.0, "eps": 2581800.0, "w_b": 53.0},
        "M4": {"rho": 2.0, "eps": 1250.0, "alpha": 0.98},
    },
    "dry": {
        "M1": {"eps": 195.0},
        "M2": {"rho": 166.0, "eps": 510.0},
        "M3": {"rho": 4000.0, "eps": 1326700.0, "w_b": 50.0},
        "M4": {"rho": 2.0, "eps": 8669.0, "alpha": 0.995},
    },
    "rain": {
        "M1": {"eps": 239.0},
        "M2": {"rho": 500.0, "eps": 784.0},
        "M3": {"rho": 9300.0, "eps": 1733700.0, "w_b": 100.0},
        "M4": {"rho": 13.8, "eps": 4914.0, "alpha": 0.996},
    },
}
# Table 5: (OS %, T_s min, SSQ) per loop and method
TABLE5 = {
    "M1": [(6.7, 28, 4.18e-5), (8.3, 43.2, 3.08e-4), (25, 57.6, 9.8e-4)],
    "M2": [(0.7, 7.2, 3.28e-5), (2, 8.64, 2.19e-4), (15, 5.76, 9.76e-4)],
    "M3": [(0.2, 8.64, 3.28e-5), (1.8, 8.65, 1.65e-4), (10, 8.64, 9.59e-4)],
    "M4": [(0.3, 2.85, 9.97e-6), (2, 2.88, 7.10e-5), (6, 2.80, 4.26e-4)],
}
FIG11_DB = {"M2": (50, 55), "M4": (40, 45), "M3": (30, 35), "M1": (15, 20)}
METHODS = ("M1", "M2", "M3", "M4")
LOOPS = ("DO3", "DO4", "DO5")
W_FIG11 = 14.4  # rad/d = 1e-2 rad/min
W_LOW = 0.1  # rad/d
W_NOISE = 1000.0  # rad/d
GRID = np.logspace(-1, 4, 400)  # rad/d
T_STEP = 0.01  # d
SETPOINT_DAYS = 0.3
STEP_FRACTION = 0.1  # Table 5's second reading: one set point stepped by +10 %, the others held
# BSM1's class-A DO sensor: bsm2-python's STD_SO5 (0.025 of the range) times MAX_SO5 (10 mg/l)
DO_SENSOR_SD = 0.25  # mg/l
NOISE_DAYS = 0.5
NOTE_ALL = (
    "step from the open-loop steady state to 1.5/3/2 mg/l at t = 0.01 d, constant influent; T_s in min, SSQ in "
    "(mg/l)^2 d"
)
NOTE_ONE = (
    "from the set-point state, one loop's set point stepped by +10 % at t = 0.01 d (its own run), the others held; "
    "constant influent; T_s in min, SSQ in (mg/l)^2 d"
)
REJECT = (7.0, 10.0, 7.5)  # start, end, evaluation start (d of the influent)


def _row(claim, printed, ours, ok, note=""):
    verdict = ok if isinstance(ok, str) else ("reproduced" if ok else "not reproduced")
    return {"claim": claim, "printed": printed, "ours": ours, "verdict": verdict, "note": note}


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def printed_gains() -> dict:
    """Table 3's constant-influent gains as (Kp, Ki): the printed matrices times the
    printed scalars (the printed K_i is G(0)^-1 itself, study.printed_checks)."""
    ki, kc, k3, k4 = (np.array(m) for m in (KI_CONST, KC_CONST, K3_CONST, K4_CONST))
    return {
        "M1": (0 * ki, 126.0 * ki),
        "M2": (283.0 * kc, 545.0 * ki),
        "M3": (4800.0 * k3, 2581800.0 * k3),
        "M4": (2.0 * k4, 1250.0 * k4),
    }


def linear_checks(x_ol, u_ol) -> tuple[list, dict]:
    """The plant's linearisation at the open-loop point and at the set points against
    Table 3's constant K_i (= G(0)^-1) and K_c (= (C B)^-1) and Eq. 10."""
    from ...analysis.interaction import rga
    from . import case1 as C

    A, B, Cm = C.linearise(x_ol, u_ol)
    G0 = -Cm @ np.linalg.solve(A, B)
    CB = Cm @ B
    x_sp, u_sp = C.set_point_state(x_ol, u_ol)
    A2, B2, C2 = C.linearise(x_sp, u_sp)
    G0sp = -C2 @ np.linalg.solve(A2, B2)
    e_ol, e_sp = _rel(np.linalg.inv(G0), KI_CONST), _rel(np.linalg.inv(G0sp), KI_CONST)
    ec_ol, ec_sp = _rel(np.linalg.inv(CB), KC_CONST), _rel(np.linalg.inv(C2 @ B2), KC_CONST)
    L = rga(G0)
    rows = [
        _row(
            "Case 1 constant: Table 3's K_i (= G(0)^-1) is our plant's linearised G(0)^-1 at the open-loop point",
            "K_i constant (Table 3)",
            f"rel. error {100 * e_ol:.1f} % at K_La 240/240/84; {100 * e_sp:.1f} % at the set points "
            f"(K_La {u_sp[2]:.1f}/{u_sp[3]:.1f}/{u_sp[4]:.1f})",
            e_ol < 0.1,
            "Frobenius norm of the difference / norm of the printed matrix; the chapter names no operating point",
        ),
        _row(
            "Case 1 constant: Table 3's M2 K_c (= (C B)^-1) is our linearised (C B)^-1",
            "K_c constant (Table 3)",
            f"rel. error {100 * ec_ol:.1f} % at the open-loop point; {100 * ec_sp:.1f} % at the set points",
            ec_ol < 0.1,
            "C B: the initial slopes of DO per K_La (Eq. 20), 1/d per mg/l",
        ),
        _row(
            "Case 1 constant RGA (Eq. 10) from our linearisation",
            "diag 1.042, 1.059, 1.073",
            "diag "
            + ", ".join(f"{v:.3f}" for v in np.diag(L))
            + f"; max |diff| {np.max(np.abs(L - EQ_RGA['constant'])):.3f}",
            float(np.max(np.abs(L - np.array(EQ_RGA["constant"])))) < 0.05,
            "Eq. 9 on -C A^-1 B of the 145-state Jacobian",
        ),
    ]
    data = {
        "G0_lin_ol": G0.tolist(),
        "CB_lin_ol": CB.tolist(),
        "G0_lin_sp": G0sp.tolist(),
        "u_sp": u_sp.tolist(),
        "rga_lin_ol": L.tolist(),
        "lin": (A, B, Cm),
        "x_sp": x_sp,
    }
    return rows, data


def _sensitivity_measures(sys, kp, ki) -> dict:
    from ...analysis.interaction import frequency_response, loop_sensitivities, pi_controller

    # python-control sorts the frequencies: one sorted grid holding the named points
    w = np.unique(np.concatenate([[W_LOW, W_FIG11, W_NOISE], GRID]))
    at = {k: int(np.searchsorted(w, v)) for k, v in (("low", W_LOW), ("fig11", W_FIG11), ("noise", W_NOISE))}
    ls = loop_sensitivities(sys, pi_controller(kp, ki), w)
    Kw = frequency_response(pi_controller(kp, ki), w)
    ks = np.linalg.svd(Kw @ ls["S"], compute_uv=False)[:, 0]
    s = ls["sigma_max_S"]
    above = np.nonzero(s >= 1 / np.sqrt(2))[0]
    return {
        "S_low": float(s[at["low"]]),
        "S_peak": float(s.max()),
        "margin": float(1.0 / s.max()),
        "T_noise": float(ls["sigma_max_T"][at["noise"]]),
        "T_peak": float(ls["sigma_max_T"].max()),
        "KS_peak": float(ks.max()),
        "bandwidth": float(w[above[0]]) if above.size else float("nan"),
        "SG_fig11_db": float(20 * np.log10(ls["sigma_max_SG"][at["fig11"]])),
    }


def stable_start(sys, method: str, start: dict, tries: int = 10) -> tuple[dict, int]:
    """``start`` with ``rho`` and ``eps`` divided by 10 until the loop on ``sys`` is stable
    (at most ``tries`` times; small enough gains always are for M1, whose ``Ki`` is
    ``eps G(0)^-1``). Returns the start and the number of divisions."""
    from ...tuning.mimo_pi import lyapunov_cost, tune

    p = dict(start)
    for k in range(tries + 1):
        g = tune(sys, method, **p)
        if np.isfinite(lyapunov_cost(sys, g.kp, g.ki)[1]):
            return p, k
        p = {**p, **{n: p[n] / 10 for n in ("rho", "eps") if n in p}}
    return dict(start), 0


def _argbest(d: dict, key, low=True):
    return min(d, key=lambda k: d[k][key]) if low else max(d, key=lambda k: d[k][key])


def run_case1(x_ol, u_ol, out: Path, quick: bool = False, backend: str = "numba") -> tuple[list, dict]:
    rows, lin = linear_checks(x_ol, u_ol)
    data = {k: v for k, v in lin.items() if k not in ("lin", "x_sp")}
    if quick:
        rows.append(_row("Case 1 identification, Tables 1, 3, 5, DRGA, Figs. 6, 9, 11", "-", "-", "not run (--quick)"))
        return rows, data
    from . import case1 as C

    # identification at the three conditions
    ex = {"constant": C.excite(x_ol, u_ol, "constant", C.WINDOWS["constant"], backend=backend)}
    x7 = C.window_state(x_ol, u_ol, "dry", C.WINDOWS["dry"][0], backend=backend)
    for kind in ("dry", "rain"):
        ex[kind] = C.excite(x7, u_ol, kind, C.WINDOWS[kind], backend=backend)
    models, vafs = _identify(ex)
    data["vaf"] = {k: v.tolist() for k, v in vafs.items()}
    for kind in ("constant", "dry", "rain"):
        rows.append(_vaf_row(kind, vafs))
    # models for design: constant; dry and rain from the u+d identification (B_p part)
    design = {"constant": "constant", "dry": "dry+d", "rain": "rain+d"}
    syss = {kind: C.plant_part(models[key]) for kind, key in design.items()}
    rgas = _rgas(syss)
    data["rga"] = {k: v.tolist() for k, v in rgas.items()}
    data["rga_u_only"] = {
        k: v.tolist() for k, v in _rgas({k: C.plant_part(models[k]) for k in ("dry", "rain")}).items()
    }
    rows += [_rga_row(kind, L) for kind, L in rgas.items()]
    rows += _drga_rows(syss, data)
    rows.append(_bandwidth_row(syss["constant"], data))
    # tunings (Table 3's analog)
    tunings = {kind: _tune(s, kind) for kind, s in syss.items()}
    rows += [_tuning_row(kind, t) for kind, t in tunings.items()]
    data["tunings"] = _listed(tunings)
    # loop analysis on the constant model
    meas = {m: _sensitivity_measures(syss["constant"], e["kp"], e["ki"]) for m, e in tunings["constant"].items()}
    meas_p = {m: _sensitivity_measures(syss["constant"], *g) for m, g in printed_gains().items()}
    data["loop_measures"] = {"lyapunov": meas, "printed_gains": meas_p}
    rows += _loop_rows(meas, meas_p)
    # set-point tests (Table 5)
    sp = {"lyapunov": {m: (e["kp"], e["ki"]) for m, e in tunings["constant"].items()}, "printed_gains": printed_gains()}
    t5, traces, notes = {}, {}, {}
    x_sp, u_sp = lin["x_sp"], np.asarray(lin["u_sp"])
    for reading, gains in sp.items():
        t5[reading], traces[reading] = setpoint_tests(gains, x_ol, u_ol, backend)
        notes[reading] = NOTE_ALL
    for reading, gains in sp.items():
        key = f"{reading}, one loop at a time"
        t5[key] = single_loop_tests(gains, x_sp, u_sp, backend)
        notes[key] = NOTE_ONE
    data["table5"] = t5
    rows += _table5_rows(t5, notes)
    noise = {reading: noise_runs(gains, x_sp, u_sp, backend) for reading, gains in sp.items()}
    data["noise"] = noise
    rows += _noise_rows(noise)
    # rejection (Fig. 6): each condition's own tuning, and the constant model's tuning
    rej, rtraces = {}, {}
    const_gains = {m: (e["kp"], e["ki"]) for m, e in tunings["constant"].items()}
    for kind in ("dry", "rain"):
        own = {m: (e["kp"], e["ki"]) for m, e in tunings[kind].items()}
        for reading, gains in (("own", own), ("constant-model", const_gains)):
            rej[f"{kind}/{reading}"], rtraces[f"{kind}/{reading}"] = rejection_runs(gains, x7, u_ol, kind, backend)
    # the chapter states neither the operating point nor the excitation amplitude of its dry and
    # rain models: a second reading, around the set-point state (where those loops run) with
    # PRBS +-30 % of its K_La
    x7_sp = C.window_state(x_sp, u_sp, "dry", C.WINDOWS["dry"][0], backend=backend)
    ex30 = {k: C.excite(x7_sp, u_sp, k, C.WINDOWS[k], amp=AMP_ALT, backend=backend) for k in ("dry", "rain")}
    models30, vafs30 = _identify(ex30)
    data["vaf_prbs30"] = {k: v.tolist() for k, v in vafs30.items()}
    syss30 = {k: C.plant_part(models30[k + "+d"]) for k in ("dry", "rain")}
    rgas30 = _rgas(syss30)
    data["rga_prbs30"] = {k: v.tolist() for k, v in rgas30.items()}
    tun30 = {k: _tune(s, k) for k, s in syss30.items()}
    data["tunings_prbs30"] = _listed(tun30)
    for kind in ("dry", "rain"):
        rows.append(_vaf_row(kind, vafs30, ALT_LABEL))
        rows.append(_rga_row(kind, rgas30[kind], ALT_LABEL))
        rows.append(_tuning_row(kind, tun30[kind], ALT_LABEL))
        own = {m: (e["kp"], e["ki"]) for m, e in tun30[kind].items()}
        rej[f"{kind}/own{ALT_LABEL}"], _ = rejection_runs(own, x7, u_ol, kind, backend)
    data["rejection"] = rej
    rows += [_rejection_row(key, runs) for key, runs in rej.items()]
    data["figures"] = case1_figures(syss, models, lin["lin"], tunings, traces, rtraces, out)
    return rows, data


AMP_ALT = 0.3  # the second dry/rain identification: PRBS +-30 % of the set-point state's K_La
ALT_LABEL = ", at the set points, PRBS +-30 %"


def _identify(ex: dict) -> tuple[dict, dict]:
    """Models and VAFs of each condition's excitation data: ``kind`` (K_La only) and, for
    dry and rain, ``kind+d`` (the measured influent as inputs too, Eq. 4)."""
    from . import case1 as C

    models, vafs = {}, {}
    for kind, d in ex.items():
        for with_d in (False, True) if kind != "constant" else (False,):
            key = kind + ("+d" if with_d else "")
            models[key], vafs[key] = C.identify_case1(d, C.ORDERS[kind], with_d=with_d)
    return models, vafs


def _rgas(syss: dict) -> dict:
    from ...analysis.interaction import rga_steady_state

    return {kind: rga_steady_state(s) for kind, s in syss.items()}


def _listed(tunings: dict) -> dict:
    return {
        k: {
            m: {a: np.asarray(b).tolist() if isinstance(b, np.ndarray) else b for a, b in e.items()}
            for m, e in v.items()
        }
        for k, v in tunings.items()
    }


def _vaf_row(kind: str, vafs: dict, label: str = "") -> dict:
    from . import case1 as C

    keys = [kind] if kind == "constant" else [kind, kind + "+d"]
    ours = "; ".join(
        f"{'u+d' if k.endswith('+d') else 'u only'}: " + ", ".join(f"{x:.2f}" for x in vafs[k]) for k in keys
    )
    best = vafs[keys[-1]]
    return _row(
        f"Table 1 {kind}{label}: VAF (Eq. 7) of the order-{C.ORDERS[kind]} model on the held-out quarter, % "
        "(DO3, DO4, DO5)",
        ", ".join(f"{x:g}" for x in TABLE1[kind]),
        ours,
        bool((best >= 80).all()) or "not reproduced",
        "reproduced = every VAF >= 80 % (the chapter: 'around 85 % and above'); u+d: Q_in, S_NH,in, S_S,in "
        "as measured inputs (Eq. 4); "
        + (
            f"PRBS +-{100 * AMP_ALT:g} % of the set-point state's K_La"
            if label
            else "PRBS +-10 % of the open-loop K_La (240/240/84 1/d)"
        )
        + ", clock 7.2 min"
        if kind != "constant"
        else "PRBS +-10 % of K_La, clock 7.2 min, days 0-3",
    )


def _rga_row(kind: str, L, label: str = "") -> dict:
    d = float(np.max(np.abs(L - np.array(EQ_RGA[kind]))))
    ordering = kind != "constant"
    return _row(
        f"Case 1 {kind}{label} steady-state RGA (Eq. {EQ_NO[kind]}) of our identified model",
        "diag " + ", ".join(f"{v:.3f}" for v in np.diag(EQ_RGA[kind])),
        "diag " + ", ".join(f"{v:.3f}" for v in np.diag(L)) + f"; max |diff| {d:.3f}",
        d < 0.1 if not ordering else (bool((np.diag(L) > 1).all()) or "not reproduced"),
        "constant: within 0.1 per entry; dry/rain: reproduced = every diagonal > 1 (the chapter's "
        "'large values on the diagonal, negative off-diagonal'); the DC gain of a 3-day identification "
        "is the gain of the fast (hours) modes",
    )


def _tune(s, kind: str) -> dict:
    """M1-M4 Lyapunov-tuned on the model ``s`` from Table 3's ``kind`` scalars."""
    from ...tuning.mimo_pi import optimise_scalars

    out = {}
    for meth in METHODS:
        start, shrunk = stable_start(s, meth, TABLE3[kind][meth])
        g, cost = optimise_scalars(s, meth, start, q=1e6, r=1e-3)
        out[meth] = {
            "kp": g.kp,
            "ki": g.ki,
            "K": g.K,
            "rho": g.rho,
            "eps": g.eps,
            "cost": cost,
            "stable_on_model": bool(np.isfinite(cost)),
            "start_divided_by": 10**shrunk,
            **g.extra,
        }
    return out


def _tuning_row(kind: str, tun: dict, label: str = "") -> dict:
    unstable = [m for m, e in tun.items() if not e["stable_on_model"]]
    shrunk_m = [f"{m} (/{e['start_divided_by']:g})" for m, e in tun.items() if e["start_divided_by"] > 1]
    return _row(
        f"Table 3 {kind}{label}: M1-M4 Lyapunov-tuned on our {kind} model (a stable loop on the model)",
        "4 designs",
        "stable: "
        + (", ".join(m for m in METHODS if m not in unstable) or "none")
        + ("; no stable scalars found (cost inf): " + ", ".join(unstable) if unstable else "")
        + ("; started from Table 3's scalars divided by: " + ", ".join(shrunk_m) if shrunk_m else ""),
        not unstable,
        "Nelder-Mead on log(rho), log(eps) from Table 3's scalars; where the loop on our model is unstable "
        "there (cost inf, the search cannot move), from those scalars divided by 10 until it is stable",
    )


def _rejection_row(key: str, runs: dict) -> dict:
    kind, reading = key.split("/")
    ok = {m: v for m, v in runs.items() if v.get("status") == "ok"}
    best = min(ok, key=lambda m: ok[m]["rms_total"]) if ok else None
    return _row(
        f"Fig. 6 {kind} ({reading} tuning): M4 lowest output error ('M4 best for rejection')",
        "M4",
        ", ".join(
            f"{m} {v['rms_total']:.4f}" if v.get("status") == "ok" else f"{m} {v['status']}" for m, v in runs.items()
        ),
        best == "M4",
        f"RMS of r - y over DO3-5, days {REJECT[2]:g}-{REJECT[1]:g}, mg/l; own = the {kind} (u+d) model's "
        "Lyapunov tuning (see the Table 3 row: unstable designs are run as found), constant-model = the "
        "constant model's",
    )


def _drga_rows(syss, data) -> list:
    from ...analysis.interaction import dynamic_rga

    rows = []
    w = np.logspace(-1, 1, 50)
    D = dynamic_rga(syss["constant"], w)
    off = ~np.eye(3, dtype=bool)
    worst = float(np.max(np.abs(D.real[:, off])))
    data["drga_const_offdiag_max"] = worst
    rows.append(
        _row(
            "DRGA constant: Re of the off-diagonal elements close to zero over 0.1-10 rad/d",
            "close to zero",
            f"max |Re lambda_ij| {worst:.3f}",
            worst < 0.1,
            "reproduced = every off-diagonal |Re lambda| < 0.1 on 0.1-10 rad/d",
        )
    )
    wh = np.logspace(1, 3, 80)
    for kind in ("dry", "rain"):
        Dh = dynamic_rga(syss[kind], wh).real[:, off]
        depth = float(np.max(np.minimum(Dh[0], Dh[-1]) - Dh.min(axis=0)))
        rows.append(
            _row(
                f"DRGA {kind}: a deep valley in some off-diagonal Re lambda at high frequency",
                "a deep valley",
                f"deepest interior dip {depth:.3f} below the lower end value (10-1000 rad/d)",
                depth > 0.2,
                "reproduced = an off-diagonal Re lambda dips > 0.2 below both ends of 10-1000 rad/d",
            )
        )
    return rows


def _bandwidth_row(sys, data) -> dict:
    from ...analysis.interaction import singular_values

    sv = singular_values(sys, GRID)[:, 0]
    below = np.nonzero(sv < sv[0] / np.sqrt(2))[0]
    wb = float(GRID[below[0]]) if below.size else float("nan")
    data["open_loop_bandwidth_rad_d"] = wb
    return _row(
        "Case 1 open-loop bandwidth 0.02 rad/min (28.8 rad/d)",
        "0.02 rad/min",
        f"{wb / 1440:.3f} rad/min ({wb:.0f} rad/d)",
        bool(np.isfinite(wb) and 0.5 <= wb / 28.8 <= 2),
        "sigma_max G falls to 1/sqrt 2 of its value at 0.1 rad/d; reproduced = within a factor 2",
    )


def _loop_rows(meas: dict, meas_p: dict) -> list:
    rows = []
    for label, m in (("Lyapunov-tuned", meas), ("Table 3's printed gains", meas_p)):
        low = _argbest(m, "S_low")
        peak = _argbest(m, "S_peak", low=False)
        marg = _argbest(m, "margin")
        rows.append(
            _row(
                f"Fig. 9 ({label}): M2 lowest |S| at low frequency, but the worst peak and the lowest stability margin",
                "M2, M2, M2",
                f"lowest sigma_max S(0.1 rad/d) {low}; highest peak {peak}; lowest 1/||S||_inf {marg} ("
                + ", ".join(f"{k} {v['S_low']:.2e}/{v['S_peak']:.2f}" for k, v in m.items())
                + ")",
                low == peak == marg == "M2" or (f"partly: lowest |S| {low}" if low == "M2" else False),
                "S(0.1 rad/d) / ||S||_inf per method; margin 1/||S||_inf",
            )
        )
        tn = _argbest(m, "T_noise")
        ks = _argbest(m, "KS_peak")
        bw = _argbest(m, "bandwidth")
        rows.append(
            _row(
                f"Fig. 9 ({label}): M1 best noise immunity but lowest closed-loop bandwidth",
                "M1, M1",
                f"lowest sigma_max T(1000 rad/d) {tn}; lowest ||K S||_inf {ks}; lowest bandwidth {bw} ("
                + ", ".join(
                    f"{k} T {v['T_noise']:.3f} KS {v['KS_peak']:.0f} wB {v['bandwidth']:.0f}" for k, v in m.items()
                )
                + ")",
                tn == "M1" and bw == "M1",
                "noise immunity read as sigma_max T past the bandwidth (noise to output); ||K S||_inf (noise to K_La) "
                "beside it; bandwidth rad/d",
            )
        )
        order = sorted(m, key=lambda k: -m[k]["SG_fig11_db"])
        lv = {k: v["SG_fig11_db"] for k, v in m.items()}
        rows.append(
            _row(
                f"Fig. 11 ({label}, Case 1): sigma_max (I+GK)^-1 G at 1e-2 rad/min, dB",
                "M2 50-55, M4 40-45, M3 30-35, M1 15-20",
                ", ".join(f"{k} {v:.1f}" for k, v in lv.items()) + f" (order {'>'.join(order)})",
                fig11_verdict(lv, order),
                "G in (mg/l)/(1/d); with K_La in 1/h add 27.6 dB, 1/min add 63.2 dB (the chapter states no unit); "
                "levels checked against the printed bands under each of the three units",
            )
        )
    return rows


UNIT_OFFSETS_DB = {"1/d": 0.0, "1/h": 20 * np.log10(24.0), "1/min": 20 * np.log10(1440.0)}


def fig11_verdict(levels: dict, order: list) -> str:
    """Fig. 11's printed order (M2 > M4 > M3 > M1, methods present) and bands (dB) under
    each reading of the K_La unit."""
    printed = [k for k in ("M2", "M4", "M3", "M1") if k in levels]
    in_band = [
        u
        for u, off in UNIT_OFFSETS_DB.items()
        if all(FIG11_DB[k][0] - 2.5 <= v + off <= FIG11_DB[k][1] + 2.5 for k, v in levels.items())
    ]
    o = "order reproduced" if order == printed else "order not reproduced"
    b = (
        f"levels in the bands with K_La in {in_band[0]}"
        if in_band
        else "levels outside the bands under 1/d, 1/h, 1/min"
    )
    return "reproduced" if order == printed and in_band else f"{o}; {b}"


def setpoint_tests(gains: dict, x_ol, u_ol, backend: str) -> tuple[dict, dict]:
    """Table 5's runs (module docstring) for each method's (Kp, Ki)."""
    from . import case1 as C

    y0 = {o: float(x_ol[C.state_index(o)]) for o in C.Y1}
    sched = {o: [(0.0, y0[o]), (T_STEP, r)] for o, r in zip(C.Y1, C.SET_POINTS)}
    table, traces = {}, {}
    for meth, (kp, ki) in gains.items():
        try:
            res = C.closed_loop(
                C.gains_on_bsm1(kp, ki, u_ol), x_ol, u_ol, sched, SETPOINT_DAYS, backend=backend, name=meth
            )
        except RuntimeError as exc:
            table[meth] = {"status": str(exc)}
            continue
        entry = {"status": "ok"}
        for loop, o, r in zip(LOOPS, C.Y1, C.SET_POINTS):
            entry[loop] = _step_entry(res.time, res.signals[o], r)
        table[meth] = entry
        traces[meth] = {
            "t": res.time,
            **{o: res.signals[o] for o in C.Y1},
            **{f"KLa{j + 1}": res.signals[f"KLa{j + 1}"] for j in C.U1_INDEX},
        }
    return table, traces


def _step_entry(t, y, r: float) -> dict:
    """One loop's Table 5 metrics for its step to ``r`` at ``T_STEP`` (:mod:`.setpoint_metrics`)."""
    from .setpoint_metrics import BANDS, step_metrics

    ms = {b: step_metrics(t, y, T_STEP, r, band=b) for b in BANDS}
    return {
        "os": ms[0.02].overshoot_pct,
        "ts_2pct": ms[0.02].settling_min,
        "ts_5pct": ms[0.05].settling_min,
        "ssq": ms[0.02].ssq_integral,
        "ssq_sum": ms[0.02].ssq_sum,
    }


def single_loop_tests(gains: dict, x_sp, u_sp, backend: str) -> dict:
    """Table 5's second reading (module docstring): per method and loop, that loop's metrics
    in its own run, and ``coupling``, the largest |y - r| of the two held loops, mg/l."""
    from . import case1 as C

    held = dict(zip(C.Y1, C.SET_POINTS))
    table = {}
    for meth, (kp, ki) in gains.items():
        entry: dict = {"status": "ok"}
        for loop, o, r in zip(LOOPS, C.Y1, C.SET_POINTS):
            r1 = r * (1.0 + STEP_FRACTION)
            sched = {**held, o: [(0.0, r), (T_STEP, r1)]}
            try:
                res = C.closed_loop(
                    C.gains_on_bsm1(kp, ki, u_sp), x_sp, u_sp, sched, SETPOINT_DAYS, backend=backend, name=meth
                )
            except RuntimeError as exc:
                entry = {"status": str(exc)}
                break
            after = res.time >= T_STEP
            entry[loop] = {
                **_step_entry(res.time, res.signals[o], r1),
                "coupling": max(
                    float(np.max(np.abs(res.signals[oo][after] - rr))) for oo, rr in held.items() if oo != o
                ),
            }
        table[meth] = entry
    return table


def noise_runs(gains: dict, x_sp, u_sp, backend: str) -> dict:
    """The noise-immunity runs (module docstring): per method, the RMS of K_La3-5 about their
    means (1/d) and of the true DO3-5 about their set points (mg/l)."""
    from . import case1 as C
    from ...engine.system import Sensors

    sd = [DO_SENSOR_SD if o in C.Y1 else 0.0 for o in C.OUTPUTS]
    out = {}
    for meth, (kp, ki) in gains.items():
        try:
            res = C.closed_loop(
                C.gains_on_bsm1(kp, ki, u_sp),
                x_sp,
                u_sp,
                dict(zip(C.Y1, C.SET_POINTS)),
                NOISE_DAYS,
                backend=backend,
                name=meth,
                sensors=Sensors(sigma=sd),
                seed=7,
            )
        except RuntimeError as exc:
            out[meth] = {"status": str(exc)}
            continue
        kla = [res.signals[C.INPUTS[j]] for j in C.U1_INDEX]
        out[meth] = {
            "status": "ok",
            "kla_rms": [float(np.sqrt(np.mean((k - np.mean(k)) ** 2))) for k in kla],
            "do_rms": [float(np.sqrt(np.mean((res.signals[o] - r) ** 2))) for o, r in zip(C.Y1, C.SET_POINTS)],
        }
    return out


def _noise_rows(noise: dict) -> list:
    rows = []
    for reading, runs in noise.items():
        ok = {m: v for m, v in runs.items() if v.get("status") == "ok"}
        if len(ok) < len(runs):
            failed = ", ".join(m for m in runs if m not in ok)
            rows.append(_row(f"M1 best noise immunity, simulated ({reading})", "M1", f"runs failed: {failed}", False))
            continue
        kla = {m: float(np.sqrt(np.mean(np.square(v["kla_rms"])))) for m, v in ok.items()}
        do = {m: float(np.sqrt(np.mean(np.square(v["do_rms"])))) for m, v in ok.items()}
        best_k, best_d = min(kla, key=kla.get), min(do, key=do.get)
        rows.append(
            _row(
                f"M1 best noise immunity, simulated with noisy DO sensors ({reading})",
                "M1 (lowest command and output noise)",
                f"lowest K_La RMS {best_k}, lowest DO RMS {best_d} (K_La RMS, 1/d: "
                + ", ".join(f"{m} {v:.3g}" for m, v in kla.items())
                + "; DO RMS, mg/l: "
                + ", ".join(f"{m} {v:.3g}" for m, v in do.items())
                + ")",
                best_k == "M1" and best_d == "M1",
                f"0.5 d at the set points, constant influent, white noise sd {DO_SENSOR_SD:g} mg/l on DO3-5 "
                "(BSM1 class-A sensor), the same stream for every design; RMS over DO3-5 / K_La3-5",
            )
        )
    return rows


def _table5_rows(t5: dict, notes: dict) -> list:
    """The Table 5 rows of each reading ``t5[reading]``; ``notes[reading]`` says how it was run."""
    rows = []
    for reading, tab in t5.items():
        ok = {m: e for m, e in tab.items() if e.get("status") == "ok"}
        if len(ok) < 4:
            rows.append(
                _row(f"Table 5 ({reading})", "-", "runs failed: " + ", ".join(m for m in tab if m not in ok), False)
            )
            continue
        for key, label in (("ssq", "SSQ"), ("ts_2pct", "T_s (2 % band)"), ("ts_5pct", "T_s (5 % band)"), ("os", "OS")):
            best = [min(ok, key=lambda m, lp=lp: ok[m][lp][key]) for lp in LOOPS]
            printed = [min(TABLE5, key=lambda m, i=i: TABLE5[m][i][{"os": 0, "ssq": 2}.get(key, 1)]) for i in range(3)]
            rows.append(
                _row(
                    f"Table 5 ({reading}): lowest {label} per loop (DO3, DO4, DO5)",
                    ", ".join(printed),
                    ", ".join(best)
                    + " ("
                    + "; ".join(f"{lp}: " + " ".join(f"{m} {ok[m][lp][key]:.3g}" for m in METHODS) for lp in LOOPS)
                    + ")",
                    best == printed,
                    notes[reading],
                )
            )
        worst = [max(ok, key=lambda m, lp=lp: ok[m][lp]["ts_2pct"]) for lp in LOOPS]
        os_worst = [max(ok, key=lambda m, lp=lp: ok[m][lp]["os"]) for lp in LOOPS]
        rows.append(
            _row(
                f"Table 5 ({reading}): M1 worst (slowest and largest overshoot) in every loop",
                "M1 slowest in 3/3, largest OS in 3/3",
                f"slowest {', '.join(worst)}; largest OS {', '.join(os_worst)}",
                worst == ["M1"] * 3 and os_worst == ["M1"] * 3,
            )
        )
        m4_vs_m3 = [ok["M4"][lp]["os"] < ok["M3"][lp]["os"] for lp in LOOPS]
        rows.append(
            _row(
                f"Table 5 text ({reading}): M3 'slightly bigger overshoot than M4'",
                "in the text; Table 5 itself: M3 < M4 on DO3, DO4",
                ", ".join(f"{lp} M3 {ok['M3'][lp]['os']:.1f} / M4 {ok['M4'][lp]['os']:.1f} %" for lp in LOOPS),
                all(m4_vs_m3),
            )
        )
        ts4 = [ok["M4"][lp]["ts_2pct"] for lp in LOOPS]
        rows.append(
            _row(
                f"Table 5 ({reading}): M4 settles in 2.8-2.9 min (table) / 'about 10-15 minutes' (text)",
                "2.85, 2.88, 2.80 min",
                ", ".join(f"{v:.1f}" for v in ts4) + " min (2 % band)",
                "table: " + ("yes" if max(ts4) <= 5 else "no") + "; text: " + ("yes" if max(ts4) <= 15 else "no"),
            )
        )
    return rows


def rejection_runs(gains: dict, x7, u_ol, kind: str, backend: str) -> tuple[dict, dict]:
    """The dry/rain runs of Fig. 6: set points from t = 0 (influent day 7), RMS error from
    day 7.5 to 10."""
    from . import case1 as C

    start, end, ev = REJECT
    sched = {o: r for o, r in zip(C.Y1, C.SET_POINTS)}
    out, traces = {}, {}
    for meth, (kp, ki) in gains.items():
        try:
            res = C.closed_loop(
                C.gains_on_bsm1(kp, ki, u_ol),
                x7,
                u_ol,
                sched,
                end - start,
                kind=kind,
                start=start,
                backend=backend,
                name=meth,
            )
        except RuntimeError as exc:
            out[meth] = {"status": str(exc)}
            continue
        sel = res.time >= ev - start
        rms = [float(np.sqrt(np.mean((r - res.signals[o][sel]) ** 2))) for o, r in zip(C.Y1, C.SET_POINTS)]
        sat = [float(res.metrics["inputs"][C.INPUTS[j]]["saturated_fraction"]) for j in C.U1_INDEX]
        out[meth] = {"status": "ok", "rms": rms, "rms_total": float(np.sqrt(np.mean(np.square(rms)))), "saturated": sat}
        traces[meth] = {"t": res.time + start, **{o: res.signals[o] for o in C.Y1}}
    return out, traces


def case1_figures(syss, models, lin, tunings, traces, rtraces, out: Path) -> list:
    import control
    import matplotlib.pyplot as plt

    from ...analysis.interaction import dynamic_rga, loop_sensitivities, pi_controller, singular_values
    from . import case1 as C

    names = []
    colors = {"M1": "C0", "M2": "C1", "M3": "C2", "M4": "C3"}
    # set-point responses (Lyapunov-tuned)
    tr = traces.get("lyapunov", {})
    if tr:
        fig, ax = plt.subplots(2, 3, figsize=(13, 6), sharex=True)
        for meth, d in tr.items():
            tmin = (d["t"] - T_STEP) * 1440
            for i, o in enumerate(C.Y1):
                ax[0, i].plot(tmin, d[o], color=colors[meth], lw=0.9, label=meth)
                ax[1, i].plot(tmin, d[f"KLa{C.U1_INDEX[i] + 1}"], color=colors[meth], lw=0.9)
        for i, o in enumerate(C.Y1):
            ax[0, i].axhline(C.SET_POINTS[i], color="k", lw=0.5, ls="--")
            ax[0, i].set_ylabel(f"{LOOPS[i]} = S_O,{i + 3} [mg/l]")
            ax[1, i].set_ylabel(f"K_La{i + 3} [1/d]")
            ax[1, i].set_xlabel("time after the set-point step [min]")
            ax[0, i].set_xlim(-5, 120)
        ax[0, 0].legend(fontsize=8)
        fig.suptitle(
            "BSM1 Case 1, constant influent: set-point step to DO 1.5/3/2 mg/l, M1-M4 (Lyapunov-tuned), 30 s PI"
        )
        fig.tight_layout()
        fig.savefig(out / "case1_setpoint.png", dpi=100)
        plt.close(fig)
        names.append(("case1_setpoint.png", "Case 1 set-point tests (Table 5's runs): DO3-5 and K_La3-5 per design"))
    # DRGA
    w = np.logspace(-1, 4, 300)
    fig, ax = plt.subplots(1, 3, figsize=(13, 4), sharey=True)
    for a, (kind, s) in zip(ax, syss.items()):
        D = dynamic_rga(s, w).real
        for i in range(3):
            for j in range(3):
                a.semilogx(
                    w,
                    D[:, i, j],
                    lw=1.2 if i == j else 0.8,
                    ls="-" if i == j else "--",
                    label=f"Re lambda_{i + 1}{j + 1}",
                )
        a.set_title(f"Case 1 DRGA, {kind} model")
        a.set_xlabel("frequency [rad/d]")
    ax[0].set_ylabel("Re dynamic RGA [1]")
    ax[0].legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(out / "case1_drga.png", dpi=100)
    plt.close(fig)
    names.append(("case1_drga.png", "Case 1 dynamic RGA (real part) of the constant, dry and rain models"))
    # singular values (identified and the plant's linearisation)
    A, B, Cm = lin
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.loglog(w, singular_values(control.ss(A, B, Cm, 0), w), color="k", lw=0.8, label=["linearised plant", None, None])
    for (kind, s), c in zip(syss.items(), ("C0", "C1", "C2")):
        ax.loglog(w, singular_values(s, w), color=c, lw=1.0, label=[f"{kind} model", None, None])
    ax.set_xlabel("frequency [rad/d]")
    ax.set_ylabel("singular values of G [(mg/l) / (1/d)]")
    ax.set_title("BSM1 Case 1 (DO3-5 by K_La3-5): identified models; black: the plant linearised at K_La 240/240/84")
    ax.title.set_fontsize(8)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "case1_sv.png", dpi=100)
    plt.close(fig)
    names.append(("case1_sv.png", "Case 1 open-loop singular values (Fig. 8a)"))
    # S, T, S G per design on the constant model
    fig, ax = plt.subplots(1, 3, figsize=(13, 4))
    for meth, e in tunings["constant"].items():
        ls = loop_sensitivities(syss["constant"], pi_controller(e["kp"], e["ki"]), w)
        ax[0].loglog(w, ls["sigma_max_S"], color=colors[meth], label=meth)
        ax[1].loglog(w, ls["sigma_max_T"], color=colors[meth], label=meth)
        ax[2].semilogx(w / 1440, 20 * np.log10(ls["sigma_max_SG"]), color=colors[meth], label=meth)
    ax[0].set_ylabel("sigma_max S [1]")
    ax[1].set_ylabel("sigma_max T [1]")
    ax[2].set_ylabel("sigma_max (I+GK)^-1 G [dB of (mg/l)/(1/d)]")
    for a in ax[:2]:
        a.set_xlabel("frequency [rad/d]")
    ax[2].set_xlabel("frequency [rad/min]")
    ax[2].axvline(1e-2, color="k", lw=0.5, ls="--")
    for a in ax:
        a.legend(fontsize=8)
    ax[0].set_title("Case 1 sensitivity (Fig. 9), Lyapunov-tuned M1-M4", fontsize=9)
    ax[1].set_title("complementary sensitivity", fontsize=9)
    ax[2].set_title("input disturbance (Fig. 11a)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "case1_sensitivity.png", dpi=100)
    plt.close(fig)
    names.append(("case1_sensitivity.png", "Case 1 sigma_max of S, T and S G per design, constant model"))
    # rejection traces (DO5)
    if any(rtraces.values()):
        fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
        for a, kind in zip(ax, ("dry", "rain")):
            for meth, d in rtraces.get(f"{kind}/constant-model", {}).items():
                a.plot(d["t"], d["r5.S_O"], color=colors[meth], lw=0.7, label=meth)
            a.axhline(2.0, color="k", lw=0.5, ls="--")
            a.set_ylabel("DO5 = S_O,5 [mg/l]")
            a.set_title(f"BSM1 Case 1, {kind} influent, the constant model's Lyapunov tunings", fontsize=9)
            a.legend(fontsize=8)
        ax[1].set_xlabel("time [d of the influent file]")
        fig.tight_layout()
        fig.savefig(out / "case1_rejection.png", dpi=100)
        plt.close(fig)
        names.append(("case1_rejection.png", "Case 1 disturbance rejection (Fig. 6's runs): DO5 under dry and rain"))
    return names
