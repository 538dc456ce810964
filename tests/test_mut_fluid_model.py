"""The chapter-10 plant (:mod:`looplab.plants.hydraulic_cylinder.model`) away from its defaults:
every declared bound at its edge, the cross checks of ``__post_init__``, the assumed defaults as
docs/ch10.md's table lists them, the derived values and Eq. 7's coefficients with a tank pressure,
a load and another K_c opening, and both right-hand sides (the fluid-power one with dry friction,
the end stops, the laminar band, no spool lag and the second-order spool) against the module
docstring's equations typed here again, without the fluid_power kernels."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from looplab.plants.hydraulic_cylinder.model import HydraulicCylinderParams, hydraulic_cylinder_plant

P = HydraulicCylinderParams()


def test_assumed_defaults_are_docs_ch10s():
    # docs/ch10.md "Values: printed and assumed" and the class docstring
    assert (P.model, P.spool) == ("linear", "first-order")
    assert (P.beta, P.mass, P.load_mass, P.B, P.dead_zone, P.line_volume) == (1.0e9, 1.0, 0.0, 200.0, 2.0, 1e-5)
    assert (P.kc_opening, P.spool_tau, P.spool_zeta, P.pt) == (0.5, 0.020, 0.7, 0.0)
    assert (P.Fc, P.Fs, P.vs, P.veps) == (0.0, 0.0, 0.01, 1e-4)
    assert (P.ks, P.cs, P.dp_lin, P.y0) == (1e7, 1e4, 1e4, 0.06)


# (field, a value it refuses, a value it takes, other fields set with it so that only the bound acts)
BOUNDS = [
    ("piston_d", 0.0, 0.5, {"rod_d": 0.0}),
    ("piston_d", -0.5, 0.5, {"rod_d": 0.0}),
    ("rod_d", -0.5, 0.0, {}),
    ("stroke", 0.0, 0.5, {"y0": 0.0}),
    ("stroke", -0.5, 0.5, {"y0": 0.0}),
    ("q_nom", 0.0, 0.5, {}),
    ("q_nom", -0.5, 0.5, {}),
    ("dp_nom", 0.0, 0.5, {}),
    ("dp_nom", -0.5, 0.5, {}),
    ("t_step", -0.5, 0.0, {}),
    ("spool_tau", -0.5, 0.0, {}),
    ("spool_zeta", 0.0, 0.5, {}),
    ("spool_zeta", -0.5, 0.5, {}),
    ("ps", 0.0, 0.5, {}),
    ("ps", -0.5, 0.5, {}),
    ("pt", -0.5, 0.0, {}),
    ("leak_q", -0.5, 0.0, {}),
    ("u_max", 0.0, 0.5, {"dead_zone": 0.0}),
    ("u_max", -0.5, 0.5, {"dead_zone": 0.0}),
    ("pot_gain", 0.0, 0.5, {}),
    ("pot_gain", -0.5, 0.5, {}),
    ("beta", 0.0, 0.5, {}),
    ("beta", -0.5, 0.5, {}),
    ("mass", 0.0, 0.5, {}),
    ("mass", -0.5, 0.5, {}),
    ("load_mass", -0.5, 0.0, {}),
    ("B", -0.5, 0.0, {}),
    ("dead_zone", -0.5, 0.0, {}),
    ("line_volume", 0.0, 0.5, {}),
    ("line_volume", -0.5, 0.5, {}),
    ("kc_opening", 0.0, 1.0, {}),
    ("kc_opening", -0.5, 1.0, {}),
    ("kc_opening", 1.5, 1.0, {}),
    ("Fc", -0.5, 0.0, {}),
    ("Fs", -0.5, 0.0, {}),
    ("vs", 0.0, 0.5, {}),
    ("vs", -0.5, 0.5, {}),
    ("veps", 0.0, 0.5, {}),
    ("veps", -0.5, 0.5, {}),
    ("ks", 0.0, 0.5, {}),
    ("ks", -0.5, 0.5, {}),
    ("cs", -0.5, 0.0, {}),
    ("dp_lin", -0.5, 0.0, {}),
    ("y0", -0.5, 0.0, {}),
]


@pytest.mark.parametrize("name, bad, good, extra", BOUNDS)
def test_each_bound_at_its_edge(name, bad, good, extra):
    with pytest.raises(ValueError, match=rf"^{name}={bad!r}: "):
        HydraulicCylinderParams(**{**extra, name: bad})
    assert getattr(HydraulicCylinderParams(**{**extra, name: good}), name) == good


@pytest.mark.parametrize(
    "kw, field",
    [
        ({"rod_d": 0.016}, "rod_d"),  # rod as thick as the piston: no annulus
        ({"dead_zone": 10.0}, "dead_zone"),  # dead zone the whole command
        ({"y0": 0.2001}, "y0"),
        ({"pt": 60e5}, "pt"),  # tank at supply
    ],
)
def test_cross_checks_refuse_the_edge(kw, field):
    with pytest.raises(ValueError, match=rf"^{field}="):
        HydraulicCylinderParams(**kw)


def test_cross_checks_take_what_is_just_inside():
    HydraulicCylinderParams(rod_d=0.0159, dead_zone=9.99, y0=0.2, pt=59e5)


# a rig away from every default: tank pressure, a load, another opening, dry friction
Q = HydraulicCylinderParams(
    piston_d=0.025, rod_d=0.012, stroke=0.3, q_nom=4e-5, dp_nom=7e5, t_step=0.05, spool_tau=0.015, spool_zeta=0.55,
    ps=90e5, pt=3e5, leak_q=2e-7, u_max=8.0, pot_gain=30.0, beta=1.3e9, mass=2.0, load_mass=3.0, B=150.0,
    dead_zone=1.2, line_volume=2e-5, kc_opening=0.8, Fc=15.0, Fs=25.0, vs=0.02, veps=3e-4, ks=3e7, cs=2e4,
    dp_lin=2e4, y0=0.1,
)  # fmt: skip


def test_derived_values_typed():
    aa, ab = math.pi / 4 * 0.025**2, math.pi / 4 * (0.025**2 - 0.012**2)
    assert Q.area_a == pytest.approx(aa, rel=1e-14) and Q.area_b == pytest.approx(ab, rel=1e-14)
    assert Q.lap == pytest.approx(-1.2 / 8.0, rel=1e-15)
    assert Q.cv == pytest.approx(4e-5 / ((1 - 0.15) * math.sqrt(7e5)), rel=1e-14)
    assert Q.tau == 0.015 and Q.total_mass == 5.0
    # full signal, no load: each edge drops (p_S - p_T)/2
    assert Q.q_full_open() == pytest.approx(4e-5 * math.sqrt(87e5 / 2 / 7e5), rel=1e-14)
    assert replace(Q, t_step=0.0).spool_wn == 0.0
    assert Q.spool_wn > 0.0


def _coefficients(p):
    """Eqs. 2-7 typed (model.py's docstring; K_c of valve.py's Merritt coefficients at the
    opening kc_opening, each edge dropping (p_S - p_T)/2; C_tp the leakage over p_S - p_T)."""
    ap = math.pi / 4 * p.piston_d**2
    vt = ap * p.stroke + 2 * p.line_volume
    lap = -p.dead_zone / p.u_max
    cv = p.q_nom / ((1 + lap) * math.sqrt(p.dp_nom))
    r = math.sqrt((p.ps - p.pt) / 2)
    kq = cv * (1 + lap) * r / p.u_max
    kc = cv * p.kc_opening / (4 * r)
    ctp = p.leak_q / (p.ps - p.pt)
    mt = p.mass + p.load_mass
    k = 4 * p.beta / vt
    kce = kc + ctp
    return {
        "Kq": kq, "Kc": kc, "Ctp": ctp, "Vt": vt, "Ap": ap, "Mt": mt, "beta": p.beta, "Bp": p.B,
        "m": p.u_max / (p.u_max - p.dead_zone), "b0": k * kq, "a0": k * (p.B / ap * kce + ap),
        "a1": p.B / ap + 4 * p.beta * mt / (vt * ap) * kce, "a2": mt / ap,
        "omega_h": math.sqrt(4 * p.beta * ap**2 / (vt * mt)),
        "zeta_h": kce / ap * math.sqrt(p.beta * mt / vt) + p.B / (4 * ap) * math.sqrt(vt / (p.beta * mt)),
    }  # fmt: skip


def test_coefficients_are_eq7_away_from_the_defaults():
    got, want = Q.coefficients(), _coefficients(Q)
    assert set(got) == set(want)
    for k in want:
        assert got[k] == pytest.approx(want[k], rel=1e-13), k


def test_transfer_and_state_space_are_eq6():
    c = _coefficients(Q)
    tf = Q.transfer()
    assert np.allclose(np.ravel(tf.num[0][0]), [c["b0"]], rtol=1e-13, atol=0)
    assert np.allclose(np.ravel(tf.den[0][0]), [c["a2"], c["a1"], c["a0"], 0.0], rtol=1e-13, atol=0)
    ss = Q.state_space()
    k = 4 * c["beta"] / c["Vt"]
    a = [[0, 1, 0], [0, -c["Bp"] / c["Mt"], c["Ap"] / c["Mt"]], [0, -k * c["Ap"], -k * (c["Kc"] + c["Ctp"])]]
    assert np.allclose(ss.A, a, rtol=1e-13, atol=0)
    assert np.allclose(ss.B, [[0], [0], [k * c["Kq"]]], rtol=1e-13, atol=0)
    assert np.array_equal(ss.C, [[1, 0, 0]]) and np.array_equal(ss.D, [[0]])


def _rhs(plant, x, u, f):
    dx = np.zeros(len(x))
    plant.deriv(np.asarray(x, float), np.array([u]), np.array([f]), plant.params, dx)
    return dx


def test_linear_plant_away_from_the_defaults():
    plant = hydraulic_cylinder_plant(Q)
    assert plant.states == ("y_s", "v", "P_L") and np.array_equal(plant.x0, [0.1, 0.0, 0.0])
    assert (tuple(plant.u_min), tuple(plant.u_max)) == ((-8.0,), (8.0,))
    c = _coefficients(Q)
    for x, u, f in (([0.12, 0.02, 3e5], 5.0, 40.0), ([0.2, -0.01, -2e5], -7.5, -5.0), ([0.05, 0.0, 1e5], 1.0, 0.0)):
        uv = c["m"] * (u - 1.2) if u > 1.2 else (c["m"] * (u + 1.2) if u < -1.2 else 0.0)
        ql = c["Kq"] * uv - c["Kc"] * x[2]
        want = [
            x[1],
            (c["Ap"] * x[2] - 150.0 * x[1] - f) / 5.0,
            4 * 1.3e9 / c["Vt"] * (ql - c["Ctp"] * x[2] - c["Ap"] * x[1]),
        ]
        assert np.allclose(_rhs(plant, x, u, f), want, rtol=1e-12, atol=0)
    y = np.zeros(1)
    plant.output(np.array([0.1, 0.0, 0.0]), np.zeros(1), plant.params, y)
    assert y[0] == pytest.approx(30.0 * 0.1, rel=1e-15)


def _root(dp, d):
    """The orifice's root with its laminar cubic below d (orifice.py's docstring)."""
    if abs(dp) >= d:
        return math.copysign(math.sqrt(abs(dp)), dp)
    return dp * (3 - abs(dp) / d) / (2 * math.sqrt(d))


def _fluid_rhs(p, x, u, f, xv=None):
    """model.py's fluid-power model typed: the lap -d/u_max, four edges to p_S and p_T, the
    chambers under beta with the cross leak C_tp = leak_q / (p_S - p_T), viscous, Coulomb and
    Stribeck friction, the end stops; ``xv``: the spool's position when it has no lag."""
    aa, ab = math.pi / 4 * p.piston_d**2, math.pi / 4 * (p.piston_d**2 - p.rod_d**2)
    lap = -p.dead_zone / p.u_max
    cv = p.q_nom / ((1 + lap) * math.sqrt(p.dp_nom))
    s = min(max(x[0] if xv is None else xv, -1.0), 1.0)
    y, v, pa, pb = x[1], x[2], x[3], x[4]
    d = p.dp_lin
    qa = cv * (max(s + lap, 0) * _root(p.ps - pa, d) - max(-s + lap, 0) * _root(pa - p.pt, d))
    qb = cv * (max(-s + lap, 0) * _root(p.ps - pb, d) - max(s + lap, 0) * _root(pb - p.pt, d))
    ci = p.leak_q / (p.ps - p.pt)
    dpa = p.beta / (p.line_volume + aa * y) * (qa - aa * v - ci * (pa - pb))
    dpb = p.beta / (p.line_volume + ab * (p.stroke - y)) * (qb + ab * v + ci * (pa - pb))
    fr = p.B * v + (p.Fc + (p.Fs - p.Fc) * math.exp(-((v / p.vs) ** 2))) * math.tanh(v / p.veps)
    stop = 0.0
    if y < 0:
        stop = -p.ks * y - (p.cs * v if v < 0 else 0.0)
    elif y > p.stroke:
        stop = -p.ks * (y - p.stroke) - (p.cs * v if v > 0 else 0.0)
    acc = (aa * pa - ab * pb - f - fr + stop) / (p.mass + p.load_mass)
    return [v, acc, dpa, dpb]


# spool open each way, one edge's drop inside the laminar band (p_A 1 bar above the tank), the
# piston past either end, moving into and out of the stop
STATES = [
    ([0.6, 0.12, 0.01, 40e5, 30e5], 5.0, 30.0),
    ([-0.5, 0.2, -0.03, 3.1e5, 50e5], -6.0, -10.0),
    ([0.9, -0.002, -0.05, 20e5, 60e5], 7.9, 0.0),
    ([-0.9, 0.302, 0.04, 70e5, 10e5], -2.0, 100.0),
    ([0.3, 0.305, -0.04, 89.5e5, 3.05e5], 9.0, 0.0),
    ([0.05, 0.15, 0.0, 45e5, 45e5], 0.0, 0.0),
]


@pytest.mark.parametrize("x, u, f", STATES)
def test_fluid_power_plant_first_order_spool(x, u, f):
    p = replace(Q, model="fluid-power")
    plant = hydraulic_cylinder_plant(p)
    dx = _rhs(plant, x, u, f)
    assert dx[0] == pytest.approx((u / 8.0 - x[0]) / 0.015, rel=1e-13)
    assert np.allclose(dx[1:], _fluid_rhs(p, x, u, f), rtol=1e-12, atol=0)


@pytest.mark.parametrize("x, u, f", STATES)
def test_fluid_power_plant_without_spool_lag_uses_the_command(x, u, f):
    p = replace(Q, model="fluid-power", spool_tau=0.0)
    dx = _rhs(hydraulic_cylinder_plant(p), x, u, f)
    assert dx[0] == 0.0
    assert np.allclose(dx[1:], _fluid_rhs(p, x, u, f, xv=u / 8.0), rtol=1e-12, atol=0)


@pytest.mark.parametrize("x, u, f", STATES)
def test_fluid_power_plant_second_order_spool(x, u, f):
    p = replace(Q, model="fluid-power", spool="second-order")
    plant = hydraulic_cylinder_plant(p)
    assert plant.states == ("x_v", "y_s", "v", "p_A", "p_B", "xd_v")
    wn, z = p.spool_wn, 0.55
    dx = _rhs(plant, x + [0.7], u, f)
    assert dx[0] == 0.7
    assert dx[5] == pytest.approx(wn * wn * (u / 8.0 - x[0]) - 2 * z * wn * 0.7, rel=1e-12)
    assert np.allclose(dx[1:5], _fluid_rhs(p, x, u, f), rtol=1e-12, atol=0)
    # no step time: no lag either, the spool is the command
    q = replace(p, t_step=0.0)
    dx = _rhs(hydraulic_cylinder_plant(q), x + [0.7], u, f)
    assert dx[0] == 0.0 and dx[5] == 0.0
    assert np.allclose(dx[1:5], _fluid_rhs(q, x, u, f, xv=u / 8.0), rtol=1e-12, atol=0)


def test_fluid_power_rest_state_and_output():
    p = replace(Q, model="fluid-power")
    plant = hydraulic_cylinder_plant(p)
    aa, ab = math.pi / 4 * 0.025**2, math.pi / 4 * (0.025**2 - 0.012**2)
    pb0 = 3e5 + (90e5 - 3e5) / 2  # half way between tank and supply
    assert plant.x0 == pytest.approx([0.0, 0.1, 0.0, pb0 * ab / aa, pb0], rel=1e-14)
    assert plant.states == ("x_v", "y_s", "v", "p_A", "p_B")
    assert (tuple(plant.u_min), tuple(plant.u_max), plant.disturbances) == ((-8.0,), (8.0,), ("F_L",))
    y = np.zeros(1)
    plant.output(np.array([0.3, 0.1, 0.0, 1e5, 1e5]), np.zeros(1), plant.params, y)
    assert y[0] == pytest.approx(30.0 * 0.1, rel=1e-15)
    second = hydraulic_cylinder_plant(replace(p, spool="second-order"))
    assert len(second.x0) == 6 and second.x0[5] == 0.0
