"""Chapter 1, Case 2 (S_NO,2 and S_O,5 by Q_intr and K_La5) beyond the model at ũ2: the
identifications at ũ1 and ũ3 (Eqs. 13, 15) and under the dry influent (Table 2's dry row,
Eq. 16), Table 4's printed gains run on our plant (Table 6, Figs. 5, 7 and 10), and the
chapter's claims about them as rows of the one claims rule (docs/claims.md, :mod:`.readings`).

What the chapter leaves open is chosen here and named (the rows say it again):

* ũ1, ũ3: the open-loop equilibrium at each (Q_intr, K_La5) under the constant influent
  (K_La3,4 = 240 1/d), excited and identified exactly as ũ2 (``case2.excite``: PRBS +-10 %
  of ũ, clock 0.05 d, 8 days, sampled at 0.01 d; order 4; VAF on the held-out quarter).
* the dry model: Case 1's path (``case1.window_state`` then the excitation, the ``u+d``
  model with Q_in, S_NH,in and S_S,in as measured inputs, Eq. 4) on Case 2's inputs, around
  ũ2's commands (the design point, Sect. 3.1.1: "the second operating point will be
  considered for control design"), over days 7-14 of the dry file (700 samples at the
  chapter's 0.01 d; Case 1's days 7-11 hold only 400 at that sampling), from the open-loop
  state at day 7.
* Table 4's gains: the printed matrices times the printed scalars (M2 rho K_c, eps K_i;
  M3 and M4 rho K, eps K), time in days, rows (Q_intr, K_La5) by columns (S_NO,2, S_O,5),
  as Table 3's; the dry column runs Table 6 and Fig. 7, the constant column Figs. 5 and 10.
* Fig. 5 (constant influent, the chapter states neither test): (a) from ũ2's equilibrium
  (where the constant model was identified) the set points step to S_NO,2 1 and S_O,5 2 mg/l
  at t = 0.01 d, 1 day; (b) from the set-point equilibrium, the influent flow steps by +20 %
  at t = 0.01 d (its concentrations held), 1 day. The measure: the RMS over both loops of
  the error relative to each set point, (r - y) / r, after the step.
* Fig. 7 and the Table 6 runs: the dry influent from the set-point equilibrium (the
  default strategy's), 14 days; Fig. 7's measures over days 8-10 (the days it shows): the
  RMS and mean absolute error of each loop, and the relative RMS over both loops.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .readings import (
    DEFAULT_READING,
    FIG11_CASE2,
    RETUNED,
    RETUNED_CONSTANT,
    both,
    margin,
    margin_text,
    printed_matrix,
    row,
)

U1 = (57552.0, 88.0)
U3 = (83007.0, 84.84)
#: the three constant-influent operating points (Q_intr m3/d, K_La5 1/d), Sect. 3.1.1
POINTS = {"u1": U1, "u2": (58104.0, 210.0), "u3": U3}
#: Eqs. 13-16 as printed (rows of the matrix: S_NO,2, S_O,5 by Q_intr, K_La5)
EQ_RGA2_PRINTED = {
    "u1": ("1.031 -0.031", "-0.031 1.031"),
    "u2": ("0.682 0.318", "0.318 0.682"),
    "u3": ("0.948 0.052", "0.052 0.948"),
    "dry": ("1.558 -0.558", "-0.558 1.558"),
}
EQ_NO2 = {"u1": 13, "u2": 14, "u3": 15, "dry": 16}
#: Table 2 as printed (VAF %, order 4): DO5, SNO2
TABLE2 = {"constant": ("92.23", "97.03"), "dry": ("88.42", "85.63")}
DRY_WINDOW = (7.0, 14.0)  # d of the dry file
EXCITE_DAYS = 8.0  # the constant-influent excitations (as ũ2's)
#: Table 4 as printed: the matrices (rows Q_intr, K_La5; columns S_NO,2, S_O,5) and scalars
TABLE4_PRINTED: dict[str, dict[str, Any]] = {  # mixed: matrices' rows, scalars, per-method dicts
    "constant": {
        "K_c": ("181.673 29.368", "1.627 0.511"),
        "K_i": ("3427 -5302", "3.5 36.9"),
        "K3": ("0.002 0.013", "-0.0 0.008"),
        "K4": ("1694.5 -564.1", "11.3 8.7"),
        "alpha": "0.988",
        "M2": {"rho": "63.266", "eps": "170.561"},
        "M3": {"rho": "4800", "eps": "2581800", "w_b": "0.027"},
        "M4": {"rho": "3.798", "eps": "518.408", "alpha": "0.988"},
    },
    "dry": {
        "K_c": ("283.386 -494.794", "0.058 0.635"),
        "K_i": ("5642.8 6996", "2.2 7.5"),
        "K3": ("0.001 -0.03", "0.0 0.025"),
        "K4": ("4483.1 4624.4", "1.7 6.2"),
        "alpha": "0.985",
        "M2": {"rho": "31.038", "eps": "117.231"},
        "M3": {"rho": "4000", "eps": "1326700", "w_b": "0.002"},
        "M4": {"rho": "25", "eps": "3183", "alpha": "0.985"},
    },
}
#: the start of our Eq.-34 tuning on the Case-2 models: Table 4's dry scalars
TABLE4_DRY = {
    "M2": {"rho": 31.038, "eps": 117.231},
    "M3": {"rho": 4000.0, "eps": 1326700.0},
    "M4": {"rho": 25.0, "eps": 3183.0, "alpha": 0.985},
}
METHODS2 = ("M2", "M3", "M4")
LOOPS2 = ("S_NO2", "DO5")
FIG7_DAYS = (8.0, 10.0)
FIG5_STEP_T = 0.01  # d
FIG5_DAYS = 1.0
FIG5_QIN_STEP = 0.2  # Fig. 5b: the influent flow +20 %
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
#: the Table 6 / Fig. 7 runs: data key -> (reading, how the gains were made)
TABLE6_READINGS = {
    "printed": (DEFAULT_READING, "Table 4's printed dry gains"),
    "own": (RETUNED, "our Eq.-34 tuning on our dry (u+d) model, from Table 4's dry scalars"),
    "constant-model": (RETUNED_CONSTANT, "our Eq.-34 tuning on our constant model at u2, from Table 4's dry scalars"),
}
#: the constant-influent loops (Figs. 5 and 10): data key -> (reading, gains)
CONSTANT_READINGS = {
    "printed": (DEFAULT_READING, "Table 4's printed constant gains"),
    "lyapunov": (RETUNED, "our Eq.-34 tuning on our constant model at u2"),
}
ABOUT = margin("about").value


def printed_gains(kind: str) -> dict:
    """Table 4's ``kind`` gains as (Kp, Ki) per method: the printed matrices times the printed
    scalars (the printed K_i is G(0)^-1 itself, as Table 3's: study.printed_checks)."""
    t = TABLE4_PRINTED[kind]
    kc, ki, k3, k4 = (printed_matrix(t[k])[0] for k in ("K_c", "K_i", "K3", "K4"))
    s = {m: {k: float(v) for k, v in t[m].items()} for m in METHODS2}
    return {
        "M2": (s["M2"]["rho"] * kc, s["M2"]["eps"] * ki),
        "M3": (s["M3"]["rho"] * k3, s["M3"]["eps"] * k3),
        "M4": (s["M4"]["rho"] * k4, s["M4"]["eps"] * k4),
    }


def bandwidth(sys) -> float:
    """The frequency (rad/d) where sigma_max G falls to 1/sqrt 2 of its value at 0.1 rad/d
    (1 rad/d where it never does): M3's design frequency w_b on our models."""
    from ...analysis.interaction import singular_values

    w = np.logspace(-1, 3, 200)
    sv = singular_values(sys, w)[:, 0]
    below = sv < sv[0] / np.sqrt(2)
    return float(w[np.argmax(below)]) if below.any() else 1.0


def _model_data(m, sys, v) -> dict:
    from ...analysis.interaction import rga_steady_state
    from ...tuning.mimo_pi import dc_gain

    B = np.asarray(sys.B)
    return {
        "vaf": np.asarray(v).tolist(),
        "rga": rga_steady_state(sys).tolist(),
        "G0": dc_gain(np.asarray(sys.A), B, np.asarray(sys.C)).tolist(),
        "CB": (np.asarray(sys.C) @ B).tolist(),
        "poles_re_im": [[float(p.real), float(p.imag)] for p in np.linalg.eigvals(np.asarray(sys.A))],
    }


def identify_points(x_ol, backend: str = "numba") -> dict:
    """ũ1 and ũ3 identified as ũ2 (module docstring): per point the outputs at its
    equilibrium and the model's VAF, RGA(0), G(0) and C B."""
    from ...plants.bsm1.model import state_index
    from . import case2 as C

    out = {}
    for name in ("u1", "u3"):
        x, u = C.operating_point(x_ol, POINTS[name])
        uu, yy = C.excite(x, u, EXCITE_DAYS, backend=backend)
        m, v = C.identify_case2(uu, yy)
        out[name] = {
            "u": list(POINTS[name]),
            "y_op": [float(x[state_index(o)]) for o in C.Y2],
            **_model_data(m, m.continuous(), v),
        }
    return out


def identify_dry(x_ol, backend: str = "numba") -> tuple[dict, object, dict]:
    """The dry model (module docstring). Returns the data (VAF of ``u`` and ``u+d``, RGA(0),
    G(0), C B of the ``u+d`` model's B_p part and the RGA of the ``u`` model), the ``u+d``
    model's B_p part (python-control) and the validation traces of Fig. 2c."""
    from . import case1 as C1
    from . import case2 as C

    x2, u2 = C.operating_point(x_ol)
    x7 = C1.window_state(x2, u2, "dry", DRY_WINDOW[0], backend=backend)
    ex = C.excite_window(x7, u2, "dry", DRY_WINDOW, backend=backend)
    m_u, v_u = C.identify_case2(ex["u"], ex["y"])
    m_d, v_d = C.identify_case2(ex["u"], ex["y"], d=ex["d"])
    sys = C.plant_part(m_d)
    # mixed values: the two models' data, the window, the bandwidth
    data: dict[str, Any] = {"u+d": _model_data(m_d, sys, v_d), "u": _model_data(m_u, C.plant_part(m_u), v_u)}
    data["window"] = list(DRY_WINDOW)
    data["w_b"] = bandwidth(sys)
    n = int(len(ex["u"]) * 0.75)
    from ...identification.subspace import detrend

    uv = detrend(np.hstack([ex["u"], ex["d"]])[n:])
    traces = {"t": ex["t"][n:], "y": detrend(ex["y"][n:]), "yhat": m_d.simulate(uv)}
    return data, sys, traces


def tune_on(sys, w_b: float) -> dict:
    """M2-M4 Lyapunov-tuned (Eq. 34, Q = 1e6 on the integrators, R = 1e-3 I) on ``sys`` from
    Table 4's dry scalars (divided by 10 until the start is stable: case1_study.stable_start)."""
    from ...tuning.mimo_pi import optimise_scalars
    from .case1_study import stable_start

    out: dict[str, dict[str, Any]] = {}
    for meth in METHODS2:
        start = dict(TABLE4_DRY[meth])
        if meth == "M3":
            start["w_b"] = w_b
        start, shrunk = stable_start(sys, meth, start)
        g, cost = optimise_scalars(sys, meth, start, q=1e6, r=1e-3)
        out[meth] = {
            "kp": g.kp.tolist(),
            "ki": g.ki.tolist(),
            "K": g.K.tolist(),
            "rho": g.rho,
            "eps": g.eps,
            "cost": cost,
            "stable_on_model": bool(np.isfinite(cost)),
            "start_divided_by": 10**shrunk,
            **{k: v for k, v in g.extra.items() if not isinstance(v, np.ndarray)},
        }
    return out


def _errors(t, sig: dict, window) -> dict:
    """Per loop the RMS and mean absolute error of r - y over ``window`` (d), and the RMS
    over both loops of the error relative to each set point."""
    from . import case2 as C

    sel = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    out: dict[str, Any] = {"rms": [], "mae": []}  # per-loop lists, then the overall rel_rms
    rel = []
    for o, _name in zip(C.Y2, LOOPS2):
        r = C.SET_POINTS[o]
        e = r - sig[o][sel]
        out["rms"].append(float(np.sqrt(np.mean(e**2))))
        out["mae"].append(float(np.mean(np.abs(e))))
        rel.append(float(np.mean((e / r) ** 2)))
    out["rel_rms"] = float(np.sqrt(np.mean(rel)))
    return out


TRACE_KEYS = ("r2.S_NO", "r5.S_O", "Q_intr", "KLa5")


def dry_runs(gains: dict, x_cl, kla5: float, q_intr: float, backend: str = "numba") -> tuple[dict, dict]:
    """Table 6's dry runs (case2.dry_run) for each method's (Kp, Ki): the evaluation (days
    7-14) and Fig. 7's errors (days 8-10); and the traces of days 8-10 (every 4th sample)."""
    from . import case2 as C

    out, traces = {}, {}
    for meth, (kp, ki) in gains.items():
        res, ev = C.dry_run(
            C.gains_on_bsm1(np.asarray(kp), np.asarray(ki), None), x_cl, kla5, q_intr, backend=backend, name=meth
        )
        if ev is None:
            out[meth] = {"status": res.status, "t_stop": float(res.metrics.get("t_stop", float("nan")))}
            continue
        out[meth] = {
            "status": "ok",
            "ae": ev["ae"],
            "nh4": ev["effluent_avg"]["S_NH"],
            "no3": ev["effluent_avg"]["S_NO"],
            "q_intr_avg": ev["q_intr_avg"],
            "eq": ev["eq"],
            "fig7": _errors(res.time, res.signals, FIG7_DAYS),
            "saturated": {k: float(res.metrics["inputs"][k]["saturated_fraction"]) for k in ("Q_intr", "KLa5")},
        }
        sel = np.nonzero((res.time >= FIG7_DAYS[0]) & (res.time <= FIG7_DAYS[1]))[0][::4]
        traces[meth] = {"t": res.time[sel], **{k: res.signals[k][sel] for k in TRACE_KEYS}}
    return out, traces


def _constant_with_flow_step(step: float, t_step: float):
    """The constant influent with its flow times ``1 + step`` from ``t_step`` on (the
    concentrations held): rows held ``t_step`` d each, the last to the end."""
    from ...plants.bsm1.influent import influent

    sig, _ = influent("constant")
    row1 = sig[0].copy()
    row1[-1] *= 1.0 + step
    return np.vstack([sig[0], row1]), t_step


def _loop(gains, x0, u_start, schedule: dict, days: float, signal, backend: str, name: str):
    from ...controllers.mimo_pi import mimo_pi
    from ...engine.mimo import simulate_system
    from ...engine.references import steps
    from ...engine.system import Disturbances, Run
    from ...plants.bsm1.model import INPUTS, OUTPUTS, bsm1_system

    i0 = np.zeros(len(INPUTS))
    i0[4], i0[5] = u_start[4], u_start[5]
    ctrl = mimo_pi(gains, 1.0 / 2880.0, OUTPUTS, INPUTS, integral0=i0, name=name)
    sig, dt = signal
    res = simulate_system(
        bsm1_system(x0=x0),
        ctrl,
        steps(OUTPUTS, schedule),
        Run(duration=days, substeps=1, integrator="rosenbrock"),
        dist=Disturbances(signal=sig, signal_dt=dt),
        backend=backend,
    )
    return res


def fig5_runs(gains: dict, x_u2, u2, x_cl, u_cl, backend: str = "numba") -> tuple[dict, dict]:
    """Fig. 5's two tests (module docstring) per method: ``tracking`` and ``rejection``,
    each with its status and errors after the step; and the traces (every 4th sample)."""
    from ...plants.bsm1.influent import influent
    from ...plants.bsm1.model import state_index
    from . import case2 as C

    y0 = {o: float(x_u2[state_index(o)]) for o in C.Y2}
    track = {o: [(0.0, y0[o]), (FIG5_STEP_T, r)] for o, r in C.SET_POINTS.items()}
    # (initial state, initial inputs, set-point schedule, influent (signal, dt)) per test
    tests: dict[str, tuple[Any, Any, dict, tuple]] = {
        "tracking": (x_u2, u2, track, influent("constant")),
        "rejection": (x_cl, u_cl, dict(C.SET_POINTS), _constant_with_flow_step(FIG5_QIN_STEP, FIG5_STEP_T)),
    }
    out: dict[str, dict[str, dict]] = {}
    traces: dict[str, dict[str, dict]] = {}
    for test, (x0, u0, sched, signal) in tests.items():
        out[test], traces[test] = {}, {}
        for meth, (kp, ki) in gains.items():
            res = _loop(
                C.gains_on_bsm1(np.asarray(kp), np.asarray(ki), None), x0, u0, sched, FIG5_DAYS, signal, backend, meth
            )
            if res.status != "ok":
                out[test][meth] = {"status": res.status, "t_stop": float(res.metrics.get("t_stop", float("nan")))}
                continue
            out[test][meth] = {"status": "ok", **_errors(res.time, res.signals, (FIG5_STEP_T, FIG5_DAYS))}
            sel = slice(None, None, 4)
            traces[test][meth] = {"t": res.time[sel], **{k: res.signals[k][sel] for k in TRACE_KEYS}}
    return out, traces


# -- the rows ------------------------------------------------------------------------------
def _rga_entrywise(L, key: str) -> tuple[bool, str]:
    printed, half = printed_matrix(EQ_RGA2_PRINTED[key])
    L = np.asarray(L, dtype=float)
    diff = np.abs(L - printed)
    ok = bool((diff <= half * (1 + 1e-12)).all())
    return ok, f"max |diff| {float(diff.max()):.4f} against +-0.0005"


def rga_rows(points: dict | None, dry: dict | None) -> list:
    """Eqs. 13, 15 (our ũ1, ũ3 models) and 16 (our dry model) by the printed digits, and
    what the text says of each: ũ1 off-diagonal negative with the diagonal close to one,
    ũ3 the diagonal close to one (low interaction), dry the anti-diagonal negative."""
    rows = []
    about = margin_text("about")
    for key in ("u1", "u3"):
        d = None if points is None else points[key]
        res = None
        if d is not None:
            L = np.asarray(d["rga"])
            ok, why = _rga_entrywise(L, key)
            res = (
                "; ".join(" ".join(f"{v:.3f}" for v in r) for r in L),
                ok,
                why + f"; our model at {key} (Q_intr {d['u'][0]:g} m3/d, K_La5 {d['u'][1]:g} 1/d; S_NO,2 "
                f"{d['y_op'][0]:.2f}, S_O,5 {d['y_op'][1]:.2f} mg/l there), identified as at u2",
            )
        rows.append(
            row(
                f"Case 2 at {key}: the steady-state RGA (Eq. 9) of our identified model is Eq. {EQ_NO2[key]}",
                where=f"Sect. 3.1.1, Eq. {EQ_NO2[key]}",
                source_value="; ".join(EQ_RGA2_PRINTED[key]),
                tolerance="+-0.0005 (printed digits), every entry",
                result=res,
            )
        )
    res = None
    if points is not None:
        L = np.asarray(points["u1"]["rga"])
        diag_ok = all(abs(L[i, i] - 1.0) <= ABOUT for i in range(2))
        off_neg = L[0, 1] < 0 and L[1, 0] < 0
        res = (
            f"diag {L[0, 0]:.3f}, {L[1, 1]:.3f}; off-diagonal {L[0, 1]:.3f}, {L[1, 0]:.3f}",
            diag_ok and off_neg,
            "our model at u1" + ("" if off_neg else "; an off-diagonal element is not negative"),
        )
    rows.append(
        row(
            "Case 2 at u1: the off-diagonal RGA elements negative and the diagonal close to one (a diagonal controller)",
            where="Sect. 3.1.1 (on Eq. 13)",
            source_value="off-diagonal < 0, diagonal close to 1",
            tolerance=about + "; here each diagonal element within 0.2 of 1, and the off-diagonal below 0 (the sign)",
            result=res,
        )
    )
    res = None
    if points is not None:
        L = np.asarray(points["u3"]["rga"])
        res = (
            f"diag {L[0, 0]:.3f}, {L[1, 1]:.3f}",
            all(abs(L[i, i] - 1.0) <= ABOUT for i in range(2)),
            "our model at u3",
        )
    rows.append(
        row(
            "Case 2 at u3: the diagonal RGA elements close to one (low interaction)",
            where="Sect. 3.1.1 (on Eq. 15)",
            source_value="diagonal close to 1",
            tolerance=about + "; here each diagonal element within 0.2 of 1",
            result=res,
        )
    )
    d = None if dry is None else dry["u+d"]
    res = None
    if d is not None:
        assert dry is not None  # d is dry's u+d model
        L = np.asarray(d["rga"])
        ok, why = _rga_entrywise(L, "dry")
        res = (
            "; ".join(" ".join(f"{v:.3f}" for v in r) for r in L),
            ok,
            why
            + "; our dry (u+d) model's B_p part (u only: diag "
            + ", ".join(f"{v:.3f}" for v in np.diag(dry["u"]["rga"]))
            + ")",
        )
    rows.append(
        row(
            "Case 2 dry: the steady-state RGA (Eq. 9) of our identified dry model is Eq. 16",
            where="Sect. 3.1.1, Eq. 16",
            source_value="; ".join(EQ_RGA2_PRINTED["dry"]),
            tolerance="+-0.0005 (printed digits), every entry",
            result=res,
        )
    )
    res = None
    if d is not None:
        L = np.asarray(d["rga"])
        res = (f"off-diagonal {L[0, 1]:.3f}, {L[1, 0]:.3f}", bool(L[0, 1] < 0 and L[1, 0] < 0), "our dry (u+d) model")
    rows.append(
        row(
            "Case 2 dry: the anti-diagonal RGA elements negative, as for the constant flow",
            where="Sect. 3.1.1 (on Eq. 16)",
            source_value="anti-diagonal < 0",
            tolerance="the sign (no qualitative word)",
            result=res,
        )
    )
    return rows


def vaf_row(dry: dict | None) -> dict:
    """Table 2's dry row: Sect. 3's 'good models ... VAF at around 85 % and above' on our dry model."""
    from .case1_study import VAF_FLOOR

    res = None
    if dry is not None:
        v = np.asarray(dry["u+d"]["vaf"])
        vu = np.asarray(dry["u"]["vaf"])
        mean = float(v.mean())
        res = (
            f"u+d: S_NO2 {v[0]:.2f}, DO5 {v[1]:.2f} (mean {mean:.2f}); u only: {vu[0]:.2f}, {vu[1]:.2f}",
            mean >= VAF_FLOOR,
            f"days {DRY_WINDOW[0]:g}-{DRY_WINDOW[1]:g} of the dry file around u2's commands, PRBS +-10 %, clock "
            "0.05 d; VAF on the held-out quarter; u+d: Q_in, S_NH,in, S_S,in as measured inputs (Eq. 4), the model "
            "judged (Case 1's path)",
        )
    return row(
        "Table 2 dry: a good Case-2 model, VAF (Eq. 7) on average around 85 % and above (order 4)",
        where="Table 2; Sect. 3",
        source_value=f"around 85 % and above (Table 2: DO5 {TABLE2['dry'][0]}, SNO2 {TABLE2['dry'][1]})",
        tolerance=margin_text("about") + f"; here the model's mean VAF >= {VAF_FLOOR:g} % (85 % less 20 %)",
        result=res,
    )


def _row_rel(ours, printed) -> float:
    """The largest relative difference of a row (one input's gains: homogeneous units)."""
    ours, printed = np.asarray(ours, float), np.asarray(printed, float)
    return float(max(np.linalg.norm(o - p) / np.linalg.norm(p) for o, p in zip(ours, printed)))


def table4_rows(models: dict | None, tunings: dict | None) -> list:
    """Table 4 against our models: the printed K_i (= G(0)^-1) and K_c (= (C B)^-1) against
    ours (looplab's comparison; the chapter's models are not printed), and the printed
    scalars as Eq. 34's optimum (not testable; ours beside)."""
    rows = []
    names = {"constant": "constant model at u2", "dry": "dry (u+d) model"}
    about = margin_text("about") + "; here each row's (input's) ||ours - printed|| / ||printed|| <= 0.2"
    for kind in ("constant", "dry"):
        t = TABLE4_PRINTED[kind]
        m = None if models is None else models.get(kind)
        for mat, what, fn in (
            ("K_i", "G(0)^-1", lambda d: np.linalg.inv(np.asarray(d["G0"]))),
            ("K_c", "(C B)^-1", lambda d: np.linalg.inv(np.asarray(d["CB"]))),
        ):
            # (our value, within the margin or None where not testable, why): readings.row's result
            res: tuple[str, bool | None, str] | None = None
            if m is not None:
                ours = fn(m)
                e = _row_rel(ours, printed_matrix(t[mat])[0])
                res = (
                    "; ".join(" ".join(f"{v:.4g}" for v in r) for r in ours) + f" (worst row {100 * e:.0f} % off)",
                    e <= ABOUT,
                    f"our {names[kind]}; rows Q_intr (m3/d), K_La5 (1/d) per mg/l of S_NO,2, S_O,5"
                    + ("" if mat == "K_i" else ", per day"),
                )
            rows.append(
                row(
                    f"Table 4 {kind}: the printed {mat} (= {what}) is about our {names[kind]}'s {what}",
                    where=f"Table 4 ({kind}); Eqs. 18-20",
                    origin="looplab",
                    source_value=f"{mat}: " + "; ".join(t[mat]),
                    tolerance=about,
                    result=res,
                )
            )
        tun = None if tunings is None else tunings.get(kind)
        res = None
        if tun is not None:
            res = (
                "; ".join(
                    f"{k} rho {e['rho']:.4g}, eps {e['eps']:.4g}" + ("" if e["stable_on_model"] else " (unstable)")
                    for k, e in tun.items()
                ),
                None,
                "Eq. 34's optimum belongs to the chapter's identified model, which is not printed; ours: the optimum "
                f"on our {names[kind]} from Table 4's dry scalars",
            )
        rows.append(
            row(
                f"Table 4 {kind}: the printed scalars minimise ||P|| (Eq. 34) for each method",
                where="Table 4; Sect. 4.2 (Eqs. 26-34)",
                source_value="; ".join(
                    m + " " + ", ".join(f"{k} {v}" for k, v in t[m].items() if k != "w_b") for m in METHODS2
                ),
                tolerance="+-half a unit of each printed scalar (printed digits)",
                result=res,
            )
        )
    return rows


def printed_stable_rows(t6_printed: dict | None, fig5_printed: dict | None) -> list:
    """looplab's: Table 4's printed gains keep our plant within its bounds (every run ok)."""
    rows = []
    for kind, runs, what in (
        ("dry", t6_printed, "Table 6's 14-day dry runs"),
        (
            "constant",
            None if fig5_printed is None else {f"{t} {m}": e for t, v in fig5_printed.items() for m, e in v.items()},
            "Fig. 5's runs",
        ),
    ):
        res = None
        if runs is not None:
            bad = [k for k, e in runs.items() if e.get("status") != "ok"]
            res = ("every run ok" if not bad else "failed: " + ", ".join(bad), not bad, what + " on our plant")
        rows.append(
            row(
                f"Table 4's printed {kind} gains run on our plant without diverging (M2-M4)",
                where="Table 4",
                origin="looplab",
                source_value="M2, M3, M4",
                tolerance=margin_text("stable"),
                result=res,
            )
        )
    return rows


def _pct(e: dict, base) -> list:
    return [100 * (e["ae"] / base[0] - 1), 100 * (e["nh4"] / base[1] - 1), 100 * (e["no3"] / base[2] - 1)]


def table6_rows(t6: dict | None, bench: dict | None, reading: str, how: str) -> list:
    """Table 6 and its text under one reading's gains (``t6``: method -> run entry)."""
    from ...report.claims import within_printed

    have = t6 is not None and bench is not None
    done = [] if t6 is None else [k for k in METHODS2 if t6.get(k, {}).get("status") == "ok"]
    base = None
    if bench is not None:
        b = bench["evaluation"]
        base = (b["ae"], b["effluent_avg"]["S_NH"], b["effluent_avg"]["S_NO"])
    rows = []
    for meth in METHODS2:
        res = res_abs = None
        if have:
            assert t6 is not None and base is not None  # have: both runs are there
            e = t6[meth]
            if meth not in done:
                res = res_abs = (f"run {e['status']}", False, f"the dry run failed; {how}")
            else:
                pct = _pct(e, base)
                e["pct"] = pct
                oks = [within_printed(p, s)[0] for p, s in zip(pct, TABLE6_PCT_PRINTED[meth])]
                res = (
                    ", ".join(f"{p:+.2f}" for p in pct),
                    all(oks),
                    f"AE {e['ae']:.0f} kWh/d, NH4 {e['nh4']:.3f}, NO3 {e['no3']:.3f} mg/l against our benchmark run "
                    f"from the same start (the constant-influent equilibrium); {how}",
                )
                vals = (e["ae"], e["nh4"], e["no3"])
                oks = [within_printed(v, s)[0] for v, s in zip(vals, TABLE6_PRINTED[meth])]
                res_abs = (
                    f"{vals[0]:.2f}, {vals[1]:.3f}, {vals[2]:.3f}",
                    all(oks),
                    f"{how}; from the constant-influent equilibrium, days 7-14 of the dry file",
                )
        rows.append(
            row(
                f"Table 6 {meth}: AE, NH4, NO3 against the benchmark, %",
                where="Table 6",
                source_value=", ".join(TABLE6_PCT_PRINTED[meth]),
                tolerance="+-0.05 (printed digits), each",
                result=res,
                reading=reading,
            )
        )
        rows.append(
            row(
                f"Table 6 {meth}: AE (kWh/d), average NH4-N and NO3-N (mg/l)",
                where="Table 6",
                source_value=", ".join(TABLE6_PRINTED[meth]),
                tolerance="+-half a unit of each printed value's last digit (printed digits), each",
                result=res_abs,
                reading=reading,
            )
        )
    res = None
    if have:
        assert t6 is not None and base is not None  # have: both runs are there
        res = (
            ", ".join(f"{k} {t6[k]['ae']:.0f}" for k in done) + f" against {base[0]:.0f} kWh/d",
            len(done) == 3 and all(t6[k]["ae"] < base[0] for k in done),
            how,
        )
    rows.append(
        row(
            "Sect. 5.2: a lower aeration energy with MPID (M2, M3, M4 each below the benchmark)",
            where="Sect. 5.2, Table 6",
            source_value="M2, M3, M4 < benchmark",
            tolerance="the direction (no qualitative word)",
            result=res,
            reading=reading,
        )
    )
    res = None
    if have:
        assert t6 is not None and base is not None  # have: both runs are there
        e = t6["M4"]
        res = (
            "M4 NH4 "
            + (f"{e['nh4']:.3f}, NO3 {e['no3']:.3f}" if "M4" in done else e.get("status", "-"))
            + f" against {base[1]:.3f}, {base[2]:.3f} mg/l",
            "M4" in done and e["nh4"] < base[1] and e["no3"] < base[2],
            how,
        )
    rows.append(
        row(
            "Sect. 5.2: better nitrogen removal with M4, both NH4 and NO3 below the benchmark's",
            where="Sect. 5.2, Table 6",
            source_value="M4 NH4, NO3 < benchmark",
            tolerance="the direction (no qualitative word)",
            result=res,
            reading=reading,
        )
    )
    res = None
    if t6 is not None:
        best = min(done, key=lambda k: t6[k]["ae"]) if done else None
        res = (str(best), best == "M4", ", ".join(f"{k} {t6[k]['ae']:.1f}" for k in done) + f" kWh/d; {how}")
    rows.append(
        row(
            "Table 6: M4 the lowest AE of the MPID designs",
            where="Table 6",
            source_value="M4",
            tolerance="the order (no qualitative word)",
            result=res,
            reading=reading,
        )
    )
    res = None
    if have:
        assert t6 is not None and bench is not None  # have: both runs are there
        qb = bench["evaluation"]["q_intr_avg"]
        if "M3" in done:
            q3 = t6["M3"]["q_intr_avg"]
            res = (
                f"mean Q_intr {q3:.0f} against the benchmark's {qb:.0f} m3/d (ratio {qb / q3:.2f})",
                qb / q3 >= margin("much").value,
                how,
            )
        else:
            res = ("M3's run failed", False, how)
    rows.append(
        row(
            "Sect. 5: M3 'has no control on S_NO2', evident from the low value of Q_intr",
            where="Sect. 5 (Fig. 7)",
            source_value="low Q_intr",
            tolerance=margin_text("much") + "; here the benchmark's mean Q_intr at least 2 x M3's",
            result=res,
            reading=reading,
        )
    )
    rows += fig7_rows(t6, reading, how)
    return rows


def fig7_rows(t6: dict | None, reading: str, how: str) -> list:
    """Fig. 7 (days 8-10 of the Table 6 runs): M4 the best, M2 better than M3 but not as good
    as M4, M3's good DO5 tracking and its failure on S_NO,2."""
    done = [] if t6 is None else [k for k in METHODS2 if t6.get(k, {}).get("status") == "ok"]
    f = {k: t6[k]["fig7"] for k in done} if t6 is not None else {}
    where = "Sect. 5, Fig. 7 (days 8-10 of the dry influent)"
    note = f"{how}; relative RMS: over both loops, (r - y) / r, days {FIG7_DAYS[0]:g}-{FIG7_DAYS[1]:g}"
    failed = (
        None
        if t6 is None or len(done) == 3
        else ("runs failed: " + ", ".join(k for k in METHODS2 if k not in done), False, how)
    )

    def res(fn):
        return None if t6 is None else (failed or fn())

    def listing(key="rel_rms"):
        return ", ".join(f"{k} {f[k][key]:.3f}" for k in done)

    rows = [
        row(
            "Fig. 7: M4 the best disturbance rejection under the dry influent (Case 2)",
            where=where + "; 'M4 has the best performance'",
            source_value="M4",
            tolerance="the order: M4 the lowest relative RMS error over both loops (no qualitative word)",
            result=res(lambda: (listing(), min(done, key=lambda k: f[k]["rel_rms"]) == "M4", note)),
            reading=reading,
        ),
        row(
            "Fig. 7: M2 performs better than M3, but not as good as M4",
            where=where,
            source_value="M4 < M2 < M3",
            tolerance="the order of the relative RMS error over both loops (no qualitative word)",
            result=res(lambda: (listing(), f["M4"]["rel_rms"] < f["M2"]["rel_rms"] < f["M3"]["rel_rms"], note)),
            reading=reading,
        ),
    ]
    gt = margin("good_tracking").value
    rows.append(
        row(
            "Fig. 7: M3 shows good tracking of DO5 (and compensates its disturbances)",
            where=where,
            source_value="M3 tracks DO5 well",
            tolerance=margin_text("good_tracking") + f"; here M3's mean |r - y| of DO5 at most {100 * gt:g} % of its "
            "set point (2 mg/l; the regulation has no step)",
            result=res(
                lambda: (
                    f"MAE {f['M3']['mae'][1]:.4f} mg/l ({100 * f['M3']['mae'][1] / 2.0:.2f} % of 2 mg/l)",
                    f["M3"]["mae"][1] <= gt * 2.0,
                    how,
                )
            ),
            reading=reading,
        )
    )
    vl = margin("very_low_quality").value
    rows.append(
        row(
            "Fig. 7: M3 has no control on S_NO2 (against M4's)",
            where=where,
            source_value="M3 fails on S_NO2",
            tolerance=margin_text("very_low_quality") + f"; here M3's RMS error of S_NO2 at least {vl:g} x M4's",
            result=res(
                lambda: (
                    f"RMS S_NO2 M3 {f['M3']['rms'][0]:.3f}, M4 {f['M4']['rms'][0]:.3f} mg/l (ratio "
                    f"{f['M3']['rms'][0] / f['M4']['rms'][0]:.1f})",
                    f["M3"]["rms"][0] >= vl * f["M4"]["rms"][0],
                    how,
                )
            ),
            reading=reading,
        )
    )
    return rows


WORDS5 = {"tracking": "set-point tracking", "rejection": "disturbance rejection"}


def fig5_rows(f5: dict | None, reading: str, how: str) -> list:
    """Fig. 5: M4 better than the others for set-point tracking and for disturbance rejection."""
    rows = []
    for test, (label, what) in {
        "tracking": ("a", "set-point tracking: from u2's equilibrium the set points step to 1 and 2 mg/l at 0.01 d"),
        "rejection": ("b", "disturbance rejection: at the set points, the influent flow +20 % at 0.01 d"),
    }.items():
        res = None
        if f5 is not None:
            runs = f5[test]
            done = [k for k in METHODS2 if runs.get(k, {}).get("status") == "ok"]
            if len(done) < 3:
                res = ("runs failed: " + ", ".join(k for k in METHODS2 if k not in done), False, how)
            else:
                best = min(done, key=lambda k: runs[k]["rel_rms"])
                res = (
                    ", ".join(f"{k} {runs[k]['rel_rms']:.4f}" for k in done) + f" (lowest {best})",
                    best == "M4",
                    f"{how}; {what}, constant influent, 1 d; relative RMS over both loops, (r - y) / r",
                )
        rows.append(
            row(
                f"Fig. 5{label} (Case 2): M4 better than the others for {WORDS5[test]}",
                where="Sect. 5, Fig. 5 ('M4 gives a better performance compared to the others')",
                source_value="M4",
                tolerance="the order: M4 the lowest relative RMS error over both loops (no qualitative word)",
                result=res,
                reading=reading,
            )
        )
    return rows


def case2_more_rows(c2: dict | None, bench: dict | None) -> list:
    """Every new Case-2 row from the run's data ``c2`` (None: not run)."""

    def get(*keys):
        v = c2
        for k in keys:
            if v is None:
                return None
            v = v.get(k)
        return v

    rows = [vaf_row(get("dry_model"))]
    rows += rga_rows(get("points"), get("dry_model"))
    models = None
    if c2 is not None:
        models = {"constant": {"G0": c2["G0"], "CB": c2["CB"]}}
        if get("dry_model", "u+d") is not None:
            models["dry"] = c2["dry_model"]["u+d"]
    rows += table4_rows(models, get("table4_tunings"))
    rows += printed_stable_rows(get("table6_runs", "printed"), get("fig5", "printed"))
    for key, (reading, how) in TABLE6_READINGS.items():
        rows += table6_rows(get("table6_runs", key), bench, reading, how)
    for key, (reading, how) in CONSTANT_READINGS.items():
        rows += fig5_rows(get("fig5", key), reading, how)
    return rows


def fig10_reading(key: str) -> str:
    return CONSTANT_READINGS[key][0]


def fig11_reading(key: str) -> str:
    return both(CONSTANT_READINGS[key][0], FIG11_CASE2)


__all__ = [
    "CONSTANT_READINGS",
    "EQ_RGA2_PRINTED",
    "POINTS",
    "TABLE4_PRINTED",
    "TABLE6_READINGS",
    "case2_more_rows",
    "dry_runs",
    "fig5_runs",
    "identify_dry",
    "identify_points",
    "printed_gains",
    "tune_on",
]
