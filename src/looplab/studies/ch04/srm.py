"""Fig. 16-17 of chapter 4: C-PID against FPID on the SRM loop, under every reading of what
the chapter leaves open, and the claims of Sect. 6.1 checked per reading."""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ...controllers.fpid import CPID, FPID, FPIDParams, fpid
from ...controllers.fpid import S as FPID_S
from ...engine.mimo import simulate_system
from ...engine.system import Disturbances, Run, Sensors, SystemController, SystemPlant, SystemReference
from ...plants.srm import FIG16, SRM, SRMParams
from ...report.claims import NOT_REPRODUCED, NOT_TESTABLE, REPRODUCED, claim_row, margin, margin_text
from .metrics import load_figures, step_figures
from .replay import replay

REF = FIG16["omega_ref"]
T_LOAD = FIG16["t_load"]
#: the one rule's margins (docs/claims.md), taken from report.claims, never chosen here:
#: "significantly" (the chapter's word for every FPID advantage): at least 10 % better
SIGNIFICANT = margin("significant").value
#: "no overshoot" and "changed into their initial values": no qualitative word of the rule
#: names them; the closest is 'zero_error' ("no offset": at most 1 % of the step), applied to
#: the overshoot (% of the 100 rad/s step) and to each gain's deviation from its K_0
ZERO = margin("zero_error").value
NO_OVERSHOOT_PCT = 100 * ZERO
GAIN_RETURN = ZERO
#: a gain "is tuned" when its range over the run exceeds the same 1 % of K_0: a gain that never
#: leaves the return band cannot be told from one that returned, and is not judged on it
GAIN_MOVES = ZERO
#: controller period per inverter reading, s (the k_c reading's loop has poles at
#: -1.3e3 +- 5.2e4 j, which a 1 ms controller cannot follow)
TS = {"literal": 1e-3, "window": 1e-3, "kc": 1e-5}


@dataclass(frozen=True)
class Reading:
    """One reading of the chapter's open choices for the FPID on the SRM."""

    inverter: str
    kick: bool
    flc: FPIDParams | None  # None: the C-PID baseline

    @property
    def name(self) -> str:
        base = f"inverter={self.inverter}, kick={'yes' if self.kick else 'no'}"
        if self.flc is None:
            return f"C-PID; {base}"
        f = self.flc
        sign = "r-y" if f.ke > 0 else "y-r"
        return (
            f"FPID tables={f.tables}, mf={f.mf}, e={sign}, ke=kec={abs(f.ke):g}, ku={f.ku:g}, "
            f"integral={f.integral}; {base}"
        )


def readings(quick: bool) -> list[Reading]:
    """The grid: C-PID baselines, and FPIDs over tables x membership functions x the FLC's error
    sign x input scaling x output scaling, for both derivative starts, under the literal
    inverter; the C-PID alone under the other two inverter readings and the window reading's
    FPID at the chapter's defaults."""
    out = []
    kicks = (False, True)
    if quick:
        grid = [("table1+liu", "tri", 0.03, 1.0), ("table1+zero", "tri", 0.03, 1.0)]
    else:
        grid = list(
            itertools.product(
                ("table1+liu", "table1+zero", "liu"), ("tri", "trap", "gauss"), (0.03, -0.03, 0.3, -0.3), (1.0, 5.0)
            )
        )
    for kick in kicks:
        out.append(Reading("literal", kick, None))
        for tables, mf, ke, ku in grid:
            out.append(Reading("literal", kick, FPIDParams(tables=tables, mf=mf, ke=ke, kec=ke, ku=ku, kick=kick)))
        if not quick:
            out.append(Reading("literal", kick, FPIDParams(kick=kick, integral="gain-times-integral")))
    for inv in ("window", "kc") if not quick else ():
        for kick in kicks:
            out.append(Reading(inv, kick, None))
            if inv == "window":
                out.append(Reading(inv, kick, FPIDParams(kick=kick)))
    return out


#: the default reading, named before anything runs: the package's defaults (``FPIDParams()``,
#: ``SRMParams()``), each the plainest reading of what the chapter prints or leaves open: the
#: literal inverter of Eq. 16 (the digest's check: the only reading giving the described Fig. 16),
#: the derivative started from e_0 (a sampled PID's usual start, no kick), Table 1 with the
#: classic Delta-Ki, Delta-Kd tables of Liu 2004 (the tables the chapter's adjustment principles
#: come from), seven evenly spaced triangles, e = r - y (Eq. 1), ke = kec = 0.03 (the 100 rad/s
#: step to the universe's edge), ku = 1 (the universe [-0.6, 0.6] in gain units) and the gain
#: integrated into the integral (I += Ki Ts e)
DEFAULT = Reading("literal", False, FPIDParams())
DEFAULT_WHY = (
    "the package's defaults (FPIDParams(), SRMParams()): the literal inverter of Eq. 16 (the only one "
    "giving the described Fig. 16), no derivative kick, Table 1 with Liu's Delta-Ki and Delta-Kd tables, "
    "seven evenly spaced triangles, e = r - y, ke = kec = 0.03 (the step to the universe's edge), ku = 1 "
    "(the output universe in gain units), I += Ki Ts e"
)


def _records(
    rd: Reading, duration: float
) -> tuple[tuple[SystemPlant, SystemController, SystemReference, Run, Sensors, Disturbances], FPIDParams]:
    srm = SRM()
    sc = replace(srm.scenario(), Ts=TS[rd.inverter], duration=duration, substeps=4 if rd.inverter != "kc" else 2)
    ctrl = CPID() if rd.flc is None else FPID()
    params = rd.flc if rd.flc is not None else FPIDParams(kick=rd.kick)
    rec = srm.records(SRMParams(inverter=rd.inverter), ctrl, params, sc)
    if rd.flc is None:
        # the C-PID needs no replay: record every millisecond (the k_c reading runs at 10 us)
        rec = (*rec[:3], replace(rec[3], decimate=max(1, round(1e-3 / sc.Ts))), *rec[4:])
    return rec, params


def run(quick: bool, backend: str) -> dict:
    """Every reading's run and figures; the C-PID of each (inverter, kick) is the FPIDs' baseline."""
    duration = FIG16["duration"]
    rds = readings(quick)
    jobs, params = [], []  # the records (plant, ctrl, ref, run, sensors, dist) of each reading
    for rd in rds:
        rec, p = _records(rd, duration)
        jobs.append(rec)
        params.append(p)
    # one compiled run each (the batch kernel's parallel compile costs minutes on a loaded machine)
    res = [simulate_system(*job, seed=0, backend=backend) for job in jobs]
    rows = []
    traces: dict[str, tuple] = {}
    for rd, p, r, job in zip(rds, params, res, jobs, strict=True):
        row: dict[str, Any] = {
            "reading": rd.name,
            "inverter": rd.inverter,
            "kick": rd.kick,
            "fpid": rd.flc is not None,
            "status": r.status,
        }
        if rd.flc is not None:
            row.update(tables=p.tables, mf=p.mf, ke=p.ke, ku=p.ku, integral=p.integral)
        if r.status == "ok":
            w = r["omega"]
            row.update(step_figures(r.time, w, REF, T_LOAD))
            row.update(load_figures(r.time, w, REF, T_LOAD))
            if rd.flc is not None:
                g = replay(
                    fpid(p, job[1].Ts, job[0]), r, {"Kp": FPID_S.kp, "Ki": FPID_S.ki, "Kd": FPID_S.kd}, backend=backend
                )
                k0 = {"Kp": p.kp0, "Ki": p.ki0, "Kd": p.kd0}
                before = r.time < T_LOAD
                # each gain's deviation from K_0 just before the load and at the end, and its range
                # over the run, as fractions of K_0
                row["gain_dev"] = {
                    k: float(max(abs(g[k][before][-1] - k0[k]), abs(g[k][-1] - k0[k])) / k0[k]) for k in k0
                }
                row["gain_moved"] = {k: float((g[k].max() - g[k].min()) / k0[k]) for k in k0}
                row["gain_return_dev"] = max(row["gain_dev"].values())
                row["gain_range"] = {k: [float(g[k].min()), float(g[k].max())] for k in k0}
                row["replay_mismatch"] = g["max_command_mismatch"]
                traces[rd.name] = (r, g)
            else:
                traces[rd.name] = (r, None)
        rows.append(row)
    base = {(r["inverter"], r["kick"]): r for r in rows if not r["fpid"]}
    for row in rows:
        if row["fpid"]:
            row["claims"] = claims(row, base[(row["inverter"], row["kick"])])
    return {"rows": rows, "traces": traces, "baselines": base}


def significantly_less(ours, theirs) -> bool:
    """FPID's figure is 'significantly' below the C-PID's: shorter by at least the rule's 10 %
    of the C-PID's (``report.claims.MARGINS['significant']``). ``None`` is never reached
    (infinitely long): a figure that never comes is never shorter, one against never always is."""
    if ours is None:
        return False
    if theirs is None:
        return True
    if not theirs > 0:
        return False
    return (theirs - ours) / theirs >= SIGNIFICANT * (1 - 1e-12)


def no_overshoot(overshoot_pct: float) -> bool:
    """'No overshoot': at most 1 % of the step (the rule's 'zero_error' margin)."""
    return overshoot_pct <= NO_OVERSHOOT_PCT * (1 + 1e-12)


def gains_tuned(moved: dict) -> bool:
    """'The three parameters are tuned dynamically': each moves by more than 1 % of its K_0."""
    return all(v > GAIN_MOVES for v in moved.values())


def gains_return(dev: dict, moved: dict) -> bool | None:
    """'The three parameters are also changed into their initial values': judged on the gains that
    move (a gain that never leaves K_0's band cannot fail it); ``None`` (not testable) when none does."""
    judged = [k for k in dev if moved[k] > GAIN_MOVES]
    if not judged:
        return None
    return all(dev[k] <= GAIN_RETURN * (1 + 1e-12) for k in judged)


def _rel(ours, theirs) -> str:
    if ours is None or theirs is None:
        return ""
    return f" ({100 * (ours - theirs) / theirs:+.1f} %)" if theirs else ""


def claims(f: dict, c: dict) -> dict:
    """Sect. 6.1's claims for one FPID reading against its C-PID: each True/False, or None (not
    testable: the run failed, or no gain moves for 'gains return')."""
    if f["status"] != "ok" or c["status"] != "ok":
        return {k: None for k in CLAIMS}
    return {
        "no_overshoot": no_overshoot(f["overshoot_pct"]),
        "shorter_settling": significantly_less(f["settling_s"], c["settling_s"]),
        "smaller_dip": significantly_less(f["dip"], c["dip"]),
        "shorter_recovery": significantly_less(f["recovery_s"], c["recovery_s"]),
        "gains_tuned": gains_tuned(f["gain_moved"]),
        "gains_return": gains_return(f["gain_dev"], f["gain_moved"]),
    }


def _ours(key: str, f: dict, c: dict) -> str:
    if f["status"] != "ok" or c["status"] != "ok":
        return f"FPID run {f['status']}, C-PID run {c['status']}"
    fx = {"shorter_settling": "settling_s", "smaller_dip": "dip", "shorter_recovery": "recovery_s"}
    if key == "no_overshoot":
        return f"FPID {f['overshoot_pct']:.2f} % (C-PID {c['overshoot_pct']:.2f} %)"
    if key in fx:
        a, b = f[fx[key]], c[fx[key]]
        unit = "rad/s" if key == "smaller_dip" else "s"
        fa = "never" if a is None else f"{a:.3f}"
        fb = "never" if b is None else f"{b:.3f}"
        return f"FPID {fa}, C-PID {fb} {unit}{_rel(a, b)}"
    if key == "gains_tuned":
        return "range / K0: " + ", ".join(f"{k} {100 * v:.2f} %" for k, v in f["gain_moved"].items())
    judged = [k for k in f["gain_dev"] if f["gain_moved"][k] > GAIN_MOVES]
    return "deviation from K0: " + ", ".join(
        f"{k} {100 * v:.2f} %" + ("" if k in judged else " (never moves)") for k, v in f["gain_dev"].items()
    )


def _why(key: str, ok, f: dict, c: dict) -> str:
    if f["status"] != "ok" or c["status"] != "ok":
        return "a run failed: nothing to compare"
    if key == "gains_return":
        still = [k for k in f["gain_moved"] if f["gain_moved"][k] <= GAIN_MOVES]
        if ok is None:
            return "no gain moves by more than 1 % of K0 in this reading: not testable"
        note = (
            f"{', '.join(still)} never move in this reading (judged on {', '.join(k for k in f['gain_moved'] if k not in still)} alone)"
            if still
            else ""
        )
        if ok:
            return note
        bad = [k for k in f["gain_dev"] if k not in still and f["gain_dev"][k] > GAIN_RETURN]
        off = ", ".join(f"{k} ends {100 * f['gain_dev'][k]:.2f} % off its K0" for k in bad)
        return "; ".join(x for x in (off + f" (the margin allows {100 * GAIN_RETURN:g} %)", note) if x)
    if ok:
        return ""
    if key == "no_overshoot":
        return f"the FPID overshoots {f['overshoot_pct']:.2f} % of the step, the margin allows {NO_OVERSHOOT_PCT:g} %"
    if key == "gains_tuned":
        return "; ".join(f"{k} moves {100 * v:.2f} % of K0" for k, v in f["gain_moved"].items() if v <= GAIN_MOVES)
    fx = {"shorter_settling": "settling_s", "smaller_dip": "dip", "shorter_recovery": "recovery_s"}[key]
    a, b = f[fx], c[fx]
    if a is None:
        return "the FPID never gets there"
    return f"FPID {_rel(a, b).strip(' ()') or 'n/a'} against the C-PID; 'significantly' asks for -10 % or better"


def claim_rows(f: dict, c: dict, reading: str, origin: str = "source", plant: str = "SRM") -> list[dict]:
    """The claims table's rows (report.claims.claim_row) of one FPID reading against its C-PID
    (``origin``/``plant``: the nonlinear SRM's rows are looplab's, the chapter's on another model)."""
    res = f["claims"]
    out = []
    for key, (claim, where, said, tol) in CLAIMS.items():
        ok = res[key]
        v = NOT_TESTABLE if ok is None else (REPRODUCED if ok else NOT_REPRODUCED)
        out.append(
            claim_row(
                claim,
                where=where,
                origin=origin,
                reading=reading,
                source_value=said,
                ours=_ours(key, f, c),
                tolerance=tol,
                verdict=v,
                why=_why(key, ok, f, c),
                key=key,
                plant=plant,
                variant=f["reading"],
            )
        )
    return out


_SIG = margin_text("significant")
#: claim -> (the chapter's words, where, what the source says, tolerance / margin). "The FPID
#: controller can improve the performance of the system significantly. It has advantages of ...":
#: the word qualifies each advantage listed after it. "C-PID overshoots" is the comparison's
#: premise, not a claim (docs/claims.md), and has no row; the C-PID's own figures are context.
CLAIMS = {
    "no_overshoot": (
        "FPID: 'no overshoot'",
        "Sect. 6.1, Fig. 16",
        "no overshoot",
        f"{margin_text('zero_error')}; here the overshoot, at most {NO_OVERSHOOT_PCT:g} % of the 100 rad/s step",
    ),
    "shorter_settling": (
        "FPID improves 'significantly': 'shorter adjusting time'",
        "Sect. 6.1, Fig. 16",
        "shorter (significantly)",
        f"{_SIG}; 2 % settling time, FPID <= 0.9 x C-PID",
    ),
    "smaller_dip": (
        "at the 50 N m load: 'the drop of the angular speed is smaller' (significantly)",
        "Sect. 6.1, Fig. 16",
        "smaller (significantly)",
        f"{_SIG}; speed dip after the load, FPID <= 0.9 x C-PID",
    ),
    "shorter_recovery": (
        "after the load: 'the transition time is shorter' (significantly)",
        "Sect. 6.1, Fig. 16",
        "shorter (significantly)",
        f"{_SIG}; time to re-enter +-1 % of 100 rad/s, FPID <= 0.9 x C-PID",
    ),
    "gains_tuned": (
        "Fig. 17: 'the three parameters are tuned dynamically'",
        "Sect. 6.1, Fig. 17",
        "Kp, Ki and Kd all vary",
        f"each gain's range over the run > {100 * GAIN_MOVES:g} % of its K0 (the return band of the next row)",
    ),
    "gains_return": (
        "Fig. 17: at steady state the three parameters 'are also changed into their initial values'",
        "Sect. 6.1, Fig. 17",
        "back at K0 = 5, 7, 2",
        f"{margin_text('zero_error')}; here each gain that moves within {100 * GAIN_RETURN:g} % of its K0 "
        "just before the load and at the end (a gain that never moves is not judged)",
    ),
}

#: short names of the claims for the per-reading tables
SHORT = {
    "no_overshoot": "no overshoot",
    "shorter_settling": "settling",
    "smaller_dip": "dip",
    "shorter_recovery": "recovery",
    "gains_tuned": "gains tuned",
    "gains_return": "gains return",
}


def ranked(rows: list[dict]) -> list[dict]:
    """FPID readings by the number of claims they reproduce (most first, the grid's order among
    equals): for the best-of-N summary and its figure, never the headline."""
    f = [r for r in rows if r["fpid"]]
    return sorted(f, key=lambda r: -sum(v is True for v in r["claims"].values()))


def summary_numbers(rows) -> dict:
    """How many FPID readings reproduce each claim (and how many could not judge it)."""
    f = [r for r in rows if r["fpid"]]
    out: dict[str, Any] = {k: int(sum(r["claims"][k] is True for r in f)) for k in CLAIMS}
    out["untestable"] = {k: int(sum(r["claims"][k] is None for r in f)) for k in CLAIMS}
    out["readings"] = len(f)
    return out


def max_replay_mismatch(rows) -> float:
    return float(max((r.get("replay_mismatch", 0.0) for r in rows), default=0.0))


__all__ = ["CLAIMS", "DEFAULT", "claim_rows", "claims", "np", "ranked", "readings", "run", "summary_numbers"]


def continuous_poles() -> dict:
    """Poles of the continuous C-PID loop (ideal derivative) per inverter reading, python-control
    (the window reading by its first-order approximation, i.e. as the literal one)."""
    import control

    s = control.tf("s")
    out = {}
    for inv in ("literal", "kc"):
        Gu, _, Gw = SRMParams(inverter=inv).transfer()
        T = control.feedback((5 + 7 / s + 2 * s) * Gu, Gw)
        out[inv] = [complex(p) for p in sorted(control.poles(T), key=lambda z: z.real)]
    return out
