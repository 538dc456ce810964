"""The rule tables of the book's chapter 10 (Pratumsuwan & Thongchaisuratkrul), rows e, columns
Delta-e (the text's worked example, "if error is zero and change of error is negative medium,
then ... negative big", holds only in that orientation: cell (ZO, NM) = NB).

* :data:`TABLE1`: the FLC's 5x5 rules, labels NB N Z P PB (the OCR's Greek/Cyrillic N and P read
  as Latin). It is the saturated sum of the indices (Z at 0, N/P at |i + j| in {1, 2}, NB/PB
  beyond), which tests/test_ch10_controllers.py checks against the table typed from the text.
* :data:`TABLE2`: the pre-compensator's 7x7 rules; 28 of 49 cells are printed, ``None`` marks an
  empty cell. Two readings of the empty cells: ``"no-rule"`` (the default: a sparse rule base,
  as Kim et al. 1994 use; where nothing fires mu = 0) and ``"zero"`` (an empty cell is ZO).
"""

from __future__ import annotations

LABELS5 = ("NB", "N", "Z", "P", "PB")
LABELS7 = ("NB", "NM", "NS", "ZO", "PS", "PM", "PB")
EMPTY_READINGS = ("no-rule", "zero")


def _t(text: str) -> tuple:
    return tuple(tuple(None if c == "." else c for c in row.split()) for row in text.strip().splitlines())


TABLE1 = _t(
    """
    NB NB N  N  Z
    NB N  N  Z  P
    N  N  Z  P  P
    N  Z  P  P  PB
    Z  P  P  PB PB
    """
)

TABLE2 = _t(
    """
    .  NB NB NB NM .  .
    .  .  .  NM NM .  .
    .  .  .  NS PS .  PM
    NB NB NM ZO PS PM PM
    NB NB NM PS PM PB PB
    .  .  NM PM .  PB .
    .  .  PM PB .  .  .
    """
)


def table2(empty: str = "no-rule") -> tuple:
    """Table 2 under a reading of its empty cells (module docstring)."""
    if empty not in EMPTY_READINGS:
        raise ValueError(f"empty={empty!r}: allowed {', '.join(EMPTY_READINGS)}")
    if empty == "no-rule":
        return TABLE2
    return tuple(tuple("ZO" if c is None else c for c in row) for row in TABLE2)
