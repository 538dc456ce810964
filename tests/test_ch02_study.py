"""``looplab reproduce ch02``'s parts: the kinematics and stability sections of its payload
and the claims logic (the whole --quick run is the reports test's)."""

import numpy as np
import pytest

from looplab.report.claims import NOT_RUN_QUICK, NOT_TESTABLE, REPRODUCED
from looplab.studies.ch02 import study


def test_kinematics_section():
    k = study.kinematics_check(quick=True)
    assert k["branches"] == 8 and k["poses"] > 40
    assert k["fk_ik_max_error_m"] < 1e-9
    # the text's preferable branches a and e: every elbow the same side, mirror images
    a, e = k["branches_at_home"]["a"], k["branches_at_home"]["e"]
    assert a["signs"] == [1, 1, 1] and e["signs"] == [-1, -1, -1]
    assert np.allclose(a["alpha_deg"], [-x for x in e["alpha_deg"]], atol=1e-9)


@pytest.fixture(scope="module")
def stab():
    return study.stability(quick=True)


def test_stability_section_with_the_text_gains(stab):
    s = stab
    near = s["experiment_region_pm_35mm"]
    # (48)'s necessary part from the text alone: 0.22 > 0.176; the M term adds little
    assert near["eq48"]["holds"] and 0.0 < near["eq48"]["margin"] < 0.22 - 0.176
    assert near["eq47"]["holds"]
    assert not s["kd_in_m_per_s_experiment_region"]["eq47"]["holds"]
    assert "linearised_loop" not in s  # full runs only


def fake_run(settled_abs, settled_mean, rise=0.02, over=30.0):
    return {
        "settled_mean_abs_px": settled_mean,
        "settled_abs_mean_px": settled_abs,
        "first_x_step_rise_s": rise,
        "first_x_step_overshoot_pct": over,
        "diverged_at_s": None,
    }


def test_claims_logic(stab):
    runs = {"with K_I": fake_run(0.1, 0.4), "without K_I": fake_run(2.5, 2.5), "held step": None}
    runs.pop("held step")
    rows = study.claims(runs, stab)
    by = {r["claim"]: r for r in rows if r["reading"] == study.DEFAULT_READING}
    assert by["with integral action the position error settles around 0.5 pixels"]["verdict"] == NOT_TESTABLE
    assert by["the integral action removes the steady state error"]["verdict"] == REPRODUCED  # 0.1 <= 0.32 px
    assert by["without integral action a steady-state error remains"]["verdict"] == REPRODUCED
    quick = study.claims(runs, stab, quick=True)
    assert {r["verdict"] for r in quick if "removes the steady" in r["claim"]} == {NOT_RUN_QUICK}
    worse = study.claims({"with K_I": fake_run(0.5, 0.6), "without K_I": fake_run(2.5, 2.5)}, stab)
    assert [r["verdict"] for r in worse if "removes the steady" in r["claim"]] == ["not reproduced"]


def test_registered():
    from looplab import registry as R

    R.load_studies()
    assert R.study("ch02").default_out == "results/ch02"
    assert R.study("ch02").default_backend == "auto"  # nothing to compile: "auto" runs it interpreted
    assert R.plant("rrr3").default_controller == "visual-pid"
