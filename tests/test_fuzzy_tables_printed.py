"""The FPID's fuzzy rule tables (book chapter 4) against independently typed copies.

* Table 1 (Delta-K_p), the only table the chapter prints: its lines are copied verbatim from
  seed 1 (tab-separated, with the OCR's Cyrillic "\u0420\u041c"/"\u0420\u0412" for PM/PB, normalised here) and
  parsed.
* Liu Jinkun's tables (``LIU_*``; *Advanced PID Control and MATLAB Simulation*): the rule
  list of his fuzzy self-tuning PID script ("Fuzzy Tunning PID Control", ``newfis('fuzzpid')``;
  public copies e.g. liujimu/fuzzy_control_homework ``fuzzPID.m``, holly-heyi/classwork
  ``Fuzzyrule.m``), typed here in its own numeric form ``[e ec kp ki kd]`` with 1..7 = NB..PB.
  The module's tables follow the printed tables, which the script matches in 146 of the 147
  cells; the one exception, Delta-K_d at (e = PM, ec = NM), is printed NS where the script
  has PS, and is asserted as such.

Both sides of the scikit-fuzzy comparison (tests/test_ch04_models.py) are built from the
module's tables, so only a comparison with typed copies finds a transcription error. The
FLC itself is checked too: at each cell's centre exactly one rule fires and the crisp output
is the centroid of the typed cell's term.
"""

from __future__ import annotations

import pytest

from looplab.controllers.fpid import TABLES, FPIDParams
from looplab.controllers.fuzzy.tables import LABELS7, LIU_DKD, LIU_DKI, LIU_DKP, TABLE1_DKP, ZERO

LABELS = ("NB", "NM", "NS", "ZO", "PS", "PM", "PB")

#: seed 1, chapter 4, Table 1 "Fuzzy rule base of Delta-K_p", verbatim (rows e, columns ec)
TABLE1_SEED = [
    "\u0394K_p ec\tNB\tNM\tNS\tZO\tPS\t\u0420\u041c\t\u0420\u0412",
    "NB\tNB\tNB\tNM\tPB\tPB\t\u0420\u0412\tZO",
    "NM\tNB\tNB\tNM\tPM\tPB\tZO\tPS",
    "NS\tNB\tNM\tNS\tPS\tZO\tNM\tNS",
    "ZO\tNB\tNM\tNS\tZO\tNS\tNM\tNB",
    "PS\tNS\tNM\tZO\tPS\tNS\tNM\tNB",
    "PM\tPS\tZO\tPB\tPM\tNM\tNB\tNB",
    "PB\tZO\tPB\tPB\tPB\tNM\tNB\tNB",
]
#: the OCR's Cyrillic look-alikes (Er, Em, Ve) -> Latin
OCR = str.maketrans({"\u0420": "P", "\u041c": "M", "\u0412": "B"})

#: Liu's script: rulelist rows [e ec kp ki kd] (the trailing weight and AND columns dropped)
LIU_RULELIST = """
1 1 7 1 5; 1 2 7 1 3; 1 3 6 2 1; 1 4 6 2 1; 1 5 5 3 1; 1 6 4 4 2; 1 7 4 4 5;
2 1 7 1 5; 2 2 7 1 3; 2 3 6 2 1; 2 4 5 3 2; 2 5 5 3 2; 2 6 4 4 3; 2 7 3 4 4;
3 1 6 1 4; 3 2 6 2 3; 3 3 6 3 2; 3 4 5 3 2; 3 5 4 4 3; 3 6 3 5 3; 3 7 3 5 4;
4 1 6 2 4; 4 2 6 2 3; 4 3 5 3 3; 4 4 4 4 3; 4 5 3 5 3; 4 6 2 6 3; 4 7 2 6 4;
5 1 5 2 4; 5 2 5 3 4; 5 3 4 4 4; 5 4 3 5 4; 5 5 3 5 4; 5 6 2 6 4; 5 7 2 7 4;
6 1 5 4 7; 6 2 4 4 5; 6 3 3 5 5; 6 4 2 5 5; 6 5 2 6 5; 6 6 2 7 5; 6 7 1 7 7;
7 1 4 4 7; 7 2 4 4 6; 7 3 2 5 6; 7 4 2 6 6; 7 5 2 6 5; 7 6 1 7 5; 7 7 1 7 7
"""
#: where the printed Delta-K_d table and the script differ: (e, ec) -> (printed, script)
LIU_KD_PRINTED_NOT_SCRIPT = {("PM", "NM"): ("NS", "PS")}


def table1_from_seed():
    head, *rows = (line.translate(OCR).split("\t") for line in TABLE1_SEED)
    assert head[1:] == list(LABELS)
    assert [r[0] for r in rows] == list(LABELS)
    return [r[1:] for r in rows]


def liu_from_script():
    """(kp, ki, kd) tables from the rule list; every (e, ec) cell exactly once."""
    tabs = [[[None] * 7 for _ in range(7)] for _ in range(3)]
    rows = [r.split() for r in LIU_RULELIST.replace("\n", " ").split(";")]
    assert len(rows) == 49
    for r in rows:
        i, j, *outs = (int(v) - 1 for v in r)
        for t, o in zip(tabs, outs):
            assert t[i][j] is None
            t[i][j] = LABELS[o]
    return tabs


def test_labels_are_the_chapters_seven_terms():
    assert tuple(LABELS7) == LABELS


def test_table1_is_the_printed_table_cell_by_cell():
    seed = table1_from_seed()
    assert len(TABLE1_DKP) == 7
    for i in range(7):
        for j in range(7):
            assert TABLE1_DKP[i][j] == seed[i][j], f"Table 1 at e={LABELS[i]}, ec={LABELS[j]}"


def test_table1_states_the_printed_example_rule():
    """The text: "if e=NB and ec=NB then Delta-K_p =NB" (its other two consequents are not Table 1's)."""
    assert TABLE1_DKP[0][0] == "NB"


@pytest.mark.parametrize("k, table", [(0, LIU_DKP), (1, LIU_DKI), (2, LIU_DKD)], ids=["dKp", "dKi", "dKd"])
def test_liu_tables_are_liu_scripts_rule_list_cell_by_cell(k, table):
    script = liu_from_script()[k]
    for i in range(7):
        for j in range(7):
            cell = (LABELS[i], LABELS[j])
            if k == 2 and cell in LIU_KD_PRINTED_NOT_SCRIPT:
                printed, theirs = LIU_KD_PRINTED_NOT_SCRIPT[cell]
                assert script[i][j] == theirs
                assert table[i][j] == printed, f"Delta-Kd at e={cell[0]}, ec={cell[1]}"
                continue
            assert table[i][j] == script[i][j], f"table {k} at e={cell[0]}, ec={cell[1]}"


def test_the_readings_use_the_tables_they_name():
    assert TABLES["table1+liu"] == (TABLE1_DKP, LIU_DKI, LIU_DKD)
    assert TABLES["table1+zero"] == (TABLE1_DKP, ZERO, ZERO)
    assert TABLES["liu"] == (LIU_DKP, LIU_DKI, LIU_DKD)
    assert all(c == "ZO" for r in ZERO for c in r) and len(ZERO) == 7


def _centroid(label: str) -> float:
    """The centroid of a term on [-0.6, 0.6] (triangles, shoulders at the ends): the peak
    inside, 0.6 - 0.2/3 at the ends (a half triangle of base 0.2)."""
    k = LABELS.index(label) - 3
    if abs(k) == 3:
        return (0.6 - 0.2 / 3) * (1 if k > 0 else -1)
    return 0.2 * k


@pytest.mark.parametrize("reading", ["table1+liu", "liu"])
def test_the_flc_fires_the_typed_cell_at_each_centre(reading):
    """At (e, ec) on a cell's centre only that rule fires (triangles: memberships 1 and 0):
    each output is the centroid of the typed table's term (grid 0.01: within 2e-3)."""
    seed1 = table1_from_seed()
    kp_s, ki_s, kd_s = liu_from_script()
    kd_printed = [row[:] for row in kd_s]
    for (e, ec), (printed, _) in LIU_KD_PRINTED_NOT_SCRIPT.items():
        kd_printed[LABELS.index(e)][LABELS.index(ec)] = printed
    typed = (seed1 if reading == "table1+liu" else kp_s, ki_s, kd_printed)
    fs = FPIDParams(ke=1.0, kec=1.0, tables=reading, mf="tri").flc()
    for i in range(7):
        for j in range(7):
            out = fs.evaluate(float(i - 3), float(j - 3))
            for k in range(3):
                want = _centroid(typed[k][i][j])
                assert out[k] == pytest.approx(want, abs=2e-3), f"output {k} at e={LABELS[i]}, ec={LABELS[j]}"
