"""Chapter 11's reproduction: the DNN-PID (Eqs. 1-15) against the conventional PID (the same
structure, learning off) on the pam-arm surrogate, four references at 0.5 and 2 kg; the error
bands beside the printed hardware bands; the claims table (docs/claims.md).

The chapter's numbers are error bands read from hardware plots of a rig we do not have (and
whose model it does not give): each printed band is a ``not testable`` row with ours beside it,
and the claims are judged as orderings (``direction`` rows: the DNN-PID's band inside the PID's,
the PID's band wider at 2 kg; ``unaffected`` rows for "the same good result").

**Default reading** (named before anything runs), :data:`DEFAULT_READING`: Eqs. 3-15 with the
stated corrections (e_i summed, K_d's law with e_d, e_n read as e_p), the prose's initial values
(G 0.8, K_P 0.089, K_I 0.09, K_D 0.07, B_i = B_h = 0), Fig. 7's single rate 0.0005, and dy/du
taken as +1, the plant's gain sign (``jacobian="one"``). Why not Eq. 10's ratio: one 10 ms
period's change of the arm's angle answers its velocity, set by commands several periods
earlier (the valve's lag and the joint's inertia), so the ratio's sign is the motion's, not the
plant's gain, and its size jumps with the encoder's 0.1 deg steps; the ratio (guarded) is the
reading ``ratio``, with its own rows. The other readings are rows of their own.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from ...plants.pam_arm.model import MUSCLE_SCALE
from ...report.claims import NOT_REPRODUCED, NOT_RUN_QUICK, NOT_TESTABLE, REPRODUCED, claim_row, margin, margin_text
from ...report.claims import score as claims_score
from .runs import AMPLITUDE, CONTROLLERS, PAYLOADS, PERIOD, REFERENCES, gradient_check, run

DEFAULT_READING = "gain-sign"
#: readings: DNN-PID settings of both variants ("all"), the SIG variant's extra ones ("sig"), and
#: those the conventional PID shares ("pid": the initial values and Eq. 4's integral; the text
#: gives the DNN-PID the PID's initial gains), so the PID is rerun under a reading that has them
READINGS: dict[str, dict[str, dict[str, Any]]] = {
    "gain-sign": {"all": {"jacobian": "one"}, "sig": {}, "pid": {}},
    # Eq. 10 as printed, guarded: held where |du| < 1e-6 V, clipped to +-1 deg/V (pam-arm's default)
    "ratio": {"all": {"jacobian": "ratio"}, "sig": {}, "pid": {}},
    # the logistic neuron's output centred at the start: B_h = -K/2 (the text: B_h = 0)
    "sig-centred": {"all": {"jacobian": "one"}, "sig": {"bh0": -0.4}, "pid": {}},
    # a fifth of Fig. 7's rate
    "slow": {"all": {"jacobian": "one", "eta": 1e-4}, "sig": {}, "pid": {}},
    # Fig. 7's vector read as [B_i, K_P, K_I, K_D, B_h, K]: K_D = 0.007 (the prose: 0.07)
    "fig7-kd": {"all": {"jacobian": "one", "kd0": 0.007}, "sig": {}, "pid": {"kd0": 0.007}},
    # Sect. 3's first paragraph: K_P = 0.09, K_I = 0.089 (the later paragraph swaps them)
    "first-paragraph": {
        "all": {"jacobian": "one", "kp0": 0.09, "ki0": 0.089},
        "sig": {},
        "pid": {"kp0": 0.09, "ki0": 0.089},
    },
    # Eq. 4's e_i as printed, e_p Ts (no integral), in both controllers
    "printed-ei": {"all": {"jacobian": "one", "integral": "printed"}, "sig": {}, "pid": {"integral": "printed"}},
    # Eq. 14's K_d law as printed (e_p e_i)
    "printed-kd-law": {"all": {"jacobian": "one", "kd_law": "printed"}, "sig": {}, "pid": {}},
}
#: the run length, s (two periods of the 0.05 Hz sine); the band is max |e| over its second half
DURATION = {"full": 40.0, "quick": 4.0}
#: the references the other readings rerun
READING_REFERENCES = ("triangular", "sine-0.05Hz")
#: Monte Carlo over the assumed plant values (uniform ranges; docs/ch11.md): draws, full only
MC_RANGES = {
    "tau_p": (0.03, 0.1),
    "x0": (10.0, 20.0),
    "r": (0.015, 0.025),
    "b_v": (0.02, 0.1),
    "tau_c": (0.05, 0.2),
    "muscle_scale": (0.8 * MUSCLE_SCALE, 1.2 * MUSCLE_SCALE),
}
MC_DRAWS = 3
MC_SEED = 11

#: the printed hardware bands, +-deg, as the text prints them (None: not stated)
PRINTED: dict[tuple[str, float], dict[str, str | None]] = {
    ("triangular", 0.5): {"PID": "1.5", "DNN-PID-SIG": "0.5", "DNN-PID-HYP": "0.5"},
    ("triangular", 2.0): {"PID": "2", "DNN-PID-SIG": "the same as 0.5 kg", "DNN-PID-HYP": "the same as 0.5 kg"},
    ("trapezoidal", 0.5): {"PID": "2", "DNN-PID-SIG": "0.5", "DNN-PID-HYP": "0.5"},
    ("trapezoidal", 2.0): {"PID": "2.2", "DNN-PID-SIG": "0.5", "DNN-PID-HYP": "0.5"},
    ("sine-0.05Hz", 0.5): {"PID": "3", "DNN-PID-SIG": "1.5", "DNN-PID-HYP": "1"},
    ("sine-0.05Hz", 2.0): {"PID": "4", "DNN-PID-SIG": "the same as 0.5 kg", "DNN-PID-HYP": "the same as 0.5 kg"},
    ("sine-0.2Hz", 0.5): {"PID": "uncontrollable and unstable", "DNN-PID-SIG": "1.5", "DNN-PID-HYP": None},
    ("sine-0.2Hz", 2.0): {"PID": "uncontrollable and unstable", "DNN-PID-SIG": None, "DNN-PID-HYP": "1"},
}
WHERE = {
    "triangular": "Sect. 4, Figs. 8a-c",
    "trapezoidal": "Sect. 4, Figs. 9a-c",
    "sine-0.05Hz": "Sect. 4, Figs. 10a-c",
    "sine-0.2Hz": "Sect. 4, Figs. 11a-b",
}


def _settings(label: str, reading: str) -> dict:
    r = READINGS[reading]
    if label == "PID":
        return {**CONTROLLERS["PID"], **r["pid"]}
    return {**CONTROLLERS[label], **r["all"], **(r["sig"] if label == "DNN-PID-SIG" else {})}


def _key(ref: str, payload: float) -> str:
    return f"{ref}@{payload:g}kg"


def _ran() -> None:
    """A run done, for nobody (a call outside :func:`reproduce` draws no bar)."""


def run_all(
    duration,
    backend,
    reading,
    references=tuple(REFERENCES),
    labels=tuple(CONTROLLERS),
    plant_changes=None,
    ran=_ran,
):
    out: dict = {}
    for ref in references:
        for pl in PAYLOADS:
            d = out[_key(ref, pl)] = {}
            for lab in labels:
                d[lab] = run(ref, pl, _settings(lab, reading), duration, backend, plant_changes)
                ran()
    return out


def _reading_labels(reading: str) -> tuple[str, ...]:
    """The controllers a reading reruns: the PID too only where the reading changes it (it does
    not learn: else its default runs serve)."""
    return ("DNN-PID-SIG", "DNN-PID-HYP") if not READINGS[reading]["pid"] else tuple(CONTROLLERS)


def run_count(readings, draws: int) -> int:
    """The runs :func:`reproduce` makes under ``readings`` (besides the default) and ``draws``
    Monte Carlo draws: the length of its bar."""
    n = len(REFERENCES) * len(PAYLOADS) * len(CONTROLLERS)
    n += sum(len(READING_REFERENCES) * len(PAYLOADS) * len(_reading_labels(r)) for r in readings)
    return n + draws * len(PAYLOADS) * len(CONTROLLERS)  # the Monte Carlo: the triangle, both payloads


def reproduce(out: Path, quick: bool = False, backend: str = "python", readings=None):
    from ...core import progress

    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    duration = DURATION["quick" if quick else "full"]
    if readings is None:
        readings = [] if quick else [r for r in READINGS if r != DEFAULT_READING]
    draws = 0 if quick else MC_DRAWS
    grad = gradient_check(points=50 if quick else 200)
    # a bar over the runs at a terminal (none under --json, in a pipe or a library call), the
    # phase beside it; closed on Ctrl-C too, so that "looplab: interrupted" has a line of its own
    bar = None

    def ran() -> None:
        if bar is not None:
            bar.update(1)

    def phase(text: str) -> None:
        if bar is not None:
            # drawn now only once the bar shows: tqdm's refresh ignores the bar's delay, and a bar
            # drawn before its delay is not cleared by close (nor before "looplab: interrupted")
            bar.set_postfix_str(text, refresh=bar.last_print_t >= bar.start_t + bar.delay)

    try:
        bar = progress.bar(run_count(readings, draws), None, desc="ch11 runs")
        phase(f"reading {DEFAULT_READING}")
        runs = run_all(duration, backend, DEFAULT_READING, ran=ran)
        rows = _claims(runs, DEFAULT_READING, quick) + _printed_rows(runs) + _additions(grad)
        other = {}
        for reading in readings:
            phase(f"reading {reading}")
            labels = _reading_labels(reading)
            rr = run_all(duration, backend, reading, READING_REFERENCES, labels, ran=ran)
            if "PID" not in labels:
                for k, d in rr.items():
                    d["PID"] = runs[k]["PID"]
            other[reading] = rr
            rows += _claims(rr, reading, quick)
        mc = monte_carlo(duration, backend, draws, ran, phase)
        rows += mc["rows"]
    finally:
        if bar is not None:
            bar.close()
    sc = claims_score(rows, DEFAULT_READING)
    bands = {k: {lab: r["band_deg"] for lab, r in d.items()} for k, d in runs.items()}
    payload = {
        "study": "ch11",
        "default_reading": DEFAULT_READING,
        "readings": {k: v for k, v in READINGS.items()},
        "gradient_check_max_rel_error": grad["max_rel_error"],
        "gradient_check": grad,
        "references": {
            "amplitude_deg": AMPLITUDE,
            "period_s": PERIOD,
            "duration_s": duration,
            "band": "max |e| over the run's second half (after the learning transient), deg",
        },
        "bands": bands,
        "printed_bands": {_key(*k): v for k, v in PRINTED.items()},
        "runs": {k: {c: {m: v for m, v in r.items() if m != "trace"} for c, r in d.items()} for k, d in runs.items()},
        "other_readings": {
            name: {k: {c: r["band_deg"] for c, r in d.items()} for k, d in rr.items()} for name, rr in other.items()
        },
        "monte_carlo": {k: v for k, v in mc.items() if k != "rows"},
        "claims": rows,
        "claims_score": sc,
        "quick": quick,
        "wall_s": 0.0,
    }
    from .report import write_report

    paths = write_report(payload, runs, out)
    payload["report_md"] = str(paths["report_md"])
    payload["wall_s"] = time.perf_counter() - t0
    (out / "ch11.json").write_text(json.dumps(payload, indent=1, default=float))
    lines = [f"report: {paths['report_md']}", f"gradient check: max relative error {grad['max_rel_error']:.2e}"]
    for k, d in bands.items():
        lines.append(f"{k}: " + ", ".join(f"{lab} +-{v:.2f} deg" for lab, v in d.items()))
    lines.append(f"claims: {sc['text']}")
    return payload, "\n".join(lines)


def _band_text(r) -> str:
    return f"+-{r['band_deg']:.3g} deg" if math.isfinite(r["band_deg"]) else f"no band ({r['status']})"


def _row(claim, where, source_value, ours, key, ok, reading, quick, why_not, **kw):
    if quick:
        return claim_row(
            claim,
            where=where,
            source_value=source_value,
            ours=ours,
            tolerance=margin_text(key),
            verdict=NOT_RUN_QUICK,
            reading=reading,
            why="the band needs the full run's second half",
            **kw,
        )
    return claim_row(
        claim,
        where=where,
        source_value=source_value,
        ours=ours,
        tolerance=margin_text(key),
        verdict=REPRODUCED if ok else NOT_REPRODUCED,
        reading=reading,
        why="" if ok else why_not,
        **kw,
    )


def _same(a: float, b: float) -> bool:
    """The ``unaffected`` margin: a within 5 % of the reference value b."""
    return math.isfinite(a) and math.isfinite(b) and b > 0 and abs(a - b) / b <= margin("unaffected").value


def _claims(runs, reading, quick) -> list:
    rows = []
    for ref in ("triangular", "trapezoidal", "sine-0.05Hz", "sine-0.2Hz"):
        for pl in PAYLOADS:
            k = _key(ref, pl)
            if k not in runs:
                continue
            d = runs[k]
            pid = d["PID"]["band_deg"]
            for lab in ("DNN-PID-SIG", "DNN-PID-HYP"):
                printed = PRINTED[(ref, pl)][lab]
                if printed is None:
                    continue  # the text states no band for this one
                b = d[lab]["band_deg"]
                rows.append(
                    _row(
                        f"{lab}'s error band lies inside the conventional PID's ({ref}, {pl:g} kg)",
                        WHERE[ref],
                        f"+-{printed} deg against the PID's {PRINTED[(ref, pl)]['PID']}"
                        if printed[0].isdigit()
                        else f"{printed} against the PID's {PRINTED[(ref, pl)]['PID']}",
                        f"{_band_text(d[lab])} against {_band_text(d['PID'])}",
                        "direction",
                        b < pid,
                        reading,
                        quick,
                        f"the DNN-PID's band {b:.3g} deg is not inside the PID's {pid:.3g} deg",
                    )
                )
    # the PID degrades at 2 kg (its band widens: "up to +-2 deg" against +-1.5, ...)
    for ref in ("triangular", "trapezoidal", "sine-0.05Hz"):
        a, b = _key(ref, 0.5), _key(ref, 2.0)
        if a not in runs or b not in runs:
            continue
        lo, hi = runs[a]["PID"]["band_deg"], runs[b]["PID"]["band_deg"]
        rows.append(
            _row(
                f"the conventional PID's error band widens at 2 kg ({ref})",
                WHERE[ref],
                f"+-{PRINTED[(ref, 2.0)]['PID']} deg at 2 kg against +-{PRINTED[(ref, 0.5)]['PID']} deg at 0.5 kg",
                f"+-{hi:.3g} deg against +-{lo:.3g} deg",
                "direction",
                hi > lo,
                reading,
                quick,
                f"the band at 2 kg ({hi:.3g} deg) is not wider than at 0.5 kg ({lo:.3g} deg)",
            )
        )
    # the DNN-PID's "same good result" at 2 kg
    for ref in ("triangular", "trapezoidal", "sine-0.05Hz"):
        a, b = _key(ref, 0.5), _key(ref, 2.0)
        if a not in runs or b not in runs:
            continue
        for lab in ("DNN-PID-SIG", "DNN-PID-HYP"):
            lo, hi = runs[a][lab]["band_deg"], runs[b][lab]["band_deg"]
            rows.append(
                _row(
                    f"{lab} gives the same band at 2 kg as at 0.5 kg ({ref})",
                    WHERE[ref],
                    "the same good result",
                    f"+-{hi:.3g} deg against +-{lo:.3g} deg",
                    "unaffected",
                    _same(hi, lo),
                    reading,
                    quick,
                    f"{hi:.3g} deg at 2 kg is {abs(hi - lo) / lo * 100 if lo > 0 else float('inf'):.0f} % from {lo:.3g} deg",
                )
            )
    # SIG and HYP equivalent on the triangle and the trapezoid; HYP best on the 0.05 Hz sine
    for ref in ("triangular", "trapezoidal"):
        for pl in PAYLOADS:
            k = _key(ref, pl)
            if k not in runs:
                continue
            s, h = runs[k]["DNN-PID-SIG"]["band_deg"], runs[k]["DNN-PID-HYP"]["band_deg"]
            rows.append(
                _row(
                    f"DNN-PID-SIG and -HYP give the same band ({ref}, {pl:g} kg)",
                    WHERE[ref],
                    "both +-0.5 deg",
                    f"SIG +-{s:.3g} deg, HYP +-{h:.3g} deg",
                    "unaffected",
                    _same(s, h),
                    reading,
                    quick,
                    f"SIG's {s:.3g} deg is not within 5 % of HYP's {h:.3g} deg",
                )
            )
    for pl in PAYLOADS:
        k = _key("sine-0.05Hz", pl)
        if k not in runs:
            continue
        s, h = runs[k]["DNN-PID-SIG"]["band_deg"], runs[k]["DNN-PID-HYP"]["band_deg"]
        rows.append(
            _row(
                f"DNN-PID-HYP's band is narrower than -SIG's (sinusoidal 0.05 Hz, {pl:g} kg)",
                WHERE["sine-0.05Hz"],
                "HYP +-1 deg, SIG +-1.5 deg" + (" (at 0.5 kg; 'the same good result' at 2 kg)" if pl == 2.0 else ""),
                f"HYP +-{h:.3g} deg, SIG +-{s:.3g} deg",
                "direction",
                h < s,
                reading,
                quick,
                f"HYP's {h:.3g} deg is not below SIG's {s:.3g} deg",
            )
        )
    # SIG's "significant overshoot in the initial stage" (not said of the trapezoid)
    for ref in ("triangular", "sine-0.05Hz"):
        k = _key(ref, 0.5)
        if k not in runs:
            continue
        s, h = runs[k]["DNN-PID-SIG"]["initial_max_error_deg"], runs[k]["DNN-PID-HYP"]["initial_max_error_deg"]
        ok = math.isfinite(s) and s >= (1.0 + margin("significant").value) * h
        rows.append(
            _row(
                f"DNN-PID-SIG overshoots significantly more than -HYP in the initial stage ({ref}, 0.5 kg)",
                WHERE[ref],
                "significant overshoot (figures only)",
                f"max |e| over the first 5 s: SIG {s:.3g} deg, HYP {h:.3g} deg",
                "significant",
                ok,
                reading,
                quick,
                f"SIG's {s:.3g} deg is not 10 % above HYP's {h:.3g} deg",
            )
        )
    # the PID at 0.2 Hz: "uncontrollable and unstable" (the 'stable' margin, inverted)
    for pl in PAYLOADS:
        k = _key("sine-0.2Hz", pl)
        if k not in runs:
            continue
        r = runs[k]["PID"]
        ok = r["status"] != "ok"
        rows.append(
            _row(
                f"the conventional PID is unstable on the 0.2 Hz sine ({pl:g} kg)",
                WHERE["sine-0.2Hz"],
                "impossible to apply ... uncontrollable and unstable",
                f"status {r['status']}, {_band_text(r)}",
                "stable",
                ok,
                reading,
                quick,
                f"the run stays within the plant's bounds (status {r['status']}): stable, with a band of {r['band_deg']:.3g} deg",
            )
        )
    return rows


def _printed_rows(runs) -> list:
    """The printed hardware bands: not testable (another rig), ours beside each."""
    rows = []
    for (ref, pl), d in PRINTED.items():
        for lab, printed in d.items():
            if printed is None or not printed[0].isdigit():
                continue
            r = runs[_key(ref, pl)][lab]
            rows.append(
                claim_row(
                    f"{lab}'s error band on the hardware ({ref}, {pl:g} kg)",
                    where=WHERE[ref],
                    source_value=f"+-{printed} deg",
                    ours=_band_text(r),
                    tolerance="half a unit of the printed digit (docs/claims.md 1); measured on the authors' rig",
                    verdict=NOT_TESTABLE,
                    reading=DEFAULT_READING,
                    why="a hardware band read from a plot of a rig whose model the chapter does not give; ours is a surrogate's",
                )
            )
    return rows


def _additions(grad) -> list:
    ok = grad["max_rel_error"] < 1e-6
    return [
        claim_row(
            "the analytic gradients (Eqs. 10-12, K_d's law corrected) equal finite differences",
            where="Eqs. 10-15",
            source_value="(the derivation)",
            ours=f"max relative error {grad['max_rel_error']:.2e} over {grad['points']} points per activation",
            tolerance="relative error below 1e-6 (central differences, h = 1e-6)",
            verdict=REPRODUCED if ok else NOT_REPRODUCED,
            reading=DEFAULT_READING,
            origin="looplab",
            why="" if ok else f"max relative error {grad['max_rel_error']:.2e}",
        )
    ]


def monte_carlo(duration, backend, draws, ran=_ran, phase=lambda text: None) -> dict:
    """The triangular reference at both payloads under the default reading, the assumed plant
    values drawn from :data:`MC_RANGES`: in how many draws each DNN-PID variant's band lies
    inside the PID's (a row each: reproduced where more than half do, docs/claims.md)."""
    from ...engine.distributed import map_draws

    rng = np.random.default_rng(MC_SEED)
    wins = {(lab, pl): 0 for lab in ("DNN-PID-SIG", "DNN-PID-HYP") for pl in PAYLOADS}
    samples = []
    plants = [{k: float(rng.uniform(*r)) for k, r in MC_RANGES.items()} for _ in range(draws)]
    # run_all's runs of every draw: here one after the other, or Dask tasks under 'reproduce --scheduler'
    each = [(pl, lab) for pl in PAYLOADS for lab in CONTROLLERS]
    jobs = [
        ("triangular", pl, _settings(lab, DEFAULT_READING), duration, backend, ch) for ch in plants for pl, lab in each
    ]
    per_draw = map_draws(run, jobs, len(each), ran, phase)
    for ch, results in zip(plants, per_draw, strict=True):
        res: dict = {}
        for (pl, lab), r in zip(each, results, strict=True):
            res.setdefault(_key("triangular", pl), {})[lab] = r
        rec: dict = {"plant": ch}
        for pl in PAYLOADS:
            d = res[_key("triangular", pl)]
            rec[f"{pl:g}kg"] = {lab: r["band_deg"] for lab, r in d.items()}
            for lab in ("DNN-PID-SIG", "DNN-PID-HYP"):
                wins[(lab, pl)] += d[lab]["band_deg"] < d["PID"]["band_deg"]
        samples.append(rec)
    rows = []
    for (lab, pl), w in wins.items():
        txt = f"{lab}'s error band lies inside the conventional PID's (triangular, {pl:g} kg, {draws} draws of the assumed plant values)"
        if draws == 0:
            rows.append(
                claim_row(
                    txt,
                    where=WHERE["triangular"],
                    source_value="+-0.5 deg against +-1.5 / 2 deg",
                    ours="(not run)",
                    tolerance=margin_text("direction") + "; more than half of the draws",
                    verdict=NOT_RUN_QUICK,
                    reading="monte-carlo",
                    why="the Monte Carlo runs with the full study only",
                )
            )
            continue
        ok = w > draws / 2
        rows.append(
            claim_row(
                txt,
                where=WHERE["triangular"],
                source_value="+-0.5 deg against +-1.5 / 2 deg",
                ours=f"inside in {w} of {draws} draws",
                tolerance=margin_text("direction") + "; more than half of the draws",
                verdict=REPRODUCED if ok else NOT_REPRODUCED,
                reading="monte-carlo",
                why="" if ok else f"inside in only {w} of {draws} draws",
            )
        )
    return {
        "draws": draws,
        "seed": MC_SEED,
        "ranges": MC_RANGES,
        "wins": {f"{lab}@{pl:g}kg": w for (lab, pl), w in wins.items()},
        "samples": samples,
        "rows": rows,
    }
