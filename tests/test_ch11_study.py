"""``looplab reproduce ch11``'s pieces: the references' shapes, the error band against numpy on
the run's own trace, the claims' orderings on bands given by hand (a DNN-PID band inside the
PID's is reproduced, outside is not), the printed bands typed from the text, and a short
in-process reproduction's payload (``gradient_check_max_rel_error``, every band, valid rows)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.report.claims import NOT_REPRODUCED, NOT_RUN_QUICK, NOT_TESTABLE, REPRODUCED, VERDICTS
from looplab.studies.ch11 import runs as RU
from looplab.studies.ch11 import study as ST


def test_reference_shapes():
    A, P = RU.AMPLITUDE, RU.PERIOD
    t = np.array([0.0, P / 8, P / 4, P / 2, 3 * P / 4, P])
    np.testing.assert_allclose(RU.reference_signal("triangular", t), [0, A / 2, A, 0, -A, 0], atol=1e-12)
    # trapezoid: up in P/8, held a quarter period, down to -A
    tz = np.array([0.0, P / 16, P / 8, P / 4, 3 * P / 8, P / 2, 5 * P / 8, 3 * P / 4])
    np.testing.assert_allclose(RU.reference_signal("trapezoidal", tz), [0, A / 2, A, A, A, 0, -A, -A], atol=1e-12)
    ts = np.linspace(0, 20, 7)
    np.testing.assert_allclose(RU.reference_signal("sine-0.05Hz", ts), A * np.sin(2 * np.pi * 0.05 * ts), rtol=1e-14)
    np.testing.assert_allclose(RU.reference_signal("sine-0.2Hz", ts), A * np.sin(2 * np.pi * 0.2 * ts), rtol=1e-14)


def test_band_is_the_late_max_abs_error():
    r = RU.run("sine-0.2Hz", 2.0, {"learning": False}, 3.0)
    t, y, ref = r["trace"]["t"], r["trace"]["y"], r["trace"]["r"]
    late = t >= 1.5 - 1e-9
    assert r["band_deg"] == float(np.max(np.abs(ref[late] - y[late])))
    assert r["initial_max_error_deg"] == float(np.max(np.abs(ref - y)))  # 3 s: all of it is initial
    # the reference the loop saw is the 0.2 Hz sine of amplitude 10 deg, held per period
    np.testing.assert_allclose(ref, RU.reference_signal("sine-0.2Hz", np.round(t / 0.01) * 0.01), atol=1e-9)


def test_printed_bands_are_the_texts():
    # typed from the chapter (digest B3): triangle +-0.5 / +-1.5, up to +-2 at 2 kg; trapezoid +-0.5 / +-2,
    # up to +-2.2; 0.05 Hz HYP +-1, SIG +-1.5, PID +-3, up to +-4; 0.2 Hz HYP +-1 at 2 kg, SIG +-1.5 at 0.5 kg
    P = ST.PRINTED
    assert P[("triangular", 0.5)] == {"PID": "1.5", "DNN-PID-SIG": "0.5", "DNN-PID-HYP": "0.5"}
    assert P[("triangular", 2.0)]["PID"] == "2"
    assert P[("trapezoidal", 0.5)]["PID"] == "2" and P[("trapezoidal", 2.0)]["PID"] == "2.2"
    assert P[("sine-0.05Hz", 0.5)] == {"PID": "3", "DNN-PID-SIG": "1.5", "DNN-PID-HYP": "1"}
    assert P[("sine-0.05Hz", 2.0)]["PID"] == "4"
    assert P[("sine-0.2Hz", 2.0)]["DNN-PID-HYP"] == "1" and P[("sine-0.2Hz", 0.5)]["DNN-PID-SIG"] == "1.5"


def _fake(bands, status="ok"):
    runs = {}
    for (ref, pl), d in bands.items():
        runs[ST._key(ref, pl)] = {
            lab: {"band_deg": b, "initial_max_error_deg": b, "status": status} for lab, b in d.items()
        }
    return runs


def test_claims_are_orderings():
    runs = _fake(
        {
            ("triangular", 0.5): {"PID": 1.5, "DNN-PID-SIG": 0.5, "DNN-PID-HYP": 0.5},
            ("triangular", 2.0): {"PID": 2.0, "DNN-PID-SIG": 0.51, "DNN-PID-HYP": 2.5},
        }
    )
    rows = {r["claim"]: r for r in ST._claims(runs, "gain-sign", quick=False)}
    assert (
        rows["DNN-PID-SIG's error band lies inside the conventional PID's (triangular, 0.5 kg)"]["verdict"]
        == REPRODUCED
    )
    assert (
        rows["DNN-PID-HYP's error band lies inside the conventional PID's (triangular, 2 kg)"]["verdict"]
        == NOT_REPRODUCED
    )
    assert rows["the conventional PID's error band widens at 2 kg (triangular)"]["verdict"] == REPRODUCED
    # 'the same good result': within 5 % (0.51 against 0.5 is 2 %; 2.5 against 0.5 is not)
    assert rows["DNN-PID-SIG gives the same band at 2 kg as at 0.5 kg (triangular)"]["verdict"] == REPRODUCED
    assert rows["DNN-PID-HYP gives the same band at 2 kg as at 0.5 kg (triangular)"]["verdict"] == NOT_REPRODUCED
    quick = ST._claims(runs, "gain-sign", quick=True)
    assert quick and all(r["verdict"] == NOT_RUN_QUICK for r in quick)


def test_a_short_reproduction(tmp_path, monkeypatch):
    monkeypatch.setitem(ST.DURATION, "quick", 0.5)
    payload, text = ST.reproduce(tmp_path, quick=True)
    assert payload["gradient_check_max_rel_error"] < 1e-6
    assert set(payload["bands"]) == {ST._key(r, p) for r in RU.REFERENCES for p in RU.PAYLOADS}
    for d in payload["bands"].values():
        assert set(d) == set(RU.CONTROLLERS) and all(math.isfinite(v) and v > 0 for v in d.values())
    assert all(r["verdict"] in VERDICTS for r in payload["claims"])
    printed = [r for r in payload["claims"] if r["verdict"] == NOT_TESTABLE]
    assert len(printed) == 16  # every printed number (16 bands): a hardware band, not testable
    assert payload["claims_score"]["total"] == 0  # --quick judges no ordering
    assert (tmp_path / "report.md").is_file() and (tmp_path / "ch11.json").is_file()
    assert "gradient check" in text


@pytest.mark.parametrize("reading", sorted(ST.READINGS))
def test_readings_are_valid_settings(reading):
    from looplab.controllers.dnn_pid import DNNPIDParams

    for lab in RU.CONTROLLERS:
        DNNPIDParams(**ST._settings(lab, reading))
    assert ST.DEFAULT_READING in ST.READINGS
