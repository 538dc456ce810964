"""A 10 % error in any valve, cylinder or rule-table value of chapter 10 fails here: each check
types the seed text's values (Table 3, Tables 1 and 2, K_1, K_P, e_0; the seed is
shared/seeds/001_fa4f4cf2394485ed.txt) and the formulas the module docstrings state, and
compares them with what the model *uses* (its right-hand sides, its fuzzy systems, its switch),
not only with the defaults it holds (tests/test_ch10_plant.py and test_ch10_controllers.py check
those). Values marked assumed are the defaults docs/ch10.md lists."""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.controllers import hybrid_fuzzy_pid as H
from looplab.engine.frame import F_R, F_Y, N_FRAME
from looplab.engine.system import SystemPlant
from looplab.plants.hydraulic_cylinder import HydraulicCylinderParams, hydraulic_cylinder_plant

LPM = 1e-3 / 60.0
BAR = 1e5
# Table 3 typed: cylinder 16 mm / rod 10 mm / stroke 200 mm; valve 1.5 l/min at 5 bar per control
# edge, leakage 0.01 l/min at 60 bar; pump 60 bar; set point +-10 V; potentiometer 0-10 V / 200 mm
D_P, D_R, STROKE = 0.016, 0.010, 0.200
Q_N, DP_N, LEAK, P_S, U_MAX, POT = 1.5 * LPM, 5 * BAR, 0.01 * LPM, 60 * BAR, 10.0, 10.0 / 0.200
# assumed (docs/ch10.md): bulk modulus, mass, viscous friction, dead zone, line volume, spool lag,
# K_c's opening
BETA, MASS, B_P, DZ, V_LINE, TAU, KC_OPEN = 1e9, 1.0, 200.0, 2.0, 1e-5, 0.020, 0.5
A_A = math.pi / 4 * D_P**2
A_B = math.pi / 4 * (D_P**2 - D_R**2)

# Sect. 4: K_1 = 0.93, K_P = 5.6, e_0 = 0.92
K1, KP, E0 = 0.93, 5.6, 0.92
# Table 1 (rows e, columns De; NB N Z P PB) and Table 2 (NB NM NS ZO PS PM PB; "." an empty cell)
SEED_TABLE1 = """
NB NB N N Z
NB N N Z P
N N Z P P
N Z P P PB
Z P P PB PB
"""
SEED_TABLE2 = """
. NB NB NB NM . .
. . . NM NM . .
. . . NS PS . PM
NB NB NM ZO PS PM PM
NB NB NM PS PM PB PB
. . NM PM . PB .
. . PM PB . . .
"""


def _rows(text):
    return [line.split() for line in text.strip().splitlines()]


def _sqrt_signed(dp):
    return math.copysign(math.sqrt(abs(dp)), dp)


# -- the plant's right-hand sides at arbitrary states ---------------------------------------


def _linear_rhs(x, u, f_load):
    """Eqs. 1, 2, 4, 5 typed, their coefficients from Table 3 (valve.py / model.py docstrings)."""
    _y, v, pl = x
    m = U_MAX / (U_MAX - DZ)
    uv = m * (u - DZ) if u > DZ else (m * (u + DZ) if u < -DZ else 0.0)
    lap = -DZ / U_MAX
    cv = Q_N / ((1 + lap) * math.sqrt(DP_N))
    kq = cv * (1 + lap) * math.sqrt(P_S / 2) / U_MAX  # full-open no-load flow per volt of u_v
    kc = cv * KC_OPEN / (4 * math.sqrt(P_S / 2))
    ctp = LEAK / P_S
    vt = A_A * STROKE + 2 * V_LINE
    ql = kq * uv - kc * pl
    return [v, (A_A * pl - B_P * v - f_load) / MASS, 4 * BETA / vt * (ql - ctp * pl - A_A * v)]


def _fluid_rhs(x, u, f_load):
    """The Table 3 rig (model.py's docstring): spool lag, four square-root edges, two chambers."""
    xv, y, v, pa, pb = x
    lap = -DZ / U_MAX
    cv = Q_N / ((1 + lap) * math.sqrt(DP_N))
    xc = min(max(xv, -1.0), 1.0)
    qa = cv * (max(xc + lap, 0) * _sqrt_signed(P_S - pa) - max(-xc + lap, 0) * _sqrt_signed(pa))
    qb = cv * (max(-xc + lap, 0) * _sqrt_signed(P_S - pb) - max(xc + lap, 0) * _sqrt_signed(pb))
    ci = LEAK / P_S
    dpa = BETA / (V_LINE + A_A * y) * (qa - A_A * v - ci * (pa - pb))
    dpb = BETA / (V_LINE + A_B * (STROKE - y)) * (qb + A_B * v + ci * (pa - pb))
    return [(u / U_MAX - xv) / TAU, v, (A_A * pa - A_B * pb - f_load - B_P * v) / MASS, dpa, dpb]


def _rhs(model, x, u, f_load):
    plant = hydraulic_cylinder_plant(HydraulicCylinderParams(model=model))
    dx = np.zeros(len(x))
    plant.deriv(np.asarray(x, float), np.array([u]), np.array([f_load]), plant.params, dx)
    return dx


@pytest.mark.parametrize(
    "x, u, f",
    [([0.05, 0.03, 4e5], 6.5, 3.0), ([0.17, -0.02, -1.5e6], -4.0, -10.0), ([0.1, 0.0, 2e5], 1.0, 0.0)],
)
def test_linear_model_uses_table3(x, u, f):
    got = _rhs("linear", x, u, f)
    want = _linear_rhs(x, u, f)
    assert np.allclose(got, want, rtol=1e-12, atol=0.0)


@pytest.mark.parametrize(
    "x, u, f",
    [
        # the spool well open each way, pressures that put every edge's drop above dp_lin
        ([0.7, 0.05, 0.012, 31 * BAR, 24 * BAR], 8.0, 5.0),
        ([-0.6, 0.16, -0.02, 22 * BAR, 41 * BAR], -9.0, -20.0),
        ([0.35, 0.12, 0.0, 12 * BAR, 47 * BAR], 2.5, 0.0),
    ],
)
def test_fluid_power_model_uses_table3(x, u, f):
    got = _rhs("fluid-power", x, u, f)
    want = _fluid_rhs(x, u, f)
    assert np.allclose(got, want, rtol=1e-12, atol=0.0)


def test_fluid_power_rest_pressures_hold_the_piston_at_half_supply():
    # p_B = p_S / 2 and p_A A_A = p_B A_B (model.py: balanced at rest)
    plant = hydraulic_cylinder_plant(HydraulicCylinderParams(model="fluid-power"))
    assert plant.x0[4] == pytest.approx(P_S / 2, rel=1e-12)
    assert plant.x0[3] == pytest.approx(P_S / 2 * A_B / A_A, rel=1e-12)
    assert plant.x0[1] == pytest.approx(0.060, rel=1e-12)


@pytest.mark.parametrize("model", ["linear", "fluid-power"])
def test_command_limits_and_potentiometer(model):
    plant = hydraulic_cylinder_plant(HydraulicCylinderParams(model=model))
    assert tuple(plant.u_min) == (-U_MAX,) and tuple(plant.u_max) == (U_MAX,)
    x = np.array(plant.x0, float)
    yv = np.zeros(1)
    plant.output(x, np.zeros(1), plant.params, yv)
    pos = x[0] if model == "linear" else x[1]
    assert yv[0] == pytest.approx(POT * pos, rel=1e-12)


# -- the fuzzy systems at each cell's centre ------------------------------------------------


def _centroid(k, n):
    """Centre of gravity of term k of n evenly spaced triangles on [-1, 1] (shoulders: the end
    terms are half triangles, centroid a third of the spacing in from the end)."""
    h = 2.0 / (n - 1)
    c = -1.0 + k * h
    if k == 0:
        return c + h / 3
    if k == n - 1:
        return c - h / 3
    return c


@pytest.mark.parametrize(
    "which, empty", [("flc", "no-rule"), ("precompensator", "no-rule"), ("precompensator", "zero")]
)
def test_each_rule_fires_its_printed_consequent(which, empty):
    """At the centre of cell (e_i, De_j) that cell's rule fires fully and its neighbours' at most
    by rounding: the output is the consequent's centroid. A changed cell, a transposed table or a
    swapped label moves the output by a sixth of the range or more. Table 2's empty cells: read
    as ZO (``empty="zero"``) they give 0; read as no rule, a rounding-level firing of a
    neighbour's rule gives that rule's whole consequent (centre of gravity normalises the
    firing away), so there only the printed cells are checked."""
    prm = H.HybridFuzzyPIDParams(empty=empty)
    fs = getattr(prm, which)()
    table = _rows(SEED_TABLE1 if which == "flc" else SEED_TABLE2)
    labels = ["NB", "N", "Z", "P", "PB"] if which == "flc" else ["NB", "NM", "NS", "ZO", "PS", "PM", "PB"]
    span = prm.u_span if which == "flc" else prm.mu_span
    n = len(labels)
    worst, checked = 0.0, 0
    for i in range(n):
        for j in range(n):
            cell = table[i][j]
            if cell == ".":
                if empty == "no-rule":
                    continue
                cell = "ZO"
            e = (-1.0 + i * 2.0 / (n - 1)) * prm.e_span
            de = (-1.0 + j * 2.0 / (n - 1)) * prm.de_span
            want = span * _centroid(labels.index(cell), n)
            worst = max(worst, abs(fs.evaluate(e, de)[0] - want) / span)
            checked += 1
    assert checked == (28 if (which, empty) == ("precompensator", "no-rule") else n * n)
    # the discretised universe (step 0.01) moves an end term's centroid by < 1e-3 of the range
    assert worst < 2e-3


# -- the switch at e_0 and Eq. 24's K_1 ------------------------------------------------------


def _plant():
    def deriv(x, uc, w, p, dx):
        dx[0] = 0.0

    def out(x, uc, p, y):
        y[0] = 0.0

    return SystemPlant(deriv, out, np.zeros(1), np.zeros(1), states=("x",), inputs=("u",), outputs=("y",))


def _first_step(ctrl, r):
    s = ctrl.state0.copy()
    fr = np.zeros((N_FRAME, 1))
    fr[F_R, 0], fr[F_Y, 0] = r, 0.0
    u = np.zeros(1)
    ctrl.step(s, ctrl.params, fr, u)
    return u[0], s


@pytest.mark.parametrize("r, flc", [(0.97 * E0, False), (1.03 * E0, True), (0.5, False), (2.0, True)])
def test_the_switch_is_at_e0(r, flc):
    prm = H.HybridFuzzyPIDParams(precompensate=False)
    u, s = _first_step(H.hybrid_fuzzy_pid(prm, 0.005, _plant(), "hybrid-fuzzy-pid"), r)
    assert s[H.S.flc] == (1.0 if flc else 0.0)
    if flc:  # Eq. 24 with y'_m = r (no pre-compensator): K_1 r plus Table 1's FLC
        assert u == pytest.approx(K1 * r + prm.flc().evaluate(r, r)[0], rel=1e-12)  # no limits here
    else:  # Eq. 15 from rest: K_P De' + K_I e' with De' = e' = r
        assert u == pytest.approx(KP * r + prm.ki * r, rel=1e-12)
