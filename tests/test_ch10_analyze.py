"""``looplab analyze hydraulic-cylinder --controller pid --json``: the margins equal
python-control's on the loop built here from Eq. 6 (the linear model without its dead zone:
inside the dead band the linearised valve has no gain) and the generic PID's discrete form."""

from __future__ import annotations

import json
import math

import pytest

from looplab.cli.main import main


def test_analyze_margins_equal_python_control(capsys):
    import control

    rc = main(["analyze", "hydraulic-cylinder", "--controller", "pid", "--json", "--set", "plant.dead_zone=0"])
    assert rc in (0, None)
    d = json.loads(capsys.readouterr().out)
    m = d["margins"][0]
    from looplab.plants.hydraulic_cylinder import HydraulicCylinderParams

    p = HydraulicCylinderParams(dead_zone=0.0)
    c = p.coefficients()
    # Eq. 6 typed: b0 / (s (a2 s^2 + a1 s + a0)), times the potentiometer's 50 V/m
    G = control.tf([50.0 * c["b0"]], [c["a2"], c["a1"], c["a0"], 0.0])
    Ts = 0.005
    P = control.sample_system(G, Ts, method="zoh")
    z = control.tf([1.0, 0.0], [1.0], Ts)
    C = 5.6 + 1.0 * Ts * z / (z - 1)  # the plant's PID defaults: kp 5.6, ki 1/s, backward rectangle
    gm, pm, _, wpc, wgc, _ = control.stability_margins(C * P)
    assert m["phase_margin"] == pytest.approx(pm, rel=1e-6)
    assert m["w_gain_crossover"] == pytest.approx(wgc, rel=1e-6)
    # python-control's only phase crossover is the DC end of the two integrators (PI and the
    # piston), where |L| is infinite: no crossing in the band, as looplab's "inf" says
    assert wpc < 1e-2 and gm < 1e-3
    assert m["gain_margin"] in ("inf", math.inf) and m["w_phase_crossover"] is None
    # a 10 % error in K_P moves the crossover by about as much: the check would see it
    wgc2 = control.stability_margins((1.1 * 5.6 + Ts * z / (z - 1)) * P)[4]
    assert abs(wgc2 - m["w_gain_crossover"]) > 0.05 * wgc
