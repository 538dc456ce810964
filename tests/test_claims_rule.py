"""The one rule for claims (docs/claims.md) as report/claims.py applies it."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from looplab.report import claims as C

DOC = Path(__file__).resolve().parents[1] / "docs" / "claims.md"


def test_the_page_prints_the_margins_the_code_applies():
    rows = {}
    for line in DOC.read_text().splitlines():
        m = re.match(r"^\| (\w+) \| (.+?) \| (.+?) \|$", line)
        if m and m.group(1) not in ("key",):
            rows[m.group(1)] = (m.group(2), m.group(3))
    assert set(rows) == set(C.MARGINS)
    for key, (words, meaning) in rows.items():
        assert tuple(w.strip() for w in words.split(",")) == C.MARGINS[key].words, key
        assert meaning == C.MARGINS[key].meaning, key


@pytest.mark.parametrize(
    "printed, half_unit",
    [("0.279", 0.0005), ("120", 0.5), ("1.2e-3", 0.00005), ("-3.2", 0.05), ("8", 0.5), ("0.0300", 0.00005)],
)
def test_printed_digits_set_the_tolerance(printed, half_unit):
    assert C.printed_tolerance(printed) == pytest.approx(half_unit, rel=1e-12)


def test_within_printed_is_rounding_to_the_printed_value():
    assert C.within_printed(0.2794, "0.279")[0]
    assert not C.within_printed(0.2796, "0.279")[0]
    assert not C.within_printed(0.230, "0.279")[0]  # 17.7 % off is not reproduced
    assert C.within_printed(0.2796, "0.279", extra=0.001) == (True, pytest.approx(0.0015))
    assert not C.within_printed(float("nan"), "0.279")[0]
    with pytest.raises(ValueError, match="not a number"):
        C.printed_tolerance("about 3")


def test_a_row_states_its_tolerance_and_a_known_verdict():
    with pytest.raises(ValueError, match="tolerance"):
        C.claim_row("x", source_value=1, ours=1, tolerance=" ", verdict=C.REPRODUCED)
    with pytest.raises(ValueError, match="verdict"):
        C.claim_row("x", source_value=1, ours=1, tolerance="+-1", verdict="matched-ish")
    with pytest.raises(ValueError, match="origin"):
        C.claim_row("x", source_value=1, ours=1, tolerance="+-1", verdict=C.REPRODUCED, origin="blog")


def test_the_score_counts_the_sources_rows_of_the_default_reading_only():
    def r(v, reading="a", origin="source"):
        return C.claim_row("c", source_value=0, ours=0, tolerance="t", verdict=v, reading=reading, origin=origin)

    rows = [
        r(C.REPRODUCED),
        r(C.NOT_REPRODUCED),
        r(C.NOT_RUN_QUICK),
        r(C.REPRODUCED, reading="b"),
        r(C.REPRODUCED, reading="b"),
        r(C.REPRODUCED, origin="looplab"),
    ]
    s = C.score(rows, "a")
    assert (s["matched"], s["total"], s["untested"]) == (1, 2, 1)
    assert s["additions"] == {"matched": 1, "total": 1, "untested": 0}
    assert s["text"] == "1/2 claims reproduced (reading a), 1 not judged"
    every = C.readings_summary(rows, "a")
    assert every["a"]["default"] and not every["b"]["default"]
    assert (every["b"]["matched"], every["b"]["total"]) == (2, 2)


def test_an_unknown_margin_names_the_known_ones():
    with pytest.raises(KeyError, match="significant"):
        C.margin("hugely")
