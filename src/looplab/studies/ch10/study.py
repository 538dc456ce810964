"""Chapter 10's reproduction: model checks, the valve's figures, and the controllers under the
dead zone on step and sinusoid tracking, with and without load; the claims table (docs/claims.md).

The chapter prints no result number: its claims are qualitative ("the pre-compensation of a
hybrid fuzzy PID controller gives the most satisfying results of rise time, overshoot, and
steady state error", against the conventional hybrid fuzzy PID). Each is a ``direction`` row.

**Default reading** (named before anything runs): the linear model of Eqs. 1-5
(``plant.model="linear"``), Table 2's empty cells as no rule, the switch on ``|e'|`` with the
PID keeping its own ``u(k-1)``, Eq. 24 with ``K_1 y'_m`` as printed: the text read literally
where it is explicit, the assumed values of docs/ch10.md elsewhere. The other readings are rows
of their own.
"""

from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from ...report.claims import NOT_REPRODUCED, REPRODUCED, claim_row, margin_text, score

DEFAULT_READING = "literal"
#: readings: controller settings of the proposed scheme
READINGS = {
    "literal": {},
    "switch-on-e": {"switch_on": "e"},
    "empty-zero": {"empty": "zero"},
    "bumpless": {"switch": "bumpless"},
    # the switch on |e| and a De universe three times wider (6 V/s at its edge): where the claim holds
    "switch-on-e-wide-de": {"switch_on": "e", "de_span": 0.03},
}
#: the controllers compared (name, registered controller, settings)
CONTROLLERS: tuple[tuple[str, str, dict[str, object]], ...] = (
    ("PID (Eq. 8)", "pid-eq8", {}),
    ("pre-compensated PID (Eqs. 9-15)", "precomp-pid", {}),
    ("hybrid fuzzy PID (Fig. 9)", "hybrid-fuzzy-pid", {"precompensate": False}),
    ("pre-compensated hybrid fuzzy PID (Fig. 14)", "hybrid-fuzzy-pid", {}),
)
#: the load case (assumed): an added 10 kg and 200 N against extension
LOAD = {"load_mass": 10.0, "F_L": 200.0}
#: inner RK4 steps per period in the study's runs: the switching controllers make the loop
#: sensitive to the step (the switching instants move), so twice the plant's default; the
#: payload's "step_check" gives the engine's convergence check of both hybrids at it
SUBSTEPS = 40
STEP = (3.0, 7.0)  # V: 60 -> 140 mm (assumed; the text's square wave has no printed levels)
SINE = {"offset": 5.0, "amplitude": 2.0, "frequency": 0.25}


def model_checks() -> dict:
    import control

    from ...controllers import hybrid_fuzzy_pid as H
    from ...engine.frame import F_R, N_FRAME
    from ...plants.fluid_power import dead_zone, dead_zone_inverse
    from ...plants.hydraulic_cylinder import HydraulicCylinderParams, hydraulic_cylinder_plant

    p = HydraulicCylinderParams()
    w = np.logspace(0, 4, 200)
    g_ss = np.ravel(control.frequency_response(p.state_space(), w).complex)
    g_tf = np.ravel(control.frequency_response(p.transfer(), w).complex)
    ss_err = float(np.max(np.abs(g_ss - g_tf) / np.abs(g_tf)))
    plant = hydraulic_cylinder_plant(p)
    prm = H.HybridFuzzyPIDParams(kp=5.6, ki=0.07, kd=1.3, precompensate=False)
    e = np.sin(np.linspace(0, 6, 300)) * 0.8 + 0.1
    us = []
    for form in ("pid-eq8", "precomp-pid"):
        c = H.hybrid_fuzzy_pid(prm, 0.005, plant, form)
        s, fr, u, out = c.state0.copy(), np.zeros((N_FRAME, 2)), np.zeros(1), []
        for x in e:
            fr[F_R, 0] = x
            c.step(s, c.params, fr, u)
            out.append(u[0])
        us.append(np.array(out))
    d, m = p.dead_zone, p.coefficients()["m"]
    v = np.linspace(-10, 10, 2001)
    v = v[v != 0]
    dz = max(abs(dead_zone(dead_zone_inverse(x, d, m), d, m) - x) for x in v)
    uu = np.concatenate([np.linspace(-10, -d - 1e-3, 500), np.linspace(d + 1e-3, 10, 500)])
    dz = max(dz, max(abs(dead_zone_inverse(dead_zone(x, d, m), d, m) - x) for x in uu))
    return {
        "state_space_equals_tf_max_error": ss_err,
        "eq15_equals_eq8_max_error": float(np.max(np.abs(us[0] - us[1]))),
        "dead_zone_inverse_max_error": float(dz),
    }


def valve_figures() -> dict:
    from ...plants.hydraulic_cylinder import HydraulicCylinderParams

    p = HydraulicCylinderParams()
    c = p.coefficients()
    return {
        "q_full_open_no_load_lpm": p.q_full_open() / (1e-3 / 60.0),
        "omega_h_rad_s": c["omega_h"],
        "zeta_h": c["zeta_h"],
        "v_max_m_s": p.q_full_open() / p.area_a,
        "Kq_m3_s_per_V": c["Kq"],
        "Kc_m3_s_per_Pa": c["Kc"],
        "Ctp_m3_s_per_Pa": c["Ctp"],
    }


#: Monte Carlo over the assumed values (uniform ranges; docs/ch10.md): draws, full and --quick
MC_RANGES = {"beta": (0.7e9, 1.5e9), "mass": (0.5, 2.0), "B": (100.0, 400.0), "dead_zone": (1.0, 3.0)}
MC_DRAWS = {"full": 12, "quick": 3}
MC_SEED = 10


def _run(ctrl, settings, case, load, duration, backend, reading, plant_changes=None):
    from ... import registry as R
    from ...engine.mimo import simulate_system
    from ...engine.references import sine, steps

    pm = R.plant("hydraulic-cylinder")
    cm = R.controller(ctrl, pm)
    pp = pm.params(load_mass=LOAD["load_mass"] if load else 0.0, y0=STEP[0] / 50.0, **(plant_changes or {}))
    cp = replace(cm.Params(), **settings, **(READINGS[reading] if ctrl == "hybrid-fuzzy-pid" else {}))
    sc = replace(
        pm.scenario(),
        duration=duration,
        substeps=SUBSTEPS,
        disturbances=((0.0, duration + 1.0, LOAD["F_L"], "F_L"),) if load else (),
    )
    plant, c, ref, run, sens, dist = pm.records(pp, cm, cp, sc)
    if case == "sine":
        ref = sine(plant.outputs, {"y_pot": SINE})
        plant = replace(plant, x0=np.array([SINE["offset"] / 50.0, 0.0, 0.0]))
    else:
        ref = steps(plant.outputs, {"y_pot": STEP[1]})
    r = simulate_system(plant, c, ref, run, sens, dist, backend=backend)
    t = np.asarray(r.time)
    y = np.asarray(r.signals["y_pot"])
    yr = np.asarray(r.signals["y_pot_ref"])
    e = yr - y
    tail = slice(int(0.9 * len(t)), None)
    out = {"status": r.metrics["status"], "iae": r.metrics["outputs"]["y_pot"]["iae"]}
    if case == "step":
        h = STEP[1] - STEP[0]
        frac = (y - STEP[0]) / h
        i10 = np.argmax(frac >= 0.1) if np.any(frac >= 0.1) else None
        i90 = np.argmax(frac >= 0.9) if np.any(frac >= 0.9) else None
        out["rise_time_s"] = float(t[i90] - t[i10]) if i10 is not None and i90 is not None else float("inf")
        out["overshoot_pct"] = float(max(0.0, (y.max() - STEP[1]) / h * 100.0))
        out["steady_state_error_V"] = float(np.mean(np.abs(e[tail])))
    else:
        out["max_abs_error_V"] = float(np.max(np.abs(e[len(t) // 4 :])))
        out["mean_abs_error_V"] = float(np.mean(np.abs(e[len(t) // 4 :])))
    out["trace"] = {"t": t, "y": y, "r": yr, "u": np.asarray(r.signals["u"])}
    return out


def reproduce(out: Path, quick: bool = False, backend: str = "numba", readings=None):
    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    duration = 2.0 if quick else 4.0
    checks = model_checks()
    valve = valve_figures()
    runs: dict = {}
    for case in ("step", "sine"):
        for load in (False, True):
            key = f"{case}{'-load' if load else ''}"
            runs[key] = {}
            for label, ctrl, settings in CONTROLLERS:
                runs[key][label] = _run(ctrl, settings, case, load, duration, backend, DEFAULT_READING)
    rows = _claims(runs, DEFAULT_READING) + _additions(runs)
    other = {}
    for reading in (
        readings if readings is not None else ([] if quick else [r for r in READINGS if r != DEFAULT_READING])
    ):
        rr: dict[str, dict[str, dict]] = {"step": {}}  # case -> controller label -> run
        for label, ctrl, settings in CONTROLLERS[2:]:
            rr["step"][label] = _run(ctrl, settings, "step", False, duration, backend, reading)
        other[reading] = rr
        rows += _claims(rr, reading, cases=("step",))
    mc = monte_carlo(duration, backend, MC_DRAWS["quick" if quick else "full"])
    checks_step = step_checks(duration, backend)
    rows += mc["rows"]
    sc = score(rows, DEFAULT_READING)
    payload = {
        "study": "ch10",
        "model_checks": checks,
        "valve": valve,
        "default_reading": DEFAULT_READING,
        "runs": {k: {c: {m: v for m, v in r.items() if m != "trace"} for c, r in d.items()} for k, d in runs.items()},
        "monte_carlo": {k: v for k, v in mc.items() if k != "rows"},
        "step_check": checks_step,
        "claims": rows,
        "claims_score": sc,
        "quick": quick,
        "wall_s": time.perf_counter() - t0,
    }
    from .report import write_report

    paths = write_report(payload, runs, out)
    payload["report_md"] = str(paths["report_md"])
    (out / "ch10.json").write_text(json.dumps(payload, indent=1, default=float))
    text = (
        f"report: {paths['report_md']}\n"
        f"model checks: " + ", ".join(f"{k} {v:.2e}" for k, v in checks.items()) + "\n"
        f"valve: full-open no-load flow {valve['q_full_open_no_load_lpm']:.4g} l/min, omega_h {valve['omega_h_rad_s']:.4g} rad/s\n"
        f"claims: {sc['text']}"
    )
    return payload, text


def step_checks(duration, backend) -> dict:
    """The engine's convergence check (1x, 2x, 4x the inner steps) of the step run of both hybrids."""
    from ... import registry as R

    pm = R.plant("hydraulic-cylinder")
    cm = R.controller("hybrid-fuzzy-pid", pm)
    sc = replace(pm.scenario(), duration=duration, substeps=SUBSTEPS)
    out = {}
    for label, pre in ((PROPOSED, True), (CONVENTIONAL, False)):
        chk = pm.step_check(pm.params(y0=STEP[0] / 50.0), cm, cm.Params(precompensate=pre), sc, backend=backend)
        out[label] = {
            k: chk[k] for k in ("substeps", "integrator", "observed_order", "error_estimate", "tolerance", "ok")
        }
    return out


def monte_carlo(duration, backend, draws):
    """The step without load under the default reading, the assumed plant values drawn from
    :data:`MC_RANGES`: per metric, in how many draws the proposed scheme beats the conventional
    hybrid (a row per metric: reproduced where more than half do, docs/claims.md)."""
    from ...engine.distributed import map_runs

    rng = np.random.default_rng(MC_SEED)
    wins = {m: 0 for m in ("rise_time_s", "overshoot_pct", "steady_state_error_V")}
    samples = []
    plants = [{k: float(rng.uniform(*r)) for k, r in MC_RANGES.items()} for _ in range(draws)]
    # both hybrids per draw: here one after the other, or Dask tasks under 'reproduce --scheduler'
    pair = ({}, {"precompensate": False})
    jobs = [
        ("hybrid-fuzzy-pid", s, "step", False, duration, backend, DEFAULT_READING, ch) for ch in plants for s in pair
    ]
    res = map_runs(_run, jobs)
    for i, ch in enumerate(plants):
        a, b = res[2 * i], res[2 * i + 1]
        rec = {"plant": ch}
        for m in wins:
            better = _better(m, a[m], b[m])
            wins[m] += better
            rec[m] = [a[m], b[m]]
        samples.append(rec)
    rows = []
    for m, words in (
        ("rise_time_s", "rise time"),
        ("overshoot_pct", "overshoot"),
        ("steady_state_error_V", "steady-state error"),
    ):
        ok = wins[m] > draws / 2
        rows.append(
            claim_row(
                f"the pre-compensated hybrid gives a better {words} than the conventional hybrid (step, "
                f"{draws} draws of the assumed plant values)",
                where="Sect. 4, Figs. 18-19; Conclusions",
                source_value="better (no number printed)",
                ours=f"better in {wins[m]} of {draws} draws",
                tolerance=margin_text("direction") + "; more than half of the draws (unprinted values)",
                verdict=REPRODUCED if ok else NOT_REPRODUCED,
                reading="monte-carlo",
                why="" if ok else f"better in only {wins[m]} of {draws} draws",
            )
        )
    return {"draws": draws, "seed": MC_SEED, "ranges": MC_RANGES, "wins": wins, "samples": samples, "rows": rows}


def _additions(runs) -> list:
    """looplab's rows: the pre-compensator (Eqs. 9-15) against the plain PID (Eq. 8) on the
    sinusoid under the dead zone, the compensation the chapter's scheme builds on."""
    rows = []
    for case in ("sine", "sine-load"):
        a = runs[case]["pre-compensated PID (Eqs. 9-15)"]["mean_abs_error_V"]
        b = runs[case]["PID (Eq. 8)"]["mean_abs_error_V"]
        ok = a < b
        rows.append(
            claim_row(
                f"the fuzzy pre-compensator lowers the PID's tracking error under the dead zone ({case})",
                where="Sect. 2.4 (after Kim et al. 1994)",
                source_value="lower (no number printed)",
                ours=f"mean |e| {a:.4g} V vs {b:.4g} V",
                tolerance=margin_text("direction"),
                verdict=REPRODUCED if ok else NOT_REPRODUCED,
                reading=DEFAULT_READING,
                origin="looplab",
                why="" if ok else f"mean |e| {a:.4g} V (pre-compensated) against {b:.4g} V (Eq. 8)",
            )
        )
    return rows


def _better(metric, a, b) -> bool:
    """The proposed value ``a`` strictly below the conventional ``b`` (no overshoot in both counts
    as not worse: 'the most satisfying' then holds with equality)."""
    if metric == "overshoot_pct" and a == b == 0.0:
        return True
    return bool(a < b)


PROPOSED = "pre-compensated hybrid fuzzy PID (Fig. 14)"
CONVENTIONAL = "hybrid fuzzy PID (Fig. 9)"


def _claims(runs, reading, cases=("step", "step-load")):
    rows = []
    for case in cases:
        if case not in runs:
            continue
        a, b = runs[case][PROPOSED], runs[case][CONVENTIONAL]
        for metric, words in (
            ("rise_time_s", "rise time"),
            ("overshoot_pct", "overshoot"),
            ("steady_state_error_V", "steady-state error"),
        ):
            ok = _better(metric, a[metric], b[metric])
            rows.append(
                claim_row(
                    f"the pre-compensated hybrid gives a better {words} than the conventional hybrid ({case})",
                    where="Sect. 4, Figs. 18-19; Conclusions",
                    source_value="better (no number printed)",
                    ours=f"{a[metric]:.4g} vs {b[metric]:.4g}",
                    tolerance=margin_text("direction"),
                    verdict=REPRODUCED if ok else NOT_REPRODUCED,
                    reading=reading,
                    why=""
                    if ok
                    else f"{words}: {a[metric]:.4g} (proposed) against {b[metric]:.4g} (conventional)"
                    + (" (inf: 90 % of the step not reached in the run)" if metric == "rise_time_s" else ""),
                )
            )
    return rows
