"""``looplab reproduce ch01 --quick``: the claims table and both reports."""

from __future__ import annotations

import json


def test_reproduce_ch01_quick(cli, tmp_path):
    rc, out, err = cli("reproduce", "ch01", "--out", tmp_path, "--quick", "--json")
    assert rc == 0, err
    pl = json.loads(out)
    rows = {r["claim"]: r for r in pl["claims"]}
    assert (tmp_path / "report.md").exists() and (tmp_path / "report.html").exists()
    dry = rows["Case 1 dry: printed M4 K = Eq. 25 [alpha G(0) + (1-alpha) CB]^-1"]
    assert dry["verdict"] == "reproduced"
    assert pl["printed"]["m4_alpha_best_dry"] == __import__("pytest").approx(0.995, abs=1e-3)
    ss = [r for r in pl["claims"] if r["claim"].startswith("BSM1 open-loop steady state")][0]
    assert ss["verdict"] == "reproduced"
    assert "Claims" in (tmp_path / "report.md").read_text()
    ki = [r for c, r in rows.items() if c.startswith("Case 1 constant: Table 3's K_i")][0]
    assert ki["verdict"] == "reproduced"
    assert any(c.startswith("Case 1 identification") and r["verdict"] == "not run (--quick)" for c, r in rows.items())
    assert "Case 1 (DO3, DO4, DO5" in (tmp_path / "report.md").read_text()
