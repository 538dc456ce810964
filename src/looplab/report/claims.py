"""One rule for claims (docs/claims.md): the row every claims table is made of, the
tolerance a printed number implies, one margin per qualitative word, and the one score.

Every study builds its claims table from :func:`claim_row` and scores it with :func:`score`;
the index of ``looplab reproduce all``, the report and the CLI all print that score, so the
three agree. A row says where the claim is from (``origin``: the source, or one of looplab's
additions), the source's value and ours, the tolerance or margin that judged it, and the
reading of the source it was judged under. The headline counts the source's rows of the
default reading, a reading the study names before anything is run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation

# -- verdicts ---------------------------------------------------------------------------
REPRODUCED = "reproduced"
NOT_REPRODUCED = "not reproduced"
NOT_TESTABLE = "not testable"  # the source gives nothing a simulation can be compared with
NOT_RUN_QUICK = "not run (--quick)"  # the criterion needs the full run
VERDICTS = (REPRODUCED, NOT_REPRODUCED, NOT_TESTABLE, NOT_RUN_QUICK)

#: where a claim comes from: the source's text, or a comparison looplab adds (another
#: method, our own tuning); the two are scored apart
ORIGINS = ("source", "looplab")


@dataclass(frozen=True)
class Margin:
    """The one margin of a qualitative word, the same in every chapter."""

    words: tuple[str, ...]
    value: float
    meaning: str


#: one margin per qualitative word (docs/claims.md prints this table)
MARGINS: dict[str, Margin] = {
    "significant": Margin(
        ("significantly", "considerably", "markedly", "clearly", "substantially", "considerable"),
        0.10,
        "a relative difference of at least 10 % in the stated direction (and beyond 3 standard errors where the runs are noisy)",
    ),
    "much": Margin(
        ("much", "far", "many times", "highly"),
        2.0,
        "a ratio of at least 2 in the stated direction",
    ),
    "very_low_quality": Margin(
        ("very low quality", "very poor", "fails to track"),
        5.0,
        "an error measure at least 5 times that of the good reference it is contrasted with",
    ),
    "slight": Margin(
        ("slightly", "minor", "barely", "a little", "marginally", "very small"),
        0.10,
        "a relative difference in the stated direction of more than 0 and less than 10 %",
    ),
    "unaffected": Margin(
        ("unaffected", "does not depend", "insensitive", "the same", "independent of"),
        0.05,
        "every value within 5 % of the reference value (spread / reference at most 5 %)",
    ),
    "about": Margin(
        ("about", "around", "approximately", "roughly", "close to", "very similar", "almost the same"),
        0.20,
        "within 20 % of the stated value (a stated range widened by 20 % of its ends)",
    ),
    "monotone": Margin(
        ("increases with", "decreases with", "grows with", "monotone"),
        0.90,
        "Spearman rank correlation of at least 0.9 in the stated direction, and last beyond first",
    ),
    "good_tracking": Margin(
        ("good tracking", "tracks well", "accurate tracking"),
        0.05,
        "a mean absolute error of at most 5 % of the reference's step, and no run diverged",
    ),
    "direction": Margin(
        ("worse", "better", "less", "more", "larger", "smaller", "higher", "lower"),
        0.0,
        "a plain comparative: strictly in the stated direction, beyond 3 standard errors where the runs are noisy",
    ),
    "stable": Margin(
        ("stable", "bounded"),
        0.0,
        "no run diverged: every state within the plant's bounds over the whole run",
    ),
    "zero_error": Margin(
        ("zero steady-state error", "no offset", "removes the error", "e -> 0", "no overshoot", "eliminated"),
        0.01,
        "at most 1 % of the step (or of the reference's range): the final error, over the run's last tenth, or the overshoot",
    ),
}


#: the standard errors a noisy difference must exceed ("significant", "direction")
NOISY_STANDARD_ERRORS = 3.0
#: a rank correlation or ratio compared with its margin allows this much for float rounding
#: (a Spearman rho of exactly 0.9 computes as 0.8999999999999998)
ROUNDING = 1e-12


def at_least(value: float, bound: float) -> bool:
    """``value >= bound`` but for float rounding (:data:`ROUNDING`)."""
    return value >= bound - ROUNDING * max(1.0, abs(bound))


def margin(key: str) -> Margin:
    """The margin of one qualitative word (a key of :data:`MARGINS`)."""
    try:
        return MARGINS[key]
    except KeyError:
        raise KeyError(f"no margin {key!r}; the rule has {sorted(MARGINS)}") from None


def margin_text(key: str) -> str:
    """``'significantly': >= 10 % ...`` as a table prints it."""
    m = margin(key)
    return f"'{m.words[0]}': {m.meaning}"


# -- printed numbers ----------------------------------------------------------------------
def printed_tolerance(printed: str | float | int) -> float:
    """Half a unit of the last printed digit: ``'0.279' -> 0.0005``, ``'120' -> 0.5``,
    ``'1.2e-3' -> 5e-5``. Give the number as the source prints it (a string): a float has
    lost the digits the source printed."""
    text = str(printed).strip().replace("\u2212", "-")
    try:
        d = Decimal(text)
    except InvalidOperation:
        raise ValueError(f"printed value {printed!r}: not a number") from None
    exp = d.as_tuple().exponent
    if not isinstance(exp, int):
        raise ValueError(f"printed value {printed!r}: not finite")
    return 0.5 * 10.0**exp


def within_printed(ours: float, printed: str, extra: float = 0.0) -> tuple[bool, float]:
    """``(ok, tolerance)``: ``ours`` rounds to the printed value (within half a unit of its
    last digit), with ``extra`` (absolute) added where the text justifies more."""
    tol = printed_tolerance(printed) + abs(extra)
    value = float(str(printed).replace("\u2212", "-"))
    ok = ours is not None and math.isfinite(ours) and abs(ours - value) <= tol * (1 + 1e-12)
    return ok, tol


def verdict(ok: bool | None) -> str:
    """``reproduced`` / ``not reproduced`` / ``not testable`` (``None``)."""
    if ok is None:
        return NOT_TESTABLE
    return REPRODUCED if ok else NOT_REPRODUCED


def claim_row(
    claim: str,
    *,
    source_value,
    ours,
    tolerance: str,
    verdict: str,
    reading: str = "default",
    origin: str = "source",
    where: str = "",
    why: str = "",
    **extra,
) -> dict:
    """One row of a claims table, checked: the verdict is one of :data:`VERDICTS`, the origin
    one of :data:`ORIGINS`, and the tolerance is said (the margin's words or the printed
    digits' half unit)."""
    if verdict not in VERDICTS:
        raise ValueError(f"verdict {verdict!r}: one of {VERDICTS}")
    if origin not in ORIGINS:
        raise ValueError(f"origin {origin!r}: one of {ORIGINS}")
    if not str(tolerance).strip():
        raise ValueError(f"claim {claim!r}: a row states its tolerance or margin")
    row = {
        "claim": claim,
        "where": where,
        "origin": origin,
        "reading": reading,
        "source_value": source_value,
        "ours": ours,
        "tolerance": tolerance,
        "verdict": verdict,
        "why": why,
    }
    row.update(extra)
    return row


def score(rows: list[dict], default_reading: str = "default") -> dict:
    """The headline: the source's claims of the default reading, reproduced of judged.

    Rows ``not testable`` or ``not run (--quick)`` are counted apart (``untested``), never as
    reproduced. looplab's additions are scored on their own (``additions``). Returns
    ``{"matched", "total", "untested", "reading", "text", "additions": {...}}``."""

    def count(sel: list[dict]) -> tuple[int, int, int]:
        k = sum(r["verdict"] == REPRODUCED for r in sel)
        n = sum(r["verdict"] in (REPRODUCED, NOT_REPRODUCED) for r in sel)
        return k, n, len(sel) - n

    mine = [r for r in rows if r.get("reading", "default") == default_reading]
    k, n, u = count([r for r in mine if r.get("origin", "source") == "source"])
    ak, an, au = count([r for r in mine if r.get("origin") == "looplab"])
    text = f"{k}/{n} claims reproduced"
    if default_reading != "default":
        text += f" (reading {default_reading})"
    if u:
        text += f", {u} not judged"
    return {
        "matched": k,
        "total": n,
        "untested": u,
        "reading": default_reading,
        "text": text,
        "additions": {"matched": ak, "total": an, "untested": au},
    }


def readings_summary(rows: list[dict], default_reading: str = "default") -> dict[str, dict]:
    """The score of every reading present, keyed by reading (the default one marked); a
    best-of-N figure is this, labelled as such, never the headline."""
    names = sorted({r.get("reading", "default") for r in rows})
    out = {}
    for name in names:
        s = score(rows, name)
        s["default"] = name == default_reading
        out[name] = s
    return out
