"""Chapter 5's reproduction (Yang, Han, Peter & Huang): the Gough-Stewart platform's kinematics
and statics, the classical PID against the PDGC on steps of each DOF and on the Fig. 7
sinusoids, the +12 % payload test, and the claims table (docs/claims.md).

Every result number of the chapter is from its hardware (Sect. 4): those rows are
``not testable`` with our simulation's value beside them. What can be judged are the trends
the text states (PDGC's steady error below the PID's in every DOF, the PID's gravity error in
heave that the PDGC removes, better sinusoid tracking, the payload's small effect).

**Default reading** (named before anything runs): ``hydraulic``: the hydraulic legs of
Eqs. 9-15 with the assumed values of docs/ch05.md, Kp = 40 read as spool fraction per metre of
leg error for both controllers, the PID's integral slow (Ki = Kp / 5 s), Kd = 0 for both,
Eq. 20's velocity terms on the desired legs' speed, the run started at rest at home with the
chambers holding the platform. ``pid-ki0`` is the same with the PID's integral off (the
chapter prints no Ki). The horizon of the steady-state claims is stated here, before
the runs: the steps' last tenth of :data:`STEP_DURATION` s. The other reading, ``force-legs``
(ideal force actuators, assumed gains), has rows of its own.
"""

from __future__ import annotations

import csv
import json
import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from ...report.claims import (
    NOT_REPRODUCED,
    NOT_RUN_QUICK,
    NOT_TESTABLE,
    REPRODUCED,
    claim_row,
    margin,
    margin_text,
    score,
)

DEFAULT_READING = "hydraulic"
READINGS = ("hydraulic", "pid-ki0", "force-legs")
DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw")
LINEAR = (0, 1, 2)
ANGULAR = (3, 4, 5)
#: Sect. 4's steps: 0.02 m and 2 deg, one DOF at a time
STEPS = (0.02, 0.02, 0.02, math.radians(2.0), math.radians(2.0), math.radians(2.0))
#: Fig. 7's sinusoids: (amplitude, Hz) per DOF
SINES = (
    (0.01, 1.0),
    (0.01, 2.0),
    (0.01, 1.0),
    (math.radians(1.0), 1.0),
    (math.radians(1.0), 2.0),
    (math.radians(1.0), 1.0),
)
STEP_AT = 0.1
#: s: the steps' horizon (full, --quick); the steady-state error is the mean over the last tenth
STEP_DURATION = {"full": 2.0, "quick": 0.6}
SINE_DURATION = 3.0
SINE_FIT_FROM = 1.0
PAYLOAD = 1.12
#: ideal force legs: the PD(ID) gains (assumed: a ~3 Hz heave mode), N/m, N s/m, N/(m s)
FORCE_GAINS = {"kp": 2.5e5, "kd": 5e4, "ki": 2.5e5 / 5.0, "u_limit": 1e5}
#: the printed hardware values (Sect. 4, Fig. 6): (claim, where, printed, unit, our key)
PRINTED = (
    ("max steady-state error, linear DOFs, PDGC", "0.41", "mm", ("pdgc", "max_linear_mm")),
    ("max steady-state error, linear DOFs, classical PID", "1.01", "mm", ("pid", "max_linear_mm")),
    ("max steady-state error, angular DOFs, PDGC", "0.04", "deg", ("pdgc", "max_angular_deg")),
    ("max steady-state error, angular DOFs, classical PID", "0.052", "deg", ("pid", "max_angular_deg")),
    ("steady-state error in heave, PDGC", "0.1", "mm", ("pdgc", "heave_mm")),
    ("steady-state error in heave, classical PID", "1.01", "mm", ("pid", "heave_mm")),
    ("steady-state error in yaw, PDGC", "0.03", "deg", ("pdgc", "yaw_deg")),
    ("steady-state error in yaw, classical PID", "0.052", "deg", ("pid", "yaw_deg")),
)


# -- the pieces ------------------------------------------------------------------------------
def kinematics_check(quick: bool) -> dict:
    """FK of IK over a grid of poses within the stroke: the largest pose error (m or rad)."""
    import itertools

    from ...plants.stewart.kinematics import Geometry

    geo = Geometry()
    lin = (-0.1, 0.0, 0.12) if not quick else (-0.1, 0.12)
    ang = (-0.12, 0.0, 0.15) if not quick else (-0.12, 0.15)
    worst, iters, n = 0.0, 0, 0
    for pose in itertools.product(lin, lin, lin, ang, ang, ang):
        q = np.array(pose)
        qf, it, _ = geo.forward(geo.lengths(q))
        worst = max(worst, float(np.max(np.abs(qf - q))))
        iters = max(iters, it)
        n += 1
    return {"fk_ik_max_error_m": worst, "poses": n, "max_newton_iterations": iters}


def statics() -> dict:
    from ...plants.stewart.dynamics import Dynamics
    from ...plants.stewart.params import StewartParams

    p = StewartParams()
    d = Dynamics(p)
    F = d.static_leg_forces(np.zeros(6))
    F0 = Dynamics(replace(p, leg_density=0.0)).static_leg_forces(np.zeros(6))
    return {
        "home_height_m": d.geo.h0,
        "horizontal_reach_m": d.geo.horizontal,
        "leg_force_home_N": [float(x) for x in F],
        "leg_force_home_massless_legs_N": float(F0[0]),
        "statics_formula_N": p.m_p * p.g * p.l0 / (6.0 * d.geo.h0),
        "jacobian_condition_home": float(np.linalg.cond(d.geo.jacobian(np.zeros(6)))),
        "leg_masses_kg": {"tube": p.m_t, "rod": p.m_u},
    }


def _controllers(reading: str):
    """``(hydraulic params or None, make(name, plant_model) -> controller)``."""
    from ...plants.stewart.control import PDGC, JointPID, JointPIDParams, PDGCParams
    from ...plants.stewart.hydraulics import HydraulicLegParams

    if reading in ("hydraulic", "pid-ki0"):
        hp = HydraulicLegParams()
        pid_p, pd_p = JointPIDParams(ki=0.0 if reading == "pid-ki0" else JointPIDParams().ki), PDGCParams()
    else:
        hp = None
        g = FORCE_GAINS
        pid_p = JointPIDParams(kp=g["kp"], ki=g["ki"], kd=g["kd"], u_limit=g["u_limit"])
        pd_p = PDGCParams(kp=g["kp"], kd=g["kd"], u_limit=g["u_limit"])

    def make(name, model):
        return JointPID(pid_p) if name == "pid" else PDGC(pd_p, model=model, hydraulic=hp)

    return hp, make


def _step_run(reading, ctrl, dof, duration, keep):
    from ...plants.stewart.dynamics import Dynamics
    from ...plants.stewart.params import StewartParams
    from ...plants.stewart.simulate import simulate, step_reference

    hp, make = _controllers(reading)
    r = simulate(
        make(ctrl, Dynamics(StewartParams())),
        step_reference(dof, STEPS[dof], STEP_AT),
        duration,
        hydraulic=hp,
        substeps=1,
    )
    tail = slice(int(0.9 * len(r.t)), None)
    e = r.error
    ss = abs(float(np.mean(e[tail, dof])))
    scale = 1e3 if dof in LINEAR else 180.0 / math.pi
    y = r.q[:, dof]
    peak = float(np.max(y) - STEPS[dof]) / STEPS[dof] * 100.0
    out = {
        "steady_state_error": ss * scale,
        "unit": "mm" if dof in LINEAR else "deg",
        "overshoot_pct": max(0.0, peak),
        "max_abs_command": float(np.max(np.abs(r.u))),
        "diverged": bool(r.diverged),
        "other_dofs_max_error": float(np.max(np.abs(np.delete(e[tail], dof, axis=1)))),
    }
    if keep:
        out["trace"] = (r.t, y, r.q_des[:, dof])
    return out


def _sine_run(reading, ctrl, dof, mass_scale, keep):
    from ...plants.stewart.dynamics import Dynamics
    from ...plants.stewart.params import StewartParams
    from ...plants.stewart.simulate import gain_phase, simulate, sine_reference

    hp, make = _controllers(reading)
    amp, f = SINES[dof]
    plant = replace(StewartParams(), mass_scale=mass_scale)
    r = simulate(
        make(ctrl, Dynamics(StewartParams())),
        sine_reference(dof, amp, f),
        SINE_DURATION,
        plant=plant,
        hydraulic=hp,
        substeps=1,
    )
    a, ph = gain_phase(r.t, r.q[:, dof], f, SINE_FIT_FROM)
    m = r.t >= SINE_FIT_FROM
    scale = 1e3 if dof in LINEAR else 180.0 / math.pi
    out = {
        "amplitude_dB": 20.0 * math.log10(a / amp),
        "phase_rad": ph,
        "max_abs_error": float(np.max(np.abs(r.error[m, dof]))) * scale,
        "unit": "mm" if dof in LINEAR else "deg",
        "diverged": bool(r.diverged),
    }
    if keep:
        out["trace"] = (r.t, r.q[:, dof], r.q_des[:, dof])
    return out


def _summary(steps: dict) -> dict:
    """Per controller: the steady-state error per DOF and the chapter's maxima."""
    out = {}
    for ctrl, per in steps.items():
        e = {DOFS[d]: per[d]["steady_state_error"] for d in range(6)}
        out[ctrl] = {
            **{f"{k}_{'mm' if i in LINEAR else 'deg'}": v for i, (k, v) in enumerate(e.items())},
            "max_linear_mm": max(e[DOFS[d]] for d in LINEAR),
            "max_angular_deg": max(e[DOFS[d]] for d in ANGULAR),
        }
    return out


# -- the claims -----------------------------------------------------------------------------
def _step_claims(sse: dict, steps: dict, reading: str, quick: bool = False) -> list:
    """The steady-state rows (``not run (--quick)`` on the short horizon, but stability) and the
    stability row."""
    rows = _steady_rows(sse, reading)
    if quick:
        for r in rows:
            r["verdict"] = NOT_RUN_QUICK
            r["why"] = f"the --quick horizon ({STEP_DURATION['quick']:g} s) is short of the steady state"
    return [*rows, _stable_row(steps, reading)]


def _steady_rows(sse: dict, reading: str) -> list:
    pid, pd = sse["pid"], sse["pdgc"]
    rows = []
    keys = [f"{DOFS[d]}_{'mm' if d in LINEAR else 'deg'}" for d in range(6)]
    worse = [k for k in keys if not pd[k] < pid[k]]
    rows.append(
        claim_row(
            "PDGC's steady-state error is smaller than the classical PID's in all six DOFs",
            where="Sect. 4, Figs. 5-6",
            source_value="smaller in all six (hardware)",
            ours="; ".join(f"{k} {pd[k]:.3g} vs {pid[k]:.3g}" for k in keys),
            tolerance=margin_text("direction"),
            verdict=REPRODUCED if not worse else NOT_REPRODUCED,
            reading=reading,
            why="" if not worse else f"not smaller in {', '.join(worse)}",
        )
    )
    ok = pid["heave_mm"] > max(pid["surge_mm"], pid["sway_mm"])
    rows.append(
        claim_row(
            "under the classical PID the largest linear steady-state error is in heave (gravity)",
            where="Sect. 4, Fig. 6",
            source_value="heave (1.01 mm, hardware)",
            ours=f"heave {pid['heave_mm']:.3g}, surge {pid['surge_mm']:.3g}, sway {pid['sway_mm']:.3g} mm",
            tolerance=margin_text("direction"),
            verdict=REPRODUCED if ok else NOT_REPRODUCED,
            reading=reading,
            why="" if ok else "heave's is not the largest",
        )
    )
    ok = pid["yaw_deg"] > max(pid["roll_deg"], pid["pitch_deg"])
    rows.append(
        claim_row(
            "under the classical PID the largest angular steady-state error is in yaw",
            where="Sect. 4, Fig. 6",
            source_value="yaw (0.052 deg, hardware)",
            ours=f"yaw {pid['yaw_deg']:.3g}, roll {pid['roll_deg']:.3g}, pitch {pid['pitch_deg']:.3g} deg",
            tolerance=margin_text("direction"),
            verdict=REPRODUCED if ok else NOT_REPRODUCED,
            reading=reading,
            why=""
            if ok
            else "yaw's is not the largest: gravity loads the legs alike, so the PID's sag is a heave, and a yaw step changes it least",
        )
    )
    lim = margin("zero_error").value * STEPS[2] * 1e3
    ok = pd["heave_mm"] <= lim
    rows.append(
        claim_row(
            "PDGC removes the gravity error in heave (steady-state error converges to zero)",
            where="Sect. 3 (Eq. 24-25), Sect. 4, Conclusions",
            source_value="converges to zero (0.1 mm on the rig)",
            ours=f"{pd['heave_mm']:.3g} mm",
            tolerance=margin_text("zero_error")
            + f": <= {lim:.3g} mm of the 20 mm step, over the last tenth of the horizon",
            verdict=REPRODUCED if ok else NOT_REPRODUCED,
            reading=reading,
            why="" if ok else f"{pd['heave_mm']:.3g} mm > {lim:.3g} mm",
        )
    )
    ok = pid["heave_mm"] > lim
    rows.append(
        claim_row(
            "the classical PID leaves a gravity error in heave",
            where="Sect. 1, Sect. 4",
            source_value="large steady-state error (1.01 mm on the rig)",
            ours=f"{pid['heave_mm']:.3g} mm",
            tolerance=f"beyond the 'zero_error' margin ({lim:.3g} mm, 1 % of the step) at the stated horizon",
            verdict=REPRODUCED if ok else NOT_REPRODUCED,
            reading=reading,
            why="" if ok else f"{pid['heave_mm']:.3g} mm is within {lim:.3g} mm",
        )
    )
    return rows


def _stable_row(steps: dict, reading: str) -> dict:
    div = [f"{c} {DOFS[d]}" for c, per in steps.items() for d in range(6) if per[d]["diverged"]]
    return claim_row(
        "both controllers are stable on the steps",
        where="Sect. 4",
        source_value="steady",
        ours="no run diverged" if not div else "diverged: " + ", ".join(div),
        tolerance=margin_text("stable"),
        verdict=REPRODUCED if not div else NOT_REPRODUCED,
        reading=reading,
        why="" if not div else "a run diverged",
    )


def _printed_rows(sse: dict) -> list:
    rows = []
    for claim, printed, unit, (ctrl, key) in PRINTED:
        rows.append(
            claim_row(
                claim,
                where="Sect. 4, Fig. 6",
                source_value=f"{printed} {unit}",
                ours=f"{sse[ctrl][key]:.3g} {unit} (simulation, assumed hydraulics)",
                tolerance="measured on the rig (hardware we do not have): not a target",
                verdict=NOT_TESTABLE,
                reading=DEFAULT_READING,
                why="a hardware number; its size depends on the rig's unprinted valve, leakage and friction",
            )
        )
    return rows


def _sine_claims(sines: dict | None, payload: dict | None) -> list:
    rows = []
    if sines is None:
        for claim in (
            "PDGC tracks the sinusoids better than the classical PID in all DOFs",
            "PDGC's tracking gain over the PID is largest in heave",
            "a 12 % heavier payload changes the PDGC's sinusoid amplitude by less than 1 dB",
        ):
            rows.append(
                claim_row(
                    claim,
                    where="Sect. 4, Figs. 7-8",
                    source_value="(Figs. 7-8)",
                    ours="",
                    tolerance="needs the sinusoid runs",
                    verdict=NOT_RUN_QUICK,
                )
            )
        return rows
    pid, pd = sines["pid"], sines["pdgc"]
    worse = [DOFS[d] for d in range(6) if not pd[d]["max_abs_error"] < pid[d]["max_abs_error"]]
    rows.append(
        claim_row(
            "PDGC tracks the sinusoids better than the classical PID in all DOFs",
            where="Sect. 4, Fig. 7",
            source_value="better, especially in heave",
            ours="; ".join(
                f"{DOFS[d]} {pd[d]['max_abs_error']:.3g} vs {pid[d]['max_abs_error']:.3g} {pd[d]['unit']}"
                for d in range(6)
            ),
            tolerance=margin_text("direction") + " (max |error| after the first second)",
            verdict=REPRODUCED if not worse else NOT_REPRODUCED,
            reading=DEFAULT_READING,
            why="" if not worse else f"not better in {', '.join(worse)}",
        )
    )
    gain = {d: 1.0 - pd[d]["max_abs_error"] / pid[d]["max_abs_error"] for d in LINEAR}
    best = max(gain, key=lambda d: gain[d])
    ok = best == 2
    rows.append(
        claim_row(
            "PDGC's tracking gain over the PID is largest in heave (of the linear DOFs)",
            where="Sect. 4",
            source_value="especially in heave",
            ours="relative reduction of max |error|: " + ", ".join(f"{DOFS[d]} {gain[d] * 100:.1f} %" for d in LINEAR),
            tolerance=margin_text("direction"),
            verdict=REPRODUCED if ok else NOT_REPRODUCED,
            reading=DEFAULT_READING,
            why="" if ok else f"largest in {DOFS[best]}",
        )
    )
    assert payload is not None  # the payload runs come with the sinusoid runs (sines is not None here)
    nom, heavy = payload["nominal"], payload["heavy"]
    d_db = [abs(heavy[d]["amplitude_dB"] - nom[d]["amplitude_dB"]) for d in range(6)]
    ok = max(d_db) < 1.0
    rows.append(
        claim_row(
            "a 12 % heavier payload changes the PDGC's sinusoid amplitude by less than 1 dB",
            where="Sect. 4, Fig. 8",
            source_value="0.644 vs 0.661 dB (linear), 0.154 vs 0.153 dB (angular)",
            ours="|change| " + ", ".join(f"{DOFS[d]} {d_db[d]:.3f}" for d in range(6)) + " dB",
            tolerance="< 1 dB (every attenuation the text prints is below 1 dB)",
            verdict=REPRODUCED if ok else NOT_REPRODUCED,
            reading=DEFAULT_READING,
            why="" if ok else f"{max(d_db):.3f} dB",
        )
    )
    fade = {k: max(-v[d]["amplitude_dB"] for d in LINEAR) for k, v in payload.items()}
    fade_a = {k: max(-v[d]["amplitude_dB"] for d in ANGULAR) for k, v in payload.items()}
    lag = [heavy[d]["phase_rad"] - nom[d]["phase_rad"] for d in range(6)]
    amp = " (negative: amplified)"
    for claim, printed, ours in (
        ("max amplitude fading, linear DOFs, 112 % mass", "0.644 dB", f"{fade['heavy']:.3f} dB" + amp),
        ("max amplitude fading, angular DOFs, 112 % mass", "0.154 dB", f"{fade_a['heavy']:.3f} dB" + amp),
        ("max amplitude fading, linear DOFs, initial mass", "0.661 dB", f"{fade['nominal']:.3f} dB" + amp),
        ("max amplitude fading, angular DOFs, initial mass", "0.153 dB", f"{fade_a['nominal']:.3f} dB" + amp),
        ("max extra phase delay with 112 % mass, linear DOFs", "0.14 rad", f"{-min(lag[d] for d in LINEAR):.4f} rad"),
        (
            "max extra phase delay with 112 % mass, angular DOFs",
            "0.023 rad",
            f"{-min(lag[d] for d in ANGULAR):.4f} rad",
        ),
    ):
        rows.append(
            claim_row(
                claim,
                where="Sect. 4, Fig. 8",
                source_value=printed,
                ours=ours + " (simulation)",
                tolerance="measured on the rig: not a target",
                verdict=NOT_TESTABLE,
                reading=DEFAULT_READING,
                why="a hardware number (which sinusoid it is from is not said)",
            )
        )
    return rows


def _kinematics_row(kin: dict) -> dict:
    ok = kin["fk_ik_max_error_m"] < 1e-7
    return claim_row(
        "Newton-Raphson forward kinematics is accurate to better than 1e-7 m",
        where="Sect. 4 (ref. [29])",
        source_value="< 1e-7 m",
        ours=f"{kin['fk_ik_max_error_m']:.2e} over {kin['poses']} poses",
        tolerance="the printed bound",
        verdict=REPRODUCED if ok else NOT_REPRODUCED,
        reading=DEFAULT_READING,
        why="" if ok else "above the bound",
    )


# -- the study --------------------------------------------------------------------------------
def reproduce(out: Path, quick: bool = False, progress=None):
    from ...core import progress as P

    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    say = progress or (lambda msg: None)
    kin = kinematics_check(quick)
    st = statics()
    dur = STEP_DURATION["quick" if quick else "full"]
    readings = (DEFAULT_READING,) if quick else READINGS
    jobs = [("step", rd, c, d) for rd in readings for c in ("pid", "pdgc") for d in range(6)]
    if not quick:
        jobs += [("sine", DEFAULT_READING, c, d) for c in ("pid", "pdgc") for d in range(6)]
        jobs += [("heavy", DEFAULT_READING, "pdgc", d) for d in range(6)]
    bar = P.bar(len(jobs), None, desc="ch05 runs")
    steps: dict = {rd: {"pid": {}, "pdgc": {}} for rd in readings}
    sines: dict | None = None if quick else {"pid": {}, "pdgc": {}}
    heavy: dict = {}
    try:
        for i, (kind, rd, c, d) in enumerate(jobs):
            say(f"[{i + 1}/{len(jobs)}] {kind} {DOFS[d]} {c} ({rd})")
            if kind == "step":
                steps[rd][c][d] = _step_run(rd, c, d, dur, keep=rd == DEFAULT_READING)
            elif kind == "sine":
                assert sines is not None
                sines[c][d] = _sine_run(rd, c, d, 1.0, keep=True)
            else:
                heavy[d] = _sine_run(rd, c, d, PAYLOAD, keep=False)
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    sse = {rd: _summary(steps[rd]) for rd in readings}
    payload_runs = None if sines is None else {"nominal": sines["pdgc"], "heavy": heavy}
    rows = [_kinematics_row(kin)]
    for rd in readings:
        rows += _step_claims(sse[rd], steps[rd], rd, quick)
    rows += _printed_rows(sse[DEFAULT_READING])
    rows += _sine_claims(sines, payload_runs)
    sc = score(rows, DEFAULT_READING)

    def strip(d):
        return {k: v for k, v in d.items() if k != "trace"}

    payload = {
        "study": "ch05",
        "default_reading": DEFAULT_READING,
        "kinematics": kin,
        "statics": st,
        "steady_state_error": sse[DEFAULT_READING],
        "steady_state_error_by_reading": sse,
        "printed_hardware": {claim: f"{v} {u}" for claim, v, u, _ in PRINTED},
        "steps": {
            rd: {c: {DOFS[d]: strip(r) for d, r in per.items()} for c, per in steps[rd].items()} for rd in readings
        },
        "sines": None
        if sines is None
        else {c: {DOFS[d]: strip(r) for d, r in per.items()} for c, per in sines.items()},
        "payload": None
        if payload_runs is None
        else {k: {DOFS[d]: strip(r) for d, r in v.items()} for k, v in payload_runs.items()},
        "horizon_s": dur,
        "claims": rows,
        "claims_score": sc,
        "quick": quick,
    }
    _csv(out, sse, payload)
    from .report import write_report

    paths = write_report(payload, steps[DEFAULT_READING], sines, out)
    payload["report_md"] = str(paths["report_md"])
    payload["report_html"] = str(paths["report_html"])
    payload["wall_s"] = time.perf_counter() - t0
    (out / "ch05.json").write_text(json.dumps(payload, indent=1, default=float))
    pid, pd = sse[DEFAULT_READING]["pid"], sse[DEFAULT_READING]["pdgc"]
    text = (
        f"report: {paths['report_md']} (and report.html)\n"
        f"kinematics: FK(IK) max error {kin['fk_ik_max_error_m']:.2e} over {kin['poses']} poses; "
        f"home height {st['home_height_m']:.4f} m, leg force at home {st['leg_force_home_N'][0]:.1f} N\n"
        f"steady-state error ({DEFAULT_READING}, {dur:g} s): PID heave {pid['heave_mm']:.3g} mm, yaw {pid['yaw_deg']:.3g} deg; "
        f"PDGC heave {pd['heave_mm']:.3g} mm, yaw {pd['yaw_deg']:.3g} deg (rig: 1.01 / 0.052 and 0.1 / 0.03)\n"
        f"claims: {sc['text']}; wall {payload['wall_s']:.1f} s"
    )
    return payload, text


def _csv(out: Path, sse: dict, payload: dict) -> None:
    with open(out / "steady_state_error.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["reading", "controller", "dof", "steady_state_error", "unit"])
        for rd, per in sse.items():
            for c, v in per.items():
                for d in range(6):
                    unit = "mm" if d in LINEAR else "deg"
                    w.writerow([rd, c, DOFS[d], f"{v[f'{DOFS[d]}_{unit}']:.6g}", unit])
    if payload["sines"] is not None:
        with open(out / "sinusoids.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["case", "dof", "amplitude_dB", "phase_rad", "max_abs_error", "unit"])
            cases = {**payload["sines"], **{f"pdgc-{k}": v for k, v in payload["payload"].items()}}
            for c, per in cases.items():
                for dof, r in per.items():
                    w.writerow(
                        [
                            c,
                            dof,
                            f"{r['amplitude_dB']:.6g}",
                            f"{r['phase_rad']:.6g}",
                            f"{r['max_abs_error']:.6g}",
                            r["unit"],
                        ]
                    )
