"""Chapter 9 reproduced: both examples on the general engine (the sampled adaptive PID
kernel, its gains recorded by the engine as named traces) and in continuous time (``solve_ivp``), every OCR reading checked
against the assumptions, and what the chapter does not show: fixed-gain PI/PID, plant
perturbations, measurement noise, Remark 1 measured.

Every number of the report comes from :func:`reproduce`'s result dict.
"""

from __future__ import annotations

import itertools
import time
from typing import Any

import numpy as np

from ...analysis.tracking_assumptions import check_assumptions, ideal_trajectories
from ...controllers.adaptive_pid import adaptive_pid, gain_matrices
from ...engine.mimo import simulate_system
from ...engine.system import Run, Sensors
from ...plants.ch09 import chapter_params, reference_of, system_of
from ...plants.ch09.model import A_ROW7, B_SIGN, C_EX2, C_ROW1, D_I, Example, missile, unstable
from ...report.claims import (
    NOT_REPRODUCED,
    NOT_RUN_QUICK,
    NOT_TESTABLE,
    REPRODUCED,
    claim_row,
    margin,
    margin_text,
    readings_summary,
    score,
    verdict,
)
from .continuous import simulate_continuous

#: controller period per example, s, and RK4 steps per period. The missile's sampled
#: derivative loop has the gain CAB K_D1 Ts per period (CAB = 2073 I, K_D1 ~ 1): at 1 ms it
#: is ~2 and the loop sits at the edge (the default reading converges, the other readings
#: and a 10 % perturbed plant diverge within a second: measured, see docs/ch09.md); at 0.1 ms
#: it is ~0.2. Example 2 (CB = I, CAB ~ 4) tracks its continuous loop at 1 ms.
TS = {"missile": 1e-4, "unstable": 1e-3}
SUBSTEPS = {"missile": 1, "unstable": 2}
#: the run length that judges "asymptotic tracking" (the chapter gives no duration)
T_FULL = 100.0
#: the OCR readings of the default reading (the model's defaults, ``looplab.plants.ch09.model``)
MISSILE_DEFAULT = {"a_row7": "symmetric", "b": "printed", "c_row1": "append", "d_i": "leading"}
UNSTABLE_DEFAULT = {"c": "identity"}
#: the reading the headline score counts, named before anything runs (docs/claims.md, 4)
DEFAULT_READING = "ocr-default"
DEFAULT_READING_WHY = (
    "every OCR defect of Section 5 read as the model's defaults: the missile's A row 7 symmetric (the mirror of "
    "row 8), B as printed (-1 at (7,1), (8,2)), C row 1 with a trailing 0 (the mirror of row 2), d_i with a "
    "leading 0 (on the actuator states); Example 2's C = [I 0]. They are the readings the matrices' structure "
    "supports (CB = 0 and CAB = 2073 I > 0 for the Case A gains the chapter uses; CB = I for Case B), chosen "
    "before any run. Remark 1's overshoot is read as the input's peak over the first second, across every h swept."
)
#: the tuned multi-loop PI's start and input range (about the adaptive loop's max |u|)
TUNED_PI: dict[str, dict[str, Any]] = {
    "missile": {"start": (0.5, 0.5, 0.5, 0.5), "u_limit": 3.0},
    "unstable": {"start": (10.0,) * 4, "u_limit": 20.0},
}
SOURCE = "Tamura & Ohmori, 'Adaptive PID Control for Asymptotic Tracking Problem of MIMO Systems', ch. 9 of PID Control, Implementation and Tuning (InTech 2011)"


def _assumptions(ex: Example) -> dict:
    chk = check_assumptions(ex.A, ex.B, ex.C, ex.A_M, ex.B_M, ex.C_M)
    out = {
        "ok": chk.as_dict(),
        "case": chk.case,
        "failures": chk.failures(),
        "zeros": [[float(z.real), float(z.imag)] for z in chk.zeros],
        "CB": np.round(ex.C @ ex.B, 6).tolist(),
        "CAB": np.round(ex.C @ ex.A @ ex.B, 6).tolist(),
        "open_loop_poles": [[float(p.real), float(p.imag)] for p in np.linalg.eigvals(ex.A)],
        "min_abs_product_minus_1": chk.checks["1"].values.get("min_abs_product_minus_1"),
    }
    if chk.checks["1"].ok and chk.checks["2"].ok:
        it = ideal_trajectories(ex.A, ex.B, ex.C, ex.A_M, ex.B_M, ex.C_M)
        xm = ex.x_M0
        xs = it.x_star(xm, ex.u_M, ex.d_i, ex.d_o)
        us = it.u_star(xm, ex.u_M, ex.d_i, ex.d_o)
        r7 = it.T11 @ (ex.A_M @ xm + ex.B_M @ ex.u_M) - (ex.A @ xs + ex.B @ us + ex.d_i)
        r8 = ex.C @ xs + ex.d_o - ex.C_M @ xm
        out["x_star_0"] = xs.tolist()
        out["u_star_0"] = us.tolist()
        out["eq7_residual"] = float(np.abs(r7).max())
        out["eq8_residual"] = float(np.abs(r8).max())
        out["S1"] = it.S1.tolist()
        out["S2"] = it.S2.tolist()
        out["d_tilde"] = it.d_tilde(ex.C_M, ex.B_M, ex.u_M, ex.d_i, ex.d_o).tolist()
    return out


def _windows(t, e, width: float) -> list:
    """max |e_y| per channel in consecutive windows of ``width`` s (the decay)."""
    out = []
    t0 = 0.0
    while t0 < t[-1] - 1e-9:
        sel = (t >= t0) & (t < t0 + width)
        if sel.any():
            out.append([t0, *np.abs(e[:, sel]).max(axis=1).tolist()])
        t0 += width
    return out


def engine_run(
    ex: Example, duration: float, backend: str, A=None, sensors=Sensors(), seed=0, Ts=None, **changes
) -> dict:
    """The sampled loop of ``ex`` on the general engine; traces decimated for figures."""
    ts = TS[ex.name] if Ts is None else Ts
    plant = system_of(ex, ex.name, A=A)
    ref = reference_of(ex, plant.outputs, ts)
    ctrl = adaptive_pid(chapter_params(ex, **changes), ex.B.shape[1], ts)
    t0 = time.perf_counter()
    run = Run(duration=duration, substeps=SUBSTEPS[ex.name])
    r = simulate_system(plant, ctrl, ref, run, sensors, seed=seed, backend=backend)
    wall = time.perf_counter() - t0
    y = r.outputs
    ym = np.vstack([r[f"{n}_ref"] for n in plant.outputs])
    e = ym - y
    last = r.time >= 0.9 * duration  # the last tenth of the requested run (empty if it stopped before)
    res = {
        "status": r.status,
        "Ts": ts,
        "t_stop": r.metrics["t_stop"],
        "wall_s": wall,
        "duration": duration,
        "abs_e_y_final": np.abs(e[:, -1]).tolist(),
        "max_abs_u": float(np.abs(r.inputs).max()),
        "max_abs_u_first_1s": float(np.abs(r.inputs[:, r.time < 1.0]).max()),
        "rms_e_y_last_10s": np.sqrt(np.mean(e[:, r.time >= r.time[-1] - 10.0] ** 2, axis=1)).tolist(),
        "windows": _windows(r.time, e, max(duration / 10, ts)),
        # the reference's range per channel (the zero_error margin's scale) and the error's last tenth
        "y_M_range": (ym.max(axis=1) - ym.min(axis=1)).tolist(),
        "max_abs_e_y_last_tenth": np.abs(e[:, last]).max(axis=1).tolist() if last.any() else None,
    }
    # the input's overshoot over the ideal input u* (Eq. 10) in the first second (Remark 1)
    first = r.time < 1.0
    ideal = _u_star(ex, r.time[first])
    if ideal is not None:
        res["max_abs_u_minus_u_star_first_1s"] = float(np.abs(r.inputs[:, first] - ideal).max())
    # the engine's traces of the gains: after each period's step (row k: the gains of period k + 1)
    g = gain_matrices(r, ex.B.shape[1])
    res["max_abs_gain"] = {k: float(np.abs(v).max()) for k, v in g.items()}  # up to the stop if it diverged
    res["gains_finite"] = bool(all(np.isfinite(v).all() for v in g.values()))
    if r.status == "ok":
        res["gains_final"] = {k: v[-1].tolist() for k, v in g.items()}
        n = len(r.time)
        # the gains' movement over the last and the first tenth: do they settle?
        tenth = max(n // 10, 1)
        # the initial gains: the leading entries of the state (the rest is not traced)
        k0 = gain_matrices(dict(zip(ctrl.traced, ctrl.state0, strict=False)), ex.B.shape[1])
        res["gain_change_first_tenth"] = float(max(np.abs(v[tenth - 1] - k0[k]).max() for k, v in g.items()))
        res["gain_change_last_tenth"] = float(max(np.abs(v[-1] - v[-tenth]).max() for v in g.values()))
        dec = max(n // 2000, 1)
        res["trace"] = {
            "t": r.time[::dec],
            "y": y[:, ::dec],
            "y_M": ym[:, ::dec],
            "u": r.inputs[:, ::dec],
            "gains": {k: v[::dec] for k, v in g.items()},
        }
    return res


def _x_M(ex: Example, t: np.ndarray) -> np.ndarray:
    """The reference model's state at the uniform times ``t`` (exact: the augmented expm)."""
    from scipy.linalg import expm

    nm = ex.A_M.shape[0]
    big = np.zeros((nm + 1, nm + 1))
    big[:nm, :nm] = ex.A_M
    if ex.u_M.size:
        big[:nm, nm] = ex.B_M @ ex.u_M
    z = np.concatenate([ex.x_M0, [1.0]])
    out = np.zeros((nm, len(t)))
    if len(t) == 0:
        return out
    step = expm(big * (t[1] - t[0])) if len(t) > 1 else np.eye(nm + 1)
    z = expm(big * t[0]) @ z
    for k in range(len(t)):
        out[:, k] = z[:nm]
        z = step @ z
    return out


def _u_star(ex: Example, t: np.ndarray):
    """u*(t) of Eq. 10 (None where Assumptions 1-2 fail)."""
    try:
        it = ideal_trajectories(ex.A, ex.B, ex.C, ex.A_M, ex.B_M, ex.C_M)
    except ValueError:
        return None
    return it.u_star(_x_M(ex, t), ex.u_M, ex.d_i, ex.d_o)


def well_posedness(ex: Example, h_scale: float, duration: float = 1.0) -> dict:
    """Case B's implicit command needs I + K_D1 CB nonsingular: the continuous loop with H1
    scaled, integrated (Radau) until it ends or fails; min det(I + K_D1 CB) along it."""
    r = simulate_continuous(ex, duration, H1=h_scale * ex.H1, method="Radau", max_step=1e-3)
    CB = ex.C @ ex.B
    dets = [float(np.linalg.det(np.eye(CB.shape[0]) + k @ CB)) for k in r.gains["K_D1"]]
    return {
        "h_scale": h_scale,
        "duration": duration,
        "success": r.success,
        "t_end": float(r.t[-1]),
        "min_det": float(min(dets)),
        "max_abs_u": float(np.abs(r.u).max()),
    }


def continuous_run(ex: Example, duration: float, **kw) -> dict:
    t0 = time.perf_counter()
    r = simulate_continuous(ex, duration, t_eval=np.linspace(0.0, duration, 2001), **kw)
    return {
        "success": r.success,
        "wall_s": time.perf_counter() - t0,
        "abs_e_y_final": np.abs(r.e_y[:, -1]).tolist(),
        "max_abs_u": float(np.abs(r.u).max()),
        "gains_final": {k: v[-1].tolist() for k, v in r.gains.items()},
        "trace": {"t": r.t, "y": r.y, "y_M": r.y_M, "u": r.u},
    }


def _readings() -> list:
    """Every reading of both examples: (example name, readings, Example)."""
    out = []
    for a7, b, c1, di in itertools.product(A_ROW7, B_SIGN, C_ROW1, D_I):
        out.append(("missile", {"a_row7": a7, "b": b, "c_row1": c1, "d_i": di}, missile(a7, b, c1, di)))
    for c in C_EX2:
        out.append(("unstable", {"c": c}, unstable(c)))
    return out


def _perturbed(ex: Example, rel: float, seed: int) -> np.ndarray:
    """A with every nonzero entry scaled by 1 + rel * U(-1, 1) (the structure kept)."""
    rng = np.random.default_rng(seed)
    return ex.A * (1.0 + rel * rng.uniform(-1.0, 1.0, ex.A.shape))


#: (relative size, seed) of each example's perturbed plants (the quick study: the middle one)
PERTURBATIONS = ((0.1, 1), (0.2, 2), (0.3, 3))


def perturbation(name: str, ex: Example, rel: float, seed: int, duration: float, backend: str) -> dict:
    """The chapter's controller on ``ex`` with A perturbed by ``rel`` (seed ``seed``): the
    tracking assumptions rechecked and the run's brief (a job of
    :func:`looplab.engine.distributed.map_runs`)."""
    A = _perturbed(ex, rel, seed)
    chk = check_assumptions(A, ex.B, ex.C, ex.A_M, ex.B_M, ex.C_M)
    r = engine_run(ex, duration, backend, A=A)
    return {"example": name, "rel": rel, "seed": seed, "assumptions": chk.as_dict(), **_brief(r)}


def perturbations(examples: dict, duration: float, backend: str, quick: bool = False) -> list[dict]:
    """:func:`perturbation` of every example and :data:`PERTURBATIONS` (quick: the middle one),
    in that order; on a Dask cluster inside ``looplab reproduce ch09 --scheduler`` (each
    perturbed plant a task: the same numbers bit for bit)."""
    from ...engine.distributed import map_runs

    grid = PERTURBATIONS if not quick else PERTURBATIONS[1:2]
    jobs = [(name, ex, rel, seed, duration, backend) for name, ex in examples.items() for rel, seed in grid]
    return map_runs(perturbation, jobs)


def reproduce(quick: bool = False, backend: str = "numba", progress=None) -> dict:
    say = progress or (lambda msg: None)
    t_all = time.perf_counter()
    T = 1.0 if quick else T_FULL
    T_side = 0.2 if quick else 30.0
    examples = {"missile": missile(), "unstable": unstable()}
    res: dict = {"source": SOURCE, "quick": quick, "Ts": TS, "substeps": SUBSTEPS, "duration": T, "examples": {}}
    res["default_reading"], res["default_reading_why"] = DEFAULT_READING, DEFAULT_READING_WHY
    res["side_duration"] = T_side
    for name, ex in examples.items():
        say(f"{name}: assumptions, sampled run ({T:g} s), continuous run")
        res["examples"][name] = {
            "assumptions": _assumptions(ex),
            "engine": engine_run(ex, T, backend),
            "continuous": continuous_run(ex, T),
        }
    # the missile's sampled loop against its period, on two readings
    say("missile: controller period")
    sweep = []
    for ts in (1e-3, 5e-4, 2e-4, 1e-4) if not quick else (1e-3,):
        for rd in ({}, {"d_i": "trailing"}):
            r = engine_run(missile(**rd), T_side, backend, Ts=ts)
            sweep.append({"Ts": ts, "readings": rd or {"d_i": "leading"}, **_brief(r)})
    res["ts_sweep"] = sweep
    # Case B's algebraic loop ignored (the previous command's rate)
    say("unstable: the algebraic loop ignored")
    res["loop_ignored"] = engine_run(examples["unstable"], T_side, backend, loop="delay")
    # every reading: the assumptions, and the loop wherever they hold (and a few where not)
    say("readings")
    rows = []
    for exname, rd, ex in _readings():
        a = _assumptions(ex)
        row = {"example": exname, "readings": rd, "assumptions": a["ok"], "case": a["case"], "failures": a["failures"]}
        row["CB"], row["CAB"], row["zeros"] = a["CB"], a["CAB"], a["zeros"]
        default = rd in (MISSILE_DEFAULT, UNSTABLE_DEFAULT)
        row["default"] = default
        row["reading"] = reading_label(exname, rd)
        row["rank_C"], row["m"] = int(np.linalg.matrix_rank(ex.C)), int(ex.C.shape[0])
        # a run for every reading except the default one (already run) and one whose C ties the outputs
        if not default and row["rank_C"] == row["m"] and not quick:
            side = not all(a["ok"].values())
            # off the assumptions: the chapter's settings regardless (which case the controller assumes: the example's)
            ch = {"loop": "delay"} if side and ex.case == "B" else {}
            r = engine_run(ex, T_side if side else T, backend, **ch)
            row["run"] = _brief(r) | {k: r[k] for k in ("windows", "gains_finite") if k in r}
        rows.append(row)
    res["readings"] = rows
    # beyond the chapter: fixed gains
    say("fixed-gain PI / PID")
    zero = (0.0,)
    fixed: dict[str, dict] = {}
    for name, ex in examples.items():
        fixed[name] = {}
        pi = engine_run(ex, T_side, backend, Gamma_P1=zero, Gamma_D1=zero, Gamma_P2=zero, Gamma_D2=zero)
        fixed[name]["chapter K_I0, K_P0 (Gamma = 0)"] = _brief(pi)
        gf = res["examples"][name]["engine"].get("gains_final")
        if gf:
            k0 = tuple(np.concatenate([np.ravel(gf[k]) for k in ("K_P1", "K_D1", "K_P2", "K_D2")]))
            fr = engine_run(ex, T_side, backend, K0=k0, Gamma_P1=zero, Gamma_D1=zero, Gamma_P2=zero, Gamma_D2=zero)
            fixed[name]["frozen final adaptive gains (a fixed PID)"] = _brief(fr)
    res["fixed"] = fixed
    if not quick:
        from .fixed import evaluate_pi, tune_pi

        say("multi-loop PI tuned over an uncertainty box")
        tuned = {}
        for name, ex in examples.items():
            ulim = TUNED_PI[name]["u_limit"]
            tu = tune_pi(ex, start=TUNED_PI[name]["start"], maxfev=80, u_limit=ulim, backend=backend)
            ev = evaluate_pi(ex, tu["kp"] + tu["ki"], T, u_limit=ulim, backend=backend)
            tuned[name] = {"tuning": tu, "nominal": ev}
        res["tuned_pi"] = tuned
    # plant perturbations: the same controller on perturbed plants (assumptions rechecked)
    say("perturbations")
    res["perturbations"] = perturbations(examples, T if not quick else T_side, backend, quick)
    # measurement noise, with and without a lag on the rate
    say("noise")
    noise = []
    for name, ex in examples.items():
        for sigma in (0.0, 1e-5, 1e-4, 1e-3) if not quick else (1e-3,):
            for tf in (0.0, 0.01):
                r = engine_run(ex, T_side, backend, sensors=Sensors(sigma=sigma), Tf=tf)
                noise.append({"example": name, "sigma": sigma, "Tf": tf, **_brief(r)})
    res["noise"] = noise
    # Remark 1: h scaled
    say("Remark 1")
    rem = []
    for name, ex in examples.items():
        full = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0) if ex.case == "A" else (0.25, 0.5, 1.0, 2.0, 4.0)
        for k in full if not quick else (1.0, 16.0):
            hs = {"H1": tuple(k * np.diag(ex.H1))}
            if ex.case == "A":
                hs["H2"] = tuple(k * np.diag(ex.H2))
            r = engine_run(ex, T_side, backend, **hs)
            rem.append({"example": name, "h_scale": k, **_brief(r)})
    res["remark1"] = rem
    say("Case B: well-posedness of the implicit command")
    res["well_posed"] = [
        well_posedness(examples["unstable"], k) for k in ((1.0, 2.0) if quick else (1.0, 1.5, 2.0, 4.0))
    ]
    res["claims"] = claims(res)
    res["wall_s"] = time.perf_counter() - t_all
    return res


def reading_label(example: str, rd: dict) -> str:
    """The default reading's name, or the options that differ from it (``missile: d_i=trailing``)."""
    base = MISSILE_DEFAULT if example == "missile" else UNSTABLE_DEFAULT
    diff = {k: v for k, v in rd.items() if base.get(k) != v}
    return DEFAULT_READING if not diff else f"{example}: " + ", ".join(f"{k}={v}" for k, v in diff.items())


def _brief(r: dict) -> dict:
    keys = (
        "status",
        "t_stop",
        "duration",
        "abs_e_y_final",
        "rms_e_y_last_10s",
        "max_abs_u",
        "max_abs_u_first_1s",
        "max_abs_u_minus_u_star_first_1s",
        "y_M_range",
        "max_abs_e_y_last_tenth",
    )
    out = {k: r[k] for k in keys if k in r}
    if "max_abs_gain" in r:
        out["max_abs_gain"] = max(r["max_abs_gain"].values())
    if "gains_finite" in r:
        out["gains_finite"] = r["gains_finite"]
    return out


def _mat(v) -> str:
    """A small matrix as ``[[2073, 0], [0, 2073]]`` (4 significant digits)."""
    return "[" + ", ".join("[" + ", ".join(f"{x:.4g}" for x in row) + "]" for row in v) + "]"


def _g(v) -> str:
    """A list of numbers as ``[0.000448, 0.00106]`` (3 significant digits)."""
    return "[" + ", ".join(f"{x:.3g}" for x in v) + "]"


def _zero_error(r: dict, T: float) -> tuple[bool | None, str]:
    """Asymptotic tracking on one run by the zero_error margin: status ok over ``T`` s, max |e_y| over the
    last tenth at most 1 % of the reference's range per channel, and the windowed maxima still falling
    (the last window the smallest). ``None``: the run is shorter than ``T`` and did not diverge."""
    if r["status"] != "ok":
        return False, f"diverged at t = {r['t_stop']:.3g} s"
    if r["duration"] < T:
        return None, f"a {r['duration']:g} s run only"
    m = margin("zero_error").value
    lim = [m * x for x in r["y_M_range"]]
    last = r["max_abs_e_y_last_tenth"]
    w = r.get("windows")
    falls = w is None or (len(w) >= 3 and all(max(w[-1][1:]) < max(x[1:]) for x in w[:-1]))
    ok = all(a <= b for a, b in zip(last, lim, strict=True)) and falls
    text = f"max |e_y| over the last tenth {_g(last)} against 1 % of the reference's range {_g(lim)}"
    if w is not None:
        text += "; windowed maxima " + ("falling to the end" if falls else "not falling to the end")
    return ok, text


def _spearman(x, y) -> float:
    from scipy.stats import spearmanr

    if len(x) < 3:
        return float("nan")
    return float(spearmanr(x, y).statistic)


def claims(res: dict) -> list:
    """The chapter's claims (``origin="source"``) and looplab's additions (``"looplab"``), each a
    :func:`report.claims.claim_row` judged by docs/claims.md: the margin of the text's word, the
    reading it was judged under, ``not run (--quick)`` where the criterion needs the full run."""
    quick = res["quick"]
    T = T_FULL
    exact = "exact: ranks, eigenvalue signs and the signs of CB, CAB (no margin)"
    track_tol = (
        margin_text("zero_error") + f"; max |e_y| per channel over the last tenth of a {T:g} s run (the chapter "
        "gives no duration), its windowed maxima falling to the end"
    )
    bounded_tol = margin_text("stable") + f"; every adaptive gain finite over a {T:g} s run"
    quick_why = f"the criterion needs the {T:g} s run; --quick runs {res['duration']:g} s"
    out = []

    def assumption_row(name: str, a: dict, reading: str, where: str):
        case = "A" if name == "missile" else "B"
        holds = all(a["ok"].values()) and a["case"] == case
        ok = ", ".join(k for k, v in a["ok"].items() if v) or "none"
        bad = ", ".join(k for k, v in a["ok"].items() if not v)
        out.append(
            claim_row(
                f"{name}: Assumptions 1-4 hold, Case {case}",
                where=where,
                reading=reading,
                source_value=f"Case {case} (Section 5 applies {'Theorem 1' if case == 'A' else 'Corollary 1'})",
                ours=f"hold: {ok}"
                + (f"; fail: {bad}" if bad else "")
                + f"; case {a['case'] or '-'}; CB = {_mat(a['CB'])}, "
                f"CAB = {_mat(a['CAB'])}",
                tolerance=exact,
                verdict=verdict(holds),
                why="" if holds else "; ".join(a["failures"]),
            )
        )

    def tracking_row(name: str, r: dict | None, reading: str, where: str, extra: str = "", tied: bool = False):
        claim = f"{name}: asymptotic output tracking, e_y -> 0"
        if r is None:  # not run: --quick, or a reading whose C ties the outputs (then no input tracks)
            out.append(
                claim_row(
                    claim,
                    where=where,
                    reading=reading,
                    source_value="e_y -> 0 (figure only)",
                    ours="not run" + ("" if tied else " (--quick)"),
                    tolerance=track_tol,
                    verdict=NOT_REPRODUCED if tied else NOT_RUN_QUICK,
                    why="rank C < m: y = C x + d_o ties the outputs for every input while y_M's channels are "
                    "independent, so no input tracks"
                    if tied
                    else quick_why,
                )
            )
            return
        ef = r["abs_e_y_final"]
        ours = f"|e_y({r['duration']:g} s)| = {_g(ef)}" + extra
        if quick:
            out.append(
                claim_row(
                    claim,
                    where=where,
                    reading=reading,
                    source_value="e_y -> 0 (figure only)",
                    ours=ours,
                    tolerance=track_tol,
                    verdict=NOT_RUN_QUICK,
                    why=quick_why,
                )
            )
            return
        ok, text = _zero_error(r, T)
        out.append(
            claim_row(
                claim,
                where=where,
                reading=reading,
                source_value="e_y -> 0 (figure only)",
                ours=ours + "; " + text,
                tolerance=track_tol,
                verdict=verdict(ok),
                why="" if ok else text,
            )
        )

    def bounded_row(name: str, r: dict | None, reading: str, where: str):
        claim = f"{name}: the adaptive gains stay bounded"
        if r is None:
            return
        mk = r["max_abs_gain"]
        mk = max(mk.values()) if isinstance(mk, dict) else mk
        ours = f"max |K| = {mk:.3g}" if mk is not None and np.isfinite(mk) else "max |K| not finite"
        if "gain_change_last_tenth" in r:
            ours += (
                f"; largest change in the first tenth {r['gain_change_first_tenth']:.3g}, "
                f"in the last {r['gain_change_last_tenth']:.3g}"
            )
        if quick:
            v, why = NOT_RUN_QUICK, quick_why
        elif r["status"] != "ok":
            v, why = NOT_REPRODUCED, f"the loop diverged at t = {r['t_stop']:.3g} s"
        elif r["duration"] < T:
            v, why = NOT_TESTABLE, f"a {r['duration']:g} s run only"
        else:
            ok = bool(r.get("gains_finite", True))
            v, why = verdict(ok), "" if ok else "a gain is not finite"
        out.append(
            claim_row(
                claim,
                where=where,
                reading=reading,
                source_value="bounded (Theorem 1 / Corollary 1)",
                ours=ours,
                tolerance=bounded_tol,
                verdict=v,
                why=why,
            )
        )

    for name, fig in (("missile", "Fig. 2"), ("unstable", "Fig. 3")):
        ex = res["examples"][name]
        thm = "Theorem 1" if name == "missile" else "Corollary 1"
        assumption_row(name, ex["assumptions"], DEFAULT_READING, f"Section 5 ({thm} applied)")
        c = ex["continuous"]["abs_e_y_final"]
        tracking_row(name, ex["engine"], DEFAULT_READING, f"Section 5, {fig}", f" (sampled), {_g(c)} (continuous)")
        bounded_row(name, ex["engine"], DEFAULT_READING, f"{thm}, {fig}")
    # every other OCR reading: its own verdicts (not in the headline)
    for r in res["readings"]:
        if r["default"]:
            continue
        name, fig = r["example"], ("Fig. 2" if r["example"] == "missile" else "Fig. 3")
        thm = "Theorem 1" if name == "missile" else "Corollary 1"
        a = {"ok": r["assumptions"], "case": r["case"], "CB": r["CB"], "CAB": r["CAB"], "failures": r["failures"]}
        assumption_row(name, a, r["reading"], f"Section 5 ({thm} applied)")
        run = r.get("run")
        tracking_row(name, run, r["reading"], f"Section 5, {fig}", tied=r["rank_C"] < r["m"])
        if run is not None:
            bounded_row(name, run, r["reading"], f"{thm}, {fig}")
    out.extend(_remark1_rows(res))
    out.append(_corollary1_row(res))
    out.extend(_additions(res))
    return out


def _remark1_rows(res: dict) -> list:
    """Remark 1, Case A (through K_P0 = gamma_I H2; Case B has K_P0 = 0): "taking large h_ij causes the
    large over shoot of inputs at first time range". The monotone margin over the swept h; the default
    reading takes the input's peak over the first second across every h whose run reaches 1 s."""
    reach = 0.0 if res["quick"] else 1.0  # --quick: its short runs shown, not judged
    runs = sorted(
        (r for r in res["remark1"] if r["example"] == "missile" and r["t_stop"] >= reach and "max_abs_u_first_1s" in r),
        key=lambda r: r["h_scale"],
    )
    diverged = [r["h_scale"] for r in res["remark1"] if r["example"] == "missile" and r["status"] != "ok"]
    tol = margin_text("monotone") + "; over the h scales swept whose sampled run reaches 1 s"
    readings = (
        (DEFAULT_READING, "max |u| over the first second", "max_abs_u_first_1s", 0.0),
        (
            "Remark 1: overshoot over u*",
            "max |u - u*| over the first second (u* of Eq. 10)",
            "max_abs_u_minus_u_star_first_1s",
            0.0,
        ),
        ("Remark 1: h from the chapter's up", "max |u| over the first second, h scale >= 1", "max_abs_u_first_1s", 1.0),
    )
    out = []
    m = margin("monotone").value
    for reading, what, key, h_min in readings:
        sel = [r for r in runs if r["h_scale"] >= h_min and key in r]
        h = [r["h_scale"] for r in sel]
        v = [r[key] for r in sel]
        rho = _spearman(h, v)
        ours = (
            f"{what} at H1, H2 x "
            + ", ".join(f"{a:g}: {b:.3g}" for a, b in zip(h, v, strict=True))
            + (f"; Spearman {rho:.2f}" if np.isfinite(rho) else "; Spearman - (fewer than 3 runs)")
            + ("; diverged (sampled loop, 0.1 ms) at x " + ", ".join(f"{x:g}" for x in diverged) if diverged else "")
        )
        if res["quick"]:
            vd, why = (
                NOT_RUN_QUICK,
                f"the criterion needs the sweep of 1 s runs; --quick runs {res['side_duration']:g} s",
            )
        else:
            # Spearman's rho of a few ranks is a ratio of integers (0.9 = 1 - 12/120): compare it with the
            # margin to rounding, not below
            mono = bool(np.isfinite(rho) and rho >= m - 1e-12)
            ok = mono and v[-1] > v[0]
            vd = verdict(ok)
            why = "" if ok else (f"Spearman {rho:.2f} < {m:g}" if not mono else "the last not beyond the first")
            lo = min(range(len(v)), key=lambda i: v[i]) if v else 0
            if not ok and lo > 0:
                why += f": the peak falls from x {h[0]:g} to x {h[lo]:g} ({v[0]:.3g} -> {v[lo]:.3g})"
                why += " and grows beyond" if lo < len(v) - 1 else ""
        out.append(
            claim_row(
                "missile: Remark 1, larger h_ij -> larger input overshoot at first",
                where="Remark 1",
                reading=reading,
                source_value="large h_ij causes large overshoot of inputs at first (through K_P0)",
                ours=ours,
                tolerance=tol,
                verdict=vd,
                why=why,
            )
        )
    return out


def _corollary1_row(res: dict) -> dict:
    """Corollary 1: with H2 = 0 and any h_1j > 0 the error system is asymptotically stable and the gains
    bounded. Judged on the chapter's continuous loop of Example 2 with H1 scaled (a run that fails is a
    counterexample at any length)."""
    wp = res["well_posed"]
    bad = [r for r in wp if not r["success"]]
    ours = "; ".join(
        f"H1 = {r['h_scale']:g} I: "
        + ("ok" if r["success"] else f"fails at {r['t_end']:.3g} s")
        + f", min det(I + K_D1 CB) {r['min_det']:.2g}, max |u| {r['max_abs_u']:.2g}"
        for r in wp
    )
    if bad:
        b = bad[0]
        vd = NOT_REPRODUCED
        why = (
            f"at H1 = {b['h_scale']:g} I det(I + K_D1 CB) reaches {b['min_det']:.2g} at t = {b['t_end']:.3g} s and "
            f"|u| {b['max_abs_u']:.1e}: the implicit command of Eq. 5 ceases to exist (the proof assumes it does)"
        )
    elif res["quick"]:
        vd, why = NOT_RUN_QUICK, "no counterexample in the quick sweep; a pass needs the full sweep"
    else:
        vd, why = REPRODUCED, ""
    return claim_row(
        "unstable: Corollary 1, stable with bounded gains for any h_1j > 0",
        where="Corollary 1",
        source_value="any h_1j > 0 (H2 = 0)",
        ours=ours + f" (continuous loop, Radau, {wp[0]['duration']:g} s runs)",
        tolerance=margin_text("stable") + "; the chapter's continuous loop of Example 2 with H1 scaled",
        verdict=vd,
        why=why,
        reading=DEFAULT_READING,
    )


def _additions(res: dict) -> list:
    """looplab's additions (not in the chapter; scored apart)."""
    out = []
    quick = res["quick"]
    T = T_FULL
    about = margin("about").value
    for name in ("missile", "unstable"):
        ex = res["examples"][name]
        e, c = ex["engine"], ex["continuous"]
        pairs = [*zip(e["abs_e_y_final"], c["abs_e_y_final"], strict=True), (e["max_abs_u"], c["max_abs_u"])]
        rel = [abs(a - b) / abs(b) if b else float("inf") for a, b in pairs]
        ok = e["status"] == "ok" and c["success"] and max(rel) <= about
        out.append(
            claim_row(
                f"{name}: the sampled loop (engine, Ts = {res['Ts'][name] * 1e3:g} ms) follows the continuous one",
                origin="looplab",
                where="looplab: engine against solve_ivp",
                source_value="-",
                ours=f"|e_y({e['duration']:g} s)| {_g(e['abs_e_y_final'])} against {_g(c['abs_e_y_final'])}, max |u| "
                f"{e['max_abs_u']:.3g} against {c['max_abs_u']:.3g}: largest difference {max(rel):.1%}",
                tolerance=margin_text("about") + "; |e_y(T)| per channel and max |u|",
                verdict=verdict(ok),
                why="" if ok else f"largest relative difference {max(rel):.1%}",
                reading=DEFAULT_READING,
            )
        )
    for name in ("missile", "unstable"):
        rows = [r for r in res["perturbations"] if r["example"] == name]
        ours = "; ".join(
            f"rel {r['rel']:g}: {r['status']}, max |e_y| last tenth "
            + (_g(r["max_abs_e_y_last_tenth"]) if r.get("max_abs_e_y_last_tenth") else "-")
            for r in rows
        )
        if quick:
            vd, why = NOT_RUN_QUICK, f"the criterion needs the {T:g} s runs"
        else:
            judged = [_zero_error(r, T) for r in rows]
            ok = all(j[0] for j in judged)
            vd, why = verdict(ok), "; ".join(j[1] for j in judged if not j[0])
        out.append(
            claim_row(
                f"{name}: the same controller tracks plants with A entries x (1 + rel U(-1, 1)), rel 0.1-0.3",
                origin="looplab",
                where="looplab: perturbed plants",
                source_value="- (the chapter claims unknown A, B, C; it runs one plant)",
                ours=ours,
                tolerance=margin_text("zero_error") + f"; per channel over the last tenth of {T:g} s runs",
                verdict=vd,
                why=why,
                reading=DEFAULT_READING,
            )
        )
    li = res["loop_ignored"]
    if li["status"] != "ok":
        vd, why = REPRODUCED, ""
    elif quick:
        vd, why = NOT_RUN_QUICK, f"--quick runs {li['duration']:g} s"
    else:
        vd, why = NOT_REPRODUCED, f"no divergence over {li['duration']:g} s"
    out.append(
        claim_row(
            "unstable: Case B's algebraic loop ignored (e_y' from the previous command) diverges",
            origin="looplab",
            where="looplab: loop='delay'",
            source_value="-",
            ours=f"{li['status']} at t = {li['t_stop']:.3g} s, max |u| {li['max_abs_u']:.3g}",
            tolerance=margin_text("stable") + " (its negation: the run diverges)",
            verdict=vd,
            why=why,
            reading=DEFAULT_READING,
        )
    )
    for name, v in (res.get("tuned_pi") or {}).items():
        ev = v["nominal"]
        rng = res["examples"][name]["engine"]["y_M_range"]
        lim = [margin("zero_error").value * x for x in rng]
        steady = ev["max_abs_e_y_last_10s"]
        ok = ev["status"] == "ok" and any(a > b for a, b in zip(steady, lim, strict=True))
        out.append(
            claim_row(
                f"{name}: no fixed multi-loop PI tracks the sinusoids (the tuned one keeps a steady error)",
                origin="looplab",
                where="looplab: internal model principle, tuned PI",
                source_value="-",
                ours=f"max |e_y| over the last 10 s {_g(steady)} against 1 % of the range {_g(lim)}",
                tolerance=margin_text("zero_error") + " (its negation: a channel's steady error beyond it)",
                verdict=verdict(ok),
                why="" if ok else "the tuned PI meets the zero_error margin",
                reading=DEFAULT_READING,
            )
        )
    return out


def json_payload(res: dict, report_md: str | None = None) -> dict:
    """The ``--json`` payload: per example the assumptions, |e_y| at the end, max |u|, duration."""
    ex = {}
    for name, v in res["examples"].items():
        e = v["engine"]
        ex[name] = {
            "assumptions": v["assumptions"]["ok"],
            "case": v["assumptions"]["case"],
            "abs_e_y_final": e["abs_e_y_final"],
            "max_abs_u": e["max_abs_u"],
            "duration": e["duration"],
            "status": e["status"],
            "continuous_abs_e_y_final": v["continuous"]["abs_e_y_final"],
            "gains_final": e.get("gains_final"),
        }
    keep = ("status", "t_stop", "duration", "abs_e_y_final", "max_abs_e_y_last_tenth", "y_M_range", "max_abs_u")
    return {
        "study": "ch09",
        "quick": res["quick"],
        "Ts": res["Ts"],
        "examples": ex,
        "default_reading": res["default_reading"],
        "default_reading_why": res["default_reading_why"],
        "claims": res["claims"],
        "claims_score": score(res["claims"], res["default_reading"]),
        # every reading's own score: a best-of-N figure is read from here, labelled, never the headline
        "readings_scores": readings_summary(res["claims"], res["default_reading"]),
        "readings": [
            {k2: r[k2] for k2 in ("example", "readings", "reading", "default", "assumptions", "case", "failures")}
            | ({"run": {k2: r["run"][k2] for k2 in keep if k2 in r["run"]}} if "run" in r else {})
            for r in res["readings"]
        ],
        "wall_s": res["wall_s"],
        "report_md": report_md,
    }
