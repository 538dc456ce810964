"""Chapter 1, Case 1 (DO3-5 by K_La3-5) end to end on looplab's BSM1, and the chapter's
claims about it as rows of the one claims rule (docs/claims.md, :mod:`.readings`).

``quick``: the linearisation at the operating point only (seconds), against Table 3's
constant-influent K_i and K_c and Eq. 10; every other row says ``not run (--quick)``. The
full run adds the excitation runs (constant 3 d, dry and rain 4 d after a 7-day dry
pre-run), the identified models (Table 1, Eqs. 10-12, DRGA), the Lyapunov-tuned M1-M4
(Table 3's analog), the set-point tests (Table 5), the dry/rain rejection runs (Fig. 6) and
the loop analysis (Figs. 9 and 11).

Each row carries its reading (:mod:`.readings`): the default runs Table 3's printed gains
on our plant; re-tuned gains (Eq. 34 on our identified models), the set-point
identification, Table 5's one-loop-at-a-time step, the 5 % band and the K_La units of Fig.
11 are readings of their own.

Measures chosen where the chapter names none (each stated in the rows):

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
* rejection (Fig. 6): RMS of r - y per loop over days 7.5-10 of the dry and rain influent,
  from the open-loop state at day 7.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .readings import (
    AT_SETPOINTS,
    BAND_5,
    DEFAULT_READING,
    KLA_PER_H,
    KLA_PER_MIN,
    ONE_LOOP,
    RETUNED,
    RETUNED_CONSTANT,
    both,
    margin,
    margin_text,
    printed_matrix,
    row,
)

# the chapter's printed Case-1 numbers
TABLE1 = {"constant": (96.65, 96.05, 91.4), "dry": (87.81, 88.85, 84.84), "rain": (87.28, 89.41, 82.83)}
ORDERS = {"constant": 6, "dry": 4, "rain": 4}  # Table 1's model orders
KINDS = ("constant", "dry", "rain")
# Eqs. 10-12 as printed (rows of the matrix)
EQ_RGA_PRINTED = {
    "constant": ("1.042 -0.017 -0.024", "-0.009 1.059 -0.049", "-0.032 -0.041 1.073"),
    "dry": ("1.508 -0.104 -0.401", "0.560 2.076 -1.640", "-1.068 -0.974 3.041"),
    "rain": ("1.588 -0.052 -0.540", "0.185 1.492 -0.675", "-0.777 -0.439 2.217"),
}
EQ_RGA = {k: printed_matrix(v)[0].tolist() for k, v in EQ_RGA_PRINTED.items()}
EQ_NO = {"constant": 10, "dry": 11, "rain": 12}
# Table 3 as printed: the matrices (K_i of M1 and M2, K_c of M2, K of M3 and M4) and the
# scalars of each method (w_b is Table 3's omega, read as rad/d)
TABLE3_PRINTED: dict[str, dict[str, Any]] = {
    "constant": {
        "K_i": ("68.11 0.238 -6.30", "-18.7 64.95 -16.63", "-5.09 -11.7 62.33"),
        "K_c": ("0.164 0.004 0.01", "0.0 0.183 0.003", "0.003 0.002 0.144"),
        "K3": ("0.013 -0.0 -0.001", "0.001 0.013 -0.0", "0.0 0.001 0.011"),
        "K4": ("37.029 0.165 -0.860", "-6.271 37.464 0.004", "-1.665 -3.497 32.878"),
        "M1": {"eps": "126"},
        "M2": {"rho": "283", "eps": "545"},
        "M3": {"rho": "4800", "eps": "2581800", "w_b": "53"},
        "M4": {"rho": "2", "eps": "1250", "alpha": "0.98"},
    },
    "dry": {
        "K_i": ("59.14 26.06 -40.77", "-37.30 124.33 -65.83", "-9.23 -23.39 28.20"),
        "K_c": ("0.201 -0.04 -0.02", "0.009 0.127 -0.232", "-0.019 -0.014 0.297"),
        "K3": ("0.014 0.0 0.0", "0.003 0.015 0.002", "0.001 0.002 0.014"),
        "K4": ("25.530 -2.595 -8.371", "0.097 21.744 -17.936", "-5.620 -2.438 12.232"),
        "M1": {"eps": "195"},
        "M2": {"rho": "166", "eps": "510"},
        "M3": {"rho": "4000", "eps": "1326700", "w_b": "50"},
        "M4": {"rho": "2", "eps": "8669", "alpha": "0.95"},
    },
    "rain": {
        "K_i": ("75.294 13.37 -41.365", "-18.162 80.695 -39.243", "-20.946 -19.925 38.292"),
        "K_c": ("0.159 -0.088 0.185", "-0.063 0.113 0.002", "-0.041 -0.043 0.131"),
        "K3": ("0.013 0.002 0.004", "-0.001 0.016 -0.0", "0.003 0.011 0.031"),
        "K4": ("25.849 -4.399 1.839", "-9.249 21.571 -5.454", "-6.849 -5.581 14.655"),
        "M1": {"eps": "239"},
        "M2": {"rho": "500", "eps": "784"},
        "M3": {"rho": "9300", "eps": "1733700", "w_b": "100"},
        "M4": {"rho": "13.8", "eps": "4914", "alpha": "0.96"},
    },
}
KI_CONST, KC_CONST, K3_CONST, K4_CONST = (
    printed_matrix(TABLE3_PRINTED["constant"][k])[0].tolist() for k in ("K_i", "K_c", "K3", "K4")
)
#: the start of our Lyapunov tuning: Table 3's scalars, M4's alpha held there; for dry and
#: rain alpha is the re-read 0.995/0.996 (the printed 0.95/0.96 give no printed K: the
#: printed checks), so the re-tuned reading (readings.RETUNED) carries that re-read
TABLE3 = {
    kind: {m: {k: float(v) for k, v in TABLE3_PRINTED[kind][m].items()} for m in ("M1", "M2", "M3", "M4")}
    for kind in KINDS
}
TABLE3["dry"]["M4"]["alpha"] = 0.995
TABLE3["rain"]["M4"]["alpha"] = 0.996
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


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def printed_gains(kind: str = "constant") -> dict:
    """Table 3's ``kind`` gains as (Kp, Ki): the printed matrices times the printed scalars
    (the printed K_i is G(0)^-1 itself, study.printed_checks)."""
    t = TABLE3_PRINTED[kind]
    ki, kc, k3, k4 = (printed_matrix(t[k])[0] for k in ("K_i", "K_c", "K3", "K4"))
    s = {m: {k: float(v) for k, v in t[m].items()} for m in METHODS}
    return {
        "M1": (0 * ki, s["M1"]["eps"] * ki),
        "M2": (s["M2"]["rho"] * kc, s["M2"]["eps"] * ki),
        "M3": (s["M3"]["rho"] * k3, s["M3"]["eps"] * k3),
        "M4": (s["M4"]["rho"] * k4, s["M4"]["eps"] * k4),
    }


ABOUT = margin("about").value
#: Sect. 3's "good models ... VAF at around 85 % and above", read by the rule's 'about'
VAF_FLOOR = 85.0 * (1.0 - ABOUT)


def linear_checks(x_ol, u_ol) -> tuple[list, dict]:
    """The plant's linearisation at the open-loop point and at the set points against
    Table 3's constant K_i (= G(0)^-1) and K_c (= (C B)^-1) and Eq. 10: looplab's own
    comparisons (the chapter identifies its models; it never linearises the plant)."""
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
    eL = _rel(L, EQ_RGA["constant"])
    about = margin_text("about") + "; here ||ours - printed||_F / ||printed||_F <= 0.2"
    rows = [
        row(
            "Table 3's constant K_i (= G(0)^-1) is about our plant's linearised G(0)^-1 at the open-loop point",
            where="Table 3 (constant); Eq. 18",
            origin="looplab",
            source_value="K_i constant: " + "; ".join(TABLE3_PRINTED["constant"]["K_i"]),
            tolerance=about,
            result=(
                f"rel. error {100 * e_ol:.1f} % at K_La 240/240/84; {100 * e_sp:.1f} % at the set points "
                f"(K_La {u_sp[2]:.1f}/{u_sp[3]:.1f}/{u_sp[4]:.1f})",
                e_ol <= ABOUT,
                "the chapter names no operating point; our check of where its constant model was identified",
            ),
        ),
        row(
            "Table 3's constant M2 K_c (= (C B)^-1) is about our linearised (C B)^-1 at the open-loop point",
            where="Table 3 (constant); Eqs. 19-20",
            origin="looplab",
            source_value="K_c constant: " + "; ".join(TABLE3_PRINTED["constant"]["K_c"]),
            tolerance=about,
            result=(
                f"rel. error {100 * ec_ol:.1f} % at the open-loop point; {100 * ec_sp:.1f} % at the set points",
                ec_ol <= ABOUT,
                "C B: the initial slopes of DO per K_La (Eq. 20), 1/d per mg/l",
            ),
        ),
        row(
            "Eq. 10 (constant RGA) is about the RGA of our linearised plant at the open-loop point",
            where="Eq. 10",
            origin="looplab",
            source_value="diag " + ", ".join(f"{v:.3f}" for v in np.diag(EQ_RGA["constant"])),
            tolerance=about,
            result=(
                "diag "
                + ", ".join(f"{v:.3f}" for v in np.diag(L))
                + f"; max |diff| {np.max(np.abs(L - EQ_RGA['constant'])):.3f}; rel. {100 * eL:.1f} %",
                eL <= ABOUT,
                "Eq. 9 on -C A^-1 B of the 145-state Jacobian (the chapter's Eq. 10 is of its identified model: "
                "the source row is the identified one)",
            ),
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


AMP_ALT = 0.3  # the second dry/rain identification: PRBS +-30 % of the set-point state's K_La
ALT_LABEL = ", at the set points, PRBS +-30 %"  # the data keys of that identification
#: Table 5's runs: data key -> reading (gains, step)
TABLE5_READINGS = {
    "printed_gains": DEFAULT_READING,
    "printed_gains, one loop at a time": ONE_LOOP,
    "lyapunov": RETUNED,
    "lyapunov, one loop at a time": both(RETUNED, ONE_LOOP),
}
TABLE5_NOTES = {
    "printed_gains": "Table 3's printed gains; " + NOTE_ALL,
    "printed_gains, one loop at a time": "Table 3's printed gains; " + NOTE_ONE,
    "lyapunov": "our Eq.-34 tuning on our constant model; " + NOTE_ALL,
    "lyapunov, one loop at a time": "our Eq.-34 tuning on our constant model; " + NOTE_ONE,
}
#: Fig. 9 and 11's measures and the noise runs: data key -> reading (gains)
GAINS_READINGS = {"printed_gains": DEFAULT_READING, "lyapunov": RETUNED}
#: Fig. 6's runs: data key suffix -> (reading, how the gains were made)
REJECTION_READINGS = {
    "printed": (DEFAULT_READING, "Table 3's printed gains of the condition"),
    "own": (RETUNED, "our Eq.-34 tuning on the condition's own (u+d) model, identified at the open-loop point"),
    "constant-model": (RETUNED_CONSTANT, "our Eq.-34 tuning on our constant model"),
    "own" + ALT_LABEL: (
        both(RETUNED, AT_SETPOINTS),
        "our Eq.-34 tuning on the condition's own (u+d) model, identified at the set points (PRBS +-30 %)",
    ),
}


def run_case1(x_ol, u_ol, out: Path, quick: bool = False, backend: str = "numba") -> tuple[list, dict]:
    rows, lin = linear_checks(x_ol, u_ol)
    data = {k: v for k, v in lin.items() if k not in ("lin", "x_sp")}
    if quick:
        return rows + case1_rows(None), data
    from . import case1 as C

    # identification at the three conditions
    ex = {"constant": C.excite(x_ol, u_ol, "constant", C.WINDOWS["constant"], backend=backend)}
    x7 = C.window_state(x_ol, u_ol, "dry", C.WINDOWS["dry"][0], backend=backend)
    for kind in ("dry", "rain"):
        ex[kind] = C.excite(x7, u_ol, kind, C.WINDOWS[kind], backend=backend)
    models, vafs = _identify(ex)
    data["vaf"] = {k: v.tolist() for k, v in vafs.items()}
    # models for design: constant; dry and rain from the u+d identification (B_p part)
    design = {"constant": "constant", "dry": "dry+d", "rain": "rain+d"}
    syss = {kind: C.plant_part(models[key]) for kind, key in design.items()}
    data["rga"] = {k: v.tolist() for k, v in _rgas(syss).items()}
    data["rga_u_only"] = {
        k: v.tolist() for k, v in _rgas({k: C.plant_part(models[k]) for k in ("dry", "rain")}).items()
    }
    _drga_measures(syss, data)
    _bandwidth_measure(syss["constant"], data)
    # tunings (Table 3's analog)
    tunings = {kind: _tune(s, kind) for kind, s in syss.items()}
    data["tunings"] = _listed(tunings)
    # loop analysis on the constant model
    meas = {m: _sensitivity_measures(syss["constant"], e["kp"], e["ki"]) for m, e in tunings["constant"].items()}
    meas_p = {m: _sensitivity_measures(syss["constant"], *g) for m, g in printed_gains().items()}
    data["loop_measures"] = {"lyapunov": meas, "printed_gains": meas_p}
    # set-point tests (Table 5)
    sp = {"lyapunov": {m: (e["kp"], e["ki"]) for m, e in tunings["constant"].items()}, "printed_gains": printed_gains()}
    t5, traces = {}, {}
    x_sp, u_sp = lin["x_sp"], np.asarray(lin["u_sp"])
    for reading, gains in sp.items():
        t5[reading], traces[reading] = setpoint_tests(gains, x_ol, u_ol, backend)
    for reading, gains in sp.items():
        t5[f"{reading}, one loop at a time"] = single_loop_tests(gains, x_sp, u_sp, backend)
    data["table5"] = t5
    data["noise"] = {reading: noise_runs(gains, x_sp, u_sp, backend) for reading, gains in sp.items()}
    # rejection (Fig. 6): Table 3's printed gains of each condition, our tuning on each
    # condition's own model, and our tuning on the constant model
    rej, rtraces = {}, {}
    const_gains = {m: (e["kp"], e["ki"]) for m, e in tunings["constant"].items()}
    for kind in ("dry", "rain"):
        own = {m: (e["kp"], e["ki"]) for m, e in tunings[kind].items()}
        for reading, gains in (("printed", printed_gains(kind)), ("own", own), ("constant-model", const_gains)):
            rej[f"{kind}/{reading}"], rtraces[f"{kind}/{reading}"] = rejection_runs(gains, x7, u_ol, kind, backend)
    # the chapter states neither the operating point nor the excitation amplitude of its dry and
    # rain models: a second reading, around the set-point state (where those loops run) with
    # PRBS +-30 % of its K_La
    x7_sp = C.window_state(x_sp, u_sp, "dry", C.WINDOWS["dry"][0], backend=backend)
    ex30 = {k: C.excite(x7_sp, u_sp, k, C.WINDOWS[k], amp=AMP_ALT, backend=backend) for k in ("dry", "rain")}
    models30, vafs30 = _identify(ex30)
    data["vaf_prbs30"] = {k: v.tolist() for k, v in vafs30.items()}
    syss30 = {k: C.plant_part(models30[k + "+d"]) for k in ("dry", "rain")}
    data["rga_prbs30"] = {k: v.tolist() for k, v in _rgas(syss30).items()}
    tun30 = {k: _tune(s, k) for k, s in syss30.items()}
    data["tunings_prbs30"] = _listed(tun30)
    for kind in ("dry", "rain"):
        own = {m: (e["kp"], e["ki"]) for m, e in tun30[kind].items()}
        rej[f"{kind}/own{ALT_LABEL}"], _ = rejection_runs(own, x7, u_ol, kind, backend)
    data["rejection"] = rej
    data["fig12"] = fig12_measures(rtraces)
    data["_fig2"] = _fig2_traces(ex, models)
    data["figures"] = case1_figures(syss, models, lin["lin"], tunings, traces, rtraces, out)
    return rows + case1_rows(data), data


def case1_rows(d: dict | None) -> list:
    """Every full-run row of Case 1, from the run's data ``d`` (None under --quick: every
    row then says ``not run (--quick)``)."""

    def get(*keys):
        v = d
        for k in keys:
            if v is None:
                return None
            v = v.get(k)
        return v

    rows = [_vaf_row(kind, get("vaf")) for kind in KINDS]
    rows += [_vaf_row(kind, get("vaf_prbs30"), AT_SETPOINTS) for kind in ("dry", "rain")]
    rows += [_rga_row(kind, get("rga", kind)) for kind in KINDS]
    rows += [_rga_row(kind, get("rga_prbs30", kind), AT_SETPOINTS) for kind in ("dry", "rain")]
    rows += _drga_rows(d)
    rows.append(_bandwidth_row(get("open_loop_bandwidth_rad_d")))
    for kind in KINDS:
        rows += _tuning_rows(kind, get("tunings", kind))
    for kind in ("dry", "rain"):
        rows += _tuning_rows(kind, get("tunings_prbs30", kind), AT_SETPOINTS)
    for key, reading in GAINS_READINGS.items():
        rows += _loop_rows(get("loop_measures", key), reading)
    for key, reading in TABLE5_READINGS.items():
        rows += _table5_rows(get("table5", key), reading, TABLE5_NOTES[key])
    for key, reading in GAINS_READINGS.items():
        rows.append(_noise_row(get("noise", key), reading))
    for kind in ("dry", "rain"):
        for suffix, (reading, how) in REJECTION_READINGS.items():
            rows.append(_rejection_row(kind, get("rejection", f"{kind}/{suffix}"), reading, how, get("tunings", kind)))
    rows.append(m4_summary_row(rows, quick=d is None))
    rows += _fig12_rows(get("fig12"))
    return rows


def _fig2_traces(ex: dict, models: dict) -> dict:
    """Fig. 2a-b: DO4 measured and simulated (the u+d model from x = 0) over the held-out
    quarter of the dry and rain excitations, deviations from the trend (mg/l)."""
    from ...identification.subspace import detrend

    out = {}
    for kind in ("dry", "rain"):
        d = ex[kind]
        n = int(len(d["u"]) * 0.75)
        uv = detrend(np.hstack([d["u"], d["d"]])[n:])
        out[kind] = {"t": d["t"][n:], "y": detrend(d["y"][n:])[:, 1], "yhat": models[kind + "+d"].simulate(uv)[:, 1]}
    return out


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


# -- the rows ------------------------------------------------------------------------------
IDENT_NOTE = {
    DEFAULT_READING: "PRBS +-10 % of the open-loop K_La (240/240/84 1/d), clock 7.2 min",
    AT_SETPOINTS: f"PRBS +-{100 * AMP_ALT:g} % of the set-point state's K_La, clock 7.2 min",
}


def _vaf_row(kind: str, vafs: dict | None, reading: str = DEFAULT_READING) -> dict:
    """Sect. 3's 'good models ... VAF at around 85 % and above' on our Table 1 model."""
    keys = [kind] if kind == "constant" else [kind + "+d", kind]
    result = None
    if vafs is not None:
        v = np.asarray(vafs[keys[0]], dtype=float)
        mean = float(v.mean())
        ours = ("u+d" if kind != "constant" else "u") + ": " + ", ".join(f"{x:.2f}" for x in v) + f" (mean {mean:.2f})"
        if kind != "constant":
            ours += "; u only: " + ", ".join(f"{x:.2f}" for x in vafs[kind])
        why = (
            ("days 0-3, PRBS +-10 % of K_La, clock 7.2 min" if kind == "constant" else IDENT_NOTE[reading])
            + "; VAF on the held-out quarter"
            + (
                "; u+d: Q_in, S_NH,in, S_S,in as measured inputs (Eq. 4), the model judged"
                if kind != "constant"
                else ""
            )
            + ("" if mean >= VAF_FLOOR else f"; mean {mean:.1f} % below {VAF_FLOOR:g} %")
        )
        result = (ours, mean >= VAF_FLOOR, why)
    return row(
        f"Table 1 {kind}: a good model, VAF (Eq. 7) on average around 85 % and above (order {ORDERS[kind]}; DO3-5)",
        where="Table 1; Sect. 3 ('On average, good models ... VAF at around 85% and above')",
        source_value="around 85 % and above (Table 1: " + ", ".join(f"{x:g}" for x in TABLE1[kind]) + ")",
        tolerance=margin_text("about") + f"; here the model's mean VAF >= {VAF_FLOOR:g} % (85 % less 20 %)",
        result=result,
        reading=reading,
    )


def _rga_row(kind: str, L, reading: str = DEFAULT_READING) -> dict:
    printed, half = printed_matrix(EQ_RGA_PRINTED[kind])
    result = None
    if L is not None:
        L = np.asarray(L, dtype=float)
        diff = np.abs(L - printed)
        d = float(diff.max())
        ok = bool((diff <= half * (1 + 1e-12)).all())
        why = "" if ok else f"max |diff| {d:.3f} against +-0.0005"
        if kind != "constant":
            why += "; diagonal " + ("all positive" if (np.diag(L) > 0).all() else "not all positive")
            why += f" (Eq. {EQ_NO[kind]:d}: 1.5-3.0)"
        why += "; the DC gain of a 3-day identification is the gain of its fast (hours) modes"
        result = ("diag " + ", ".join(f"{v:.3f}" for v in np.diag(L)) + f"; max |diff| {d:.3f}", ok, why.lstrip("; "))
    return row(
        f"Case 1 {kind}: the steady-state RGA (Eq. 9) of our identified model is Eq. {EQ_NO[kind]}",
        where=f"Eq. {EQ_NO[kind]}",
        source_value="; ".join(EQ_RGA_PRINTED[kind]),
        tolerance="+-0.0005 (printed digits), every entry",
        result=result,
        reading=reading,
    )


DRGA_CLOSE = ABOUT  # 'close to zero' read on the RGA's scale: 20 % of its unit row sum
DRGA_DEEP = margin("significant").value  # 'a deep valley': 10 % of that scale


def _drga_measures(syss, data) -> None:
    from ...analysis.interaction import dynamic_rga

    off = ~np.eye(3, dtype=bool)
    D = dynamic_rga(syss["constant"], np.logspace(-1, 1, 50))
    data["drga_const_offdiag_max"] = float(np.max(np.abs(D.real[:, off])))
    depth = {}
    for kind in ("dry", "rain"):
        Dh = dynamic_rga(syss[kind], np.logspace(1, 3, 80)).real[:, off]
        depth[kind] = float(np.max(np.minimum(Dh[0], Dh[-1]) - Dh.min(axis=0)))
    data["drga_valley_depth"] = depth


def _drga_rows(d: dict | None) -> list:
    worst = None if d is None else d["drga_const_offdiag_max"]
    rows = [
        row(
            "DRGA constant: the real part of the off-diagonal elements very close to zero over 0.1-10 rad/d",
            where="Sect. 3.1.2, Fig. 3",
            source_value="very close to zero",
            tolerance=margin_text("about")
            + f"; 'close to zero' read on the RGA's scale: every off-diagonal |Re lambda| <= {DRGA_CLOSE:g} "
            "(20 % of its unit row sum)",
            result=None
            if worst is None
            else (f"max |Re lambda_ij| {worst:.3f}", worst <= DRGA_CLOSE, "our constant model (order 6)"),
        )
    ]
    for kind in ("dry", "rain"):
        depth = None if d is None else d["drga_valley_depth"][kind]
        rows.append(
            row(
                f"DRGA {kind}: a deep valley in some off-diagonal Re lambda at high frequency",
                where="Sect. 3.1.2, Fig. 3",
                source_value="a deep valley",
                tolerance=margin_text("significant")
                + f"; 'deep' (not in the rule's table) read as 'markedly': an off-diagonal Re lambda dips at least "
                f"{DRGA_DEEP:g} (10 % of the RGA's unit row sum) below both ends of 10-1000 rad/d",
                result=None
                if depth is None
                else (
                    f"deepest interior dip {depth:.3f}",
                    depth >= DRGA_DEEP,
                    f"our {kind} (u+d) model identified at the open-loop point",
                ),
            )
        )
    return rows


def _bandwidth_measure(sys, data) -> None:
    from ...analysis.interaction import singular_values

    sv = singular_values(sys, GRID)[:, 0]
    below = np.nonzero(sv < sv[0] / np.sqrt(2))[0]
    data["open_loop_bandwidth_rad_d"] = float(GRID[below[0]]) if below.size else float("nan")


def _bandwidth_row(wb) -> dict:
    from ...report.claims import within_printed

    result = None
    if wb is not None:
        ok, _ = within_printed(wb / 1440, "0.02")
        result = (
            f"{wb / 1440:.3f} rad/min ({wb:.0f} rad/d)",
            ok,
            "sigma_max G of our constant model falls to 1/sqrt 2 of its value at 0.1 rad/d",
        )
    return row(
        "Case 1 open-loop bandwidth 0.02 rad/min",
        where="Sect. 5.1",
        source_value="0.02 rad/min (28.8 rad/d)",
        tolerance="+-0.005 rad/min (printed digits)",
        result=result,
    )


def _scalars_text(t: dict) -> str:
    return "; ".join(m + " " + ", ".join(f"{k} {v}" for k, v in t[m].items() if k != "w_b") for m in METHODS)


def _tuning_rows(kind: str, tun: dict | None, reading: str = DEFAULT_READING) -> list:
    """Table 3 (the printed scalars are Eq. 34's optimum: not testable without the chapter's
    model) and looplab's own check that our Eq.-34 tuning gives a stable loop."""
    src_result = stable_result = None
    if tun is not None:
        unstable = [m for m, e in tun.items() if not e["stable_on_model"]]
        shrunk = [f"{m} (/{e['start_divided_by']:g})" for m, e in tun.items() if e["start_divided_by"] > 1]
        ours = "; ".join(
            f"{m} "
            + (
                "no stable scalars (cost inf)"
                if m in unstable
                else ", ".join([f"rho {e['rho']:.3g}"] * (m != "M1") + [f"eps {e['eps']:.4g}"])
            )
            for m, e in tun.items()
        )
        seen = []
        m2, m1 = tun["M2"], tun["M1"]
        if m2["stable_on_model"] and m2["rho"] < 1e-6 * TABLE3[kind]["M2"]["rho"]:
            seen.append(
                f"M2's optimum rho {m2['rho']:.1e} removes its proportional term: M2 collapses into M1 "
                f"(eps {m2['eps']:.4g} and {m1['eps']:.4g}, the same cost)"
            )
        if unstable:
            seen.append(
                "no stable scalars for " + ", ".join(unstable) + " (started at Table 3's, divided by 10 up to 1e10)"
            )
        if shrunk:
            seen.append("stable only from Table 3's scalars divided by " + ", ".join(shrunk))
        if kind != "constant":
            seen.append(f"M4 tuned at alpha {tun['M4'].get('alpha', float('nan')):g} (the re-read of Table 3's)")
        src_result = (
            ours,
            None,
            "Eq. 34's optimum belongs to the chapter's identified model, which is not printed; what we see on our "
            f"{kind} model: " + ("; ".join(seen) if seen else "stable optima, none of them Table 3's scalars"),
        )
        stable_result = (
            "stable: " + (", ".join(m for m in METHODS if m not in unstable) or "none"),
            not unstable,
            "; ".join(seen),
        )
    where = "Table 3; Sect. 4.2 (Eqs. 26-34)"
    return [
        row(
            f"Table 3 {kind}: the printed scalars minimise ||P|| (Eq. 34) for each method",
            where=where,
            source_value=_scalars_text(TABLE3_PRINTED[kind]),
            tolerance="+-half a unit of each printed scalar (printed digits)",
            result=src_result,
            reading=reading,
        ),
        row(
            f"Our Eq.-34 tuning on our {kind} model gives a stable loop for every method (M1-M4)",
            where=where,
            origin="looplab",
            source_value="4 designs",
            tolerance=margin_text("stable") + "; here the loop on the identified model (a finite Lyapunov cost)",
            result=stable_result,
            reading=reading,
        ),
    ]


def _order_text(m: dict, key: str) -> str:
    return " < ".join(sorted(m, key=lambda k: m[k][key]))


def _loop_rows(m: dict | None, reading: str) -> list:
    """Fig. 9 and Fig. 11 (Case 1) on our constant model, under ``reading``'s gains."""
    gains = "Table 3's printed gains" if reading == DEFAULT_READING else "our Eq.-34 tuning"
    where9 = "Sect. 5.1, Fig. 9"
    rows = []
    res = None
    if m is not None:
        order = sorted(m, key=lambda k: m[k]["S_low"])
        res = (
            f"order {' < '.join(order)} (" + ", ".join(f"{k} {v['S_low']:.2e}" for k, v in m.items()) + ")",
            order == ["M2", "M4", "M3", "M1"],
            f"sigma_max S at 0.1 rad/d on our constant model, {gains}",
        )
    rows.append(
        row(
            "Fig. 9: |S| at low frequency lowest for M2, followed by M4 and M3; higher for M1 than the others",
            where=where9,
            source_value="M2 < M4 < M3 < M1",
            tolerance="the order of sigma_max S at 0.1 rad/d (no qualitative word)",
            result=res,
            reading=reading,
        )
    )
    res = None
    if m is not None:
        others = [k for k in m if k != "M2"]
        ratio = min(m["M2"]["S_peak"] / m[k]["S_peak"] for k in others)
        res = (
            "||S||_inf "
            + ", ".join(f"{k} {v['S_peak']:.3f}" for k, v in m.items())
            + f"; M2 / largest other {ratio:.2f}",
            ratio >= margin("much").value,
            f"peak of sigma_max S over 0.1-1e4 rad/d (the margin 1/||S||_inf), {gains}",
        )
    rows.append(
        row(
            "Fig. 9: M2's worst-case gain much worse than the others' (so the lowest stability margin)",
            where=where9,
            source_value="M2 much worse",
            tolerance=margin_text("much") + "; here M2's ||S||_inf at least 2 x every other method's",
            result=res,
            reading=reading,
        )
    )
    res = None
    if m is not None:
        tn, bw = _argbest(m, "T_noise"), _argbest(m, "bandwidth")
        res = (
            f"lowest sigma_max T(1000 rad/d) {tn}; lowest bandwidth {bw}; lowest ||K S||_inf {_argbest(m, 'KS_peak')} ("
            + ", ".join(f"{k} T {v['T_noise']:.3f} KS {v['KS_peak']:.0f} wB {v['bandwidth']:.0f}" for k, v in m.items())
            + ")",
            tn == "M1" and bw == "M1",
            f"noise immunity read as sigma_max T past the bandwidth (noise to output); bandwidth rad/d; {gains}",
        )
    rows.append(
        row(
            "Fig. 9: M1 the best noise immunity but the lowest closed-loop bandwidth",
            where=where9,
            source_value="M1, M1",
            tolerance="the order: M1 lowest sigma_max T at 1000 rad/d and lowest bandwidth (sigma_max S reaching 1/sqrt 2)",
            result=res,
            reading=reading,
        )
    )
    levels = None if m is None else {k: v["SG_fig11_db"] for k, v in m.items()}
    rows += fig11_rows(levels, reading, case=1, note=f"our constant model, {gains}")
    return rows


UNIT_OFFSETS_DB = {DEFAULT_READING: 0.0, KLA_PER_H: 20 * np.log10(24.0), KLA_PER_MIN: 20 * np.log10(1440.0)}
UNIT_NAMES = {DEFAULT_READING: "1/d", KLA_PER_H: "1/h", KLA_PER_MIN: "1/min"}


def fig11_rows(levels: dict | None, reading: str, case: int, note: str, units=tuple(UNIT_OFFSETS_DB)) -> list:
    """Fig. 11's order (M2 > M4 > M3 > M1, the methods present) and its printed levels (dB,
    each band's ends +-0.5 dB) under each reading of the K_La unit, from sigma_max (I + G K)^-1 G
    at 1e-2 rad/min (``levels``, dB with G per 1/d; None: not run)."""
    methods = [k for k in ("M2", "M4", "M3", "M1") if case == 1 or k != "M1"]
    bands = ", ".join(f"{k} {FIG11_DB[k][0]}-{FIG11_DB[k][1]}" for k in methods)
    where = "Sect. 5.1, Fig. 11"
    res = None
    if levels is not None:
        order = sorted(levels, key=lambda k: -levels[k])
        res = (
            ", ".join(f"{k} {v:.1f}" for k, v in levels.items()) + f" dB (order {' > '.join(order)})",
            order == methods,
            note,
        )
    rows = [
        row(
            f"Fig. 11 (Case {case}): sigma_max (I+GK)^-1 G at 1e-2 rad/min highest for M2, then "
            + ", ".join(methods[1:]),
            where=where,
            source_value=" > ".join(methods),
            tolerance="the order (no qualitative word)",
            result=res,
            reading=reading,
        )
    ]
    for unit in units:
        res = None
        if levels is not None:
            off = UNIT_OFFSETS_DB[unit]
            inside = all(FIG11_DB[k][0] - 0.5 <= v + off <= FIG11_DB[k][1] + 0.5 for k, v in levels.items())
            res = (
                ", ".join(f"{k} {v + off:.1f}" for k, v in levels.items()) + f" dB (G per {UNIT_NAMES[unit]})",
                inside,
                note,
            )
        rows.append(
            row(
                f"Fig. 11 (Case {case}): the levels of sigma_max (I+GK)^-1 G at 1e-2 rad/min, dB",
                where=where,
                source_value=bands,
                tolerance="+-0.5 dB on each band's ends (printed digits)",
                result=res,
                reading=both(reading, unit),
            )
        )
    return rows


def _noise_row(runs: dict | None, reading: str) -> dict:
    res = None
    if runs is not None:
        ok = {m: v for m, v in runs.items() if v.get("status") == "ok"}
        if len(ok) < len(runs):
            res = ("runs failed: " + ", ".join(m for m in runs if m not in ok), False, "")
        else:
            kla = {m: float(np.sqrt(np.mean(np.square(v["kla_rms"])))) for m, v in ok.items()}
            do = {m: float(np.sqrt(np.mean(np.square(v["do_rms"])))) for m, v in ok.items()}
            best_k, best_d = min(kla, key=lambda m: kla[m]), min(do, key=lambda m: do[m])
            res = (
                f"lowest K_La RMS {best_k}, lowest DO RMS {best_d} (K_La RMS, 1/d: "
                + ", ".join(f"{m} {v:.3g}" for m, v in kla.items())
                + "; DO RMS, mg/l: "
                + ", ".join(f"{m} {v:.3g}" for m, v in do.items())
                + ")",
                best_k == "M1" and best_d == "M1",
                f"0.5 d at the set points, constant influent, white noise sd {DO_SENSOR_SD:g} mg/l on DO3-5 "
                "(BSM1 class-A sensor), the same stream for every design; RMS over DO3-5 / K_La3-5; "
                + ("Table 3's printed gains" if reading == DEFAULT_READING else "our Eq.-34 tuning"),
            )
    return row(
        "M1 the best noise immunity, simulated with noisy DO sensors (lowest K_La and DO noise)",
        where="Sect. 5.1 (Fig. 9's claim, in simulation)",
        origin="looplab",
        source_value="M1",
        tolerance="the order: M1 lowest RMS of K_La3-5 about their means and of DO3-5 about the set points",
        result=res,
        reading=reading,
    )


def _table5_rows(tab: dict | None, reading: str, note: str) -> list:
    """Table 5's rows under ``reading`` (its gains and step; T_s rows twice: 2 % and 5 % bands)."""
    where = "Table 5; Sect. 5"
    fail = None
    ok: dict = {}
    if tab is not None:
        ok = {m: e for m, e in tab.items() if e.get("status") == "ok"}
        if len(ok) < len(METHODS):
            fail = ("runs failed: " + ", ".join(m for m in tab if m not in ok), False, note)

    def res(fn):
        if tab is None:
            return None
        return fail or fn()

    def lowest(key, idx):
        def fn():
            best = [min(ok, key=lambda m, lp=lp: ok[m][lp][key]) for lp in LOOPS]
            printed = [min(TABLE5, key=lambda m, i=i: TABLE5[m][i][idx]) for i in range(3)]
            return (
                ", ".join(best)
                + " ("
                + "; ".join(f"{lp}: " + " ".join(f"{m} {ok[m][lp][key]:.3g}" for m in METHODS) for lp in LOOPS)
                + ")",
                best == printed,
                note,
            )

        return fn

    def printed_lowest(idx):
        return ", ".join(min(TABLE5, key=lambda m, i=i: TABLE5[m][i][idx]) for i in range(3))

    order = "the order (each loop's lowest; no qualitative word)"
    rows = [
        row(
            "Table 5: the lowest SSQ in each loop (DO3, DO4, DO5)",
            where=where,
            source_value=printed_lowest(2),
            tolerance=order,
            result=res(lowest("ssq", 2)),
            reading=reading,
        ),
        row(
            "Table 5: the lowest OS in each loop (DO3, DO4, DO5)",
            where=where,
            source_value=printed_lowest(0),
            tolerance=order,
            result=res(lowest("os", 0)),
            reading=reading,
        ),
    ]

    def slight():
        rel = {lp: (ok["M3"][lp]["os"] - ok["M4"][lp]["os"]) / ok["M4"][lp]["os"] for lp in LOOPS}
        return (
            ", ".join(
                f"{lp} M3 {ok['M3'][lp]['os']:.2f} / M4 {ok['M4'][lp]['os']:.2f} % ({100 * r:+.0f} %)"
                for lp, r in rel.items()
            ),
            all(0 < r < margin("slight").value for r in rel.values()),
            note,
        )

    rows.append(
        row(
            "Sect. 5: M3 has a slightly bigger overshoot than M4",
            where="Sect. 5 (Table 5 itself prints M3 < M4 on DO3 and DO4)",
            source_value="M3 slightly above M4",
            tolerance=margin_text("slight")
            + "; here M3's OS above M4's by more than 0 and less than 10 % in every loop",
            result=res(slight),
            reading=reading,
        )
    )
    for band, key, r in (("2 %", "ts_2pct", reading), ("5 %", "ts_5pct", both(reading, BAND_5))):

        def worst(key=key):
            slow = [max(ok, key=lambda m, lp=lp: ok[m][lp][key]) for lp in LOOPS]
            big = [max(ok, key=lambda m, lp=lp: ok[m][lp]["os"]) for lp in LOOPS]
            return (
                f"slowest {', '.join(slow)}; largest OS {', '.join(big)}",
                slow == ["M1"] * 3 and big == ["M1"] * 3,
                note,
            )

        def table_ts(key=key):
            ts = [ok["M4"][lp][key] for lp in LOOPS]
            return (
                ", ".join(f"{v:.2f}" for v in ts) + " min",
                all(abs(v - float(p)) <= 0.005 for v, p in zip(ts, ("2.85", "2.88", "2.80"), strict=True)),
                note,
            )

        def text_ts(key=key):
            ts = [ok["M4"][lp][key] for lp in LOOPS]
            lo, hi = 10 * (1 - ABOUT), 15 * (1 + ABOUT)
            return (", ".join(f"{v:.1f}" for v in ts) + " min", all(lo <= v <= hi for v in ts), note)

        rows += [
            row(
                f"Table 5: the lowest T_s in each loop (DO3, DO4, DO5), {band} band",
                where=where,
                source_value=printed_lowest(1),
                tolerance=order,
                result=res(lowest(key, 1)),
                reading=r,
            ),
            row(
                f"Sect. 5: M1 the worst, the slowest response and the largest overshoot in every loop ({band} band)",
                where="Sect. 5, Table 5",
                source_value="M1 slowest in 3/3, largest OS in 3/3",
                tolerance="the order (no qualitative word)",
                result=res(worst),
                reading=r,
            ),
            row(
                f"Table 5: M4's T_s 2.85, 2.88, 2.80 min ({band} band)",
                where="Table 5",
                source_value="2.85, 2.88, 2.80 min",
                tolerance="+-0.005 min (printed digits)",
                result=res(table_ts),
                reading=r,
            ),
            row(
                f"Sect. 5: M4 settles in about 10-15 minutes ({band} band)",
                where="Sect. 5 ('the settling time is about 10-15 minutes as shown in Table 5')",
                source_value="about 10-15 min",
                tolerance=margin_text("about") + "; here every loop's T_s in 8-18 min",
                result=res(text_ts),
                reading=r,
            ),
        ]
    return rows


def _rejection_row(kind: str, runs: dict | None, reading: str, how: str, own_tuning: dict | None) -> dict:
    res = None
    if runs is not None:
        ok = {m: v for m, v in runs.items() if v.get("status") == "ok"}
        best = min(ok, key=lambda m: ok[m]["rms_total"]) if ok else None
        why = f"RMS of r - y over DO3-5, days {REJECT[2]:g}-{REJECT[1]:g}, mg/l; {how}"
        if reading == RETUNED and own_tuning is not None and own_tuning["M2"]["rho"] < 1e-6 * TABLE3[kind]["M2"]["rho"]:
            why += f"; M2's tuned rho {own_tuning['M2']['rho']:.1e}: M2 runs as M1"
        res = (
            ", ".join(
                f"{m} {v['rms_total']:.4f}" if v.get("status") == "ok" else f"{m} {v['status']}"
                for m, v in runs.items()
            ),
            best == "M4",
            why,
        )
    return row(
        f"Fig. 6 {kind}: M4 the lowest output error",
        where="Sect. 5, Fig. 6 ('In all cases ... lower output error for M4')",
        source_value="M4",
        tolerance="the order: M4 lowest RMS of r - y over DO3-5 (no qualitative word)",
        result=res,
        reading=reading,
    )


def m4_summary_row(rows: list, quick: bool = False) -> dict:
    """'M4 best for tracking and rejection' from the default reading's rows it rests on:
    Table 5's lowest SSQ in every loop and Fig. 6's lowest error under dry and rain."""
    mine = [r for r in rows if r["reading"] == DEFAULT_READING]
    track = [r for r in mine if r["claim"].startswith("Table 5: the lowest SSQ")]
    rej = [r for r in mine if r["claim"].startswith("Fig. 6 ")]
    res = None
    if not quick:
        res = (
            "tracking (Table 5's lowest SSQ in every loop): "
            + ", ".join(r["verdict"] for r in track)
            + "; rejection (Fig. 6, dry and rain): "
            + ", ".join(r["verdict"] for r in rej),
            bool(track and rej) and all(r["verdict"] == "reproduced" for r in track + rej),
            "Table 3's printed gains on our plant",
        )
    return row(
        "Case 1: M4 the best for set-point tracking and disturbance rejection",
        where="Sect. 5, Table 5, Fig. 6; Sect. 6",
        source_value="M4",
        tolerance="the rows it rests on (default reading): Table 5's lowest SSQ per loop, Fig. 6 dry and rain",
        result=res,
    )


def setpoint_tests(gains: dict, x_ol, u_ol, backend: str) -> tuple[dict, dict]:
    """Table 5's runs (module docstring) for each method's (Kp, Ki)."""
    from . import case1 as C

    y0 = {o: float(x_ol[C.state_index(o)]) for o in C.Y1}
    sched = {o: [(0.0, y0[o]), (T_STEP, r)] for o, r in zip(C.Y1, C.SET_POINTS, strict=True)}
    table, traces = {}, {}
    for meth, (kp, ki) in gains.items():
        try:
            res = C.closed_loop(
                C.gains_on_bsm1(kp, ki, u_ol), x_ol, u_ol, sched, SETPOINT_DAYS, backend=backend, name=meth
            )
        except RuntimeError as exc:
            table[meth] = {"status": str(exc)}
            continue
        entry: dict[str, Any] = {"status": "ok"}
        for loop, o, r in zip(LOOPS, C.Y1, C.SET_POINTS, strict=True):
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

    held = dict(zip(C.Y1, C.SET_POINTS, strict=True))
    table = {}
    for meth, (kp, ki) in gains.items():
        entry: dict = {"status": "ok"}
        for loop, o, r in zip(LOOPS, C.Y1, C.SET_POINTS, strict=True):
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
    from ...engine.system import Sensors
    from . import case1 as C

    sd = [DO_SENSOR_SD if o in C.Y1 else 0.0 for o in C.OUTPUTS]
    out: dict[str, dict[str, Any]] = {}
    for meth, (kp, ki) in gains.items():
        try:
            res = C.closed_loop(
                C.gains_on_bsm1(kp, ki, u_sp),
                x_sp,
                u_sp,
                dict(zip(C.Y1, C.SET_POINTS, strict=True)),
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
            "do_rms": [
                float(np.sqrt(np.mean((res.signals[o] - r) ** 2))) for o, r in zip(C.Y1, C.SET_POINTS, strict=True)
            ],
        }
    return out


def rejection_runs(gains: dict, x7, u_ol, kind: str, backend: str) -> tuple[dict, dict]:
    """The dry/rain runs of Fig. 6: set points from t = 0 (influent day 7), RMS error from
    day 7.5 to 10."""
    from . import case1 as C

    start, end, ev = REJECT
    sched = {o: r for o, r in zip(C.Y1, C.SET_POINTS, strict=True)}
    out: dict[str, dict[str, Any]] = {}
    traces = {}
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
        rms = [float(np.sqrt(np.mean((r - res.signals[o][sel]) ** 2))) for o, r in zip(C.Y1, C.SET_POINTS, strict=True)]
        sat = [float(res.metrics["inputs"][C.INPUTS[j]]["saturated_fraction"]) for j in C.U1_INDEX]
        out[meth] = {"status": "ok", "rms": rms, "rms_total": float(np.sqrt(np.mean(np.square(rms)))), "saturated": sat}
        traces[meth] = {"t": res.time + start, **{o: res.signals[o] for o in C.Y1 + FIG12_EXTRA}}
    return out, traces


#: Fig. 12's traces beside DO3-5: the anoxic tanks' DO, the effluent's (the settler's top
#: layer) and the underflow's (its bottom layer); the settler is non-reactive
FIG12_EXTRA = ("r1.S_O", "r2.S_O", "settler.S_O[1]", "settler.S_O[10]")
FIG12_UNAFFECTED = margin("unaffected").value


def fig12_measures(rtraces: dict) -> dict:
    """Fig. 12: under M4 with Table 3's printed gains of each influent (the default's Fig. 6
    runs), the largest |S_O - S_O,5| / S_O,5 of the effluent and the underflow over days
    7.5-10, sample by sample, and their means there."""
    out = {}
    for kind in ("dry", "rain"):
        tr = rtraces.get(f"{kind}/printed", {}).get("M4")
        if tr is None:
            out[kind] = {"status": "M4's run failed"}
            continue
        sel = tr["t"] >= REJECT[2]
        ref = tr["r5.S_O"][sel]
        e: dict[str, Any] = {"status": "ok", "DO5_mean": float(ref.mean())}
        for name, key in (("effluent", "settler.S_O[1]"), ("underflow", "settler.S_O[10]")):
            x = tr[key][sel]
            e[name] = {"max_rel": float(np.max(np.abs(x - ref) / ref)), "mean": float(x.mean())}
        out[kind] = e
    return out


def _fig12_rows(m: dict | None) -> list:
    rows = []
    for kind in ("dry", "rain"):
        res = None
        if m is not None:
            e = m[kind]
            if e.get("status") != "ok":
                res = (e.get("status", "-"), False, "")
            else:
                worst = max(e["effluent"]["max_rel"], e["underflow"]["max_rel"])
                res = (
                    f"largest |S_O - S_O,5| / S_O,5: effluent {100 * e['effluent']['max_rel']:.2f} %, underflow "
                    f"{100 * e['underflow']['max_rel']:.2f} % (means {e['effluent']['mean']:.3f}, "
                    f"{e['underflow']['mean']:.3f} against DO5 {e['DO5_mean']:.3f} mg/l)",
                    worst <= FIG12_UNAFFECTED,
                    f"M4 with Table 3's printed {kind} gains, days {REJECT[2]:g}-{REJECT[1]:g}, every 30-s sample; "
                    "effluent: the settler's top layer, underflow: its bottom layer",
                )
        rows.append(
            row(
                f"Fig. 12 {kind}: the DO of the effluent and of the underflow the same as the DO of the last tank",
                where="Sect. 5.2, Fig. 12",
                source_value="the same as DO5",
                tolerance=margin_text("unaffected") + "; here every sample within 5 % of S_O,5 at the same time",
                result=res,
            )
        )
    return rows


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
        for i in range(len(C.Y1)):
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
    for a, (kind, s) in zip(ax, syss.items(), strict=True):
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
    for (kind, s), c in zip(syss.items(), ("C0", "C1", "C2"), strict=True):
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
        for a, kind in zip(ax, ("dry", "rain"), strict=True):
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
    from .figures import fig12

    f12 = fig12(rtraces, out)
    if f12:
        names.append(f12)
    return names
