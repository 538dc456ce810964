"""The chapter-10 controllers: Table 1 and Table 2 typed here from the seed text (not imported),
Table 1's saturated-sum rule, Eq. 15 = Eq. 8 while nothing saturates, and the fuzzy systems
against scikit-fuzzy."""

from __future__ import annotations

import numpy as np
import pytest

from looplab.controllers import hybrid_fuzzy_pid as H
from looplab.controllers.hybrid_fuzzy_pid_tables import TABLE1, TABLE2, table2
from looplab.engine.frame import F_R, F_Y, N_FRAME
from looplab.engine.system import SystemPlant

# seed text, chapter 10, Table 1 (rows and columns NB N Z P PB; the OCR's Greek/Cyrillic letters read as Latin)
SEED_TABLE1 = """
NB NB NB N N Z
N NB N N Z P
Z N N Z P P
P N Z P P PB
PB Z P P PB PB
"""
# Table 2 (rows e, columns De: NB NM NS ZO PS PM PB); "." where the text's cell is empty
SEED_TABLE2 = """
NB . NB NB NB NM . .
NM . . . NM NM . .
NS . . . NS PS . PM
ZO NB NB NM ZO PS PM PM
PS NB NB NM PS PM PB PB
PM . . NM PM . PB .
PB . . PM PB . . .
"""
L5 = ["NB", "N", "Z", "P", "PB"]


def _rows(text):
    return [line.split()[1:] for line in text.strip().splitlines()]


def test_table1_as_printed():
    assert [list(r) for r in TABLE1] == _rows(SEED_TABLE1)


def test_table2_as_printed_with_its_empty_cells():
    want = [[None if c == "." else c for c in r] for r in _rows(SEED_TABLE2)]
    assert [list(r) for r in TABLE2] == want
    assert sum(c is not None for r in TABLE2 for c in r) == 28
    # the worked example: e = ZO, De = NM -> NB
    assert TABLE2[3][1] == "NB"
    assert all(c is not None for r in table2("zero") for c in r)


def test_table1_is_the_saturated_sum():
    for i, row in enumerate(_rows(SEED_TABLE1)):
        for j, cell in enumerate(row):
            s = (i - 2) + (j - 2)
            want = "Z" if s == 0 else (("P" if s > 0 else "N") if abs(s) <= 2 else ("PB" if s > 0 else "NB"))
            assert cell == want


def _plant():
    def deriv(x, uc, w, p, dx):
        dx[0] = 0.0

    def out(x, uc, p, y):
        y[0] = 0.0

    return SystemPlant(deriv, out, np.zeros(1), np.zeros(1), states=("x",), inputs=("u",), outputs=("y",))


def _run(ctrl, e_seq):
    s = ctrl.state0.copy()
    fr = np.zeros((N_FRAME, 1))
    u = np.zeros(1)
    out = []
    for e in e_seq:
        fr[F_R, 0] = e
        fr[F_Y, 0] = 0.0
        ctrl.step(s, ctrl.params, fr, u)
        out.append(u[0])
    return np.array(out)


def test_eq15_equals_eq8_while_nothing_saturates():
    prm = H.HybridFuzzyPIDParams(kp=5.6, ki=0.07, kd=1.3, precompensate=False)
    e = np.sin(np.linspace(0, 6, 300)) * 0.8 + 0.1
    u8 = _run(H.hybrid_fuzzy_pid(prm, 0.005, _plant(), "pid-eq8"), e)
    u15 = _run(H.hybrid_fuzzy_pid(prm, 0.005, _plant(), "precomp-pid"), e)
    # Eq. 8 written here: u = Kp e + Ki sum e + Kd (e(k) - e(k-1)), from rest
    ref = 5.6 * e + 0.07 * np.cumsum(e) + 1.3 * np.diff(np.concatenate([[0.0], e]))
    assert np.max(np.abs(u8 - ref)) < 1e-12
    assert np.max(np.abs(u15 - u8)) < 1e-11
    assert np.max(np.abs(u8)) < 10.0  # nothing saturated
    # a 10 % error in K_P shows
    u_bad = _run(H.hybrid_fuzzy_pid(H.HybridFuzzyPIDParams(kp=6.16, ki=0.07, kd=1.3), 0.005, _plant(), "pid-eq8"), e)
    assert np.max(np.abs(u_bad - ref)) > 0.1


def test_hybrid_switches_at_e0_to_eq24():
    prm = H.HybridFuzzyPIDParams(precompensate=False)
    c = H.hybrid_fuzzy_pid(prm, 0.005, _plant(), "hybrid-fuzzy-pid")
    # a large constant error: the FLC of Table 1 with K1 y'_m; y = 0 so y'_m = r = e
    u = _run(c, [2.0, 2.0])
    flc = prm.flc().evaluate(2.0, 0.0)[0]
    assert u[1] == pytest.approx(min(0.93 * 2.0 + flc, 10.0), rel=1e-12)
    # below e0: the incremental PID from rest
    u = _run(H.hybrid_fuzzy_pid(prm, 0.005, _plant(), "hybrid-fuzzy-pid"), [0.5, 0.5])
    assert u[0] == pytest.approx(5.6 * 0.5 + 0.02 * 0.5, rel=1e-12)
    assert u[1] == pytest.approx(u[0] + 0.02 * 0.5, rel=1e-12)


def test_the_printed_gains_are_the_defaults():
    p = H.HybridFuzzyPIDParams()
    assert (p.k1, p.kp, p.e0) == (0.93, 5.6, 0.92)


@pytest.mark.parametrize("which", ["flc", "precompensator"])
def test_fuzzy_systems_equal_scikit_fuzzy(which):
    pytest.importorskip("skfuzzy")
    from looplab.controllers.fuzzy.reference import to_skfuzzy

    fs = getattr(H.HybridFuzzyPIDParams(), which)()
    sim, _, _ = to_skfuzzy(fs)
    out = fs.outputs[0]
    worst = 0.0
    for a in np.linspace(-0.9, 0.9, 5):
        for b in np.linspace(-0.9, 0.9, 5):
            x = a / fs.inputs[0].scale
            y = b / fs.inputs[1].scale
            ours = fs.evaluate(x, y)[0]
            sim.input[fs.inputs[0].name] = a
            sim.input[fs.inputs[1].name] = b
            try:
                sim.compute()
                got = sim.output[out.name]
            except (ValueError, AssertionError, KeyError):  # no rule fires (a sparse table): ours gives 0
                assert ours == 0.0
                continue
            worst = max(worst, abs(ours - out.scale * got))
    assert worst < 1e-9
