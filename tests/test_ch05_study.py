"""Chapter 5's study: its claims logic on numbers made up here (no run), and the printed
hardware values typed from the seed text (Sect. 4)."""

from __future__ import annotations

import math

from looplab.report.claims import NOT_REPRODUCED, NOT_RUN_QUICK, NOT_TESTABLE, REPRODUCED
from looplab.studies.ch05 import study as S


def _sse(pid_heave=1.0, pd_heave=0.05, pid_yaw=0.05):
    pid = {
        "surge_mm": 0.3,
        "sway_mm": 0.3,
        "heave_mm": pid_heave,
        "roll_deg": 0.02,
        "pitch_deg": 0.02,
        "yaw_deg": pid_yaw,
    }
    pd = {"surge_mm": 0.1, "sway_mm": 0.1, "heave_mm": pd_heave, "roll_deg": 0.01, "pitch_deg": 0.01, "yaw_deg": 0.01}
    for d in (pid, pd):
        d["max_linear_mm"] = max(d["surge_mm"], d["sway_mm"], d["heave_mm"])
        d["max_angular_deg"] = max(d["roll_deg"], d["pitch_deg"], d["yaw_deg"])
    return {"pid": pid, "pdgc": pd}


def _steps(diverged=False):
    return {c: {d: {"diverged": diverged and c == "pid" and d == 2} for d in range(6)} for c in ("pid", "pdgc")}


def _verdicts(rows):
    return {r["claim"]: r["verdict"] for r in rows}


def test_the_steps_and_printed_values_match_the_seed_text():
    assert S.STEPS[:3] == (0.02, 0.02, 0.02)
    assert all(math.isclose(math.degrees(a), 2.0) for a in S.STEPS[3:])
    assert S.SINES[1] == (0.01, 2.0) and math.isclose(math.degrees(S.SINES[4][0]), 1.0) and S.SINES[4][1] == 2.0
    printed = {p for _, p, _, _ in S.PRINTED}
    assert printed == {"0.41", "1.01", "0.04", "0.052", "0.1", "0.03"}


def test_the_trend_rows_follow_the_numbers():
    v = _verdicts(S._step_claims(_sse(), _steps(), "hydraulic"))
    assert set(v.values()) == {REPRODUCED}
    # PDGC leaves 0.5 mm in heave: above 1 % of the 20 mm step
    v = _verdicts(S._step_claims(_sse(pd_heave=0.5), _steps(), "hydraulic"))
    assert v["PDGC removes the gravity error in heave (steady-state error converges to zero)"] == NOT_REPRODUCED
    # the PID's heave error within the margin: it leaves no error to speak of
    v = _verdicts(S._step_claims(_sse(pid_heave=0.1, pd_heave=0.05), _steps(), "hydraulic"))
    assert v["the classical PID leaves a gravity error in heave"] == NOT_REPRODUCED
    assert v["under the classical PID the largest linear steady-state error is in heave (gravity)"] == NOT_REPRODUCED
    v = _verdicts(S._step_claims(_sse(), _steps(diverged=True), "hydraulic"))
    assert v["both controllers are stable on the steps"] == NOT_REPRODUCED


def test_quick_leaves_the_steady_state_rows_unjudged_and_the_hardware_rows_untestable():
    rows = S._step_claims(_sse(), _steps(), "hydraulic", quick=True)
    assert [r["verdict"] for r in rows[:-1]] == [NOT_RUN_QUICK] * (len(rows) - 1)
    assert rows[-1]["verdict"] == REPRODUCED
    assert {r["verdict"] for r in S._printed_rows(_sse())} == {NOT_TESTABLE}
    assert {r["verdict"] for r in S._sine_claims(None, None)} == {NOT_RUN_QUICK}
