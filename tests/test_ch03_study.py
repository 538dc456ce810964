"""``looplab reproduce ch03 --quick``: the JSON the issue names, the claims table per
docs/claims.md (the default reading named, every source row judged), the report written; and
the measures against the filtered traces computed here with scipy."""

from __future__ import annotations

import json

import numpy as np
import pytest


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    from looplab.studies.ch03.study import reproduce

    out = tmp_path_factory.mktemp("ch03")
    # the first 3 s of each manoeuvre (the whole --quick runs in `reproduce all --quick`)
    payload, text = reproduce(out, quick=True, backend="python", duration=3.0)
    return out, payload, text


def test_quick_payload_has_the_issues_keys(quick):
    out, payload, text = quick
    assert payload["tyre"]["cornering_stiffness_N_per_rad_at_2256N"] == pytest.approx(5820.6 * 4.44822, rel=1e-3)
    for man in ("step_steer", "dlc"):
        for c in ("passive", "pid", "pid_rmr"):
            m = payload["manoeuvres"][man][c]
            assert m["status"] == "ok"
            for k in ("roll_peak_deg", "roll_rate_peak_deg_s", "heave_acc_rms_m_s2"):
                assert np.isfinite(m[k]) and m[k] > 0
    assert payload["default_reading"] == "literal"
    on_disk = json.loads((out / "ch03.json").read_text())
    assert on_disk["claims_score"] == payload["claims_score"]
    assert (out / "report.md").exists() and (out / "report.html").exists()
    assert "claims:" in text


def test_quick_claims_follow_the_rule(quick):
    _, payload, _ = quick
    rows = payload["claims"]
    src = [r for r in rows if r["origin"] == "source"]
    # 2 manoeuvres x 4 signals x 2 comparisons + the DLC's two 'minor' rows, all judged
    assert len(src) == 18 and all(r["reading"] == "literal" for r in src)
    assert all(r["verdict"] in ("reproduced", "not reproduced") for r in src)
    sc = payload["claims_score"]
    assert sc["total"] == 18 and sc["matched"] == sum(r["verdict"] == "reproduced" for r in src)
    # the Monte Carlo's rows need the full run
    mc = [r for r in rows if r["reading"] == "monte-carlo"]
    assert mc and all(r["verdict"] == "not run (--quick)" for r in mc)


def test_roll_ordering_in_the_step_steer(quick):
    _, payload, _ = quick
    m = payload["manoeuvres"]["step_steer"]
    assert m["pid_rmr"]["roll_peak_deg"] < m["pid"]["roll_peak_deg"] < m["passive"]["roll_peak_deg"]


def test_measures_are_the_filtered_traces():
    from scipy.signal import butter, filtfilt

    from looplab.studies.ch03.study import measures

    t = np.arange(1001) * 0.01
    rng = np.random.default_rng(0)
    sig = {k: rng.normal(size=t.size) * 0.01 for k in ("phi", "phi_dot", "Z_s_ddot", "Z_s", "a_y", "r", "Y")}
    sig["v_x"] = np.full(t.size, 10.0)
    m = measures(t, sig)
    b, a = butter(5, 5.0 / 50.0)  # 5 Hz of the 50 Hz Nyquist
    assert m["roll_peak_deg"] == pytest.approx(np.degrees(np.max(np.abs(filtfilt(b, a, sig["phi"])))), rel=1e-12)
    acc = filtfilt(b, a, sig["Z_s_ddot"])
    assert m["heave_acc_rms_m_s2"] == pytest.approx(np.sqrt(np.mean(acc**2)), rel=1e-12)


def test_heun_is_the_chapters_second_order_step():
    # x' = -a x + w: one Heun step multiplies by 1 - ah + (ah)^2/2 and adds h w (1 - ah/2)
    from looplab.controllers.mimo_pi import constant_command
    from looplab.engine.system import SystemPlant
    from looplab.studies.ch03.heun import heun_run

    def deriv(x, uc, w, p, dx):
        dx[0] = -p[0] * x[0] + w[0]

    def output(x, uc, p, y):
        y[0] = x[0]

    a, h, w = 3.0, 0.01, 2.0
    plant = SystemPlant(deriv, output, np.array([a]), np.array([1.0]), states=("x",), inputs=("u",), outputs=("y",))
    ctrl = constant_command([0.0], 1, h)
    t, y, ok = heun_run(plant, ctrl, np.full((200, 1), w), h, 1.0, h=h)
    x, want = 1.0, [1.0]
    for _ in range(100):
        x = x * (1 - a * h + (a * h) ** 2 / 2) + h * w * (1 - a * h / 2)
        want.append(x)
    assert ok and t[-1] == pytest.approx(1.0, rel=1e-12)
    assert np.allclose(y[:, 0], want, rtol=1e-12, atol=0)
