"""The chapter-10 plant (hydraulic-cylinder): Table 3's values typed from the seed text, Eq. 6-7
against the state-space model of Eqs. 2, 4, 5 (python-control), the hydraulic natural frequency
and damping against python-control's poles, and the stiff run's step by the engine's check."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from looplab import registry as R
from looplab.plants.hydraulic_cylinder import HydraulicCylinderParams, hydraulic_cylinder_plant

LPM = 1e-3 / 60.0
BAR = 1e5
P = HydraulicCylinderParams()


def test_table3_values_as_printed():
    # Table 3: cylinder 16 mm / 10 mm, 200 mm stroke; 1.5 l/min at 5 bar per control edge;
    # 0-100 % in 60 ms; pump 60 bar; leakage < 0.01 l/min at 60 bar; +-10 V; 0-10 V over 200 mm
    assert (P.piston_d, P.rod_d, P.stroke) == (0.016, 0.010, 0.200)
    assert P.q_nom == pytest.approx(1.5 * LPM, rel=1e-12)
    assert P.dp_nom == pytest.approx(5 * BAR, rel=1e-12)
    assert P.t_step == 0.060 and P.ps == pytest.approx(60 * BAR, rel=1e-12)
    assert P.leak_q == pytest.approx(0.01 * LPM, rel=1e-12)
    assert P.u_max == 10.0 and P.pot_gain * P.stroke == pytest.approx(10.0, rel=1e-12)
    # the areas (DERIVED in the digest): 2.011e-4 and 1.225e-4 m^2
    assert P.area_a == pytest.approx(2.011e-4, abs=5e-8)
    assert P.area_b == pytest.approx(1.225e-4, abs=5e-8)


def test_full_open_no_load_flow_by_the_square_root_law():
    # each edge drops 30 bar at no load: 1.5 l/min * sqrt(30 / 5)
    assert P.q_full_open() / LPM == pytest.approx(1.5 * math.sqrt(6.0), rel=1e-12)
    # a 10 % error in the nominal flow or the rated drop shows
    assert replace(P, q_nom=1.1 * P.q_nom).q_full_open() / LPM != pytest.approx(1.5 * math.sqrt(6.0), rel=0.05)
    assert replace(P, dp_nom=1.1 * P.dp_nom).q_full_open() / LPM != pytest.approx(1.5 * math.sqrt(6.0), rel=0.03)


def _eq7(c):
    """Eq. 7 typed from the text, on the coefficients Kq, Kc, Ctp, beta, Vt, Ap, Mt, Bp."""
    k = 4 * c["beta"] / c["Vt"]
    kce = c["Kc"] + c["Ctp"]
    b0 = k * c["Kq"]
    a0 = k * ((c["Bp"] / c["Ap"]) * kce + c["Ap"])
    a1 = c["Bp"] / c["Ap"] + (4 * c["beta"] * c["Mt"] / (c["Vt"] * c["Ap"])) * kce
    a2 = c["Mt"] / c["Ap"]
    return b0, a0, a1, a2


@pytest.mark.parametrize("load", [0.0, 10.0])
def test_state_space_reduces_to_eq6_eq7(load):
    import control

    p = replace(P, load_mass=load)
    c = p.coefficients()
    b0, a0, a1, a2 = _eq7(c)
    tf = control.ss2tf(p.state_space())
    num = np.trim_zeros(np.ravel(tf.num[0][0]), "f")
    den = np.ravel(tf.den[0][0])
    # normalise both to a monic denominator s^3 + (a1/a2) s^2 + (a0/a2) s
    want_den = np.array([1.0, a1 / a2, a0 / a2, 0.0])
    got_den = den / den[0]
    assert np.allclose(got_den, want_den, rtol=1e-9, atol=1e-9 * abs(want_den).max())
    assert num[-1] / den[0] == pytest.approx(b0 / a2, rel=1e-9)
    # frequency responses agree
    w = np.logspace(0, 4, 50)
    g1 = control.frequency_response(p.state_space(), w).complex
    g2 = control.frequency_response(control.tf([b0], [a2, a1, a0, 0.0]), w).complex
    assert np.max(np.abs(np.ravel(g1) - np.ravel(g2)) / np.abs(np.ravel(g2))) < 1e-9


def test_natural_frequency_and_damping_against_python_control_poles():
    import control

    c = P.coefficients()
    # the cylinder's position is an integrator: python-control's damp divides by its wn = 0
    with np.errstate(invalid="ignore"):
        wn, zeta, _poles = control.damp(P.state_space(), doprint=False)
    k = np.argmax(wn)
    # the exact pair of Eq. 6's quadratic; Merritt's omega_h, zeta_h to the first order of B Kce / Ap^2
    small = c["Bp"] * (c["Kc"] + c["Ctp"]) / c["Ap"] ** 2
    assert wn[k] == pytest.approx(c["omega_h"] * math.sqrt(1 + small), rel=1e-9)
    assert zeta[k] == pytest.approx(c["zeta_h"], rel=2 * small + 1e-9)
    # omega_h typed: sqrt(4 beta Ap^2 / (Vt Mt))
    assert c["omega_h"] == pytest.approx(math.sqrt(4 * 1e9 * c["Ap"] ** 2 / (c["Vt"] * 1.0)), rel=1e-12)


@pytest.mark.parametrize("model", ["linear", "fluid-power"])
def test_default_step_is_justified_by_the_convergence_check(model):
    pm = R.plant("hydraulic-cylinder")
    cm = R.controller("pid", pm)
    sc = replace(pm.scenario(), duration=0.4)
    cp = cm.Params(**pm.controller_defaults("pid"))
    chk = pm.step_check(pm.params(model=model), cm, cp, sc, backend="python")
    assert chk["ok"], chk
    # and five inner steps are not enough: the check can fail
    assert not pm.step_check(pm.params(model=model), cm, cp, replace(sc, substeps=5), backend="python")["ok"]


def test_fluid_power_model_agrees_with_the_linear_one_on_a_step():
    """Both readings of the rig under the same PID: the square-root valve and the linear Eq. 2
    share the full-open flow, so the 3 -> 7 V step differs little."""
    from looplab.registry import simulate

    out = {}
    for m in ("linear", "fluid-power"):
        r = simulate("hydraulic-cylinder", "pid", backend="python", **{"plant.model": m, "scenario.duration": 1.0})
        assert r.metrics["status"] == "ok"
        out[m] = np.asarray(r.signals["y_pot"])
    # the spool lag and the asymmetric areas shift the transient by up to a few tenths of a volt
    assert np.max(np.abs(out["linear"] - out["fluid-power"])) < 0.5
    assert abs(out["linear"][-1] - out["fluid-power"][-1]) < 0.05
    assert out["linear"][-1] > 6.5


def test_fluid_power_rest_state_is_an_equilibrium():
    plant = hydraulic_cylinder_plant(replace(P, model="fluid-power"))
    dx = np.zeros(5)
    plant.deriv(plant.x0, np.zeros(1), np.zeros(1), plant.params, dx)
    assert np.max(np.abs(dx[:3])) < 1e-12
    # closed centre: only the leakage across the piston moves the pressures (C_tp = 0.01 l/min / 60 bar)
    p = replace(P, model="fluid-power")
    pa, pb = plant.x0[3], plant.x0[4]
    leak = (0.01 * LPM / (60 * BAR)) * (pa - pb)
    assert dx[3] == pytest.approx(-1e9 / (1e-5 + p.area_a * 0.06) * leak, rel=1e-9)
    assert dx[4] == pytest.approx(1e9 / (1e-5 + p.area_b * 0.14) * leak, rel=1e-9)
