"""Figs. 18-19 of chapter 4: C-PID against NN-PID on the BLDC's ARX model (Eq. 25), under
readings of what the chapter leaves open, and the claims of Sect. 6.2 per reading.

The C-PID's gains are not printed either; here they are the NN-PID's own gains at its first
period (so the comparison isolates the online tuning), in the same PID form."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ...controllers.fpid import CPID, FPIDParams
from ...controllers.nnpid import NNPID, NNPIDParams, nnpid
from ...controllers.nnpid import S as NN_S
from ...engine.mimo import simulate_system
from ...plants.bldc import (
    BLDC,
    FIG18,
    NNPID_GAIN_SCALE,
    ARXParams,
    BLDCChapterMotor,
    BLDCStateSpace,
    ChapterMotorParams,
    StateSpaceParams,
)
from ...registry import Scenario
from ...report.claims import NOT_REPRODUCED, REPRODUCED, claim_row, margin, margin_text
from .metrics import step_figures
from .replay import replay

REF = FIG18["omega_ref"]
#: the rule's margins (docs/claims.md, report.claims), never chosen here. "Nearly eliminated",
#: "at steady state ... constant": no word of the rule names them; the closest is 'zero_error'
#: (at most 1 % of the step), applied to the overshoot, the final error and each gain's drift
ZERO = margin("zero_error").value
NEARLY_NO_OVERSHOOT_PCT = 100 * ZERO
STEADY_PCT = 100 * ZERO
CONSTANT_GAINS = ZERO
#: "can improve the performance of the system significantly. The overshoot ... is nearly
#: eliminated": the NN-PID's overshoot at least 10 % below the C-PID's ('significant')
SIGNIFICANT = margin("significant").value
#: "almost the same" settling times: the rule has no "almost the same"; the closest word is
#: 'about' (within 20 % of the C-PID's)
SAME_SETTLING = margin("about").value
#: a gain "is tuned" when it moves by more than 1 % of its first value over the run
GAIN_MOVES = ZERO
#: a reading reproduces a claim when more than half of its initial-weight seeds do (the
#: chapter's weights are not printed: its run is one draw, ours are several)
MAJORITY = 0.5
#: gain scales of the scaled readings: incremental (Kp, Ki, Kd per sample) and positional (per s at 1 ms)
SCALE_INC = NNPID_GAIN_SCALE  # the plant's default for the NN-PID (plants/bldc)
SCALE_POS = (0.2, 50.0, 1e-4)

READINGS = {
    "literal (gains in (0, 1))": NNPIDParams(),
    "literal + bias input": NNPIDParams(bias=True),
    "scaled gains": NNPIDParams(gain_scale=SCALE_INC),
    "scaled + bias input": NNPIDParams(gain_scale=SCALE_INC, bias=True),
    "scaled, Jacobian +1": NNPIDParams(gain_scale=SCALE_INC, jacobian="one"),
    "Liu's script (bias, Liu Jacobian and g')": NNPIDParams(gain_scale=SCALE_INC, bias=True, jacobian="liu", dg="liu"),
    "scaled, positional PID": NNPIDParams(gain_scale=SCALE_POS, form="positional"),
}

#: the default reading, named before anything runs: the chapter's 3-5-3 network as printed
#: (no bias input, exact g', incremental PID and sign(dy/du) of Liu 2003, the cited source), with
#: its gains scaled. The literal gains in (0, 1) cannot give the settled loop of Fig. 18 on
#: Eq. 25: a P controller alone is stable there only for Kp < 0.43 (the plant's own root locus,
#: the digest's check, no run of ours), and g starts near 0.5; output scaling is the smallest
#: change that can. The literal reading is run and judged as any other.
DEFAULT = "scaled gains"
DEFAULT_WHY = (
    "the chapter's 3-5-3 network (no bias input, incremental PID, sign(dy/du)) with its gains scaled by "
    "(0.2, 0.05, 0.1): the literal gains in (0, 1) start near 0.5, and on Eq. 25 a P controller alone is "
    "stable only for Kp < 0.43 (the plant's root locus, known before any run), so Fig. 18's settled loop "
    "needs smaller gains; the literal reading is judged as any other"
)


#: the plant of Figs. 18-19, a reading too: (label, model, parameters, scenario). Eq. 25 is
#: what Sect. 6.2 says it simulates ("the discrete form of the BLDCM used in this chapter"); the
#: chapter's own Sect. 4.1 model is Eq. 10, here with the parameters whose semi-implicit Euler
#: form at 1 ms is Eq. 25 (plants.bldc.model.chapter_motor), run in continuous time; the Control
#: Tutorials motor is Eq. 10 with a documented set (not the chapter's), over its own time scale
#: (10 ms periods, 5 s: its speed settles in seconds, not in Eq. 25's 300 samples)
_FIG18_1MS = Scenario(Ts=1e-3, duration=FIG18["samples"] * 1e-3, reference={"omega": FIG18["omega_ref"]}, substeps=10)
PLANTS = {
    "eq25": ("Eq. 25 (ARX, Sect. 6.2)", BLDC, ARXParams(), None),
    "eq10-chapter": (
        "Eq. 10, the chapter's motor (Eq. 25 its Euler form)",
        BLDCChapterMotor,
        ChapterMotorParams(),
        _FIG18_1MS,
    ),
    "eq10-tutorial": (
        "Eq. 10, Control Tutorials motor",
        BLDCStateSpace,
        StateSpaceParams(),
        Scenario(Ts=0.01, duration=5.0, reference={"omega": FIG18["omega_ref"]}, substeps=10),
    ),
}
#: the default plant, named before anything runs: Eq. 25, the model Sect. 6.2 prints as the one
#: its Figs. 18-19 come from; the two Eq. 10 motors are readings run with the default NN-PID
DEFAULT_PLANT = "eq25"


def reading_name(nn: str, plant: str) -> str:
    """A BLDC reading's name: the NN-PID reading, and the plant where it is not Eq. 25."""
    return nn if plant == DEFAULT_PLANT else f"{nn}; plant {PLANTS[plant][0]}"


@dataclass(frozen=True)
class Case:
    reading: str
    seed: int


def cases(quick: bool) -> list[tuple[str, str, str]]:
    """(reading name, NN-PID reading, plant) of the grid: every NN-PID reading on Eq. 25 (the
    first four when quick), the default NN-PID on each Eq. 10 motor."""
    names = list(READINGS)[:4] if quick else list(READINGS)
    out = [(n, n, DEFAULT_PLANT) for n in names]
    out += [(reading_name(DEFAULT, k), DEFAULT, k) for k in PLANTS if k != DEFAULT_PLANT]
    return out


def run(quick: bool, backend: str = "python") -> dict:
    """Every (reading, seed): the NN-PID run, its gains (replayed), the C-PID at its first gains,
    the figures and the claims. The loops are 300-500 samples: interpreted is fast enough."""
    from ...engine.distributed import map_runs

    seeds = range(2) if quick else range(5)
    jobs = [(name, nn_name, plant_key, seed, backend) for name, nn_name, plant_key in cases(quick) for seed in seeds]
    # here one after the other, or Dask tasks under 'reproduce --scheduler'
    done = map_runs(seed_run, jobs)
    rows = [row for row, _ in done]
    traces = {(job[0], job[3]): tr for job, (_, tr) in zip(jobs, done, strict=True)}
    return {"rows": rows, "traces": traces}


def seed_run(name: str, nn_name: str, plant_key: str, seed: int, backend: str = "python") -> tuple[dict, tuple]:
    """One (reading, seed) of :func:`run`: its row and its traces ``(NN-PID run, C-PID run,
    replayed gains)``."""
    _, Model, pparams, scen = PLANTS[plant_key]
    bldc = Model()
    sc = scen if scen is not None else bldc.scenario()
    plant = bldc.system(pparams)
    p = replace(READINGS[nn_name], seed=seed)
    rec = bldc.records(pparams, NNPID(), p, sc)
    r = simulate_system(*rec, backend=backend, meta={"reading": name})
    row = {
        "reading": name,
        "nn_reading": nn_name,
        "plant": plant_key,
        "seed": seed,
        "status": r.status,
        "nn": step_figures(r.time, r["omega"], REF) if r.status == "ok" else None,
    }
    g = None
    if r.status == "ok":
        g = replay(nnpid(p, sc.Ts, plant), r, {"Kp": NN_S.kp, "Ki": NN_S.ki, "Kd": NN_S.kd})
        row["replay_mismatch"] = g["max_command_mismatch"]
        k0 = (g["Kp"][0], g["Ki"][0], g["Kd"][0])
    else:
        # the first gains from a one-period replay of the same controller
        c = nnpid(p, sc.Ts, plant)
        s = c.state0.copy()
        fr = np.zeros((5, 1))
        fr[2, 0] = REF
        c.step(s, c.params, fr, np.zeros(1))
        k0 = (s[NN_S.kp], s[NN_S.ki], s[NN_S.kd])
    row["k0"] = [float(v) for v in k0]
    if p.form == "incremental":
        kp, ki, kd = k0[0], k0[1] / sc.Ts, k0[2] * sc.Ts
    else:
        kp, ki, kd = k0
    cp = FPIDParams(kp0=kp, ki0=ki, kd0=kd, kick=True, fuzzy=False)
    rc = simulate_system(*bldc.records(pparams, CPID(), cp, sc), backend=backend)
    row["cpid_status"] = rc.status
    row["cpid"] = step_figures(rc.time, rc["omega"], REF) if rc.status == "ok" else None
    if r.status == "ok":
        tail = r.time >= 0.8 * r.time[-1]
        row["tail_error_pct"] = float(100 * np.max(np.abs(r["omega"][tail] - REF)) / REF)
    if g is not None:
        tail = r.time >= 0.8 * r.time[-1]
        # the smallest of the three gains' ranges over the run, of its first value
        row["gain_moved"] = min(float(np.ptp(g[k]) / max(abs(g[k][0]), 1e-12)) for k in ("Kp", "Ki", "Kd"))
        row["gain_drift"] = max(
            float(np.ptp(g[k][tail]) / max(abs(np.mean(g[k][tail])), 1e-12)) for k in ("Kp", "Ki", "Kd")
        )
        row["k_end"] = [float(g[k][-1]) for k in ("Kp", "Ki", "Kd")]
    row["claims"] = claims(row)
    return row, (r, rc, g)


def claims(row: dict) -> dict:
    """Sect. 6.2's claims for one NN-PID run against its C-PID, each True/False (a run that
    diverged reproduces none)."""
    nn, c = row["nn"], row["cpid"]
    if nn is None:
        return {k: False for k in CLAIMS}
    out = {"steady": row.get("tail_error_pct", np.inf) <= STEADY_PCT * (1 + 1e-12)}
    out["nearly_no_overshoot"] = nearly_eliminated(nn["overshoot_pct"], None if c is None else c["overshoot_pct"])
    out["same_settling"] = almost_same(nn["settling_s"], None if c is None else c["settling_s"])
    out["gains_tuned"] = bool(row.get("gain_moved", 0.0) > GAIN_MOVES)
    # "when the system reaches its steady state ... constant as well": only a loop that gets there counts
    out["gains_constant"] = bool(out["steady"] and row.get("gain_drift", np.inf) <= CONSTANT_GAINS * (1 + 1e-12))
    return out


def nearly_eliminated(nn_pct: float, c_pct: float | None) -> bool:
    """'Improve the performance significantly. The overshoot ... is nearly eliminated': the
    NN-PID's overshoot at most 1 % of the step and at least 10 % below the C-PID's."""
    if c_pct is None or not c_pct > 0:
        return False
    return nn_pct <= NEARLY_NO_OVERSHOOT_PCT * (1 + 1e-12) and (c_pct - nn_pct) / c_pct >= SIGNIFICANT * (1 - 1e-12)


def almost_same(nn_s: float | None, c_s: float | None) -> bool:
    """'The adjusting times ... are almost the same': within 20 % ('about') of the C-PID's."""
    if nn_s is None or c_s is None or not c_s > 0:
        return False
    return abs(nn_s - c_s) <= SAME_SETTLING * c_s * (1 + 1e-12)


#: claim -> (the chapter's words, where, what the source says, tolerance / margin)
CLAIMS = {
    "steady": (
        "Fig. 19: 'when the system reaches its steady-state, the angular speed is constant'",
        "Sect. 6.2, Figs. 18-19",
        "the loop settles at 10 rad/s",
        f"{margin_text('zero_error')}; here |omega - 10| over the last fifth of the 300 samples",
    ),
    "nearly_no_overshoot": (
        "NN-PID improves 'significantly': 'the overshoot of the system is nearly eliminated'",
        "Sect. 6.2, Fig. 18",
        "overshoot nearly eliminated (against the C-PID's)",
        f"{margin_text('zero_error')} (NN-PID's overshoot), and {margin_text('significant')} (below the C-PID's)",
    ),
    "same_settling": (
        "'the adjusting times of the system with two controllers are almost the same'",
        "Sect. 6.2, Fig. 18",
        "almost the same",
        f"{margin_text('about')}; NN-PID's 2 % settling time against the C-PID's",
    ),
    "gains_tuned": (
        "Fig. 19: 'the three parameters are tuned dynamically'",
        "Sect. 6.2, Fig. 19",
        "Kp, Ki and Kd all vary",
        f"each gain's range over the run > {100 * GAIN_MOVES:g} % of its first value",
    ),
    "gains_constant": (
        "Fig. 19: at steady state 'the three parameters are constant as well'",
        "Sect. 6.2, Fig. 19",
        "constant at steady state",
        f"{margin_text('zero_error')}; here each gain's drift over the last fifth of the run, of its mean, "
        "in a loop that reaches its steady state",
    ),
}

#: short names of the claims for the per-run table
SHORT = {
    "steady": "steady",
    "nearly_no_overshoot": "overshoot",
    "same_settling": "settling",
    "gains_tuned": "gains tuned",
    "gains_constant": "gains constant",
}


def by_reading(rows: list[dict]) -> list[dict]:
    """Per reading: how many seeds reproduce each claim."""
    out = []
    for name in dict.fromkeys(r["reading"] for r in rows):
        rr = [r for r in rows if r["reading"] == name]
        out.append({"reading": name, "seeds": len(rr), **{k: sum(bool(r["claims"][k]) for r in rr) for k in CLAIMS}})
    return out


def _span(vals, nd=2, unit="") -> str:
    v = [x for x in vals if x is not None]
    if not v:
        return "never"
    lo, hi = f"{min(v):.{nd}f}", f"{max(v):.{nd}f}"
    s = lo if lo == hi else f"{lo}-{hi}"
    return s + (f" {unit}" if unit else "") + (f" ({len(vals) - len(v)} never)" if len(v) < len(vals) else "")


def _ours(key: str, rr: list[dict]) -> str:
    nn = [r["nn"] for r in rr]
    cp = [r["cpid"] for r in rr]
    if key == "steady":
        return "final |error| " + _span([r.get("tail_error_pct") for r in rr], 2, "%")
    if key == "nearly_no_overshoot":
        return (
            f"NN-PID {_span([x['overshoot_pct'] if x else None for x in nn], 2, '%')}, "
            f"C-PID {_span([x['overshoot_pct'] if x else None for x in cp], 2, '%')}"
        )
    if key == "same_settling":
        return (
            f"NN-PID {_span([x['settling_s'] if x else None for x in nn], 3, 's')}, "
            f"C-PID {_span([x['settling_s'] if x else None for x in cp], 3, 's')}"
        )
    if key == "gains_tuned":
        return "smallest range / first value " + _span(
            [100 * r["gain_moved"] if "gain_moved" in r else None for r in rr], 1, "%"
        )
    return "largest drift " + _span([100 * r["gain_drift"] if "gain_drift" in r else None for r in rr], 2, "%")


def claim_rows(rows: list[dict], default: str = DEFAULT, label_default: str = "default") -> list[dict]:
    """The claims table's rows (report.claims.claim_row), one per (reading, claim): reproduced
    when more than half of the reading's seeds reproduce it."""
    out = []
    for name in dict.fromkeys(r["reading"] for r in rows):
        rr = [r for r in rows if r["reading"] == name]
        for key, (claim, where, said, tol) in CLAIMS.items():
            k = sum(bool(r["claims"][key]) for r in rr)
            ok = k > MAJORITY * len(rr)
            diverged = sum(r["nn"] is None for r in rr)
            why = f"holds for {k} of {len(rr)} seeds (a reading needs more than half)"
            if diverged:
                why += f"; the NN-PID diverges for {diverged} of {len(rr)} seeds"
            flat = sum(r["cpid"] is not None and not r["cpid"]["overshoot_pct"] > 0 for r in rr)
            if key == "nearly_no_overshoot" and flat:
                why += f"; the C-PID does not overshoot for {flat} of {len(rr)} seeds: nothing to eliminate"
            out.append(
                claim_row(
                    claim,
                    where=where,
                    origin="source",
                    reading=label_default if name == default else name,
                    source_value=said,
                    ours=_ours(key, rr),
                    tolerance=tol + "; a reading: more than half of its seeds",
                    verdict=REPRODUCED if ok else NOT_REPRODUCED,
                    why=why,
                    key=key,
                    plant="BLDC",
                    variant=name,
                    seeds_reproducing=k,
                    seeds=len(rr),
                )
            )
    return out
