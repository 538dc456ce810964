"""``looplab reproduce ch08 --quick --json``: the report files, the JSON's fields, and the claims
rows judged by the one rule (docs/claims.md)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from looplab.report.claims import NOT_REPRODUCED, NOT_RUN_QUICK, REPRODUCED
from looplab.studies.ch08 import study


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("ch08")
    p = subprocess.run(
        [sys.executable, "-m", "looplab", "reproduce", "ch08", "--out", str(out), "--quick", "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    return out, json.loads(p.stdout)


def test_reproduce_ch08_quick_json(quick):
    out, payload = quick
    assert (out / "report.md").is_file() and (out / "report.html").is_file() and (out / "responses.png").is_file()
    b = payload["beam"]
    assert np.allclose(b["beta_L_clamped_free"], [1.8751, 4.6941, 7.8548], atol=0.5e-4)
    assert b["modes"] == 4 and "convergence" in b
    assert payload["surrogate"] is None and payload["speed_ratio"] is None  # --quick: no data set
    assert payload["backend"] == "python"
    rows = payload["claims"]
    assert all(r["reading"] == study.DEFAULT_READING for r in rows)
    assert {r["verdict"] for r in rows if "surrogate" in r["claim"] or "U-shaped" in r["claim"]} == {NOT_RUN_QUICK}
    sc = payload["claims_score"]
    assert sc["total"] == sum(r["verdict"] in (REPRODUCED, NOT_REPRODUCED) for r in rows if r["origin"] == "source")


def _resp(vib0, vibopt, ov_opt, ov_max):
    def one(kvc, vib, ov):
        return {"kvc": kvc, "residual_vibration_m": vib, "rms_deflection_m": vib, "overshoot_pct": ov, "criterion": 1.0}

    return {"zero": one(0.0, vib0, 0.0), "optimum": one(3e5, vibopt, ov_opt), "maximum": one(1e6, 0.01, ov_max)}


BEAM = {"convergence": {"modes": [2, 4], "first_frequency_hz": [6.0, 6.0]}}


def test_u_shape_row_needs_an_interior_minimum_and_monotone_sides():
    k = np.linspace(0, 1e6, 11)
    u = {"kvc": k, "criterion": (k - 3e5) ** 2 + 1.0}
    rows = study.claims(BEAM, _resp(1, 0.5, 0.0, 10.0), u, None, [], False)
    row = next(r for r in rows if "U-shaped" in r["claim"])
    assert row["verdict"] == REPRODUCED
    falling = {"kvc": k, "criterion": 10.0 - k / 1e6}  # minimum at the end: not a U
    rows = study.claims(BEAM, _resp(1, 0.5, 0.0, 10.0), falling, None, [], False)
    assert next(r for r in rows if "U-shaped" in r["claim"])["verdict"] == NOT_REPRODUCED


def test_overshoot_rows_use_the_one_percent_margin():
    rows = study.claims(BEAM, _resp(1.0, 0.5, 0.9, 1.1), None, None, [], True)
    by = {r["claim"].split(" (")[0][:30]: r["verdict"] for r in rows}
    avoid = next(r for r in rows if "avoids" in r["claim"])
    over = next(r for r in rows if "makes the joint overshoot" in r["claim"])
    vib = next(r for r in rows if "suppresses" in r["claim"])
    assert avoid["verdict"] == REPRODUCED and over["verdict"] == REPRODUCED and vib["verdict"] == REPRODUCED
    rows = study.claims(BEAM, _resp(0.4, 0.5, 1.2, 0.9), None, None, [], True)
    assert {r["verdict"] for r in rows if "overshoot" in r["claim"] or "suppresses" in r["claim"]} == {NOT_REPRODUCED}
    assert by
