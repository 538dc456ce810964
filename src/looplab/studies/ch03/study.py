"""Chapter 3's reproduction: passive against PID against PID + roll-moment rejection (RMR) on the
14-DOF vehicle (plant ``vehicle``) in a 180 deg step steer at 50 km/h and a synthetic double
lane change at 80 km/h (:mod:`looplab.plants.vehicle.manoeuvres`), 10 s each at the 0.01 s step;
peaks and RMS of roll angle, roll rate, body vertical acceleration and heave; the claims table
(docs/claims.md); the chapter's Heun beside the engine's RK4 and its convergence check; a Monte
Carlo over the adopted and assumed parameters.

The chapter prints no result number (Figs. 22-29 are traces). Its claims: PID + RMR < PID <
passive on all four signals in both manoeuvres (Sect. 4: the ARC "reduces" each), and in the DLC
the RMR's benefit on ride (vertical acceleration, heave) is "minor".

**Named before anything runs:**

* default reading ``literal``: Eqs. 43-44 as printed, each outside actuator ``M_r / (w/2)``
  (together 2 M_r); the other readings (``half``: M_r; ``antisymmetric``: M_r with no net heave
  force) are rows of their own;
* the measures: every trace through the chapter's 5 Hz fifth-order Butterworth (zero phase, as
  post-processing); roll angle, roll rate and heave judged on the peak of |x|, the vertical
  acceleration on its RMS over the run (a ride measure: its peak is one wheel-hop spike);
* a "reduces" is the ``direction`` margin (no noise: a deterministic run); "minor" the
  ``slight`` margin (an improvement of more than 0 and less than 10 %);
* the Monte Carlo: a reading reproduces the ordering where more than half of its draws do.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from ...report.claims import NOT_REPRODUCED, NOT_RUN_QUICK, REPRODUCED, claim_row, margin_text, score
from .filtering import BUTTER, butter

DEFAULT_READING = "literal"
READINGS = ("literal", "half", "antisymmetric")
#: (label, registered controller, settings)
CONTROLLERS: tuple[tuple[str, str, dict], ...] = (
    ("passive", "passive", {}),
    ("pid", "pid-arc", {}),
    ("pid_rmr", "pid-rmr", {}),
)
MANOEUVRES = {"step_steer": "step-steer", "dlc": "dlc"}
#: the four signals of Figs. 22-29: (key, words, measure used for the claim)
SIGNALS = (
    ("roll_peak_deg", "roll angle", "peak"),
    ("roll_rate_peak_deg_s", "roll rate", "peak"),
    ("heave_acc_rms_m_s2", "body vertical acceleration", "RMS"),
    ("heave_peak_mm", "heave", "peak"),
)
#: the Monte Carlo's ranges over the adopted and assumed values (uniform); text values stay
MC_RANGES = {
    "m_u": (25.0, 40.0),
    "K_t": (150e3, 230e3),
    "I_yy": (1000.0, 1700.0),
    "h_rc": (0.0, 0.15),
    "K_mu": (0.06, 0.18),
    "steering_ratio": (15.0, 21.0),
    "tau_p": (0.02, 0.10),
    "tau_acc": (0.002, 0.01),
}
MC_DRAWS = {"full": 8, "quick": 0}
MC_SEED = 3


def measures(t, sig) -> dict:
    """Peaks and RMS of the four signals, filtered (module docstring), plus the path's."""
    fs = 1.0 / (t[1] - t[0])
    phi = np.degrees(butter(sig["phi"], fs))
    rate = np.degrees(butter(sig["phi_dot"], fs))
    acc = butter(sig["Z_s_ddot"], fs)
    z = 1000.0 * butter(sig["Z_s"], fs)

    def rms(x):
        return float(np.sqrt(np.mean(np.square(x))))

    return {
        "roll_peak_deg": float(np.max(np.abs(phi))),
        "roll_rms_deg": rms(phi),
        "roll_rate_peak_deg_s": float(np.max(np.abs(rate))),
        "roll_rate_rms_deg_s": rms(rate),
        "heave_acc_rms_m_s2": rms(acc),
        "heave_acc_peak_m_s2": float(np.max(np.abs(acc))),
        "heave_peak_mm": float(np.max(np.abs(z))),
        "heave_rms_mm": rms(z),
        "a_y_peak_m_s2": float(np.max(np.abs(sig["a_y"]))),
        "yaw_rate_peak_deg_s": float(np.degrees(np.max(np.abs(sig["r"])))),
        "lateral_offset_max_m": float(np.max(np.abs(sig["Y"]))),
        "speed_end_km_h": float(3.6 * sig["v_x"][-1]),
    }


def _records(controller, settings, manoeuvre, plant_changes=None, reading=DEFAULT_READING, duration=None):
    from ... import registry as R

    pm = R.plant("vehicle")
    cm = R.controller(controller, pm)
    cp = cm.Params(**settings, **({"rmr": reading} if controller == "pid-rmr" else {}))
    sc = pm.scenario_named(manoeuvre)
    if duration is not None:  # a shorter run (the tests'); the manoeuvre's signal is 10 s
        sc = replace(sc, duration=duration)
    return pm, cm, pm.params(**(plant_changes or {})), cp, sc


def run(controller, settings, manoeuvre, backend, plant_changes=None, reading=DEFAULT_READING, duration=None):
    pm, cm, pp, cp, sc = _records(controller, settings, manoeuvre, plant_changes, reading, duration)
    r = pm.simulate(pp, cm, cp, sc, backend=backend)
    t = np.asarray(r.time)
    keep = ("phi", "phi_dot", "Z_s_ddot", "Z_s", "a_y", "r", "X", "Y", "psi", "v_x", "delta_sw")
    sig = {k: np.asarray(r.signals[k]) for k in keep}
    sig.update({f"u_{c}": np.asarray(r.signals[f"F_p_{c}"]) for c in ("fl", "fr", "rl", "rr")})
    out = {"status": r.metrics["status"], **measures(t, sig)}
    out["trace"] = {"t": t, **sig}
    return out


def _ran(n: int = 1) -> None:
    """A run done, for nobody (a call outside :func:`reproduce` draws no bar)."""


def heun_check(backend, ran=_ran) -> dict:
    """The chapter's Heun at 0.01 s against the engine's RK4 at 0.01 s and 0.0025 s (the step
    steer, each controller): the largest roll difference, and whether Heun stayed bounded."""
    from .heun import heun_run

    out = {}
    for label, ctrl, settings in CONTROLLERS:
        pm, cm, pp, cp, sc = _records(ctrl, settings, "step-steer")
        plant = sc.initial_state(pm.system(pp))  # rolling at the manoeuvre's speed
        c = cm.build(cp, plant, sc.Ts)
        _, y, ok = heun_run(plant, c, np.asarray(sc.signal), sc.signal_dt, sc.duration)
        fine = pm.simulate(pp, cm, cp, replace(sc, substeps=4), backend=backend)
        coarse = pm.simulate(pp, cm, cp, sc, backend=backend)
        ran(HEUN_RUNS)
        iphi = plant.outputs.index("phi")
        ref = np.asarray(fine.signals["phi"])
        n = min(len(ref), len(y))
        rec = {
            "heun_bounded": bool(ok),
            "rk4_max_roll_error_deg": float(np.degrees(np.max(np.abs(np.asarray(coarse.signals["phi"]) - ref)))),
        }
        rec["heun_max_roll_error_deg"] = float(np.degrees(np.nanmax(np.abs(y[:n, iphi] - ref[:n])))) if ok else math.inf
        out[label] = rec
    return out


def step_check(backend, ran=_ran) -> dict:
    """The engine's convergence check (1x, 2x, 4x inner RK4 steps) of PID + RMR in the step steer."""
    pm, cm, pp, cp, sc = _records("pid-rmr", {}, "step-steer")
    chk = pm.step_check(pp, cm, cp, sc, backend=backend)
    ran(STEP_CHECK_RUNS)
    return {k: chk[k] for k in ("substeps", "integrator", "observed_order", "error_estimate", "tolerance", "ok")}


def tyre_figures() -> dict:
    from ...plants.vehicle import VehicleParams
    from ...plants.vehicle.tyre import calspan_forces

    p = VehicleParams()
    t = p.tyre_vector()
    fz = p.M * 9.81 / 4.0
    _, fy = calspan_forces(fz, 1e-6, 0.0, 0.0, t)
    loads = p.static_loads
    return {
        "cornering_stiffness_N_per_rad_at_2256N": fy / 1e-6,
        "cornering_stiffness_N_per_rad_front_static": calspan_forces(loads[0], 1e-6, 0.0, 0.0, t)[1] / 1e-6,
        "cornering_stiffness_N_per_rad_rear_static": calspan_forces(loads[2], 1e-6, 0.0, 0.0, t)[1] / 1e-6,
        "peak_lateral_force_N_at_2256N": max(calspan_forces(fz, math.radians(a), 0.0, 0.0, t)[1] for a in range(1, 30)),
        "roll_stiffness_N_m_per_rad": p.roll_stiffness,
        "roll_gradient_deg_per_g": math.degrees(p.roll_gradient() * 9.81),
        "actuator_force_limit_N": p.f_max,
        "sprung_mass_kg": p.m_s,
    }


def _ordered(m, a, b) -> bool:
    return bool(m[a] < m[b])


def claims(runs, reading, origin="source") -> list:
    rows = []
    for man, d in runs.items():
        where = "Sect. 4, Figs. 22-25" if man == "step_steer" else "Sect. 4, Figs. 26-29"
        for key, words, how in SIGNALS:
            for better, worse in (("pid_rmr", "pid"), ("pid", "passive")):
                a, b = d[better][key], d[worse][key]
                ok = a < b
                rows.append(
                    claim_row(
                        f"{_label(better)} gives a lower {words} ({how}) than {_label(worse)} ({man.replace('_', ' ')})",
                        where=where,
                        source_value="lower (traces; no number printed)",
                        ours=f"{a:.4g} vs {b:.4g}",
                        tolerance=margin_text("direction"),
                        verdict=REPRODUCED if ok else NOT_REPRODUCED,
                        reading=reading,
                        origin=origin,
                        why="" if ok else f"{words}: {a:.4g} ({_label(better)}) against {b:.4g} ({_label(worse)})",
                    )
                )
        if man == "dlc":
            for key, words, how in SIGNALS[2:]:
                a, b = d["pid_rmr"][key], d["pid"][key]
                rel = (b - a) / b if b else 0.0
                ok = 0.0 < rel < 0.10
                rows.append(
                    claim_row(
                        f"in the DLC the RMR's benefit on {words} ({how}) is minor (PID + RMR against PID)",
                        where="Sect. 4 (DLC)",
                        source_value="minor",
                        ours=f"{100 * rel:+.3g} % ({a:.4g} vs {b:.4g})",
                        tolerance=margin_text("slight"),
                        verdict=REPRODUCED if ok else NOT_REPRODUCED,
                        reading=reading,
                        origin=origin,
                        why="" if ok else f"the RMR changes {words} by {100 * rel:+.3g} % (better > 0)",
                    )
                )
    return rows


def _label(k):
    return {"passive": "passive", "pid": "PID", "pid_rmr": "PID + RMR"}[k]


def monte_carlo(backend, draws, ran=_ran, phase=lambda text: None, duration=None) -> dict:
    """``draws`` plants drawn from :data:`MC_RANGES`, each manoeuvre and controller on each
    (``duration``: shorter runs, the tests'; None: the manoeuvres' 10 s)."""
    from ...engine.distributed import map_draws

    rng = np.random.default_rng(MC_SEED)
    counts = {(man, key): 0 for man in MANOEUVRES for key, _, _ in SIGNALS}
    samples = []
    plants = [{k: float(rng.uniform(*r)) for k, r in MC_RANGES.items()} for _ in range(draws)]
    # every draw's runs: here one after the other, or Dask tasks under 'reproduce --scheduler'
    each = [(man, lab) for man in MANOEUVRES for lab, _, _ in CONTROLLERS]
    jobs = [
        (c, s, sc, backend, ch, DEFAULT_READING, duration)
        for ch in plants
        for sc in MANOEUVRES.values()
        for _, c, s in CONTROLLERS
    ]
    per_draw = map_draws(run, jobs, len(each), lambda: ran(1), phase)
    for ch, results in zip(plants, per_draw, strict=True):
        rec: dict = {"plant": ch}
        got = dict(zip(each, results, strict=True))
        for man in MANOEUVRES:
            m = {lab: got[(man, lab)] for lab, _, _ in CONTROLLERS}
            for key, _, _ in SIGNALS:
                ok = m["pid_rmr"][key] < m["pid"][key] < m["passive"][key]
                counts[(man, key)] += ok
                rec[f"{man}.{key}"] = [m[lab][key] for lab in ("passive", "pid", "pid_rmr")]
        samples.append(rec)
    rows = []
    for (man, key), k in counts.items():
        words = next(w for kk, w, _ in SIGNALS if kk == key)
        if draws == 0:
            verdict, ours, why = NOT_RUN_QUICK, "not run", ""
        else:
            ok = k > draws / 2
            verdict = REPRODUCED if ok else NOT_REPRODUCED
            ours = f"ordered in {k} of {draws} draws"
            why = "" if ok else f"the ordering holds in only {k} of {draws} draws"
        rows.append(
            claim_row(
                f"PID + RMR < PID < passive on {words} ({man.replace('_', ' ')}) over the adopted and assumed values",
                where="Sect. 4 (the ordering); our Monte Carlo",
                source_value="lower (no number printed)",
                ours=ours,
                tolerance=margin_text("direction") + "; more than half of the draws (unprinted values)",
                verdict=verdict,
                reading="monte-carlo",
                origin="looplab",
                why=why,
            )
        )
    return {
        "draws": draws,
        "seed": MC_SEED,
        "ranges": MC_RANGES,
        "ordered": {f"{m}.{k}": v for (m, k), v in counts.items()},
        "samples": samples,
        "rows": rows,
    }


#: the simulations of :func:`heun_check` per controller (Heun, RK4 coarse and fine) and of
#: :func:`step_check` (1x, 2x and 4x inner steps): what they add to the bar over the runs
HEUN_RUNS = 3
STEP_CHECK_RUNS = 3


def _counted(ran, result):
    ran(1)
    return result


def run_count(quick: bool) -> int:
    """The runs :func:`reproduce` makes (the length of its bar)."""
    n = len(MANOEUVRES) * len(CONTROLLERS)
    if not quick:
        n += (len(READINGS) - 1) * len(MANOEUVRES)  # PID + RMR under each other reading
        n += MC_DRAWS["full"] * len(MANOEUVRES) * len(CONTROLLERS)
        n += HEUN_RUNS * len(CONTROLLERS) + STEP_CHECK_RUNS
    return n


def _strip(runs):
    return {m: {c: {k: v for k, v in r.items() if k != "trace"} for c, r in d.items()} for m, d in runs.items()}


def reproduce(out: Path, quick: bool = False, backend: str = "python", duration: float | None = None):
    """The study; ``duration`` shortens the manoeuvres' runs (None: the chapter's 10 s)."""
    from ...core import progress

    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tyre = tyre_figures()
    # a bar over the runs at a terminal (none under --json, in a pipe or a library call), the
    # phase beside it; closed on Ctrl-C too, so that "looplab: interrupted" has a line of its own
    bar = None

    def ran(n: int = 1) -> None:
        if bar is not None:
            bar.update(n)

    def phase(text: str) -> None:
        if bar is not None:
            # drawn now only once the bar shows: tqdm's refresh ignores the bar's delay, and a bar
            # drawn before its delay is not cleared by close (nor before "looplab: interrupted")
            bar.set_postfix_str(text, refresh=bar.last_print_t >= bar.start_t + bar.delay)

    try:
        bar = progress.bar(run_count(quick), None, desc="ch03 runs")
        runs = {}
        for man, sc in MANOEUVRES.items():
            phase(f"{man.replace('_', ' ')}, reading {DEFAULT_READING}")
            runs[man] = {lab: _counted(ran, run(c, s, sc, backend, duration=duration)) for lab, c, s in CONTROLLERS}
        rows = claims(runs, DEFAULT_READING)
        other = {}
        if not quick:
            for reading in READINGS[1:]:
                phase(f"PID + RMR, reading {reading}")
                rr = {man: dict(runs[man]) for man in MANOEUVRES}
                for man, sc in MANOEUVRES.items():
                    rr[man]["pid_rmr"] = _counted(ran, run("pid-rmr", {}, sc, backend, reading=reading))
                other[reading] = {m: {k: v for k, v in d["pid_rmr"].items() if k != "trace"} for m, d in rr.items()}
                rows += claims(rr, reading)
        mc = monte_carlo(backend, MC_DRAWS["quick" if quick else "full"], ran, phase)
        rows += mc["rows"]
        solver = {}
        if not quick:
            phase("Heun against RK4, step check")
            solver = {"heun": heun_check(backend, ran), "rk4_step_check": step_check(backend, ran)}
    finally:
        if bar is not None:
            bar.close()
    scored = score(rows, DEFAULT_READING)
    payload = {
        "study": "ch03",
        "default_reading": DEFAULT_READING,
        "tyre": tyre,
        "manoeuvres": {**_strip(runs)},
        "other_readings": other,
        "filter": BUTTER,
        "solver": solver,
        "monte_carlo": {k: v for k, v in mc.items() if k != "rows"},
        "claims": rows,
        "claims_score": scored,
        "quick": quick,
        "wall_s": 0.0,
    }
    from .report import write_report

    paths = write_report(payload, runs, out)
    payload["report_md"] = str(paths["report_md"])
    payload["wall_s"] = time.perf_counter() - t0
    (out / "ch03.json").write_text(json.dumps(payload, indent=1, default=float))
    ss, dl = runs["step_steer"], runs["dlc"]
    text = (
        f"report: {paths['report_md']}\n"
        f"tyre: C_alpha at 2256 N {tyre['cornering_stiffness_N_per_rad_at_2256N']:.5g} N/rad; roll gradient "
        f"{tyre['roll_gradient_deg_per_g']:.3g} deg/g\n"
        + "".join(
            f"{name}: roll peak passive/PID/PID+RMR {d['passive']['roll_peak_deg']:.3g}/{d['pid']['roll_peak_deg']:.3g}/"
            f"{d['pid_rmr']['roll_peak_deg']:.3g} deg\n"
            for name, d in (("step steer", ss), ("DLC", dl))
        )
        + f"claims: {scored['text']}"
    )
    return payload, text
