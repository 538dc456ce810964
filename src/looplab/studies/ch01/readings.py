"""Chapter 1's readings and its rows under the one claims rule (docs/claims.md).

The chapter leaves several things open: two of Table 3's alphas that do not give its printed
K, the gains its closed loops ran with, the operating point and amplitude of its dry and rain
identification, the start of its benchmark row, the step of Table 5, the case and the K_La
unit of Fig. 11, and the band of its settling times. Each is a choice; the **default
reading** takes one option of each (:data:`DEFAULT_CHOICES`, named here before anything runs,
with the reason), and every other option is a reading of its own, its rows beside the
default's. The headline (:func:`looplab.report.claims.score`) counts the source's rows of the
default reading alone.

:func:`row` is every claims row of the study (``claim_row``: tolerance, reading, origin), and
:func:`printed_matrix` / :func:`carried` give the tolerance of a printed matrix computed from
other printed matrices: half a unit of its own last digit, plus the half units of the printed
inputs carried through the formula (first order, worst case).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ...report.claims import NOT_RUN_QUICK, claim_row, margin, margin_text, printed_tolerance, verdict

#: the reading the headline counts (named before anything runs: the choices below)
DEFAULT_READING = "default"

#: what the default reading takes where the chapter leaves a choice open, and why
DEFAULT_CHOICES = {
    "alpha": (
        "Table 3's and Table 4's alpha as printed (Case 1 0.98, 0.95, 0.96; Case 2 0.988, 0.985)",
        "docs/claims.md: a number is taken as the source prints it; that a digit was dropped is our "
        "hypothesis, which the printed K supports and the text does not state",
    ),
    "gains": (
        "the closed loops run the chapter's printed gains (eps K_i, rho K_c, rho K, eps K of each column) "
        "on our plant: Table 3's in Case 1 (Table 5, Figs. 6, 9, 11, 12, the noise runs), Table 4's in "
        "Case 2 (the dry column in Table 6 and Fig. 7; the constant column in Figs. 5 and 10 and Fig. 11 "
        "read as Case 2, on our u2 model)",
        "the printed gains are the chapter's own controllers as printed; Table 3's were designed on a "
        "constant model that our plant reproduces (our linearised G(0)^-1 is Table 3's constant K_i "
        "within 6 %); a re-tuning rests on our identification and on what Eqs. 26-34 leave open. "
        "(Case 2 took this choice once Table 4's gains were run, issue 31; before, our u2 tuning was "
        "its only loop: that is now the reading 'gains re-tuned: the constant model's tuning')",
    ),
    "identification": (
        "the dry and rain models identified around the open-loop point (K_La 240/240/84 1/d) with "
        "PRBS +-10 % of K_La, the procedure of the constant model; measured influent as inputs (Eq. 4); "
        "Case 2's dry model the same path around u2's commands (Q_intr 58104 m3/d, K_La5 210 1/d), "
        "days 7-14 of the dry file",
        "the chapter states one procedure for its three models, and its constant model sits at the "
        "open-loop point (Table 3's K_i is our G(0)^-1 there within 6 %, 27 % at the set points); "
        "Case 2's design point is u2 (Sect. 3.1.1), and at its 0.01-d sampling Case 1's days 7-11 "
        "hold 400 samples, days 7-14 700",
    ),
    "benchmark": (
        "the benchmark row by Copp (2002)'s protocol: constant influent to steady state, 14 days of "
        "dry weather, then the evaluated dry file, with Copp (2002)'s nitrate sensor; Table 6's "
        "percentages each design against the benchmark run from the same start (the closed-loop "
        "equilibrium of the constant influent)",
        "the chapter takes its benchmark strategy from Copp (2002) ('the basic control strategy in "
        "benchmark simulation study, proposed by (Copp, 2002)'), whose protocol this is",
    ),
    "table5": (
        "Table 5's runs: from the open-loop steady state, the three set points stepped to 1.5/3/2 mg/l "
        "together at t = 0.01 d; T_s in a 2 % band",
        "the chapter's set-point test is the response to its set points (1.5, 3, 2 mg/l), under the "
        "constant influent of its constant model, which sits at the open-loop point; 2 % is the "
        "textbook settling band (the chapter names none)",
    ),
    "fig11": (
        "Fig. 11's printed levels read as Case 1, K_La in 1/d",
        "the printed levels include M1, which exists in Case 1 only; the chapter's K_La is in 1/d "
        "(Eq. 35's text) and its frequencies in rad/d",
    ),
}

# the other readings: each changes one choice of the default
ALPHA_REREAD = "alpha re-read: one dropped digit restored"
RETUNED = "gains re-tuned: Eq. 34 on our identified model"
RETUNED_CONSTANT = "gains re-tuned: the constant model's tuning under dry and rain"
AT_SETPOINTS = "dry/rain identified at the set points, PRBS +-30 %"
BENCH_EQUILIBRIUM = "benchmark from the constant-influent equilibrium, ideal sensors"
ONE_LOOP = "Table 5: one loop at a time (+10 %)"
BAND_5 = "Table 5: T_s in a 5 % band"
KLA_PER_H = "Fig. 11: K_La in 1/h"
KLA_PER_MIN = "Fig. 11: K_La in 1/min"
FIG11_CASE2 = "Fig. 11 read as Case 2"

READINGS = {
    DEFAULT_READING: "the default: " + "; ".join(c for c, _ in DEFAULT_CHOICES.values()),
    ALPHA_REREAD: "each printed alpha read with one digit restored: of the numbers one inserted digit away from "
    "it, the one whose Eq. 25 K is nearest the printed K (Case 1 dry 0.95 -> 0.995, rain 0.96 -> 0.996; each row "
    "names its alpha)",
    RETUNED: "the closed loops with the designs tuned by Eq. 34 on our identified model of the condition, not the "
    "printed gains: Case 1 M1-M4 from Table 3's scalars (M4's alpha held at Table 3's, for dry and rain the "
    "re-read 0.995/0.996); Case 2 M2-M4 from Table 4's dry scalars, on our dry model (Table 6, Fig. 7) and our "
    "u2 model (Figs. 5, 10, 11)",
    RETUNED_CONSTANT: "Fig. 6's runs (Case 1) and Table 6's and Fig. 7's (Case 2) with the constant model's Eq.-34 "
    "tuning (Case 2: our u2 model, from Table 4's dry scalars)",
    AT_SETPOINTS: "dry and rain identified around the set-point state (K_La 222.9/274.1/137.7 1/d) with PRBS "
    "+-30 % of those K_La",
    BENCH_EQUILIBRIUM: "the benchmark row from the closed-loop equilibrium of the constant influent, ideal "
    "sensors (plants/bsm1/readings.py 'ideal')",
    ONE_LOOP: "from the set-point state, one set point stepped by +10 % in a run of its own, the others held",
    BAND_5: "Table 5's settling times in a band of 5 % of the step",
    KLA_PER_H: "G in (mg/l) per (1/h): +27.6 dB",
    KLA_PER_MIN: "G in (mg/l) per (1/min): +63.2 dB",
    FIG11_CASE2: "Fig. 11's levels and order read as Case 2 (M2 > M4 > M3; M1 is not applicable there)",
}


def both(*readings: str) -> str:
    """The reading of a row judged under several non-default choices at once."""
    names = [r for r in readings if r != DEFAULT_READING]
    return "; ".join(names) if names else DEFAULT_READING


def row(
    claim: str,
    *,
    where: str,
    source_value,
    tolerance: str,
    result=None,
    reading: str = DEFAULT_READING,
    origin: str = "source",
    **extra,
) -> dict:
    """One claims row. ``result`` is ``(ours, ok, why)`` (``ok`` True/False, None for not
    testable, or a verdict word), or None where the criterion needs the full run."""
    if result is None:
        return claim_row(
            claim,
            where=where,
            origin=origin,
            reading=reading,
            source_value=source_value,
            ours="-",
            tolerance=tolerance,
            verdict=NOT_RUN_QUICK,
            why="needs the full run (without --quick)",
            **extra,
        )
    ours, ok, why = result
    v = ok if isinstance(ok, str) else verdict(None if ok is None else bool(ok))
    return claim_row(
        claim,
        where=where,
        origin=origin,
        reading=reading,
        source_value=source_value,
        ours=ours,
        tolerance=tolerance,
        verdict=v,
        why=why,
        **extra,
    )


# -- printed matrices and the tolerance carried from printed inputs --------------------------
def printed_matrix(rows) -> tuple[np.ndarray, np.ndarray]:
    """A matrix as printed (rows of strings, ``"59.14 26.06 -40.77"``): its values and the
    half unit of each entry's last printed digit."""
    vals = np.array([[float(x) for x in r.split()] for r in rows])
    half = np.array([[printed_tolerance(x) for x in r.split()] for r in rows])
    return vals, half


def half_unit(text: str) -> float:
    return printed_tolerance(text)


def carried(f, inputs: list[tuple[ArrayLike, ArrayLike]], step: float = 1e-3) -> np.ndarray:
    """The first-order worst-case change of ``f(*values)`` when every printed input moves by
    its half unit: sum over inputs and entries of |df/dp| * half(p) (central differences of
    ``step`` half units). ``inputs``: (values, half units) per argument, arrays or scalars."""
    vals = [np.array(v, dtype=float) for v, _ in inputs]
    base = np.asarray(f(*vals), dtype=float)
    total = np.zeros_like(base)
    for k, (_, h) in enumerate(inputs):
        h = np.broadcast_to(np.asarray(h, dtype=float), vals[k].shape)
        for idx in np.ndindex(vals[k].shape or (1,)):
            idx = idx if vals[k].shape else ()
            if h[idx] == 0:
                continue
            d = step * h[idx]
            up = [v.copy() for v in vals]
            dn = [v.copy() for v in vals]
            up[k][idx] += d
            dn[k][idx] -= d
            slope = (np.asarray(f(*up)) - np.asarray(f(*dn))) / (2 * d)
            total += np.abs(slope) * h[idx]
    return total


def digit_insertions(printed: str) -> list[str]:
    """The numbers one digit longer than ``printed`` with one digit inserted after the point
    (``'0.95'`` -> ``'0.095'``, ..., ``'0.995'``, ..., ``'0.959'``): the candidates of a dropped digit."""
    head, tail = printed.split(".")
    out = set()
    for i in range(len(tail) + 1):
        for d in "0123456789":
            out.add(f"{head}.{tail[:i]}{d}{tail[i:]}")
    return sorted(out, key=lambda s: (float(s), s))


__all__ = [
    "ALPHA_REREAD",
    "AT_SETPOINTS",
    "BAND_5",
    "BENCH_EQUILIBRIUM",
    "DEFAULT_CHOICES",
    "DEFAULT_READING",
    "FIG11_CASE2",
    "KLA_PER_H",
    "KLA_PER_MIN",
    "ONE_LOOP",
    "READINGS",
    "RETUNED",
    "RETUNED_CONSTANT",
    "both",
    "carried",
    "digit_insertions",
    "margin",
    "margin_text",
    "printed_matrix",
    "row",
]
