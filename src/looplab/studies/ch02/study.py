"""Chapter 2's reproduction (Trujano, Garrido & Soria): visual PID of a redundant planar
3-RRR robot. Kinematics (Eqs. 4-14, the 8 branches), the workspace and singularity map
(Fig. 3), Proposition 2's conditions (47)-(48), and the square-wave runs with and without
integral action (Figs. 12-13) on the rig's multirate loop (plants/rrr3/sim.py).

**Default reading** (named before anything runs): the text's gains with the derivative on
the end-effector velocity in image units (``kd_scale`` = 504 px/m, the nominal camera
scale), N_bar a constant load on the active joints, 1 px image quantisation, and the
assumed actuator, camera and inertial values of docs/ch02.md. The other reading, the
derivative on Xdot in m/s (``kd_scale`` = 1), is a row of its own.

The chapter's only number ("settles around 0.5 pixels") comes from hardware we do not have:
its row is ``not testable``, with our value beside it. The trends (integral action removes
the steady-state error; without it one remains; the transient is not noticeably worse) are
judged by the margins of docs/claims.md.
"""

from __future__ import annotations

import csv
import json
import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from ...report.claims import NOT_RUN_QUICK, NOT_TESTABLE, claim_row, margin_text, score, verdict

DEFAULT_READING = "kd-image-units"
#: time between reference changes: the y square wave's half period (0.4 Hz), s
HALF = 1.25
#: the share of each half period at its end over which the "settled" error is taken
TAIL = 0.2


def kinematics_check(quick: bool) -> dict:
    from ...plants.rrr3 import kinematics as kin
    from ...plants.rrr3.params import Rrr3Params

    p = Rrr3Params()
    A = kin.base_points(p.d)
    c = kin.centre(p.d)
    n = 9 if quick else 17
    worst = 0.0
    poses = 0
    for dx in np.linspace(-0.07, 0.07, n):
        for dy in np.linspace(-0.07, 0.07, n):
            X = c + np.array([dx, dy])
            if not kin.reachable(X, A, p.L) or np.any(np.linalg.norm(X - A, axis=1) > 1.98 * p.L):
                continue
            poses += 1
            for b in range(len(kin.BRANCHES)):
                th, _ = kin.inverse(X, A, p.L, b)
                worst = max(worst, float(np.linalg.norm(kin.forward(th, A, p.L) - X)))
    home = {}
    for b, sig in enumerate(kin.BRANCHES):
        th, al = kin.inverse(c, A, p.L, b)
        home[kin.branch_name(b)] = {
            "signs": list(sig),
            "theta_deg": [round(math.degrees(v), 3) for v in th],
            "alpha_deg": [round(math.degrees(v), 3) for v in al],
        }
    return {
        "fk_ik_max_error_m": worst,
        "branches": len(kin.BRANCHES),
        "poses": poses,
        "home_m": c.tolist(),
        "branches_at_home": home,
    }


def workspace(quick: bool) -> dict:
    from ...plants.rrr3 import stability as st
    from ...plants.rrr3.params import Rrr3Params

    p = Rrr3Params()
    xs, ys, reach, min_sin, smin = st.workspace_map(p, 41 if quick else 81)
    cell = (xs[1] - xs[0]) * (ys[1] - ys[0])
    ok = reach & (min_sin > 0.2)
    return {
        "grid": len(xs),
        "reachable_area_m2": float(reach.sum() * cell),
        "area_min_sin_alpha_over_0.2_m2": float(ok.sum() * cell),
        "min_abs_sin_alpha": float(np.nanmin(min_sin)),
        "min_sigma_distal_directions": float(np.nanmin(smin)),
        "_map": (xs, ys, reach, min_sin, smin),
    }


def stability(quick: bool) -> dict:
    from ...plants.rrr3 import stability as st
    from ...plants.rrr3.controller import VisualPIDParams
    from ...plants.rrr3.params import Rrr3Params

    p, c = Rrr3Params(), VisualPIDParams()
    n = 5 if quick else 13
    near = st.region(p, 0.035, n)  # the references' +-16 px about the centre, with margin
    wide = st.region(p, 0.08, n)  # a wider workspace, |sin alpha| >= 0.3
    out = {
        "reading": DEFAULT_READING,
        "experiment_region_pm_35mm": st.conditions(p, c, near),
        "workspace_pm_80mm": st.conditions(p, c, wide),
        "kd_in_m_per_s_experiment_region": st.conditions(p, replace(c, kd_scale=1.0), near),
        "note": "conditions on M/k_a, K_D v (V s/m); (48) mixes V/px and V s^2/px (seconds assumed)",
    }
    if not quick:  # python-control's import alone would take most of --quick's budget
        out["linearised_loop"] = linearised_loop()
    return out


def linearised_loop() -> dict:
    """``looplab analyze rrr3``: the sampled loop with its 5 ms vision delay, linearised at the
    first set point (single-rate: every reading every 0.5 ms), under both K_D readings."""
    from ...analysis.frequency import analyze_loop

    out = {}
    for name, settings in (("kd-image-units", {}), ("kd-m-per-s", {"controller.kd_scale": 1.0})):
        loop, _ = analyze_loop("rrr3", settings=settings)
        m = loop.margins()
        out[name] = {
            "closed_loop_stable": loop.stable(),
            "phase_margin_deg": [float(x["phase_margin"]) for x in m],
            "gain_crossover_rad_s": [float(x["w_gain_crossover"]) for x in m],
        }
    return out


def run(ki: bool, duration: float, kd_scale: float | None = None, held: bool = False, quantum: float = 1.0) -> dict:
    from ...plants.rrr3.controller import VisualPIDParams
    from ...plants.rrr3.params import Rrr3Params
    from ...plants.rrr3.sim import SquareRef, simulate

    c = VisualPIDParams()
    if not ki:
        c = replace(c, ki=(0.0, 0.0))
    if kd_scale is not None:
        c = replace(c, kd_scale=kd_scale)
    if held:  # one +16 px step in x and y, held: the asymptotic claim's run
        tr = simulate(Rrr3Params(pixel_quantum=quantum), c, duration=duration, ref=SquareRef(fx=0.0, fy=0.0))
        e = tr.ref - tr.Xi
        last = e[-max(1, len(e) // 10) :]
        return {
            "trace": tr,
            "duration_s": duration,
            "pixel_quantum_px": quantum,
            "diverged_at_s": tr.diverged_at,
            "last_tenth_mean_px": last.mean(0).tolist(),
            "last_tenth_abs_mean_px": float(np.linalg.norm(last.mean(0))),
        }
    tr = simulate(Rrr3Params(), c, duration=duration)
    return {"trace": tr, **metrics(tr)}


def metrics(tr) -> dict:
    """Per half period of the y reference: the mean and mean |.| of the image error over the
    last TAIL of it (the settled error); the first x step's overshoot and 10-90 % rise time."""
    e = tr.ref - tr.Xi
    T = tr.t[1] - tr.t[0]
    per = int(round(HALF / T))
    tail = int(round(TAIL * HALF / T))
    segs = []
    for k in range(1, len(tr.t) // per + 1):
        i = k * per
        if i > len(tr.t):
            break
        w = e[i - tail : i]
        segs.append({"t_end": k * HALF, "mean_px": w.mean(0).tolist(), "mean_abs_px": np.abs(w).mean(0).tolist()})
    out = {
        "duration_s": float(tr.t[-1] + T),
        "diverged_at_s": tr.diverged_at,
        "min_abs_sin_alpha": tr.min_sin_alpha,
        "max_abs_command_V": float(np.max(np.abs(tr.tau))),
        "segments": segs,
    }
    if tr.diverged_at is None and segs:
        x = tr.Xi[:per, 0] - tr.Xi[0, 0]
        step = tr.ref[0, 0] - tr.Xi[0, 0]
        out["first_x_step_overshoot_pct"] = float((x.max() - step) / step * 100.0)
        i10 = int(np.argmax(x >= 0.1 * step))
        i90 = int(np.argmax(x >= 0.9 * step))
        out["first_x_step_rise_s"] = float((i90 - i10) * T)
        settled = segs[1:] if len(segs) > 2 else segs  # the first half period: the integral still learns N
        out["settled_mean_abs_px"] = float(np.mean([np.linalg.norm(s["mean_abs_px"]) for s in settled]))
        out["settled_abs_mean_px"] = float(np.mean([np.linalg.norm(s["mean_px"]) for s in settled]))
        out["last_segment_mean_px"] = segs[-1]["mean_px"]
    return out


def claims(runs: dict, stab: dict, quick: bool = False) -> list:
    wi, wo = runs["with K_I"], runs["without K_I"]
    step = 32.0  # px: each change of a 16 px square wave
    rows = [
        claim_row(
            "with integral action the position error settles around 0.5 pixels",
            where="Sect. 5, Fig. 13",
            source_value="0.5 px",
            ours=f"{wi['settled_mean_abs_px']:.3g} px (mean abs e over the last {TAIL:.0%} of each half period, after the first)",
            tolerance=margin_text("about"),
            verdict=NOT_TESTABLE,
            reading=DEFAULT_READING,
            why="measured on the rig (its friction, camera and quantisation); ours comes from assumed values",
        )
    ]
    zero = wi["settled_abs_mean_px"] <= 0.01 * step
    rows.append(
        claim_row(
            "the integral action removes the steady state error",
            where="Sect. 5",
            source_value="removed",
            ours=f"abs(mean e) = {wi['settled_abs_mean_px']:.3g} px",
            tolerance=margin_text("zero_error") + f" ({0.01 * step:.2g} px of the 32 px change)",
            verdict=NOT_RUN_QUICK if quick else verdict(zero),
            reading=DEFAULT_READING,
            why="the integral needs more than the quick run's 1.25 s to learn N_bar"
            if quick
            else (
                ""
                if zero
                else "K_I/K_P = 0.8 /s relearns the pose-dependent load W^T N_bar too slowly for a 1.25 s half "
                "period (the same without pixel quantisation); the held step below does reach zero"
            ),
        )
    )
    more = wo["settled_abs_mean_px"] > wi["settled_abs_mean_px"] and wo["settled_abs_mean_px"] > 0.01 * step
    rows.append(
        claim_row(
            "without integral action a steady-state error remains",
            where="Sect. 5, Figs. 12-13 left",
            source_value="remains (size not given)",
            ours=f"abs(mean e) = {wo['settled_abs_mean_px']:.3g} px without, {wi['settled_abs_mean_px']:.3g} px with",
            tolerance=margin_text("direction") + "; and above 1 % of the change",
            verdict=verdict(more),
            reading=DEFAULT_READING,
            why="its size follows the assumed N_bar and actuator gain, not the rig's",
        )
    )
    ov_i, ov_o = wi["first_x_step_overshoot_pct"], wo["first_x_step_overshoot_pct"]
    tr_i, tr_o = wi["first_x_step_rise_s"], wo["first_x_step_rise_s"]
    same = abs(tr_i - tr_o) <= 0.05 * tr_o and abs(ov_i - ov_o) <= 0.05 * max(abs(ov_o), 1e-9)
    rows.append(
        claim_row(
            "the integral action removes the error without a noticeable degradation of the transient",
            where="Sect. 5, Sect. 6",
            source_value="not noticeably worse",
            ours=f"first x step: rise {tr_i * 1e3:.1f} / {tr_o * 1e3:.1f} ms, overshoot {ov_i:.1f} / {ov_o:.1f} % (with / without)",
            tolerance=margin_text("unaffected"),
            verdict=verdict(same),
            reading=DEFAULT_READING,
        )
    )
    for key, reading in (("held step", DEFAULT_READING), ("held step, no quantisation", "px-unquantised")):
        held = runs.get(key)
        claim = "with integral action the error goes to zero (a held 16 px step, horizon 8 s)"
        if held is None:
            rows.append(
                claim_row(
                    claim,
                    where="Proposition 2",
                    origin="looplab",
                    source_value="e -> 0",
                    ours="-",
                    tolerance=margin_text("zero_error"),
                    verdict=NOT_RUN_QUICK,
                    reading=reading,
                )
            )
            continue
        ok = held["diverged_at_s"] is None and held["last_tenth_abs_mean_px"] <= 0.01 * 16.0
        rows.append(
            claim_row(
                claim,
                where="Proposition 2",
                origin="looplab",
                source_value="e -> 0",
                ours=f"abs(mean e) over the last tenth {held['last_tenth_abs_mean_px']:.3g} px",
                tolerance=margin_text("zero_error") + " (0.16 px of the 16 px step)",
                verdict=verdict(ok),
                reading=reading,
                why=""
                if ok
                else f"inside the {held['pixel_quantum_px']:g} px quantiser's dead band the controller sees no error",
            )
        )
    cond = stab["experiment_region_pm_35mm"]
    rows.append(
        claim_row(
            "the text's gains satisfy Proposition 2's conditions (47)-(48)",
            where="Eqs. 47-48",
            origin="looplab",
            source_value="(47), (48)",
            ours=f"margins {cond['eq47']['margin']:.3g} V s/m, {cond['eq48']['margin']:.3g} V/px",
            tolerance="both margins > 0 over the references' region",
            verdict=verdict(cond["eq47"]["holds"] and cond["eq48"]["holds"]),
            reading=DEFAULT_READING,
            why="the conditions ignore the 5 ms vision delay and sampling; the runs include them",
        )
    )
    rows.append(
        claim_row(
            "the loop under the text's gains is stable",
            where="Sect. 5",
            origin="looplab",
            source_value="stable (rig)",
            ours="both runs bounded" if wi["diverged_at_s"] is None and wo["diverged_at_s"] is None else "diverged",
            tolerance=margin_text("stable"),
            verdict=verdict(wi["diverged_at_s"] is None and wo["diverged_at_s"] is None),
            reading=DEFAULT_READING,
        )
    )
    ms = runs.get("K_D on m/s")
    if ms is not None:
        c47 = stab["kd_in_m_per_s_experiment_region"]["eq47"]
        rows.append(
            claim_row(
                "the loop under the text's gains is stable",
                where="Sect. 5",
                origin="looplab",
                source_value="stable (rig)",
                ours=(
                    f"diverged at {ms['diverged_at_s']:.3g} s; (47) margin {c47['margin']:.3g} V s/m"
                    if ms["diverged_at_s"] is not None
                    else "bounded"
                ),
                tolerance=margin_text("stable"),
                verdict=verdict(ms["diverged_at_s"] is None),
                reading="kd-m-per-s",
                why="K_D = 0.004 V s/m is ~1/30 of the joint friction's damping: the reading does not fit the gains",
            )
        )
    return rows


def reproduce(out: Path, quick: bool = False) -> dict:
    from ...core import progress

    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    duration = 1.25 if quick else 10.0
    steps = [
        ("kinematics", lambda: kinematics_check(quick)),
        ("workspace", lambda: workspace(quick)),
        ("stability", lambda: stability(quick)),
        ("with K_I", lambda: run(True, duration)),
        ("without K_I", lambda: run(False, duration)),
        ("K_D on m/s", lambda: run(True, 1.25, kd_scale=1.0)),
    ]
    if not quick:
        steps.append(("held step", lambda: run(True, 8.0, held=True)))
        steps.append(("held step, no quantisation", lambda: run(True, 8.0, held=True, quantum=0.0)))
    res: dict = {}
    bar = progress.bar(len(steps), desc="reproduce ch02", unit="step")
    for name, fn in steps:
        res[name] = fn()
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    names = ("with K_I", "without K_I", "K_D on m/s", "held step", "held step, no quantisation")
    runs = {k: res[k] for k in names if k in res}
    rows = claims(runs, res["stability"], quick)
    sc = score(rows, DEFAULT_READING)
    payload = {
        "study": "ch02",
        "default_reading": DEFAULT_READING,
        "kinematics": res["kinematics"],
        "workspace": {k: v for k, v in res["workspace"].items() if not k.startswith("_")},
        "stability": res["stability"],
        "runs": {k: {m: v for m, v in r.items() if m != "trace"} for k, r in runs.items()},
        "claims": rows,
        "claims_score": sc,
        "quick": quick,
    }
    from .report import write_report

    paths = write_report(payload, runs, res["workspace"]["_map"], out)
    payload["report_md"] = str(paths["report_md"])
    payload["report_html"] = str(paths["report_html"])
    _csv(runs, out / "ch02_runs.csv")
    payload["csv"] = str(out / "ch02_runs.csv")
    payload["wall_s"] = time.perf_counter() - t0
    (out / "ch02.json").write_text(json.dumps(payload, indent=1, default=float))
    return payload


def _csv(runs, path: Path, every: int = 10) -> None:
    """The image traces every 5 ms: t, then per run x, y (px) and their references."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        names = [k for k in ("with K_I", "without K_I")]
        w.writerow(["t_s"] + [f"{n} {c} [px]" for n in names for c in ("x", "y", "x_ref", "y_ref")])
        tr0 = runs[names[0]]["trace"]
        for i in range(0, len(tr0.t), every):
            row = [f"{tr0.t[i]:.4f}"]
            for n in names:
                tr = runs[n]["trace"]
                row += [f"{v:.4f}" for v in (*tr.Xi[i], *tr.ref[i])]
            w.writerow(row)


def summary_text(payload: dict) -> str:
    k, s = payload["kinematics"], payload["stability"]["experiment_region_pm_35mm"]
    wi, wo = payload["runs"]["with K_I"], payload["runs"]["without K_I"]
    return "\n".join(
        [
            f"report: {payload['report_md']} (and report.html, {payload['csv']})",
            f"kinematics: FK(IK) max error {k['fk_ik_max_error_m']:.2e} m over {k['poses']} poses x {k['branches']} branches",
            f"stability (47): margin {s['eq47']['margin']:.3g} V s/m; (48): margin {s['eq48']['margin']:.3g} V/px;"
            f" lambda_max(M) {s['lambda_max_M_kg']:.3g} kg",
            f"settled error: {wi['settled_mean_abs_px']:.3g} px mean |e| with K_I (text: around 0.5 px),"
            f" abs(mean e) {wi['settled_abs_mean_px']:.3g} px with, {wo['settled_abs_mean_px']:.3g} px without",
            f"claims: {payload['claims_score']['text']}; wall {payload['wall_s']:.1f} s",
        ]
    )
